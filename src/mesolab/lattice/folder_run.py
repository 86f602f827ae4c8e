"""One lattice scenario run in its own folder, as ``mesolab run`` would: the shared step
of ``mesolab verify`` and ``mesolab sweep``, which run many.

The folder holds ``scenario.toml`` (the text that ran) beside the run's results. Asked to
resume, a folder whose ``scenario.toml`` is the same scenario (:func:`same_scenario`) is
not run again: a finished run (``summary.json``) is read back, an interrupted one
continues from its checkpoint, bit-identical to an uninterrupted run. Any other folder
is run afresh.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


def read_summary(out: Path) -> dict:
    """A finished run's ``summary.json``, its nulls (unmeasured numbers, written as null
    to keep the file strict JSON: :func:`mesolab.record.files.write_json`) turned back
    into the NaN that :meth:`~mesolab.lattice.runner.LatticeRun.run` returned."""
    data = json.loads((Path(out) / "summary.json").read_text())
    return {key: float("nan") if value is None else value for key, value in data.items()}


def read_curve(out: Path) -> np.ndarray:
    """The rows of a run's ``curve.csv`` (2D even for a single row)."""
    return np.loadtxt(Path(out) / "curve.csv", delimiter=",", skiprows=1, ndmin=2)


def same_scenario(out: Path, text: str, scenario) -> bool:
    """Whether ``out/scenario.toml`` is the scenario ``text`` (parsed: ``scenario``): the
    same text, or a text that validates to the same scenario (keys in another order, a
    key given at its default)."""
    from mesolab.core.checkpoint import scenario_echo
    from mesolab.lattice.scenario import parse_scenario

    path = Path(out) / "scenario.toml"
    if not path.is_file():
        return False
    earlier = path.read_text()
    if earlier == text:
        return True
    try:
        return scenario_echo(parse_scenario(tomllib.loads(earlier))) == scenario_echo(scenario)
    except Exception:  # unreadable or no longer valid: not the same scenario
        return False


def run_in_folder(text: str, scenario, out: Path, *, resume: bool, progress=None,
                  who: str = "mesolab") -> tuple[dict, bool]:
    """Run the scenario ``text`` (already parsed as ``scenario``) in ``out``.

    Parameters
    ----------
    text : str
        The scenario's TOML text, written to ``out/scenario.toml``; it decides whether
        an earlier run in ``out`` is the same one.
    scenario : mesolab.lattice.scenario.Scenario
        ``text`` parsed.
    out : Path
        The run's folder; made if missing. Its earlier results are replaced unless they
        are resumed.
    resume : bool
        Reuse a finished run of the same text, continue a checkpointed one.
    progress : mesolab.lattice.progress.ProgressLines, optional
        Status lines of the run (None: the run is quiet).
    who : str
        The command named in the one message this function prints (a checkpoint of
        another mesolab version, run afresh).

    Returns
    -------
    (dict, bool)
        The run's summary (NaN where unmeasured) and whether it was read back.
    """
    from mesolab.lattice.runner import LatticeRun, prepare_output
    from mesolab.lattice.setup_from_scenario import materials_and_phases

    out = Path(out)
    same = same_scenario(out, text, scenario)
    if resume and same and (out / "summary.json").exists():
        return read_summary(out), True
    resume = resume and same and (out / "checkpoint.npz").exists()
    # built first: a specimen that cannot be made (aggregates that do not fit) leaves
    # no folder behind, as with `mesolab run`
    specimen, materials, phase = materials_and_phases(scenario)
    out.mkdir(parents=True, exist_ok=True)
    if not resume:
        # the earlier run's summary goes first: a fresh run interrupted before its own
        # summary must not leave the new scenario.toml beside the old summary.json,
        # which the next resume would read back as this scenario's result
        (out / "summary.json").unlink(missing_ok=True)
        (out / "scenario.toml").write_text(text)
    prepare_output(out, resume=resume, overwrite=not resume)
    run = LatticeRun(scenario, out, quiet=True, materials=materials, phase=phase,
                     specimen=specimen, progress=progress)
    if resume and not run.checkpoint_matches():
        # written by another mesolab version (its scenario echo or its record layout
        # differs): it cannot be continued exactly, so the scenario runs afresh
        print(f"{who}: {out / 'checkpoint.npz'} is another version's; running it afresh",
              flush=True)
        resume = False
    return run.run(resume=resume), False
