"""Scenario keys that the chosen model, set-up or run would not read are refused.

Every key the loader accepts must change the run; a key that would be silently ignored
(a lattice-gas run given the void automaton's rough walls, a 2D perforated tube given
3D windows) exits with status 2 and one line naming it, before anything is written.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from mesolab.cli import main
from mesolab.config import read_toml, tomllib
from mesolab.silo import PRESETS, build_silo
from mesolab.silo.scenario import load

EXAMPLES = sorted((Path(__file__).parents[2] / "examples" / "silo").glob("*.toml"))

VOIDS = """
[silo]
preset = "mass_flow"
cell = 0.005
{silo}
[automaton]
model = "voids"
rule = "B"
{automaton}
[run]
steps = 20
frames = 0
{run}
"""

GAS = """
[silo]
{setup}
grid = "hexagonal"
cell = 0.005
{silo}
[automaton]
model = "lattice_gas"
{automaton}
[run]
steps = 20
frames = 0
{run}
"""

SILO = 'preset = "mass_flow"'
SANDPILE = 'setup = "sandpile"\nwidth = 0.1\nheight = 0.05'
CHANNEL = 'setup = "channel"\nwidth = 0.04\nheight = 0.1'


def _gas(setup, silo="", automaton="", run=""):
    return GAS.format(setup=setup, silo=silo, automaton=automaton, run=run)


def _voids(silo="", automaton="", run=""):
    return VOIDS.format(silo=silo, automaton=automaton, run=run)


WEDGE = '[[silo.inserts]]\ntype = "wedge"\nheight = 0.05\nwidth = 0.03\nangle = 45\n'
PERFORATED = '[[silo.inserts]]\ntype = "perforated_tube"\ndiameter = 0.012\n'


@pytest.mark.parametrize("scenario, key", [
    # fill_steps was accepted and never read by any set-up
    (_gas(SILO, automaton="fill_steps = 100"), "automaton.fill_steps"),
    # the lattice gas has no tracer layers and its wall roughness is b
    (_gas(SILO, silo="rough_wall_width = 0.01\nrough_wall_mobility = 0.3"),
     "silo.rough_wall_width"),
    (_gas(SILO, silo="layers = 4"), "silo.layers"),
    (_gas(SILO, run="measure_at = 0.5"), "run.measure_at"),
    # set-up specific lattice-gas keys
    (_gas(SILO, automaton="feed_rate = 0.5"), "automaton.feed_rate"),
    (_gas(CHANNEL, automaton="settle_steps = 100"), "automaton.settle_steps"),
    (_gas(SANDPILE, automaton="fill_density = 0.5"), "automaton.fill_density"),
    # the sandpile and channel are flat boxes without outlet
    (_gas(SANDPILE, silo="hopper_angle = 30"), "silo.hopper_angle"),
    (_gas(CHANNEL, silo="outlet = 0.01"), "silo.outlet"),
    # nothing leaves a sandpile box: until_empty would run max_steps (2 million steps)
    (_gas(SANDPILE).replace("steps = 20", "until_empty = true"), "run.until_empty"),
    # run length
    (_voids(run="max_steps = 5"), "run.max_steps"),
    (_voids(run="snapshots = [10, 500]"), "run.snapshots"),
    # inserts: keys of another insert type, and 3D-only keys in 2D
    (_voids(silo=WEDGE + "thickness = 0.004"), "silo.inserts.thickness"),
    (_voids(silo=PERFORATED + 'openings = "holes"'), "silo.inserts.openings"),
    (_voids(silo="dimension = 3\n" + PERFORATED + "holes_per_level = 6"),
     "silo.inserts.holes_per_level"),
])
def test_ignored_key_exits_2_naming_it(tmp_path, capsys, scenario, key):
    path = tmp_path / "scenario.toml"
    path.write_text(scenario)
    out = tmp_path / "out"
    assert main(["silo", str(path), "--out", str(out), "--quiet"]) == 2
    error = capsys.readouterr().err.strip()
    assert key in error and "\n" not in error, error
    assert not out.exists()


def test_a_preset_gives_a_box_set_up_its_width_and_height():
    """The preset's outlet and hopper are not read by a flat box, but its size is."""
    scenario = load(tomllib.loads(_gas('preset = "funnel_flow"\nsetup = "sandpile"')))
    assert (scenario.silo.width, scenario.silo.height) == (
        PRESETS["funnel_flow"]["width"], PRESETS["funnel_flow"]["height"])


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_every_example_passes_the_key_checks(path):
    """The shipped examples use only keys their model and set-up read."""
    load(read_toml(path))


def test_short_run_until_empty_measures_its_rate_in_valid_json(tmp_path):
    """A coarse silo that empties in ~600 steps: the rate is measured (not NaN) and
    equals the rate from a per-step record; summary.json is strict JSON."""
    rates = {}
    for every in ("", "record_every = 1"):
        path = tmp_path / "coarse.toml"
        path.write_text(_voids(run=every).replace("steps = 20", "until_empty = true"))
        out = tmp_path / f"out{len(every)}"
        assert main(["silo", str(path), "--out", str(out), "--quiet"]) == 0

        def refuse(constant):
            raise ValueError(f"summary.json holds {constant}, which is not JSON")

        summary = json.loads((out / "summary.json").read_text(), parse_constant=refuse)
        assert summary["in_silo"] == 0 and summary["mass_balance_ok"]
        rates[every] = summary["discharge_rate_per_step"]
    assert rates[""] is not None and rates[""] > 0
    np.testing.assert_allclose(rates[""], rates["record_every = 1"], rtol=0.03)


def test_unmeasurable_rate_is_null(tmp_path):
    """20 steps never reach the middle of the discharge: the rate is null, not NaN."""
    path = tmp_path / "short.toml"
    path.write_text(_voids())
    out = tmp_path / "out"
    assert main(["silo", str(path), "--out", str(out), "--quiet"]) == 0
    text = (out / "summary.json").read_text()
    assert "NaN" not in text
    assert json.loads(text)["discharge_rate_per_step"] is None


@pytest.mark.parametrize("record", ["", "record_every = 1"])
def test_controlled_outflow_until_empty_empties_the_silo(tmp_path, record):
    """Outlet emptied every 5 steps (Fig. A.15), rows every step: a chunk without an
    emptying step is not the end of the discharge. The mass-flow silo empties fully."""
    path = tmp_path / "controlled.toml"
    path.write_text(_voids(automaton="outflow_interval = 5", run=record)
                    .replace("steps = 20", "until_empty = true"))
    out = tmp_path / "out"
    assert main(["silo", str(path), "--out", str(out), "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["in_silo"] == 0 and summary["discharged"] == summary["initial"]
    # a refilled outlet passes one particle per outlet cell every 5 steps
    outlet_cells = build_silo(**PRESETS["mass_flow"], cell=0.005).outlet.size
    assert summary["discharge_rate_per_step"] == pytest.approx(outlet_cells / 5, rel=0.02)


def test_grid_too_large_for_memory_exits_2_naming_the_cell(tmp_path, capsys, monkeypatch):
    """numpy's MemoryError while allocating the automaton (a finer 3D grid on a small
    machine) becomes one line naming silo.cell, with status 2 and nothing written."""
    from mesolab.silo import runner

    def out_of_memory(*args, **kwargs):
        raise MemoryError("Unable to allocate 310. MiB for an array")

    monkeypatch.setattr(runner, "VoidAutomaton", out_of_memory)
    path = tmp_path / "fine.toml"
    path.write_text(_voids())
    out = tmp_path / "out"
    assert main(["silo", str(path), "--out", str(out), "--quiet"]) == 2
    error = capsys.readouterr().err.strip()
    assert "silo.cell 0.005 m" in error and "GB" in error and "\n" not in error, error
    assert not out.exists()
