"""Every scenario in ``examples/`` passes its schema (a renamed key fails here, not on
a user's machine after an hour of meshing)."""

from __future__ import annotations

from pathlib import Path

import pytest

from mesolab.config import read_toml

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").rglob("*.toml"))


def test_there_are_examples():
    assert len(EXAMPLES) >= 10


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_example_scenario_is_valid(path):
    data = read_toml(path)
    if path.parent.name in ("dem", "fem", "coupling"):
        from importlib import import_module

        import_module(f"mesolab.{path.parent.name}.scenario").load(data)
    elif "silo" in data:
        from mesolab.silo.scenario import load

        load(data)
    else:
        from mesolab.lattice.scenario import parse_scenario

        scenario = parse_scenario(data)
        assert scenario.specimen.dimension in (2, 3)
