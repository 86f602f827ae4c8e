"""``mesolab silo SCENARIO.toml [--out DIR] [--resume | --overwrite]``: run a silo
cellular-automaton scenario.

The top-level CLI adds ``--quiet`` and ``--threads``. The scenario is validated and the
geometry built before anything is written, so bad input (exit status 2) never touches
an existing result folder.
"""

from __future__ import annotations

import argparse

from mesolab.core.command import (
    add_scenario_arguments,
    output_folder,
    quiet,
    read_scenario,
    show_progress,
    thread_count,
)

THREADS_NOTE = ("note: --threads N sets the threads of the silo kernels (lattice gas: every "
                "phase; void automaton: the choice of sources, while the moves are serial); "
                "results never depend on the thread count. Silo runs use 1 thread unless "
                "--threads is given: each step is a few short parallel loops, and on cores "
                "shared with other work 2 threads were measured 10 to 50 times slower (OpenMP "
                "threads spin; with OMP_WAIT_POLICY=passive 0.7 times the speed). "
                "A checkpoint is written every "
                "[run] checkpoint_seconds (default 60 s) and on Ctrl-C/SIGTERM; --resume "
                "continues it to the same results.")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``mesolab silo``."""
    add_scenario_arguments(parser, "silo",
                           "silo scenario: [silo], [automaton], [run] tables (SI units)",
                           THREADS_NOTE)


def run(args: argparse.Namespace) -> int:
    """Run the scenario; return the exit status (0 on success)."""
    from mesolab.silo.runner import run_scenario
    from mesolab.silo.scenario import load

    # fine-grained parallel loops (one fork/join per phase and step) lose badly when a
    # thread is descheduled, so threads are opt-in for silo runs (see THREADS_NOTE)
    with thread_count(args, one_by_default=True):
        scenario = load(read_scenario(args))
        out = output_folder(args, "silo")
        summary = run_scenario(scenario, out, progress=show_progress(args),
                               resume=bool(args.resume), overwrite=bool(args.overwrite))
    if not quiet(args):
        print(f"mesolab silo: {summary['model']} run of {summary['steps']} steps, "
              f"{summary['discharged']} particles discharged; results in {out}/")
    return 0
