"""Scenario keys set from the command line: ``--set KEY=VALUE`` and ``--vary KEY=V1,V2``.

A key is a scenario key with its tables, joined by dots: ``material.p``,
``aggregates.fraction``, ``phases.bond.eps_min``, ``specimen.size``. A value is written
as in the scenario file (TOML): ``0.6``, ``true``, ``[0.05, 0.05]``, ``"grid"``; a bare
word that is not a TOML value is taken as a string, so ``specimen.mesh=grid`` needs no
quotes. ``--vary`` takes several values separated by commas (commas inside brackets or
quotes belong to the value) or an integer range ``A..B``, both ends included:
``specimen.seed=1..10``.

The overridden scenario is then validated like a file, so a key the scenario does not
know, or a value out of range, is refused with the scenario's own one-line message.
"""

from __future__ import annotations

import argparse
import copy
import re
import sys

from mesolab.errors import InputError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

#: a dotted scenario key: table names and the key, each a TOML bare key
_KEY = re.compile(r"[A-Za-z_][A-Za-z0-9_-]*(\.[A-Za-z_][A-Za-z0-9_-]*)+")
#: an integer range of --vary, both ends included
_RANGE = re.compile(r"\s*(-?\d+)\s*\.\.\s*(-?\d+)\s*")
#: the most runs one --vary range may give (a typo such as 1..10000 is refused)
MAX_RANGE = 10_000


def parse_value(text: str):
    """A value as the scenario file would give it (TOML), or the bare text as a string.

    >>> parse_value("0.6"), parse_value("[0.05, 0.05]"), parse_value("grid")
    (0.6, [0.05, 0.05], 'grid')
    """
    stripped = text.strip()
    try:
        return tomllib.loads(f"value = {stripped}")["value"]
    except tomllib.TOMLDecodeError:
        if stripped and not any(c in stripped for c in "[]{}\"'=,"):
            return stripped  # a bare word: a string, as the user meant
        raise InputError(f"value {text!r} is not a TOML value (e.g. 0.6, true, "
                         "[0.05, 0.05] or \"grid\")") from None


def _split_assignment(text: str, option: str, tied: bool = False) -> tuple[str, str]:
    key, equals, value = text.partition("=")
    key = key.strip()
    if not equals or not value.strip():
        raise InputError(f"{option} must be KEY=VALUE, e.g. material.p=0.6 (got {text!r})")
    for part in key.split(",") if tied else (key,):
        if not _KEY.fullmatch(part.strip()):
            raise InputError(f"{option} key must be table.key, e.g. material.p or "
                             f"phases.bond.eps_min (got {part.strip()!r})")
    return ",".join(part.strip() for part in key.split(",")) if tied else key, value


def parse_assignment(text: str, option: str = "--set") -> tuple[str, object]:
    """``KEY=VALUE`` of ``--set``: the dotted key and its value."""
    key, value = _split_assignment(text, option)
    try:
        return key, parse_value(value)
    except InputError as error:
        raise InputError(f"{option} {key}: {error}") from None


def split_values(text: str) -> list[str]:
    """The comma-separated values of ``--vary``; commas inside brackets, braces or
    quotes belong to their value."""
    parts, depth, quote, current = [], 0, None, []
    for char in text:
        if quote:
            quote = None if char == quote else quote
        elif char in "\"'":
            quote = char
        elif char in "[{":
            depth += 1
        elif char in "]}":
            depth -= 1
        elif char == "," and depth == 0:
            parts.append("".join(current))
            current = []
            continue
        current.append(char)
    parts.append("".join(current))
    return parts


def parse_vary(text: str) -> tuple[str, list]:
    """``KEY=V1,V2,...`` or ``KEY=A..B`` of ``--vary``: the dotted key and its values.

    KEY may name several keys separated by commas, which then take each value together
    (``specimen.seed,aggregates.seed=1..5``: the lattice and the aggregates of one seed);
    they are returned joined by commas.

    >>> parse_vary("specimen.seed=1..3"), parse_vary("material.p=0.3, 0.6")
    (('specimen.seed', [1, 2, 3]), ('material.p', [0.3, 0.6]))
    """
    key, value = _split_assignment(text, "--vary", tied=True)
    keys = key.split(",")
    if len(set(keys)) != len(keys):
        raise InputError(f"--vary {key}: a key is named twice")
    span = _RANGE.fullmatch(value)
    if span:
        first, last = int(span.group(1)), int(span.group(2))
        if last < first:
            raise InputError(f"--vary {key}: a range A..B needs A <= B (got {value.strip()})")
        if last - first + 1 > MAX_RANGE:
            raise InputError(f"--vary {key}: a range may give at most {MAX_RANGE} values "
                             f"(got {last - first + 1})")
        return key, list(range(first, last + 1))
    values = []
    for part in split_values(value):
        if not part.strip():
            raise InputError(f"--vary {key}: an empty value in {value!r} (values are "
                             "separated by single commas)")
        if _RANGE.fullmatch(part):
            raise InputError(f"--vary {key}: a range A..B cannot be mixed with other "
                             f"values (got {value.strip()}); list them all instead")
        try:
            values.append(parse_value(part))
        except InputError as error:
            raise InputError(f"--vary {key}: {error}") from None
    for index, later in enumerate(values):
        # equal, not the same text: 1 and 1.0 would run one scenario twice
        if any(_same_value(earlier, later) for earlier in values[:index]):
            raise InputError(f"--vary {key}: a value is given twice (got {value.strip()})")
    return key, values


def _same_value(a, b) -> bool:
    """Equal as scenario values (1 and 1.0 are; true and 1 are not)."""
    return a == b and isinstance(a, bool) == isinstance(b, bool)


def apply(data: dict, key: str, value) -> dict:
    """A copy of the scenario ``data`` with ``key`` (dotted) set to ``value``.

    Missing tables are created (``--set nonlocal.length=0.004`` adds ``[nonlocal]``);
    a key whose tables pass through a value that is not a table is refused.
    """
    parts = key.split(".")
    if parts[0] == "material" and "phases" in data:
        # [material] beside [phases] is refused by the scenario, which would not say why
        raise InputError(f"{key}: this scenario is multi-phase ([phases]); set "
                         f"phases.matrix.{parts[1]}, phases.aggregate.{parts[1]} or "
                         f"phases.bond.{parts[1]}")
    if parts[0] == "phases" and "material" in data:
        raise InputError(f"{key}: this scenario is one-phase ([material]); a [phases] key "
                         "needs a multi-phase scenario file (e.g. phases.preset = "
                         "'three-phase' in place of [material])")
    result = copy.deepcopy(data)
    table = result
    for depth, name in enumerate(parts[:-1]):
        table = table.setdefault(name, {})
        if not isinstance(table, dict):
            where = ".".join(parts[:depth + 1])
            raise InputError(f"{key}: {where} is a value, not a table (got {table!r})")
    table[parts[-1]] = value
    return result


def apply_all(data: dict, assignments: list[tuple[str, object]]) -> dict:
    """``data`` with every ``(key, value)`` applied in order (a key given twice is
    refused: the first would be silently lost)."""
    keys = [key for key, _ in assignments]
    twice = sorted({key for key in keys if keys.count(key) > 1})
    if twice:
        raise InputError(f"--set {twice[0]} is given twice")
    for key, value in assignments:
        try:
            data = apply(data, key, value)
        except InputError as error:
            raise InputError(f"--set {error}") from None
    return data


def add_set_argument(parser: argparse.ArgumentParser) -> None:
    """The ``--set KEY=VALUE`` option of every command that reads a scenario file."""
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        dest="assignments",
                        help="set a scenario key, as in the file: material.p=0.6, "
                             "specimen.size=[0.05,0.05], specimen.mesh=grid (repeatable)")


def scenario_tables(path, assignments: list[str]) -> dict:
    """The scenario file's tables with the ``--set`` assignments applied."""
    from mesolab.config import read_toml

    return apply_all(read_toml(path), [parse_assignment(text) for text in assignments])
