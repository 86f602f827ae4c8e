"""The scenario subcommands' shared steps (``mesolab.core.command``): silo, dem, fem and
couple runs take one thread unless ``--threads`` is given, and restore the pool afterwards."""

from __future__ import annotations

import argparse
from pathlib import Path

import numba
import pytest

from mesolab.cli import main
from mesolab.core.command import output_folder, thread_count

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
needs_two = pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2,
                               reason="needs a Numba pool of 2 threads or more")


@needs_two
def test_thread_count_gives_one_thread_unless_asked_and_restores_the_pool():
    numba.set_num_threads(2)
    with thread_count(argparse.Namespace(threads=None), one_by_default=True):
        assert numba.get_num_threads() == 1
    assert numba.get_num_threads() == 2
    with thread_count(argparse.Namespace(threads=2), one_by_default=True):
        assert numba.get_num_threads() == 2
    with thread_count(argparse.Namespace(threads=None), one_by_default=False):
        assert numba.get_num_threads() == 2
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)


@needs_two
@pytest.mark.parametrize("command, example, package", [
    ("silo", "silo/mass_flow.toml", "silo"),
    ("dem", "dem/triaxial.toml", "dem"),
    ("fem", "fem/wave_free_end.toml", "fem"),
    ("couple", "coupling/impact.toml", "coupling"),
])
def test_engine_subcommands_run_on_one_thread_by_default(command, example, package, tmp_path,
                                                         monkeypatch):
    import importlib

    runner = importlib.import_module(f"mesolab.{package}.runner")
    seen = []

    def fake_run(scenario, out, progress, resume, overwrite):
        seen.append(numba.get_num_threads())
        return {}

    monkeypatch.setattr(runner, "run_scenario", fake_run)
    numba.set_num_threads(2)
    scenario = str(EXAMPLES / example)
    assert main([command, scenario, "--out", str(tmp_path / "a"), "--quiet"]) == 0
    assert main([command, scenario, "--out", str(tmp_path / "b"), "--quiet",
                 "--threads", "2"]) == 0
    assert seen == [1, 2]
    assert numba.get_num_threads() == 2
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)


def test_default_output_folder_is_named_after_command_and_scenario():
    args = argparse.Namespace(out=None, scenario="cases/triaxial.toml")
    assert output_folder(args, "dem") == Path("dem-triaxial")
    assert output_folder(argparse.Namespace(out="x/y", scenario="s.toml"), "fem") == Path("x/y")
