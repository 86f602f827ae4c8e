"""A closed output pipe (``mesolab ... | head``) ends the command quietly, not with a traceback."""

import subprocess
import sys
from pathlib import Path

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "tension_2d.toml"


def test_a_closed_stdout_pipe_stops_the_command_quietly_with_status_141(tmp_path):
    # 3000 planned runs print about 150 kB, more than a pipe's buffer, so the writer
    # meets the closed pipe while it is still listing (before 2026-12-23: BrokenPipeError
    # and a traceback on stderr)
    command = [sys.executable, "-m", "mesolab", "sweep", str(EXAMPLE),
               "--vary", "specimen.seed=1..3000", "--dry-run", "--out", str(tmp_path / "s")]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    first = process.stdout.readline()
    process.stdout.close()                       # what `| head -1` does after one line
    error = process.stderr.read().decode()
    status = process.wait(timeout=300)
    assert first.decode().startswith(str(tmp_path / "s" / "seed=1"))
    assert status == 141, error
    assert error == ""
    assert not (tmp_path / "s").exists()         # a dry run writes nothing, even cut short
