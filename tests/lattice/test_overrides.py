"""``--set KEY=VALUE`` and ``--vary KEY=VALUES``: parsing, applying, refusing."""

import json

import pytest
from test_sweep import SCENARIO  # a one-phase 2 x 2 cm specimen, a second to failure

from mesolab.cli import main
from mesolab.errors import InputError
from mesolab.overrides import (
    apply,
    apply_all,
    parse_assignment,
    parse_value,
    parse_vary,
    split_values,
)


def test_values_read_as_the_scenario_file_reads_them():
    assert parse_value("0.6") == 0.6 and isinstance(parse_value("3"), int)
    assert parse_value("[0.05, 0.05]") == [0.05, 0.05]
    assert parse_value("true") is True
    assert parse_value('"grid"') == "grid"
    assert parse_value("grid") == "grid"   # a bare word is the string meant
    assert parse_value("2e-4") == 2e-4
    with pytest.raises(InputError, match="not a TOML value"):
        parse_value("[1,")


def test_assignment_needs_a_dotted_key_and_a_value():
    assert parse_assignment("phases.bond.eps_min=5e-4") == ("phases.bond.eps_min", 5e-4)
    assert parse_assignment("specimen.size = [0.1, 0.1]") == ("specimen.size", [0.1, 0.1])
    for bad in ("material.p", "material.p=", "p=0.6", "material..p=1", ".p=1"):
        with pytest.raises(InputError, match="--set"):
            parse_assignment(bad)


def test_vary_ranges_and_lists():
    assert parse_vary("specimen.seed=1..4") == ("specimen.seed", [1, 2, 3, 4])
    assert parse_vary("material.p=0.3,0.6") == ("material.p", [0.3, 0.6])
    # commas inside a list or a string belong to that value
    assert parse_vary("specimen.size=[0.05,0.05],[0.1,0.1]") == (
        "specimen.size", [[0.05, 0.05], [0.1, 0.1]])
    assert split_values('"a,b",c') == ['"a,b"', "c"]
    assert parse_vary("specimen.mesh=grid,delaunay") == ("specimen.mesh", ["grid", "delaunay"])
    # keys joined by commas take each value together
    assert parse_vary("specimen.seed, aggregates.seed=1..2") == (
        "specimen.seed,aggregates.seed", [1, 2])
    for bad, message in (("specimen.seed=4..1", "A <= B"), ("material.p=0.3,,0.6", "empty"),
                         ("material.p=0.3,0.3", "twice"), ("specimen.seed=1..20000", "at most"),
                         ("specimen.seed,specimen.seed=1", "named twice"),
                         ("material.k_l=1,1.0", "twice"), ("specimen.seed=1..3,5", "mixed"),
                         ("specimen.seed,seed=1", "table.key")):
        with pytest.raises(InputError, match=message):
            parse_vary(bad)


def test_apply_copies_creates_tables_and_refuses_what_cannot_be_meant():
    data = {"specimen": {"size": [0.1, 0.1]}, "phases": {"preset": "three-phase"}}
    changed = apply(data, "phases.bond.eps_min", 4e-4)
    assert changed["phases"]["bond"]["eps_min"] == 4e-4
    assert "bond" not in data["phases"]                       # the input is not changed
    assert apply(data, "nonlocal.length", 0.004)["nonlocal"] == {"length": 0.004}
    with pytest.raises(InputError, match="specimen.size is a value, not a table"):
        apply(data, "specimen.size.x", 1.0)
    with pytest.raises(InputError, match="multi-phase.*phases.matrix.p"):
        apply(data, "material.p", 0.3)
    with pytest.raises(InputError, match="one-phase"):
        apply({"material": {"p": 0.6}}, "phases.bond.eps_min", 1e-4)
    with pytest.raises(InputError, match="given twice"):
        apply_all(data, [("specimen.cell", 0.001), ("specimen.cell", 0.002)])


def test_run_with_set_runs_the_changed_scenario(tmp_path):
    path = tmp_path / "scenario.toml"
    path.write_text(SCENARIO)
    out = tmp_path / "run"
    assert main(["run", str(path), "--out", str(out), "--quiet",
                 "--set", "loading.max_strain=0.0002", "--set", "material.eps_min=0.002",
                 "--set", "material.p=0.3"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["scenario"]["loading"]["max_strain"] == 0.0002
    assert summary["scenario"]["material"]["p"] == 0.3
    # the stronger material stays elastic to the lowered max_strain: both took effect
    assert summary["stop_reason"] == "max_strain" and summary["broken_beams"] == 0


@pytest.mark.parametrize("assignment, message", [
    ("material.q=1", "material.q is not a known key"),
    ("material.p=-1", "material.p"),
    ("specimen.size=0.1", "specimen.size"),
])
def test_run_with_a_bad_set_says_so_in_one_line_and_writes_nothing(tmp_path, capsys,
                                                                     assignment, message):
    path = tmp_path / "scenario.toml"
    path.write_text(SCENARIO)
    out = tmp_path / "run"
    assert main(["run", str(path), "--out", str(out), "--quiet", "--set", assignment]) == 2
    error = capsys.readouterr().err.strip()
    assert len(error.splitlines()) == 1 and message in error
    assert not out.exists()


def test_the_engine_commands_take_set_too(tmp_path, capsys):
    from pathlib import Path

    examples = Path(__file__).resolve().parents[2] / "examples"
    # fem's fitted modulus follows the one set (the field is uniform: exact)
    out = tmp_path / "fem"
    assert main(["fem", str(examples / "fem" / "uniaxial_extension.toml"), "--out", str(out),
                 "--quiet", "--set", "material.young_modulus=20e9",
                 "--set", "mesh.divisions=[8, 2, 2]"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["young_modulus"] == pytest.approx(20e9, rel=1e-3)
    for command, example in (("dem", "dem/oedometric.toml"), ("silo", "silo/mass_flow.toml"),
                             ("couple", "coupling/impact.toml"), ("fem", "fem/wave_free_end.toml")):
        out = tmp_path / f"refused-{command}"
        assert main([command, str(examples / example), "--out", str(out), "--quiet",
                     "--set", "run.nonsense=1"]) == 2
        error = capsys.readouterr().err.strip()
        assert error == f"mesolab {command}: error: run.nonsense is not a known key (got 1)"
        assert not out.exists()
