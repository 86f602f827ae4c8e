"""``--threads N``: the thread count of the compiled kernels, set without breaking Numba."""

import subprocess
import sys

import pytest

from mesolab.cli import main

# A kernel compiled after ``--threads`` was applied: a fresh kernel cache compiles every
# kernel of a run at that point. Before 2026-12-17 the option also set the
# NUMBA_NUM_THREADS variable, after the subcommand's module had imported Numba; once
# the thread pool ran, Numba refused that changed variable at the next compilation, so
# ``mesolab run X --threads 1`` on a fresh install ended in a RuntimeError.
_COMPILE_AFTER_THREADS = """
import numba
import numpy as np
from mesolab.cli import _set_threads
_set_threads(1)
@numba.njit(parallel=True)
def total(values):
    result = 0.0
    for i in numba.prange(values.shape[0]):
        result += values[i]
    return result
print(total(np.ones(10)), numba.get_num_threads())
"""


def test_kernels_compile_after_the_thread_count_is_set():
    result = subprocess.run([sys.executable, "-c", _COMPILE_AFTER_THREADS],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    assert result.stdout.split() == ["10.0", "1"]


@pytest.mark.parametrize("value", ["0", "-2"])
def test_a_thread_count_below_one_exits_2_with_one_line(value, capsys, tmp_path):
    assert main(["bench", "--threads", value]) == 2
    error = capsys.readouterr().err.strip()
    assert error == f"mesolab bench: error: --threads must be >= 1 (got {value})"


def test_more_threads_than_numba_sees_are_capped_and_said(capsys):
    import numba

    from mesolab.cli import _set_threads

    available = numba.config.NUMBA_NUM_THREADS
    previous = numba.get_num_threads()
    try:
        _set_threads(available + 7)
        assert numba.get_num_threads() == available
        assert capsys.readouterr().err.strip() == (
            f"mesolab: --threads {available + 7} is more than the {available} Numba "
            f"sees here; using {available}")
        _set_threads(available)                     # at the limit: nothing to say
        assert capsys.readouterr().err == ""
    finally:
        numba.set_num_threads(previous)


@pytest.mark.parametrize("argv", [
    ["--threads", "3", "--quiet", "bench", "--all"],
    ["bench", "--all", "--threads", "3", "--quiet"],
    ["--quiet", "bench", "--threads", "3", "--all"],
])
def test_the_common_options_are_taken_before_the_command_or_after_it(argv):
    """``mesolab --threads 1 dic ...`` used to fail: the value was taken for the command
    ("invalid choice: '3'") and the subcommand's own default would have reset it."""
    from mesolab.cli import build_parser

    args = build_parser(argv).parse_args(argv)
    assert (args.command, args.threads, args.quiet) == ("bench", 3, True)
    plain = build_parser(["bench"]).parse_args(["bench"])
    assert (plain.threads, plain.quiet) == (None, False)
