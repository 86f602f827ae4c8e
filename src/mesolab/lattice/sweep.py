"""``mesolab sweep``: one lattice scenario run over a grid of key values.

A parameter study in one command: every combination of the ``--vary`` values (their
Cartesian product, the last ``--vary`` changing fastest) is a run of its own, in its own
folder under ``--out``, exactly as ``mesolab run`` would run it (``scenario.toml`` and
the usual results). The sweep's folder gets

* ``sweep.json``: the plan (base scenario, ``--set``, ``--vary``, each run's values and
  folder);
* ``sweep.csv``: one row per run: its values, its status, and the numbers of its
  ``summary.json`` (peak stress, strain at peak, Young's modulus, broken beams, ...) with
  the thesis's ductility, the post- over pre-peak energy (Sect. 5.1;
  :func:`mesolab.analysis.curves.energy_ductility`);
* ``sweep_stats.csv``: the runs grouped by every varied key but the seeds
  (``specimen.seed``, ``aggregates.seed``), with each number's mean, sample standard
  deviation and standard error over the group's seeds;
* ``sweep.png``: every run's curve, coloured by group, and the peak against the group.

The table is rewritten as every run starts (it shows as running) and ends, so an
interrupted sweep keeps every run it finished; ``--resume`` reads the finished runs
back, continues the interrupted ones from their checkpoints and runs the rest. A run
whose specimen cannot be built (e.g. aggregates that do not fit) is recorded as failed
and the others go on.
"""

from __future__ import annotations

import argparse
import itertools
import math
import re
import shutil
import sys
import time
from collections.abc import Container
from pathlib import Path

import numpy as np

from mesolab.errors import InputError
from mesolab.record.files import finite_or_none

#: the keys that only change the random lattice or aggregates: a group's repetitions
SEED_KEYS = ("specimen.seed", "aggregates.seed")
PLAN, TABLE, STATS, FIGURE = "sweep.json", "sweep.csv", "sweep_stats.csv", "sweep.png"
#: numbers of summary.json in the table, in this order, where the runs report them
SUMMARY_COLUMNS = ("peak_stress", "strain_at_peak", "young_modulus", "poisson_ratio",
                   "peak_force", "deflection_at_peak", "cmod_at_peak",
                   "tension_displacement_at_peak", "shear_force_held_mean", "peak_torque",
                   "twist_at_peak", "broken_beams", "steps", "stop_reason", "wall_time_s")
#: the numbers the group statistics are taken of (where the runs report them)
STATISTICS = ("peak_stress", "strain_at_peak", "energy_ductility", "young_modulus",
              "peak_force", "peak_torque")
#: the statuses of a run whose results are in the table
DONE = ("finished", "read back")
#: wall time between a running run's progress lines, s
PROGRESS_SECONDS = 60.0
#: a value longer than this is named in its run's folder by its place in its --vary list
NAME_VALUE_CHARACTERS = 40
#: the longest run folder name (file systems allow 255 bytes)
NAME_CHARACTERS = 200


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from mesolab.overrides import add_set_argument

    parser.add_argument("scenario", metavar="SCENARIO.toml", help="base scenario file (TOML)")
    parser.add_argument("--vary", action="append", default=[], metavar="KEY=VALUES",
                        help="a key and its values, comma-separated or an integer range "
                             "A..B: specimen.seed=1..10, aggregates.fraction=0.3,0.4,0.5; "
                             "keys joined by commas take each value together: "
                             "specimen.seed,aggregates.seed=1..10 (repeatable: every "
                             "combination runs)")
    add_set_argument(parser)
    parser.add_argument("--out", default=None, metavar="DIR",
                        help="output folder (default: runs/<scenario name>-sweep)")
    parser.add_argument("--jobs", type=int, default=1, metavar="N",
                        help="run up to N runs at once, in separate processes (default 1; "
                             "results do not depend on it)")
    parser.add_argument("--resume", action="store_true",
                        help="continue a sweep in DIR: finished runs are read back, "
                             "interrupted ones continue from their checkpoints")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace a sweep already in DIR")
    parser.add_argument("--dry-run", action="store_true",
                        help="list the runs (folder and values) and write nothing")
    parser.epilog = ("example: mesolab sweep examples/concrete_tension_2d.toml "
                     "--vary aggregates.fraction=0.3,0.5 --vary specimen.seed,aggregates.seed=1..5 "
                     "--set specimen.size=[0.05,0.05] --jobs 2 --out study")


# -- the plan ---------------------------------------------------------------------------

def _value_text(value) -> str:
    """A value as a folder name shows it: 0.3, grid, 0.05x0.05, true."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):
        return "x".join(_value_text(v) for v in value)
    return str(value)


def _short_names(keys: list[str]) -> list[str]:
    """Each key's last part (``seed``), or the whole key where two would share it."""
    last = [key.rsplit(".", 1)[-1] for key in keys]
    return [short if last.count(short) == 1 else key
            for key, short in zip(keys, last, strict=True)]


def _name_text(value, position: int) -> str:
    """A value as its folder name shows it; a table, or a value longer than
    :data:`NAME_VALUE_CHARACTERS`, by its place in its ``--vary`` list (``v2``)."""
    text = _value_text(value)
    tables = isinstance(value, dict) or (isinstance(value, (list, tuple))
                                         and any(isinstance(v, dict) for v in value))
    return f"v{position + 1}" if tables or not text or len(text) > NAME_VALUE_CHARACTERS else text


def folder_name(keys: list[str], values: tuple, positions: tuple | None = None) -> str:
    """A run's folder: ``fraction=0.3,seed=2`` (characters other than letters, digits and
    ``.+-_`` become ``_``), so that a sweep extended under ``--resume`` finds its runs.
    ``positions`` are the values' places in their ``--vary`` lists, which name a table or
    a long value (``notches=v2``)."""
    positions = positions if positions is not None else (0,) * len(values)
    parts = [f"{short}={_name_text(value, position)}" for short, value, position
             in zip(_short_names(keys), values, positions, strict=True)]
    return re.sub(r"[^A-Za-z0-9.+\-_=,]", "_", ",".join(parts))


def canonical_toml(data: dict) -> str:
    """The scenario as TOML with every table's keys sorted: the same scenario gives the
    same text whatever the order of the file's keys or of ``--set``, so that
    ``--resume`` recognises its runs."""
    import tomli_w

    def ordered(value):
        if isinstance(value, dict):
            return {key: ordered(value[key]) for key in sorted(value)}
        if isinstance(value, list):
            return [ordered(item) for item in value]
        return value

    return tomli_w.dumps(ordered(data))


def plan_runs(base: dict, vary: list[tuple[str, list]]) -> list[dict]:
    """Every combination of the varied values applied to ``base``, each validated.

    Returns a list of ``{"name", "values", "data", "text", "scenario"}``: the folder
    name, the varied values by key, the scenario tables, their TOML text
    (:func:`canonical_toml`) and the parsed scenario. A combination the scenario refuses
    is refused here, before anything runs, with the values that made it.
    """
    from mesolab.lattice.scenario import parse_scenario
    from mesolab.overrides import apply

    entries = [key for key, _ in vary]          # "a.b" or tied keys "a.b,c.d"
    runs, names = [], set()
    for pairs in itertools.product(*(list(enumerate(values)) for _, values in vary)):
        positions = tuple(position for position, _ in pairs)
        combination = tuple(value for _, value in pairs)
        values = {key: value for entry, value in zip(entries, combination, strict=True)
                  for key in entry.split(",")}
        data = base
        given = ", ".join(f"{k}={_value_text(v)}"
                          for k, v in zip(entries, combination, strict=True))
        try:
            for key, value in values.items():
                data = apply(data, key, value)
            scenario = parse_scenario(data)
        except InputError as error:
            raise InputError(f"--vary {given}: {error}") from None
        # tied keys are named by the first
        name = folder_name([entry.split(",")[0] for entry in entries], combination, positions)
        if name in names:  # two values that read alike once made file-safe
            name = f"{name},run={len(runs) + 1}"
        if len(name) > NAME_CHARACTERS:
            raise InputError(f"--vary: the run folder name {name[:40]!r}... would be "
                             f"{len(name)} characters long (at most {NAME_CHARACTERS}); "
                             "vary fewer keys at once")
        names.add(name)
        runs.append({"name": name, "values": values, "data": data,
                     "text": canonical_toml(data), "scenario": scenario})
    return runs


def varied_keys(vary: list[tuple[str, list]]) -> list[str]:
    """Every key the ``--vary`` options set, tied keys one by one, in order."""
    return [key for entry, _ in vary for key in entry.split(",")]


def _check_folder(out: Path, runs: list[dict], resume: bool, overwrite: bool) -> None:
    """The folder rules of every mesolab command, for a sweep: results already there are
    refused unless ``--resume`` or ``--overwrite``; ``--resume`` never replaces a run of
    another scenario (it would lose it), it only reuses or continues runs of the same."""
    if resume and overwrite:
        raise InputError("--resume and --overwrite exclude each other (got both)")
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {str(out)!r} exists and is not a folder")
    held = [run["name"] for run in runs if (out / run["name"] / "summary.json").exists()
            or (out / run["name"] / "checkpoint.npz").exists()]
    if resume:
        if not (out / PLAN).exists():
            raise InputError(f"--resume needs {str(out / PLAN)!r}, which does not exist "
                             "(run the sweep without --resume first)")
        # a resumed sweep may add runs, not drop them: the plan is rewritten, and an
        # earlier run left out of it would vanish from the table and be forgotten by a
        # later --overwrite
        planned = {run["name"] for run in runs}
        left_out = [name for name in _earlier_runs(out) if name not in planned]
        if left_out:
            raise InputError(f"--resume: the earlier sweep's run {left_out[0]!r} is not in "
                             f"this plan ({len(left_out)} left out; --resume adds runs, it "
                             "does not drop them: give the earlier --vary values, in the "
                             "earlier order, or another --out)")
        from mesolab.lattice.folder_run import same_scenario

        by_name = {run["name"]: run for run in runs}
        for name in held:
            run = by_name[name]
            if not same_scenario(out / name, run["text"], run["scenario"]):
                raise InputError(f"--resume: {str(out / name)!r} holds a run of another "
                                 "scenario (its scenario.toml differs: --set or the base "
                                 "file changed); use --overwrite or another --out")
    elif not overwrite and ((out / PLAN).exists() or held):
        what = PLAN if (out / PLAN).exists() else f"{held[0]}/summary.json"
        raise InputError(f"--out {str(out)!r} already holds a sweep ({what}); use --resume "
                         "to continue it, --overwrite, or another folder")


def _earlier_runs(out: Path) -> list[str]:
    """The run folders an earlier ``sweep.json`` in ``out`` lists (none if unreadable);
    only plain names inside ``out``: a hand-edited plan cannot reach outside it."""
    import json

    try:
        earlier = json.loads((out / PLAN).read_text())
        names = [str(run["name"]) for run in earlier.get("runs", [])]
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return []
    return [name for name in names if name and "/" not in name and "\\" not in name
            and name not in (".", "..")]


def _remove_earlier(out: Path) -> None:
    """Under ``--overwrite``: the earlier sweep's own files and run folders (those its
    plan lists), nothing else in the folder."""
    for name in _earlier_runs(out):
        if (out / name).is_dir():
            shutil.rmtree(out / name)
    for name in (PLAN, TABLE, STATS, FIGURE):
        (out / name).unlink(missing_ok=True)


# -- one run (also what a --jobs worker process runs) ------------------------------------

def _run_one(run: dict, out: Path, resume: bool, threads: int | None, quiet: bool) -> dict:
    """Run one planned run in ``out/run["name"]``; its row of the table."""
    from mesolab.analysis.curves import energy_ductility
    from mesolab.lattice.cli import peak_words
    from mesolab.lattice.folder_run import read_curve, run_in_folder
    from mesolab.lattice.progress import ProgressLines
    from mesolab.lattice.workers import use_threads

    use_threads(threads)
    folder = out / run["name"]
    lines = None if quiet else ProgressLines(run["name"], PROGRESS_SECONDS, stream=sys.stdout,
                                             prefix="mesolab sweep")
    try:
        summary, read_back = run_in_folder(run["text"], run["scenario"], folder,
                                           resume=resume, progress=lines,
                                           who="mesolab sweep")
    except InputError as error:
        return {"status": "failed", "error": str(error)}
    row = {key: summary[key] for key in SUMMARY_COLUMNS if key in summary}
    summary["_curve"] = read_curve(folder)
    row["energy_ductility"] = energy_ductility(summary)
    row["status"] = "read back" if read_back else "finished"
    row["words"] = peak_words(summary)
    return row


# -- the table, the statistics, the figure ------------------------------------------------

def _columns(rows: list[dict]) -> list[str]:
    present = set().union(*rows) if rows else set()
    numbers = [key for key in SUMMARY_COLUMNS if key in present]
    return numbers[:2] + ["energy_ductility"] + numbers[2:]


def write_table(out: Path, runs: list[dict], rows: dict[str, dict], keys: list[str],
                running: Container[str] = frozenset()) -> None:
    """``sweep.csv``: every planned run, finished or not, in plan order; ``running``
    names the runs under way now (their checkpoints would read as interrupted)."""
    from mesolab.record.files import write_csv

    columns = _columns([row for row in rows.values() if "status" in row and
                        row["status"] != "failed"])
    header = ["run", *keys, "status", *columns, "error"]
    table = []
    for run in runs:
        folder = out / run["name"]
        if run["name"] in running:
            waiting = "running"
        elif (folder / "summary.json").exists():
            # finished but not tabulated here (it ended while an interruption stopped
            # the workers): --resume reads it back
            waiting = "finished, not read"
        elif (folder / "checkpoint.npz").exists():
            waiting = "interrupted"
        else:
            waiting = "not run"
        row = rows.get(run["name"], {"status": waiting})
        table.append([run["name"], *(_value_text(run["values"][k]) for k in keys),
                      row["status"], *(finite_or_none(row.get(c)) for c in columns),
                      row.get("error")])
    write_csv(out / TABLE, header, table)


def group_keys(keys: list[str]) -> list[str]:
    """The varied keys that define a group: all but the seeds."""
    return [key for key in keys if key not in SEED_KEYS]


def group_statistics(runs: list[dict], rows: dict[str, dict], keys: list[str]) -> list[dict]:
    """Per group (the runs alike in every varied key but the seeds), for each number of
    :data:`STATISTICS` the runs report: the count of finite values, their mean, sample
    standard deviation (ddof 1) and standard error of the mean (NaN below two)."""
    grouping = group_keys(keys)
    groups: dict[tuple, list[dict]] = {}
    for run in runs:
        label = tuple(_value_text(run["values"][k]) for k in grouping)
        groups.setdefault(label, []).append(rows.get(run["name"], {"status": "not run"}))
    done = [row for row in rows.values() if row.get("status") in DONE]
    measured = [m for m in STATISTICS if any(m in row for row in done)]
    result = []
    for label, members in groups.items():
        finished = [row for row in members if row.get("status") in DONE]
        entry = {"values": dict(zip(grouping, label, strict=True)), "runs": len(members),
                 "finished": len(finished)}
        for metric in measured:
            values = np.array([row[metric] for row in finished if metric in row
                               and finite_or_none(row[metric]) is not None], dtype=float)
            n = len(values)
            std = float(np.std(values, ddof=1)) if n >= 2 else float("nan")
            entry[metric] = {"n": n, "mean": float(np.mean(values)) if n else float("nan"),
                             "std": std, "sem": std / math.sqrt(n) if n >= 2 else float("nan")}
        result.append(entry)
    return result


def write_statistics(out: Path, statistics: list[dict], keys: list[str]) -> None:
    from mesolab.record.files import write_csv

    grouping = group_keys(keys)
    metrics = [m for m in STATISTICS if statistics and m in statistics[0]]
    parts = ("n", "mean", "std", "sem")
    header = [*grouping, "runs", "finished", *(f"{m}_{part}" for m in metrics for part in parts)]
    table = [[*(entry["values"][k] for k in grouping), entry["runs"], entry["finished"],
              *(finite_or_none(entry[m][part]) for m in metrics for part in parts)]
             for entry in statistics]
    write_csv(out / STATS, header, table)


def _axis_label(name: str) -> tuple[str, float]:
    """A curve column's axis label and the factor to its unit there."""
    labels = {"strain": ("strain [-]", 1.0), "stress": ("stress [MPa]", 1e-6),
              "deflection": ("deflection [mm]", 1e3), "force": ("force [kN]", 1e-3),
              "tension_displacement": ("tension displacement [mm]", 1e3),
              "tension_force": ("tension force [kN]", 1e-3), "twist": ("twist [rad]", 1.0),
              "torque": ("torque [N m]", 1.0)}
    return labels.get(name, (name, 1.0))


def plot(out: Path, runs: list[dict], rows: dict[str, dict], keys: list[str],
         statistics: list[dict]) -> bool:
    """``sweep.png``: the finished runs' curves coloured by group, and each group's mean
    peak with its standard error. False when no run has finished."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from mesolab.lattice.folder_run import read_curve

    grouping = group_keys(keys)
    finished = [run for run in runs
                if rows.get(run["name"], {}).get("status") in DONE]
    if not finished:
        return False
    labels = list(dict.fromkeys(", ".join(f"{k}={_value_text(run['values'][k])}"
                                          for k in grouping) or "all runs"
                                for run in runs))
    colours = plt.get_cmap("viridis")(np.linspace(0.0, 0.9, max(len(labels), 1)))
    figure, (curves, peaks) = plt.subplots(1, 2, figsize=(11, 4.2), dpi=110)
    shown = set()
    header = []
    for run in finished:
        folder = out / run["name"]
        header = (folder / "curve.csv").read_text().split("\n", 1)[0].split(",")
        curve = read_curve(folder)
        label = ", ".join(f"{k}={_value_text(run['values'][k])}" for k in grouping) or "all runs"
        index = labels.index(label)
        (x_label, x_scale), (y_label, y_scale) = _axis_label(header[1]), _axis_label(header[2])
        curves.plot(np.abs(curve[:, 1]) * x_scale, np.abs(curve[:, 2]) * y_scale,
                    color=colours[index], lw=0.9, alpha=0.8,
                    label=None if label in shown else label)
        shown.add(label)
    curves.ticklabel_format(axis="x", style="sci", scilimits=(-3, 3))
    curves.set_xlabel(x_label)
    curves.set_ylabel(y_label)
    curves.grid(alpha=0.3)
    curves.legend(fontsize=7)
    metric = "peak_force" if header[2:3] == ["force"] else "peak_stress"
    scale, unit = (1e-3, "kN") if metric == "peak_force" else (1e-6, "MPa")
    means = [entry[metric]["mean"] * scale if metric in entry else np.nan
             for entry in statistics]
    errors = [entry[metric]["sem"] * scale if metric in entry else np.nan
              for entry in statistics]
    numeric = (len(grouping) == 1 and all(isinstance(run["values"][grouping[0]], (int, float))
                                          and not isinstance(run["values"][grouping[0]], bool)
                                          for run in runs))
    # one position per group, read from the group itself (a second de-duplication of
    # the values could merge groups that differ, or split equal ones)
    positions = ([float(entry["values"][grouping[0]]) for entry in statistics]
                 if numeric else list(range(len(statistics))))
    peaks.errorbar(positions, means, yerr=np.nan_to_num(errors), fmt="o-", capsize=4)
    if numeric:
        peaks.set_xlabel(grouping[0])
    else:
        peaks.set_xticks(positions, [", ".join(map(str, e["values"].values())) or "all runs"
                                     for e in statistics], rotation=20, fontsize=7)
    peaks.set_ylabel(f"{metric.replace('_', ' ')} [{unit}], mean +- s.e.")
    peaks.grid(alpha=0.3)
    figure.suptitle(f"mesolab sweep: {len(finished)} of {len(runs)} runs", fontsize=9)
    figure.tight_layout()
    figure.savefig(out / FIGURE)
    plt.close(figure)
    return True


def _summary_lines(statistics: list[dict], keys: list[str]) -> list[str]:
    """The closing lines: each group's mean peak and ductility."""
    lines = []
    for entry in statistics:
        label = ", ".join(f"{k}={v}" for k, v in entry["values"].items()) or "all runs"
        parts = [f"{entry['finished']}/{entry['runs']} runs"]
        for metric, scale, unit, digits in (("peak_stress", 1e-6, " MPa", 3),
                                            ("peak_force", 1e-3, " kN", 3),
                                            ("strain_at_peak", 1.0, "", 3),
                                            ("energy_ductility", 1.0, "", 3)):
            stats = entry.get(metric)
            if stats and stats["n"]:
                text = f"{metric.replace('_', ' ')} {stats['mean'] * scale:.{digits}g}"
                if stats["n"] >= 2:
                    text += f" +- {stats['sem'] * scale:.2g}"
                parts.append(text + unit)
        lines.append(f"mesolab sweep: {label}: " + "; ".join(parts))
    return lines


# -- the command --------------------------------------------------------------------------

def _warn_increments(runs: list[dict]) -> None:
    """Each distinct Eq. 4.26 warning of the planned runs once, on stderr, before any
    run starts (a sweep over seeds at one small S_critical says it once, not per run)."""
    from mesolab.lattice.scenario import increment_warning

    counts: dict[str, int] = {}
    for planned in runs:
        warning = increment_warning(planned["scenario"])
        if warning:
            counts[warning] = counts.get(warning, 0) + 1
    for warning, count in counts.items():
        print(f"mesolab sweep: warning: {count} of {len(runs)} run(s): {warning}",
              file=sys.stderr, flush=True)


def run(args) -> int:
    from mesolab import __version__
    from mesolab.core.checkpoint import forget_output
    from mesolab.lattice.workers import stop_on_sigterm
    from mesolab.overrides import parse_vary, scenario_tables
    from mesolab.record.files import create_output_folder, write_json

    if not args.vary:
        raise InputError("--vary is required: give at least one KEY=VALUES, e.g. "
                         "specimen.seed=1..5 (for one run use `mesolab run`)")
    jobs = args.jobs
    if not (isinstance(jobs, int) and jobs >= 1):
        raise InputError(f"--jobs must be an integer >= 1 (got {jobs!r})")
    vary = [parse_vary(text) for text in args.vary]
    keys = varied_keys(vary)
    twice = sorted({key for key in keys if keys.count(key) > 1})
    if twice:
        raise InputError(f"--vary {twice[0]} is given twice (give all its values in one)")
    base = scenario_tables(args.scenario, args.assignments)
    fixed = {text.partition("=")[0].strip() for text in args.assignments}
    both = sorted(fixed & set(keys))
    if both:
        raise InputError(f"{both[0]} is given to both --set and --vary")
    runs = plan_runs(base, vary)
    out = Path(args.out) if args.out else Path("runs") / f"{Path(args.scenario).stem}-sweep"
    _check_folder(out, runs, args.resume, args.overwrite)
    _warn_increments(runs)
    if getattr(args, "dry_run", False):
        # every combination is validated by now, and the folder judged: what would run,
        # and where
        for planned in runs:
            values = ", ".join(f"{k}={_value_text(v)}" for k, v in planned["values"].items())
            print(f"{out / planned['name']}: {values}")
        print(f"mesolab sweep: {len(runs)} run(s) planned; nothing was written (--dry-run)")
        return 0
    create_output_folder(out)
    if args.overwrite:
        _remove_earlier(out)
    write_json(out / PLAN, {
        "mesolab": __version__, "scenario": str(args.scenario),
        "set": list(args.assignments), "vary": {key: values for key, values in vary},
        "base": base, "runs": [{"name": r["name"], "values": r["values"]} for r in runs]})
    quiet = bool(getattr(args, "quiet", False))
    if not quiet:
        counts = ", ".join(f"{key}: {len(values)} value(s)" for key, values in vary)
        print(f"mesolab sweep: {len(runs)} run(s) ({counts}) -> {out}", flush=True)
    rows: dict[str, dict] = {}
    running: set[str] = set()
    started = time.perf_counter()

    def start(run: dict) -> None:
        running.add(run["name"])
        write_table(out, runs, rows, keys, running)

    def record(run: dict, row: dict) -> None:
        rows[run["name"]] = row
        running.discard(run["name"])
        write_table(out, runs, rows, keys, running)
        if not quiet:
            count = f"[{len(rows)}/{len(runs)}]"
            if row["status"] == "failed":
                print(f"mesolab sweep: {count} {run['name']} failed: {row['error']}",
                      flush=True)
            else:
                what = ("read back" if row["status"] == "read back"
                        else f"{row.get('wall_time_s', 0.0):.0f} s")
                print(f"mesolab sweep: {count} {run['name']}: {row['words']} ({what})",
                      flush=True)

    try:
        with stop_on_sigterm():
            _run_all(runs, out, args.resume, quiet, jobs, start, record)
    except (KeyboardInterrupt, BrokenPipeError) as stop:
        # a closed stdout (`mesolab sweep ... | head`) ends the sweep as an interruption
        # does: the running runs were stopped with their checkpoints, and the table says
        # so instead of "running"
        write_table(out, runs, rows, keys)
        _finish(out, runs, rows, keys, quiet=True)
        forget_output()
        closed = isinstance(stop, BrokenPipeError)
        print(f"\nmesolab sweep: {'its output pipe closed' if closed else 'interrupted'}; "
              f"{len(rows)} of {len(runs)} run(s) finished (table {out / TABLE}); run the "
              "same command with --resume to continue (interrupted runs go on from their "
              "checkpoints)", file=sys.stderr)
        if closed:
            raise  # the command line ends quietly, with the shell's status for SIGPIPE
        return 130
    _finish(out, runs, rows, keys, quiet=quiet)
    if not quiet:
        print(f"mesolab sweep: {len(runs)} run(s) in {time.perf_counter() - started:.0f} s; "
              f"table {out / TABLE}, statistics {out / STATS}, figure {out / FIGURE}")
    failed = [name for name, row in rows.items() if row["status"] == "failed"]
    if failed:
        raise InputError(f"{len(failed)} of {len(runs)} run(s) failed, first {failed[0]}: "
                         f"{rows[failed[0]]['error']} (the table has the others)")
    return 0


def _run_all(runs: list[dict], out: Path, resume: bool, quiet: bool, jobs: int,
             start, record) -> None:
    if jobs <= 1 or len(runs) <= 1:
        for planned in runs:
            start(planned)
            record(planned, _run_one(planned, out, resume, None, quiet))
        return
    import numba

    from mesolab.lattice.workers import run_in_workers

    # every worker may use all the threads (mesolab.lattice.workers)
    threads = numba.get_num_threads()
    run_in_workers(_run_one, [(planned, out, resume, threads, quiet) for planned in runs],
                   jobs, lambda index, row: record(runs[index], row),
                   started=lambda index: start(runs[index]))


def _finish(out: Path, runs: list[dict], rows: dict, keys: list[str], quiet: bool) -> None:
    statistics = group_statistics(runs, rows, keys)
    write_statistics(out, statistics, keys)
    if not plot(out, runs, rows, keys, statistics):
        (out / FIGURE).unlink(missing_ok=True)
    if not quiet:
        for line in _summary_lines(statistics, keys):
            print(line)
