"""``mesolab silo``: outputs, validation before writing, exit statuses."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mesolab.cli import main

SCENARIO = """
[silo]
preset = "mass_flow"
cell = 0.002
{extra_silo}
[automaton]
model = "voids"
rule = "B"
probabilities = [0.3, 0.15, 0.1, 0.15, 0.3]
seed = 1
{extra_automaton}
[run]
until_empty = true
frames = 8
"""


def write(tmp_path, extra_silo="", extra_automaton="", name="scenario.toml"):
    path = tmp_path / name
    path.write_text(SCENARIO.format(extra_silo=extra_silo, extra_automaton=extra_automaton))
    return path


def test_run_writes_all_outputs(tmp_path):
    out = tmp_path / "out"
    assert main(["silo", str(write(tmp_path)), "--out", str(out), "--quiet"]) == 0
    for name in ("discharge.csv", "flow_counts.npy", "grid.json", "summary.json",
                 "flow_rate.png", "density.png", "discharge.gif", "discharge.png"):
        assert (out / name).is_file(), name
    summary = json.loads((out / "summary.json").read_text())
    assert summary["mass_balance_ok"] and summary["in_silo"] == 0
    assert summary["flow_type"] == "mass"
    table = np.loadtxt(out / "discharge.csv", delimiter=",", skiprows=1)
    assert (out / "discharge.csv").read_text().startswith("step,discharged,in_silo")
    np.testing.assert_array_equal(table[:, 1] + table[:, 2], summary["initial"])
    grid = json.loads((out / "grid.json").read_text())
    assert grid["shape"] == list(np.load(out / "flow_counts.npy").shape)
    assert grid["up_axis"] == 0 and grid["cell"] == 0.002
    assert len(list(out.glob("pattern_*.png"))) >= 4


@pytest.mark.parametrize("extra_silo, extra_automaton, message", [
    ("headroom = -0.01", "", "silo.headroom"),
    ("", "outflow_interval = 0", "automaton.outflow_interval"),
    ("", "probabilities = [0.5, 0.5]\n", "5 values"),
    ("colour = 'red'", "", "silo.colour"),
    ("", "p = 0.2", "does not apply"),
    ("outlet = 0.5", "", "silo.outlet"),
])
def test_bad_input_exits_2_without_touching_results(tmp_path, capsys, extra_silo,
                                                    extra_automaton, message):
    out = tmp_path / "out"
    out.mkdir()
    (out / "summary.json").write_text("precious")
    scenario = SCENARIO.format(extra_silo=extra_silo, extra_automaton=extra_automaton)
    if "probabilities = [0.5" in extra_automaton:
        scenario = scenario.replace("probabilities = [0.3, 0.15, 0.1, 0.15, 0.3]\n", "")
    path = tmp_path / "bad.toml"
    path.write_text(scenario)
    assert main(["silo", str(path), "--out", str(out), "--quiet"]) == 2
    error = capsys.readouterr().err.strip()
    assert message in error and "\n" not in error
    assert (out / "summary.json").read_text() == "precious"
    assert sorted(p.name for p in out.iterdir()) == ["summary.json"]


def test_missing_file_exits_2(tmp_path):
    assert main(["silo", str(tmp_path / "nope.toml"), "--quiet"]) == 2


def test_lattice_gas_scenario(tmp_path):
    path = tmp_path / "gas.toml"
    path.write_text("""
[silo]
preset = "mass_flow"
grid = "hexagonal"
cell = 0.004
[automaton]
model = "lattice_gas"
settle_steps = 50
[run]
steps = 300
frames = 5
""")
    out = tmp_path / "gas"
    assert main(["silo", str(path), "--out", str(out), "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["mass_balance_ok"] and summary["discharged"] > 0
    assert (out / "discharge.gif").is_file() and (out / "flow_counts.npy").is_file()


def test_help_says_the_silo_kernels_are_serial(capsys):
    with pytest.raises(SystemExit):
        main(["silo", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "silo kernels" in text and "serial" in text and "--threads has no effect" in text
