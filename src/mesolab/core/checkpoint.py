"""Checkpoints of engine runs: periodic atomic saves, ``--resume``, Ctrl-C / SIGTERM.

Shared by every subpackage whose run is a state advanced by a loop (the silo automata,
:class:`mesolab.core.simulation.Simulation` for DEM and FEM). A checkpoint holds the
state's arrays, the step and the run loop's records, so a deterministic run continued
from it ends with the same results as an uninterrupted one.

Signals are deferred: SIGINT and SIGTERM set a flag that the run loop checks between
chunks, where the state is consistent, so the checkpoint written on an interruption
never holds a half-finished step. A second signal stops at once (the last periodic
checkpoint stays valid; checkpoints are written to a temporary name and renamed), except
while a checkpoint is being written, which it lets finish, and when it repeats the first
signal within :data:`REPEAT_SECONDS`: ``timeout`` and a process-group kill deliver one
SIGTERM twice, to the command and to its group, and that is one request, not two.
"""

from __future__ import annotations

import contextlib
import json
import signal
import time
from pathlib import Path

import numpy as np

from mesolab.errors import InputError
from mesolab.record.files import create_output_folder, save_npz

CHECKPOINT = "checkpoint.npz"
#: files whose presence means a folder holds (possibly partial) results of some run
RESULT_FILES = ("summary.json", CHECKPOINT)
#: a repeat of the first signal within this many seconds is the same request
REPEAT_SECONDS = 1.0
#: the result folder of the run in progress and its result files, set by
#: :func:`prepare_output` (what the message on an interruption looks at)
_ACTIVE: dict = {"out": None, "result_files": RESULT_FILES}


class Interrupted(KeyboardInterrupt):
    """Raised at a consistent point after SIGINT/SIGTERM, once the checkpoint is saved."""


def save_if_due(guard, loop: dict, started: float, save) -> float:
    """Save a checkpoint when ``guard`` asks for one (its period elapsed, or a signal).

    The wall time since ``started`` is added to ``loop["wall"]`` first, so the saved
    records hold it; returns the new start of the wall-time count. After saving on a
    signal, raises :class:`Interrupted`.
    """
    if guard.requested is None and not guard.due():
        return started
    saving = time.perf_counter()
    loop["wall"] += saving - started
    guard.saving = True           # a signal now is held until the checkpoint is written
    try:
        save()
    finally:
        guard.saving = False
    guard.saved(saving)
    if guard.requested is not None:
        raise Interrupted()
    return saving


def check_output(out: Path, resume: bool, overwrite: bool = False,
                 result_files: tuple[str, ...] = RESULT_FILES) -> None:
    """The refusals of :func:`prepare_output`, without creating or changing anything:
    for a command that builds its model (seconds to minutes) before it prepares the
    folder, so that a refused folder is said at once and a model that cannot be built
    leaves the folder as it was."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {str(out)!r} exists and is not a folder")
    existing = [name for name in result_files if (out / name).exists()]
    if resume and overwrite:
        raise InputError("--resume and --overwrite exclude each other (got both)")
    if resume:
        if not (out / CHECKPOINT).exists():
            if (out / "summary.json").exists():
                raise InputError(f"--resume: the run in {str(out)!r} is complete (summary.json "
                                 "exists, no checkpoint.npz); nothing to resume")
            raise InputError(f"--resume needs {str(out / CHECKPOINT)!r}, which does not exist "
                             "(run without --resume first)")
    elif existing and not overwrite:
        raise InputError(f"--out {str(out)!r} already holds results ({existing[0]}); use "
                         "--resume to continue that run, --overwrite, or another folder")


def prepare_output(out: Path, resume: bool, overwrite: bool = False,
                   result_files: tuple[str, ...] = RESULT_FILES) -> None:
    """Check the result folder before anything is written to it (lattice-runner rules).

    Without ``resume`` or ``overwrite`` a folder that already holds results is refused;
    ``resume`` needs the checkpoint of an unfinished run; ``overwrite`` removes a stale
    checkpoint so that a later ``--resume`` cannot mix two runs. ``result_files`` are the
    names whose presence means the folder holds (possibly partial) results.
    """
    out = Path(out)
    check_output(out, resume, overwrite, result_files)
    create_output_folder(out)
    if overwrite:
        (out / CHECKPOINT).unlink(missing_ok=True)
    _ACTIVE.update(out=out, result_files=tuple(result_files))


def forget_output() -> None:
    """Forget the folder :func:`prepare_output` recorded (a command has ended)."""
    _ACTIVE.update(out=None, result_files=RESULT_FILES)


def interruption_note() -> str | None:
    """What an interrupted run leaves, for the one-line message on Ctrl-C / SIGTERM: a
    checkpoint to resume only when ``checkpoint.npz`` is really in the result folder
    (an interruption before the first checkpoint, or a second signal before it, leaves
    none). ``None`` when no result folder was prepared (yet)."""
    out = _ACTIVE["out"]
    if out is None:
        return None
    if (out / CHECKPOINT).exists():
        return f"partial results and a checkpoint are kept in {out} (use --resume to continue)"
    partial = [name for name in _ACTIVE["result_files"] if (out / name).exists()]
    again = " with --overwrite" if partial else ""
    return (f"no checkpoint was written in {out} yet, so there is nothing to resume; run "
            f"again{again} to start over")


def scenario_echo(scenario) -> str:
    """The scenario as canonical JSON: a checkpoint may only resume the same scenario."""
    return json.dumps(scenario.model_dump(mode="json"), sort_keys=True)


def save(out: Path, arrays: dict, meta: dict) -> None:
    """Write ``checkpoint.npz`` atomically (temporary name, then rename)."""
    data = {f"a_{name}": np.asarray(value) for name, value in arrays.items()}
    data["meta"] = np.array(json.dumps(meta))
    save_npz(Path(out) / CHECKPOINT, data)   # a stopped write leaves no partial file


def load(out: Path, scenario) -> tuple[dict, dict]:
    """Read ``checkpoint.npz``; InputError if it belongs to another scenario or model."""
    path = Path(out) / CHECKPOINT
    try:
        with np.load(path) as data:
            arrays = {name[2:]: data[name] for name in data.files if name.startswith("a_")}
            meta = json.loads(str(data["meta"]))
    except (OSError, ValueError, KeyError) as error:
        raise InputError(f"{str(path)!r} is not a readable checkpoint ({error})") from None
    if meta.get("scenario") != scenario_echo(scenario):
        raise InputError(f"{str(path)!r} was written by a different scenario; resume with "
                         "the same scenario file")
    return arrays, meta


def save_run(out: Path, simulation, scenario, model: str, loop: dict, rows, width: int) -> None:
    """Checkpoint a :class:`~mesolab.core.simulation.Simulation` run whose records are one
    table: the simulation's arrays (state, engine data, clock), the record rows (``rows``,
    ``width`` columns, as ``loop.rows``) and the run loop's JSON-able ``loop`` dict, under
    the scenario's echo and the ``model`` name (``"fem"``, ``"couple"``)."""
    arrays = {**simulation.arrays(),
              "loop.rows": np.array(rows, np.float64).reshape(-1, width)}
    save(out, arrays, {"scenario": scenario_echo(scenario), "model": model, "loop": loop})


def resume_run(out: Path, simulation, scenario, model: str, kind: str) -> tuple[list, dict]:
    """Restore ``simulation`` from a :func:`save_run` checkpoint; returns the record rows
    (tuples) and the loop dict. A checkpoint of another model is refused, naming ``kind``
    (e.g. ``"an FEM"``)."""
    arrays, meta = load(out, scenario)
    if meta.get("model") != model:
        raise InputError(f"{str(Path(out) / CHECKPOINT)!r} is not {kind} checkpoint")
    simulation.restore(arrays)
    return [tuple(row) for row in arrays["loop.rows"]], meta["loop"]


def remove(out: Path) -> None:
    """Delete the checkpoint of a finished run (the results are complete)."""
    (Path(out) / CHECKPOINT).unlink(missing_ok=True)


class Guard:
    """Deferred SIGINT/SIGTERM and the periodic checkpoint clock of one run.

    Use as a context manager around the run loop; call :meth:`due` between chunks. A
    first signal sets :attr:`requested`; the loop then saves and raises
    :class:`Interrupted`. Saving is spaced by ``seconds`` and by at least 20 times the
    last save's duration, so checkpoints stay under 5 % of the run. A later signal stops
    at once, but not while :attr:`saving` (the checkpoint is let finish) nor when it
    repeats the first one within :data:`REPEAT_SECONDS` (``timeout`` sends SIGTERM to
    the command and again to its process group).
    """

    def __init__(self, seconds: float):
        self.seconds = float(seconds)
        self.requested = None
        self.saving = False
        self._previous = {}
        self._last = time.perf_counter()
        self._cost = 0.0
        self._requested_at = 0.0

    def _handler(self, signum, frame):
        now = time.perf_counter()
        if self.requested is None:
            self.requested, self._requested_at = signum, now
            return
        if self.saving or (signum == self.requested
                           and now - self._requested_at < REPEAT_SECONDS):
            return                           # the checkpoint is being written / a duplicate
        raise Interrupted()                  # second signal: stop now

    def __enter__(self):
        for number in (signal.SIGINT, signal.SIGTERM):
            with contextlib.suppress(ValueError):        # not in the main thread
                # a signal the process ignores stays ignored: a background job started
                # by a script ignores SIGINT, and a Ctrl-C meant for the script must
                # not stop it (the lattice runner's rule too)
                if signal.getsignal(number) is not signal.SIG_IGN:
                    self._previous[number] = signal.signal(number, self._handler)
        return self

    def __exit__(self, *exc):
        for number, handler in self._previous.items():
            with contextlib.suppress(ValueError, TypeError):
                signal.signal(number, handler)
        return False

    def due(self) -> bool:
        """True when a periodic checkpoint should be written now."""
        return time.perf_counter() - self._last > max(self.seconds, 20.0 * self._cost)

    def saved(self, started: float) -> None:
        """Record that a checkpoint begun at ``started`` (perf_counter) was written."""
        self._last = time.perf_counter()
        self._cost = self._last - started
