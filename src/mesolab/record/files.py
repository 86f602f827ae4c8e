"""Output folders, and result files written so that an interruption never leaves a
corrupt one.

An output folder that cannot be created is bad input (:func:`create_output_folder`).
Every file is written to a temporary name in the same folder and renamed over the
target (atomic on POSIX), so a reader sees either the old or the new content.
"""

from __future__ import annotations

import csv
import json
import os
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np

from mesolab.errors import InputError


def create_output_folder(out: Path, option: str = "--out") -> None:
    """Create the output folder ``out`` with its parents, or fail as bad input.

    A place that cannot hold it (a read-only file system, a missing mount, no
    permission) raises :class:`~mesolab.errors.InputError` naming ``option``, so the
    command ends with one line and exit status 2 before anything is written, instead
    of an ``OSError`` traceback.
    """
    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise InputError(f"{option} {str(out)!r} cannot be created "
                         f"({error.strerror or error})") from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise InputError(f"{option} {str(out)!r} is not writable")


def atomic_write_text(path: Path, text: str) -> None:
    path = Path(path)
    temporary = path.with_name(f".{path.name}.tmp")
    temporary.write_text(text)
    os.replace(temporary, path)


def finite_or_none(value):
    """``value`` with every non-finite float (NaN, inf) replaced by None, recursively
    through dicts, lists, tuples and arrays (arrays become lists).

    NaN is not JSON (RFC 8259): Python reads it back, but jq, ``JSON.parse`` and other
    strict readers refuse the whole file. An unmeasured number (the Young modulus of a
    bending run, the rate of a discharge too short to measure) is written as null.
    """
    if isinstance(value, np.ndarray):
        return finite_or_none(value.tolist())
    if isinstance(value, dict):
        return {key: finite_or_none(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite_or_none(item) for item in value]
    if isinstance(value, (float, np.floating)):
        return float(value) if np.isfinite(value) else None
    return value


def write_json(path: Path, data: dict) -> None:
    """Write ``data`` as strict JSON (non-finite numbers as null, :func:`finite_or_none`),
    atomically."""
    def default(value):
        if isinstance(value, np.generic):
            return value.item()
        raise TypeError(f"cannot write {type(value).__name__} to JSON")

    atomic_write_text(path, json.dumps(finite_or_none(data), indent=2, default=default,
                                       allow_nan=False) + "\n")


def write_csv(path: Path, header: Sequence[str], rows: Iterable[Sequence]) -> None:
    path = Path(path)
    temporary = path.with_name(f".{path.name}.tmp")
    with temporary.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(header)
        for row in rows:
            writer.writerow([f"{v:.10g}" if isinstance(v, float) else v for v in row])
    os.replace(temporary, path)


def save_npz(path: Path, arrays: dict) -> None:
    """Write ``arrays`` to ``path`` atomically; a failed or interrupted write (a second
    Ctrl-C, a full disk) leaves the old file and no partial temporary one."""
    path = Path(path)
    temporary = path.with_name(f".{path.stem}.tmp.npz")
    try:
        np.savez(temporary, **arrays)
        os.replace(temporary, path)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise
