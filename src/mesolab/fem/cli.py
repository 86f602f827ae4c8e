"""``mesolab fem SCENARIO.toml [--out DIR] [--resume | --overwrite]``: run an explicit
FEM scenario (a tetrahedral beam in uniaxial extension, thesis Fig. B.5).

The top-level CLI adds ``--quiet`` and ``--threads``. The scenario is validated and the
mesh and state built before anything is written, so bad input (exit status 2) never
touches an existing result folder.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from mesolab.config import read_toml

NOTE = ("note: results never depend on the thread count (each node gathers its element "
        "forces in a fixed order). A checkpoint is written every [run] checkpoint_seconds "
        "(default 60 s) and on Ctrl-C/SIGTERM; --resume continues it to the same results.")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``mesolab fem``."""
    parser.epilog = NOTE
    parser.add_argument("scenario", metavar="SCENARIO.toml",
                        help="FEM scenario: [mesh], [material], [test], [run] tables (SI units)")
    parser.add_argument("--out", metavar="DIR", default=None,
                        help="result folder (default: fem-<scenario name>)")
    parser.add_argument("--resume", action="store_true",
                        help="continue the interrupted run in --out from its checkpoint.npz")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace results already in --out")


def run(args: argparse.Namespace) -> int:
    """Run the scenario; return the exit status (0 on success)."""
    from mesolab.fem.runner import run_scenario
    from mesolab.fem.scenario import load

    scenario = load(read_toml(args.scenario))
    out = Path(args.out) if args.out else Path(f"fem-{Path(args.scenario).stem}")
    quiet = bool(getattr(args, "quiet", False))
    summary = run_scenario(scenario, out, progress=not quiet and sys.stderr.isatty(),
                           resume=bool(args.resume), overwrite=bool(args.overwrite))
    if not quiet:
        print(f"mesolab fem: {summary['test']} of {summary['elements']} tetrahedra in "
              f"{summary['steps']} steps: E = {summary['young_modulus']:.6g} Pa, "
              f"nu = {summary['poisson_ratio']:.4f}; results in {out}/")
    return 0
