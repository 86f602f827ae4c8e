"""``mesolab verify [--quick] [--out DIR]``: the Chapter 5 cases beside the thesis.

Every case is a set of ordinary lattice scenarios; each one is written as
``DIR/<case>/<run>/scenario.toml`` and reproduced by ``mesolab run`` on that file. The
report ``DIR/report.md`` puts each measured quantity next to what the thesis reports
(section numbers), with PASS/FAIL where the thesis gives a number or a trend, and the
wall time of every case. Nothing here is tuned to the thesis's numbers.

mesolab's stress is normalised so that a one-phase specimen's elastic slope equals E
(``analysis/stress.py``); the thesis's stress normalisation differs, so its strengths
(0.7-1.7 MPa) are compared as trends, and strains are compared directly.
``--quick`` uses smaller specimens, coarser g and fewer seeds than the thesis (listed in
the report), so its numbers are indicative; the full suite uses larger ones.

This module holds the command line and the report; the cases are in
``verify_cases`` (Sect. 4.9.3-4.9.4 in ``verify_mesh``, Sect. 5.1 in
``verify_calibration``, ``verify_compression_one_phase``, ``verify_shear`` and
``verify_nooru_mohamed``, 5.2 in ``verify_two_phase``, 5.7 in ``verify_bending``), the
running and reading back of their scenarios in ``verify_runs``.
"""

from __future__ import annotations

import argparse
import time
import typing
from pathlib import Path

from mesolab.lattice.verify_cases import CASES
from mesolab.lattice.verify_runs import (
    _MESH,
    _QUIET,
    _RESUME,
    _SEEDS,
    _SUITE,
    _TALLY,
    run_scenario,
    runs_state,
)
from mesolab.lattice.workers import stop_on_sigterm, use_threads
from mesolab.record.files import create_output_folder
from mesolab.specimen.build import SpecimenConfig

__all__ = ["CASES", "MESHES", "add_arguments", "run", "run_case", "run_scenario",
           "runs_state"]

#: the meshes ``--mesh`` may set: those ``specimen.mesh`` accepts (Sect. 4.5.1)
MESHES = typing.get_args(SpecimenConfig.model_fields["mesh"].annotation)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--quick", action="store_true",
                        help="smaller specimens, coarser g, fewer seeds (20-30 min on 2 "
                             "idle cores; the full suite takes hours)")
    parser.add_argument("--out", default="mesolab-verify", metavar="DIR",
                        help="output folder (default: mesolab-verify)")
    # appended: "--only a --only b" runs both (with a plain option the last one won)
    parser.add_argument("--only", default=None, metavar="CASES", action="append",
                        help="comma-separated case names to run, or the option given "
                             "again (default: all)")
    parser.add_argument("--resume", action="store_true",
                        help="continue a report in --out: finished runs are read back, "
                             "interrupted ones continue from their checkpoints")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace a report already in --out")
    parser.add_argument("--jobs", type=int, default=1, metavar="N",
                        help="run up to N cases at once, in separate processes (default "
                             "1: each run then takes the threads when they are faster, "
                             "which on 2 cores was the quicker way)")
    parser.add_argument("--seeds", type=int, default=None, metavar="N",
                        help="run the seed-sensitive cases (two_phase, tension_density, "
                             "tension_grading, size_effect with seeds 1..N instead of the "
                             "mode's 2-3; mesh on lattices 1..N instead of 3 or 10, shear "
                             "instead of 3, compression_one_phase instead of 1 or 3; "
                             "nonlocal, bending and nooru_mohamed on specimens 1..N "
                             "instead of one): their trends lie within a few seeds' "
                             "scatter (N >= 2)")
    parser.add_argument("--mesh", choices=MESHES, default=None,
                        help="build every lattice of the suite with this mesh, but "
                             "the mesh case's, which compares meshes (default: "
                             "the cases' own, Delaunay); 'grid' is the thesis's "
                             "non-Delaunay method of its 2D runs (r_max 1.9 g, alpha 20 "
                             "deg): in 2D a third more beams and twice the springs, in 3D "
                             "1.8x the beams and 3.3x the springs")


def _plot(out: Path, name: str, result: dict) -> str | None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if "plot" in result:
        figure, axes = plt.subplots(figsize=(6, 4), dpi=110)
        for label, r in result["plot"]:
            axes.plot(r["_curve"][:, 1], r["_curve"][:, 2] / 1e6, label=label)
        axes.set_xlabel("strain [-]")
        axes.set_ylabel("stress [MPa]")
    elif "plot_force" in result:
        figure, axes = plt.subplots(figsize=(6, 4), dpi=110)
        for label, r in result["plot_force"]:
            axes.plot(r["_curve"][:, 1] * 1e3, r["_curve"][:, 2] / 1e3, label=label)
        axes.set_xlabel("deflection [mm]")
        axes.set_ylabel("force [kN]")
    else:
        return result.get("image")
    axes.legend()
    axes.grid(alpha=0.3)
    axes.set_title(result["title"], fontsize=9)
    figure.tight_layout()
    path = out / name / f"{name}.png"
    figure.savefig(path)
    plt.close(figure)
    return f"{name}.png"


def _write_report(out: Path, lines: list[str]) -> None:
    """Write ``out/report.md`` atomically (a reader never sees half a report)."""
    partial = out / "report.md.part"
    partial.write_text("\n".join(lines) + "\n")
    partial.replace(out / "report.md")


def run(args) -> int:
    from mesolab.errors import InputError

    out = Path(args.out)
    # a case named twice runs once: twice, it would run its folder over again (under
    # --jobs, two workers at once in the same run folders) and be reported twice
    only = args.only if not isinstance(args.only, str) else [args.only]
    names = list(CASES) if not only else list(dict.fromkeys(
        n.strip() for group in only for n in group.split(",")))
    unknown = [n for n in names if n not in CASES]
    if unknown:
        raise InputError(f"--only {unknown[0]!r} is not a case (expected "
                         f"{', '.join(CASES)})")
    resume, overwrite = getattr(args, "resume", False), getattr(args, "overwrite", False)
    jobs = getattr(args, "jobs", 1)
    if not (isinstance(jobs, int) and jobs >= 1):
        raise InputError(f"--jobs must be an integer >= 1 (got {jobs!r})")
    seeds = getattr(args, "seeds", None)
    if seeds is not None and not (isinstance(seeds, int) and seeds >= 2):
        raise InputError(f"--seeds must be an integer >= 2 (got {seeds!r})")
    mesh = getattr(args, "mesh", None)
    if mesh is not None and mesh not in MESHES:
        raise InputError(f"--mesh must be one of {', '.join(MESHES)} (got {mesh!r})")
    if resume and overwrite:
        raise InputError("--resume and --overwrite exclude each other (got both)")
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {str(out)!r} exists and is not a folder")
    if (out / "report.md").exists() and not (resume or overwrite):
        raise InputError(f"--out {str(out)!r} already holds a verify report; use --resume "
                         "to continue it, --overwrite, or another folder")
    create_output_folder(out)
    _RESUME["active"] = bool(resume)
    _SEEDS["count"] = seeds
    _MESH["kind"] = mesh
    _QUIET["active"] = bool(getattr(args, "quiet", False))
    try:
        return _run_cases(out, names, args.quick, jobs)
    finally:
        _RESUME["active"] = False
        _SEEDS["count"] = None
        _MESH["kind"] = None
        _QUIET["active"] = False


def run_case(function, out: Path, name: str, quick: bool, resume: bool = False,
             threads: int | None = None, seeds: int | None = None,
             mesh: str | None = None, quiet: bool | None = None) -> dict:
    """Run one case into ``out/name`` and return its report section.

    Returns ``{"lines": [...], "failures": n, "compute": s}``: the Markdown section, the
    number of failed checks and the summed compute time of its runs. This is what a
    ``--jobs`` worker process runs (``function`` is passed, not looked up, so that a
    case defined elsewhere runs the same); ``threads`` sets that process's Numba threads
    and ``seeds`` its statistical cases' seed count (``--seeds``; None keeps the one set),
    ``mesh`` the mesh of its lattices (``--mesh``; None keeps the one set), ``quiet``
    whether it prints no progress (``--quiet``; None keeps the one set).
    """
    use_threads(threads)
    _RESUME.update(active=bool(resume) or _RESUME["active"], reused=0)
    if seeds is not None:
        _SEEDS["count"] = seeds
    if mesh is not None:
        _MESH["kind"] = mesh
    if quiet is not None:
        _QUIET["active"] = quiet
    _TALLY.update(runs=0, compute=0.0)
    _SUITE["root"] = out
    started = time.perf_counter()
    case_dir = out / name
    case_dir.mkdir(exist_ok=True)
    if not _QUIET["active"]:
        print(f"mesolab verify: {name} ...", flush=True)
    try:
        result = function(case_dir, quick)
        image = _plot(out, name, result)
    except Exception as error:  # one case failing must not hide the others
        result = {"title": name, "thesis": "", "rows": [f"ERROR: {error!r}"],
                  "checks": [("case ran", False)]}
        image = None
    wall = time.perf_counter() - started
    lines = [f"## {result['title']}", "", f"Thesis: {result['thesis']}.", "",
             "Measured:", ""] + [f"- {row}" for row in result["rows"]] + [""]
    failures = 0
    for label, ok in result["checks"]:
        lines.append(f"- **{'PASS' if ok else 'FAIL'}** {label}")
        failures += 0 if ok else 1
    if image and (case_dir / image).is_file():  # a link to a file that is there
        lines += ["", f"![{name}]({name}/{image})"]
    reused = (f" ({_RESUME['reused']} run(s) read back from an earlier invocation, "
              "their time not included)" if _RESUME["reused"] else "")
    lines += ["", f"Wall time: {wall:.0f} s{reused}; compute time of its "
              f"{_TALLY['runs']} run(s): {_TALLY['compute']:.0f} s (their own "
              "summary.json times, read-back runs included). Reproduce: `mesolab "
              f"verify {'--quick ' if quick else ''}{_suite_options()}--only {name}`.", ""]
    if not _QUIET["active"]:
        print(f"mesolab verify: {name} done in {wall:.0f} s", flush=True)
    return {"lines": lines, "failures": failures, "compute": _TALLY["compute"]}


def _suite_options() -> str:
    """The ``--seeds N`` and ``--mesh KIND`` of the command line that reproduces a
    report, or nothing."""
    return ((f"--seeds {_SEEDS['count']} " if _SEEDS["count"] else "")
            + (f"--mesh {_MESH['kind']} " if _MESH["kind"] else ""))


def _run_cases(out: Path, names: list[str], quick: bool, jobs: int = 1) -> int:
    header = ["# mesolab verify: Chapter 5 of the thesis", "",
              f"Mode: {'quick' if quick else 'full'}"
              + (f", seeds 1-{_SEEDS['count']} in the statistical cases" if _SEEDS["count"]
                 else "")
              + (f", every lattice on the {_MESH['kind']} mesh" if _MESH["kind"] else
                 ", Delaunay lattices (the thesis's 2D runs used the non-Delaunay grid: "
                 "`--mesh grid`, docs/verification.md)")
              + ". Each run's scenario is "
              "`<case>/<run>/scenario.toml` (`mesolab run` reproduces it). Stresses use "
              "mesolab's normalisation (elastic slope = E); compare trends and strains "
              "with the thesis, not its MPa values.", ""]
    total = time.perf_counter()
    sections: dict[str, dict] = {}

    def report(final: bool = False) -> None:
        # the report so far, after every case, in the suite's order: an interrupted
        # full suite (hours) keeps the cases it finished
        lines = list(header)
        for name in names:
            if name in sections:
                lines += sections[name]["lines"]
        if final:
            failures = sum(v["failures"] for v in sections.values())
            compute = sum(v["compute"] for v in sections.values())
            lines.append(f"Total wall time: {time.perf_counter() - total:.0f} s; compute "
                         f"time of all runs: {compute:.0f} s; {failures} check(s) failed.")
        else:
            left = [n for n in names if n not in sections]
            lines.append(f"Unfinished: {len(left)} case(s) still to run"
                         + (f" ({', '.join(left)})." if left else "."))
            lines += [f"- {n}: {state}" for n in left if (state := runs_state(out / n))]
        _write_report(out, lines)

    # a report from the start: the folder is then guarded (a later invocation without
    # --resume or --overwrite is refused instead of running the first case's
    # checkpointed runs afresh), and an interruption during any case, the first
    # included, leaves one saying where its runs stand
    report()
    try:
        # SIGTERM, between runs too, ends the suite as Ctrl-C does: a report of where it stands
        with stop_on_sigterm():
            if jobs <= 1 or len(names) <= 1:
                for name in names:
                    sections[name] = run_case(CASES[name], out, name, quick)
                    report()
            else:
                _run_parallel(out, names, quick, jobs, sections, report)
    except BaseException:
        report()
        raise
    report(final=True)
    failures = sum(v["failures"] for v in sections.values())
    print(f"mesolab verify: report {out / 'report.md'} ({failures} check(s) failed)")
    return 0


def _run_parallel(out: Path, names: list[str], quick: bool, jobs: int, sections: dict,
                  report) -> None:
    """Cases in ``jobs`` worker processes (:func:`mesolab.lattice.workers.run_in_workers`),
    each free to use all the Numba threads: its lattices' ThreadChooser
    (mesolab.lattice.threads) falls back to one thread while the other workers hold the
    cores and takes them all once it runs alone (the suite's last, 3D case). On Ctrl-C
    the workers (same process group) get the interrupt too and save their runs'
    checkpoints, no further case starts, and the cases finished so far stay in the
    report."""
    import numba

    from mesolab.lattice.workers import run_in_workers

    threads = numba.get_num_threads()
    arguments = [(CASES[name], out, name, quick, _RESUME["active"], threads, _SEEDS["count"],
                  _MESH["kind"], _QUIET["active"]) for name in names]

    def done(index: int, section: dict) -> None:
        sections[names[index]] = section
        report()

    run_in_workers(run_case, arguments, jobs, done)
