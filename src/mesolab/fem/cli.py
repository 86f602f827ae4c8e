"""``mesolab fem SCENARIO.toml [--out DIR] [--resume | --overwrite]``: run an explicit
FEM scenario: a tetrahedral beam in uniaxial extension (thesis Fig. B.5), a stress pulse
along a bar (``test.type = "wave"``) or a cantilever under gravity
(``test.type = "cantilever"``); see :mod:`mesolab.fem.scenario` for the keys.

The top-level CLI adds ``--quiet`` and ``--threads``. The scenario is validated and the
mesh and state built before anything is written, so bad input (exit status 2) never
touches an existing result folder.

FEM runs use one thread unless ``--threads`` is given (:data:`NOTE` says why).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from mesolab.config import read_toml

NOTE = ("note: FEM runs use 1 thread unless --threads N is given. A step is a few short "
        "parallel loops (one fork/join each); measured on 2 cores shared with other work, "
        "the 100k-tetrahedron benchmark stepped 3.4 times slower on 2 threads than on 1 "
        "while the other core was busy (24.7 against 7.3 ms per step) and 2.0 to 2.3 times "
        "faster when it was idle (3.5-4.2 against 8.0-9.3 ms); meshes of a few thousand "
        "elements lost on 2 threads even then (0.12 against 0.05-0.08 ms per step). Give "
        "--threads on idle cores for meshes of 1e5 elements and more. Results never depend "
        "on the thread count (each node gathers its element forces in a fixed order). A "
        "checkpoint is written every [run] checkpoint_seconds (default 60 s) and on "
        "Ctrl-C/SIGTERM; --resume continues it to the same results.")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``mesolab fem``."""
    parser.epilog = NOTE
    parser.add_argument("scenario", metavar="SCENARIO.toml",
                        help="FEM scenario: [mesh], [material], [test], [run] tables (SI "
                             "units); test.type: uniaxial_extension, wave, cantilever")
    parser.add_argument("--out", metavar="DIR", default=None,
                        help="result folder (default: fem-<scenario name>)")
    parser.add_argument("--resume", action="store_true",
                        help="continue the interrupted run in --out from its checkpoint.npz")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace results already in --out")


def run(args: argparse.Namespace) -> int:
    """Run the scenario; return the exit status (0 on success)."""
    import numba

    from mesolab.fem.runner import headline, run_scenario
    from mesolab.fem.scenario import load

    previous = numba.get_num_threads()
    if getattr(args, "threads", None) is None:
        # per-step parallel loops lose when a thread is descheduled (see NOTE)
        numba.set_num_threads(1)
    try:
        scenario = load(read_toml(args.scenario))
        out = Path(args.out) if args.out else Path(f"fem-{Path(args.scenario).stem}")
        quiet = bool(getattr(args, "quiet", False))
        summary = run_scenario(scenario, out, progress=not quiet and sys.stderr.isatty(),
                               resume=bool(args.resume), overwrite=bool(args.overwrite))
    finally:
        numba.set_num_threads(previous)
    if not quiet:
        print(f"mesolab fem: {summary['test']} of {summary['elements']} tetrahedra in "
              f"{summary['steps']} steps: {headline(summary)}; results in {out}/")
    return 0
