"""Scenario files: TOML tables validated one-to-one against the Python API.

Every table of a scenario file maps onto a pydantic model whose fields are the keyword
arguments of the call it configures. Unknown keys, wrong types and out-of-range values
fail at load time with one line that names the key, what was expected and what was got:
``specimen.cell must be > 0 (got -0.001)``.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, TypeVar

from pydantic import BaseModel, ConfigDict, ValidationError

from mesolab.errors import InputError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

Model = TypeVar("Model", bound=BaseModel)


class Strict(BaseModel):
    """Base of every scenario table: unknown keys are errors, values are validated."""

    model_config = ConfigDict(extra="forbid", validate_assignment=True, frozen=False)


def read_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML file, turning every failure into a one-line :class:`InputError`."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"scenario file {str(path)!r} does not exist or is not a file")
    try:
        with path.open("rb") as handle:
            return tomllib.load(handle)
    except tomllib.TOMLDecodeError as error:
        raise InputError(f"scenario file {str(path)!r} is not valid TOML: {error}") from None
    except OSError as error:
        raise InputError(f"scenario file {str(path)!r} cannot be read: {error.strerror}") from None


def _union_merged(errors: list[dict[str, Any]]) -> dict[str, Any]:
    """The first error, with the other members of its union folded in.

    A value checked against ``float | Literal["auto"]`` fails once per member, at
    locations ``(..., "step", "float")`` and ``(..., "step", "literal['auto']")``: one
    line should say ``loading.step: input should be a valid number or 'auto'``, not name
    the first member as if it were a key.
    """
    first = errors[0]
    location = tuple(first.get("loc", ()))
    if len(location) < 2 or not isinstance(location[-1], str):
        return first
    members = [e for e in errors if len(e.get("loc", ())) == len(location)
               and tuple(e["loc"])[:-1] == location[:-1]]
    if len(members) < 2:
        return first
    wanted = []
    for member in members:
        text = member.get("msg", "")
        text = text.removeprefix("Input should be ").split(", unable to")[0]
        if text not in wanted:
            wanted.append(text)
    return {**first, "loc": location[:-1], "msg": "Input should be " + " or ".join(wanted)}


def _describe(error: dict[str, Any], prefix: str) -> str:
    location = ".".join(str(part) for part in error.get("loc", ()))
    key = f"{prefix}.{location}" if prefix and location else (prefix or location or "value")
    kind = error.get("type", "")
    got = error.get("input")
    if kind == "extra_forbidden":
        return f"{key} is not a known key (got {got!r})"
    if kind == "missing":
        return f"{key} is required but missing"
    message = error.get("msg", "is invalid")
    message = message[0].lower() + message[1:] if message else message
    message = message.removeprefix("value error, ")
    if not location and isinstance(got, dict) and "(got " in message:
        # a check across a table's keys names its own values: the whole table adds nothing
        return f"{key}: {message}"
    return f"{key}: {message} (got {got!r})"


# tables only one command's scenarios hold, to name the command a misdirected file is for
COMMAND_OF_TABLE = {"specimen": "run", "loading": "run", "phases": "run",
                    "aggregates": "run", "nonlocal": "run", "output": "run",
                    "silo": "silo", "automaton": "silo", "mesh": "fem",
                    "solid": "couple", "contact": "couple", "spheres": "couple"}


def check_tables(data: Any, known: Sequence[str], required: Sequence[str] = ()) -> None:
    """Check a parsed scenario's top-level tables; raise a one-line :class:`InputError`.

    Parameters
    ----------
    data : mapping
        The parsed scenario file.
    known : sequence of str
        Every table the scenario may hold, in the order the message lists them.
    required : sequence of str
        The tables it must hold.
    """
    if not isinstance(data, dict):
        raise InputError(f"scenario must be a table (got {data!r})")
    unknown = sorted(set(data) - set(known))
    if unknown:
        owners = [(table, COMMAND_OF_TABLE[table]) for table in unknown
                  if table in COMMAND_OF_TABLE]
        hint = (f"; [{owners[0][0]}] is a table of `mesolab {owners[0][1]}` scenarios"
                if owners else "")
        raise InputError(f"{unknown[0]} is not a known table (expected one of "
                         f"{', '.join(known)}){hint}")
    for table in required:
        if table not in data:
            raise InputError(f"[{table}] table is required but missing")


def validate(model: type[Model], data: Any, prefix: str = "") -> Model:
    """Validate ``data`` against ``model``; raise a one-line :class:`InputError` if bad.

    Parameters
    ----------
    model : type of pydantic model
        The table's schema.
    data : mapping
        The parsed table.
    prefix : str
        The table's name in the file (``"specimen"``), used in messages.
    """
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise InputError(f"{prefix or 'scenario'} must be a table (got {data!r})")
    try:
        return model.model_validate(data)
    except ValidationError as error:
        raise InputError(_describe(_union_merged(error.errors()), prefix)) from None
