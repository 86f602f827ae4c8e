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


def test_a_sweep_whose_stdout_closes_stops_its_runs_and_says_where_they_stand(tmp_path):
    """Two runs at once (--jobs 2); the reader goes after the first line. The small run's
    result line meets the closed pipe while the larger run is under way: that run is
    stopped with its checkpoint (before 2026-12-24 the sweep waited for it to finish, for
    hours on a real specimen, and left it as "running" in the table), the table is
    honest, and stderr, still open, says how to go on."""
    import csv

    out = tmp_path / "s"
    command = [sys.executable, "-m", "mesolab", "sweep", str(EXAMPLE),
               "--set", "specimen.cell=0.002", "--set", "specimen.notches=[]",
               "--set", "loading.max_strain=0.01",
               "--set", "loading.stop_at_fraction_of_peak=0.01",
               "--vary", "specimen.size=[0.02,0.02],[0.2,0.2]", "--jobs", "2", "--out", str(out)]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    first = process.stdout.readline()
    process.stdout.close()
    error = process.stderr.read().decode()
    status = process.wait(timeout=600)
    assert first.decode().startswith("mesolab sweep: 2 run(s)")
    assert status == 141, error
    assert "its output pipe closed; 1 of 2 run(s) finished" in error
    assert "--resume" in error and "Traceback" not in error
    with open(out / "sweep.csv", newline="") as table:
        status_of = {row["run"]: row["status"] for row in csv.DictReader(table)}
    # the larger run: stopped while stepping (its checkpoint saved) or still building its
    # lattice (nothing to save); never left "running", never run to its end
    assert status_of["size=0.02x0.02"] == "finished"
    assert status_of["size=0.2x0.2"] in ("interrupted", "not run")
    assert (status_of["size=0.2x0.2"] == "interrupted") == \
        (out / "size=0.2x0.2" / "checkpoint.npz").is_file()
    assert not (out / "size=0.2x0.2" / "summary.json").exists()
