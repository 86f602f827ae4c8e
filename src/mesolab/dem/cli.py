"""``mesolab dem SCENARIO.toml [--out DIR] [--resume | --overwrite]``: run a sphere DEM
scenario (gravity deposition, oedometric and triaxial compression; thesis Sect. 2.1,
App. B.2, Fig. B.3).

The top-level CLI adds ``--quiet`` and ``--threads``. The scenario is validated and the
packing built before anything is written, so bad input (exit status 2) never touches an
existing result folder.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from mesolab.config import read_toml

NOTE = ("A checkpoint is written every [run] checkpoint_seconds (default 60 s) and on "
        "Ctrl-C/SIGTERM; --resume continues it to the same curve.csv. Results do not "
        "depend on the thread count (each sphere gathers its own contacts' forces).")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``mesolab dem``."""
    parser.epilog = NOTE
    parser.add_argument("scenario", metavar="SCENARIO.toml",
                        help="DEM scenario: [packing], [material], [test], [run] tables (SI)")
    parser.add_argument("--out", metavar="DIR", default=None,
                        help="result folder (default: dem-<scenario name>)")
    parser.add_argument("--resume", action="store_true",
                        help="continue the interrupted run in --out from its checkpoint.npz")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace results already in --out")


def run(args: argparse.Namespace) -> int:
    """Run the scenario; return the exit status (0 on success)."""
    from mesolab.dem.runner import run_scenario
    from mesolab.dem.scenario import load

    scenario = load(read_toml(args.scenario))
    out = Path(args.out) if args.out else Path(f"dem-{Path(args.scenario).stem}")
    quiet = bool(getattr(args, "quiet", False))
    summary = run_scenario(scenario, out, progress=not quiet and sys.stderr.isatty(),
                           resume=bool(args.resume), overwrite=bool(args.overwrite))
    if not quiet:
        extra = (f", final stress {summary['final_stress']:.4g} Pa"
                 if "final_stress" in summary else "")
        if "peak_deviator_stress" in summary:
            extra = (f", peak deviator {summary['peak_deviator_stress']:.4g} Pa "
                     f"(friction angle {summary['peak_friction_angle']:.3g} deg)")
        print(f"mesolab dem: {summary['test']} of {summary['spheres']} spheres, "
              f"{summary['steps']} steps, {summary['contacts']} contacts{extra}; "
              f"results in {out}/")
    return 0
