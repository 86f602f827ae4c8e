"""``mesolab demo`` and ``mesolab run``: lattice scenarios from the command line."""

from __future__ import annotations

import argparse
import sys
from importlib import resources
from pathlib import Path

from mesolab.lattice.scenario import increment_warning, parse_scenario
from mesolab.overrides import add_set_argument, scenario_tables


def add_run_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", metavar="SCENARIO.toml", help="scenario file (TOML)")
    _add_output_arguments(parser, default=None)
    add_set_argument(parser)


def add_demo_arguments(parser: argparse.ArgumentParser) -> None:
    _add_output_arguments(parser, default="mesolab-demo")
    add_set_argument(parser)


def _add_output_arguments(parser: argparse.ArgumentParser, default: str | None) -> None:
    parser.add_argument("--out", default=default, metavar="DIR",
                        help="output folder" + (f" (default: {default})" if default else
                                                " (default: runs/<scenario name>)"))
    parser.add_argument("--resume", action="store_true",
                        help="continue an interrupted run from DIR/checkpoint.npz")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace results already in DIR")


def demo_scenario_path() -> Path:
    return Path(str(resources.files("mesolab") / "data" / "demo.toml"))


def peak_words(summary: dict) -> str:
    """The run's peak for its last line: the stress, or the force or torque of the
    tests measured by them."""
    if summary["test"] == "three_point_bending":
        return (f"peak force {summary['peak_force'] / 1e3:.4g} kN at deflection "
                f"{summary['deflection_at_peak'] * 1e3:.3g} mm (sigma_N "
                f"{summary['peak_stress'] / 1e6:.3f} MPa)")
    if summary["test"] == "nooru_mohamed":
        return (f"peak tension {summary['peak_force'] / 1e3:.4g} kN at "
                f"{summary['tension_displacement_at_peak'] * 1e3:.3g} mm under shear "
                f"{summary['shear_force_held_mean'] / 1e3:.4g} kN")
    if summary["test"] == "torsion":
        return (f"peak torque {summary['peak_torque']:.4g} N m at twist "
                f"{summary['twist_at_peak']:.3g} rad (tau_max "
                f"{summary['peak_stress'] / 1e6:.3f} MPa)")
    return (f"peak stress {summary['peak_stress'] / 1e6:.3f} MPa at strain "
            f"{summary['strain_at_peak']:.3g}")


def _execute(scenario, out: Path, args) -> int:
    from mesolab.lattice.runner import LatticeRun, check_output, prepare_output
    from mesolab.lattice.setup_from_scenario import materials_and_phases

    # a refused folder is said before the lattice is built; the folder is made (and a
    # stale checkpoint removed under --overwrite) only once it is built, so that a
    # specimen that cannot be made (aggregates that do not fit) leaves it as it was
    check_output(out, resume=args.resume, overwrite=args.overwrite)
    warning = increment_warning(scenario)
    if warning:  # said even under --quiet: it is about the results, not progress
        command = getattr(args, "command", "run")
        print(f"mesolab {command}: warning: {warning}", file=sys.stderr, flush=True)
    specimen, materials, phase = materials_and_phases(scenario)
    run = LatticeRun(scenario, out, quiet=args.quiet, materials=materials, phase=phase,
                     specimen=specimen)
    prepare_output(out, resume=args.resume, overwrite=args.overwrite)
    s = run.state
    if not args.quiet:
        print(f"mesolab: {s.dimension}D {scenario.loading.test}, {s.n_nodes} nodes, "
              f"{s.n_beams} beams, {s.n_springs} springs, step {run.increment:.3g} "
              f"-> {out}")
    summary = run.run(resume=args.resume)
    if not args.quiet:
        print(f"mesolab: stopped ({summary['stop_reason']}) after {summary['steps']} steps "
              f"in {summary['wall_time_s']:.1f} s; {peak_words(summary)}, "
              f"{summary['broken_beams']} beams removed")
        print(f"mesolab: pictures: {out / 'curve.png'} and {out / 'cracks.png'}; "
              f"ParaView: {out}/lattice_*.vtu; numbers: {out / 'summary.json'}")
    return 0


def run_scenario(args) -> int:
    scenario = parse_scenario(scenario_tables(args.scenario, args.assignments))
    out = Path(args.out) if args.out else Path("runs") / Path(args.scenario).stem
    return _execute(scenario, out, args)


def run_demo(args) -> int:
    scenario = parse_scenario(scenario_tables(demo_scenario_path(), args.assignments))
    out = Path(args.out)
    if not args.resume and not args.overwrite and args.out == "mesolab-demo":
        # the default folder: never refuse, pick the next free one
        base, k = out, 1
        while (out / "summary.json").exists() or (out / "checkpoint.npz").exists():
            k += 1
            out = Path(f"{base}-{k}")
    return _execute(scenario, out, args)
