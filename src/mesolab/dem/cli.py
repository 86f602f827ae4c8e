"""``mesolab dem SCENARIO.toml [--out DIR] [--resume | --overwrite]``: run a sphere DEM
scenario (gravity deposition, oedometric and triaxial compression, tension of a bonded
specimen; thesis Sect. 2.1, Figs. 2.3-2.4, App. B.2, Fig. B.3).

The top-level CLI adds ``--quiet`` and ``--threads``. The scenario is validated and the
packing built before anything is written, so bad input (exit status 2) never touches an
existing result folder.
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

NOTE = ("note: DEM runs use 1 thread unless --threads N is given, as silo and fem runs do: "
        "a step is a few short parallel loops, which lose when a thread is descheduled on "
        "shared cores, and the examples' few hundred spheres gained nothing from a second "
        "idle core (triaxial example: 6.1-8.2 s on 1 thread, 6.9 s on 2). Results do not "
        "depend on the thread count (each sphere gathers its own contacts' forces). A "
        "checkpoint is written every [run] checkpoint_seconds (default 60 s) and on "
        "Ctrl-C/SIGTERM; --resume continues it to the same curve.csv.")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``mesolab dem``."""
    add_scenario_arguments(parser, "dem",
                           "DEM scenario: [packing], [material], [test], [run] tables (SI); "
                           "test.type: gravity_deposition, oedometric_compression, triaxial, "
                           "tension, three_point_bending", NOTE)


def run(args: argparse.Namespace) -> int:
    """Run the scenario; return the exit status (0 on success)."""
    from mesolab.dem.runner import run_scenario
    from mesolab.dem.scenario import load

    with thread_count(args, one_by_default=True):
        scenario = load(read_scenario(args))
        out = output_folder(args, "dem")
        summary = run_scenario(scenario, out, progress=show_progress(args),
                               resume=bool(args.resume), overwrite=bool(args.overwrite))
    if not quiet(args):
        extra = (f", final stress {summary['final_stress']:.4g} Pa"
                 if "final_stress" in summary else "")
        if summary["test"] == "tension":
            extra = (f", peak stress {summary['peak_stress']:.4g} Pa at strain "
                     f"{summary['strain_at_peak']:.3g}, {summary['bonds_broken']} of "
                     f"{summary['bonds_made']} bonds broken")
        if summary["test"] == "three_point_bending":
            extra = (f", peak force {summary['peak_force']:.4g} N at deflection "
                     f"{summary['deflection_at_peak']:.3g} m, {summary['bonds_broken']} of "
                     f"{summary['bonds_made']} bonds broken")
        if "peak_deviator_stress" in summary:
            extra = (f", peak deviator {summary['peak_deviator_stress']:.4g} Pa "
                     f"(friction angle {summary['peak_friction_angle']:.3g} deg)")
        print(f"mesolab dem: {summary['test']} of {summary['spheres']} spheres, "
              f"{summary['steps']} steps, {summary['contacts']} contacts{extra}; "
              f"results in {out}/")
    return 0
