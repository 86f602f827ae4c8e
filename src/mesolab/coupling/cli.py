"""``mesolab couple SCENARIO.toml [--out DIR] [--resume | --overwrite]``: run a coupled
DEM-FEM scenario (the "further step" of thesis App. B): spheres thrown at an elastic
block (``test.type = "impact"``) or a packing deposited on an elastic column
(``"granular_load"``); see :mod:`mesolab.coupling.scenario` for the keys.

The top-level CLI adds ``--quiet`` and ``--threads``. The scenario is validated and the
state built before anything is written, so bad input (exit status 2) never touches an
existing result folder.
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

NOTE = ("note: coupled runs use 1 thread unless --threads N is given, as dem and fem runs "
        "do (a step is a dozen short compiled passes). Results do not depend on the thread "
        "count: each sphere and each node gathers its own contacts' forces. A checkpoint is "
        "written every [run] checkpoint_seconds (default 60 s) and on Ctrl-C/SIGTERM; "
        "--resume continues it to the same curve.csv.")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``mesolab couple``."""
    add_scenario_arguments(parser, "couple",
                           "coupled scenario: [solid], [spheres] or [packing], [contact], "
                           "[test], [run] tables (SI); test.type: impact, granular_load", NOTE)


def run(args: argparse.Namespace) -> int:
    """Run the scenario; return the exit status (0 on success)."""
    from mesolab.coupling.runner import run_scenario
    from mesolab.coupling.scenario import load

    with thread_count(args, one_by_default=True):
        scenario = load(read_scenario(args))
        scenario.solid.mesh = beside_scenario(args, scenario.solid.mesh)
        out = output_folder(args, "couple")
        summary = run_scenario(scenario, out, progress=show_progress(args),
                               resume=bool(args.resume), overwrite=bool(args.overwrite))
    if not quiet(args):
        if summary["test"] == "impact":
            # None where it cannot be measured (no contact, no initial speed or energy)
            restitution, error = (("n/a" if summary[key] is None else f"{summary[key]:{spec}}")
                                  for key, spec in (("restitution", ".4g"),
                                                    ("energy_error", ".2g")))
            extra = (f"restitution {restitution}, contact "
                     f"{summary['contact_duration']:.4g} s, energy error {error}")
        else:
            extra = (f"column force {summary['force_ratio']:.4f} x the weight, mid-third "
                     f"strain {summary['strain_ratio']:.4f} x F/(EA)")
        print(f"mesolab couple: {summary['test']} of {summary['spheres']} spheres on "
              f"{summary['elements']} tetrahedra, {summary['steps']} steps: {extra}; "
              f"results in {out}/")
    return 0
