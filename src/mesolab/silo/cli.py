"""``mesolab silo SCENARIO.toml [--out DIR] [--resume | --overwrite]``: run a silo
cellular-automaton scenario.

The top-level CLI adds ``--quiet`` and ``--threads``. The scenario is validated and the
geometry built before anything is written, so bad input (exit status 2) never touches
an existing result folder.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from mesolab.config import read_toml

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
    parser.epilog = THREADS_NOTE
    parser.add_argument("scenario", metavar="SCENARIO.toml",
                        help="silo scenario: [silo], [automaton], [run] tables (SI units)")
    parser.add_argument("--out", metavar="DIR", default=None,
                        help="result folder (default: silo-<scenario name>)")
    parser.add_argument("--resume", action="store_true",
                        help="continue the interrupted run in --out from its checkpoint.npz")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace results already in --out")


def run(args: argparse.Namespace) -> int:
    """Run the scenario; return the exit status (0 on success)."""
    import numba

    from mesolab.silo.runner import run_scenario
    from mesolab.silo.scenario import load

    previous = numba.get_num_threads()
    if getattr(args, "threads", None) is None:
        # fine-grained parallel loops (one fork/join per phase and step) lose badly when a
        # thread is descheduled, so threads are opt-in for silo runs (see THREADS_NOTE)
        numba.set_num_threads(1)
    try:
        scenario = load(read_toml(args.scenario))
        out = Path(args.out) if args.out else Path(f"silo-{Path(args.scenario).stem}")
        quiet = bool(getattr(args, "quiet", False))
        summary = run_scenario(scenario, out, progress=not quiet and sys.stderr.isatty(),
                               resume=bool(args.resume), overwrite=bool(args.overwrite))
    finally:
        numba.set_num_threads(previous)
    if not quiet:
        print(f"mesolab silo: {summary['model']} run of {summary['steps']} steps, "
              f"{summary['discharged']} particles discharged; results in {out}/")
    return 0
