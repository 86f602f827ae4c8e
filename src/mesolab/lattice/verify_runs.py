"""The runs behind ``mesolab verify``: each case's scenarios, run or read back.

:func:`run_scenario` writes a scenario into its run folder and runs it there, exactly as
``mesolab run`` would; under ``--resume`` a finished run is read back and an interrupted
one continues from its checkpoint. The module also holds what the suite's invocation
sets for every case (resume, the seed count of ``--seeds``, the suite's folder) and the
per-case tally of runs and compute time that the report prints.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        # an inline table (a notch, a flaw): repr() would write Python, not TOML
        return "{ " + ", ".join(f"{k} = {_toml_value(v)}" for k, v in value.items()) + " }"
    return repr(value)


def dump_toml(data: dict) -> str:
    """TOML text of a scenario (tables of scalars, lists and inline tables, as the cases
    use); ``tomllib`` reads it back to ``data``."""
    lines = []
    for table, values in data.items():
        lines.append(f"[{table}]")
        lines += [f"{k} = {_toml_value(v)}" for k, v in values.items()]
        lines.append("")
    return "\n".join(lines)


#: set by :func:`mesolab.lattice.verify.run` for ``--resume``: reuse finished runs,
#: continue checkpointed ones
_RESUME = {"active": False, "reused": 0}
#: per case: how many runs it used and the sum of their own compute times
#: (``wall_time_s`` of each summary.json, read-back runs included), s. A suite assembled
#: over several ``--resume`` invocations is timed by this sum, not by one clock.
_TALLY = {"runs": 0, "compute": 0.0}
#: the suite's output folder, set by :func:`mesolab.lattice.verify.run_case`: runs are
#: named relative to it
_SUITE = {"root": None}
#: wall time between the progress lines of a running case, s (its runs are quiet)
PROGRESS_SECONDS = 60.0
#: set by :func:`mesolab.lattice.verify.run` for ``--seeds N``: the statistical cases'
#: seed count (None: each case's default for the mode)
_SEEDS = {"count": None}


#: set by :func:`mesolab.lattice.verify.run` for ``--mesh KIND``: the mesh of every
#: lattice of the suite (``specimen.mesh``; None keeps each case's own, Delaunay). The
#: thesis built its 2D lattices of Chapter 5 with the non-Delaunay ``grid`` method
#: (Tables 5.1-5.3, Sects. 5.2-5.3: r_max 1.9-2 g, alpha 20 deg, 180 000 beams at
#: 200 x 200 mm), which ``grid`` with the specimen defaults (1.9 g, 20 deg) is.
_MESH = {"kind": None}
#: set by :func:`mesolab.lattice.verify.run` for ``--quiet``: no progress lines of the
#: runs (nor the cases' start and end lines, :func:`mesolab.lattice.verify.run_case`)
_QUIET = {"active": False}


def seeds_for(default: tuple[int, ...]) -> tuple[int, ...]:
    """The seeds of a statistical case: 1..N under ``--seeds N``, else ``default``."""
    count = _SEEDS["count"]
    return tuple(range(1, count + 1)) if count else default


def _run_label(out: Path) -> str:
    """A run's folder relative to the suite's (``tension_3d/cube_10cm``)."""
    root = _SUITE["root"]
    try:
        return str(Path(out).resolve().relative_to(Path(root).resolve()))
    except (TypeError, ValueError):
        return str(out)


def run_scenario(data: dict, out: Path, own_mesh: bool = False) -> dict:
    """Write ``out/scenario.toml`` and run it there (the same as ``mesolab run``).

    Under ``mesolab verify --mesh KIND`` the scenario's ``specimen.mesh`` is set to KIND
    first (in ``data`` itself, so that the case sees what ran), unless ``own_mesh``: a
    case that compares meshes keeps its own. Under ``mesolab verify
    --resume`` a run whose folder holds the same scenario is not
    repeated: a finished one (``summary.json``) is read back, an interrupted one
    continues from its checkpoint (bit-identical to an uninterrupted run). A folder
    holding another scenario (the case changed) is run afresh.
    """
    from mesolab.lattice.folder_run import read_curve, run_in_folder
    from mesolab.lattice.progress import ProgressLines
    from mesolab.lattice.scenario import parse_scenario

    if _MESH["kind"] is not None and not own_mesh:
        # in place: a case that reads its scenario again after the run (to rebuild the
        # specimen, e.g. tension_density's section stress) must see the mesh that ran
        data["specimen"]["mesh"] = _MESH["kind"]
    text = dump_toml(data)
    scenario = parse_scenario(data)
    quiet = _QUIET["active"]
    label = _run_label(out)
    lines = None if quiet else ProgressLines(label, PROGRESS_SECONDS, stream=sys.stdout,
                                             prefix="mesolab verify")
    summary, read_back = run_in_folder(text, scenario, out, resume=_RESUME["active"],
                                       progress=lines, who="mesolab verify")
    if read_back:
        _RESUME["reused"] += 1
    elif not quiet and summary.get("wall_time_s", 0.0) >= PROGRESS_SECONDS:
        steps = f"{summary.get('steps', 0):,}".replace(",", " ")
        print(f"mesolab verify: {label} done: {summary.get('stop_reason')} after "
              f"{steps} steps, {summary['wall_time_s']:.0f} s", flush=True)
    _TALLY["runs"] += 1
    _TALLY["compute"] += float(summary.get("wall_time_s", 0.0))
    summary["_curve"] = read_curve(out)
    summary["_out"] = str(out)
    return summary


def runs_state(case_dir: Path) -> str:
    """Where the runs of an unfinished case stand, from their folders (cheap: the last
    row of each ``curve.csv``): finished, or at which step and strain a checkpoint holds
    it, for the report of a suite that is run in pieces. Empty when nothing ran yet."""
    states = []
    for scenario in sorted(Path(case_dir).rglob("scenario.toml")):
        folder = scenario.parent
        name = str(folder.relative_to(case_dir))
        if (folder / "summary.json").exists():
            states.append(f"{name} finished")
            continue
        curve = folder / "curve.csv"
        rows = curve.read_text().strip().splitlines() if curve.exists() else []
        header, last = (rows[0].split(","), rows[-1].split(",")) if rows else ([], [])
        if ((folder / "checkpoint.npz").exists() and len(rows) > 1 and len(last) > 1
                and last[0].isdigit()):
            # the second column is the loading's measure: strain, deflection, ...
            states.append(f"{name} at step {int(last[0]):,}".replace(",", " ")
                          + f", {header[1]} {abs(float(last[1])):.3g}"
                          + ("" if header[1] == "strain" else " m") + ", checkpointed")
        else:
            states.append(f"{name} started, nothing saved yet")
    return "; ".join(states)


def literal_peak_stress(data: dict, summary: dict, out: Path) -> tuple[float, int]:
    """Eq. 4.24 as printed (F/A = sum k_l E eps |n.n_A| over the crossing beams) at a
    run's peak, Pa, and the number of those beams. The section is rebuilt from the same
    (deterministic) scenario, because a run keeps its gauge to itself; ``out`` is only
    handed to the rebuilt run, which writes nothing there."""
    from mesolab.analysis.stress import thesis_stress_from_calibrated
    from mesolab.lattice.runner import LatticeRun
    from mesolab.lattice.scenario import parse_scenario
    from mesolab.lattice.setup_from_scenario import materials_and_phases

    scenario = parse_scenario(data)
    specimen, materials, phase = materials_and_phases(scenario)
    gauge = LatticeRun(scenario, out, quiet=True, materials=materials, phase=phase,
                       specimen=specimen).gauge
    total = thesis_stress_from_calibrated(summary["peak_stress"],
                                          summary["stress_scale_lambda"], gauge.k_sum)
    return total, len(gauge.section)
