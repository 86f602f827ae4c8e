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

from mesolab.core.command import (
    add_scenario_arguments,
    beside_scenario,
    output_folder,
    quiet,
    read_scenario,
    show_progress,
    thread_count,
)

NOTE = ("note: FEM runs use 1 thread unless --threads N is given. A step is a few short "
        "parallel loops (one fork/join each); measured on 2 cores shared with other work, "
        "the 100k-tetrahedron benchmark stepped 3.4 times slower on 2 threads than on 1 "
        "while the other core was busy (24.7 against 7.3 ms per step) and 1.5 to 1.6 times "
        "faster when it was idle (2.2-2.9 against 3.4-4.4 ms); meshes of a few thousand "
        "elements lost on 2 threads even then (0.12 against 0.05-0.08 ms per step). Give "
        "--threads on idle cores for meshes of 1e5 elements and more. Results never depend "
        "on the thread count (each node gathers its element forces in a fixed order). A "
        "checkpoint is written every [run] checkpoint_seconds (default 60 s) and on "
        "Ctrl-C/SIGTERM; --resume continues it to the same results.")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``mesolab fem``."""
    add_scenario_arguments(parser, "fem",
                           "FEM scenario: [mesh], [material], [test], [run] tables (SI "
                           "units); test.type: uniaxial_extension, wave, cantilever", NOTE)


def run(args: argparse.Namespace) -> int:
    """Run the scenario; return the exit status (0 on success)."""
    from mesolab.fem.runner import headline, run_scenario
    from mesolab.fem.scenario import load

    with thread_count(args, one_by_default=True):
        scenario = load(read_scenario(args))
        scenario.mesh.file = beside_scenario(args, scenario.mesh.file)
        out = output_folder(args, "fem")
        summary = run_scenario(scenario, out, progress=show_progress(args),
                               resume=bool(args.resume), overwrite=bool(args.overwrite))
    if not quiet(args):
        print(f"mesolab fem: {summary['test']} of {summary['elements']} tetrahedra in "
              f"{summary['steps']} steps: {headline(summary)}; results in {out}/")
    return 0
