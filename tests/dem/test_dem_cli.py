"""Scenario validation, the ``mesolab dem`` command and ``--resume``."""

from __future__ import annotations

import json
import os
import signal

import meshio
import numpy as np
import pytest
from dem_helpers import interrupt_after

from mesolab.cli import main as mesolab_main
from mesolab.dem.engines import NewtonIntegrator
from mesolab.dem.scenario import load
from mesolab.errors import InputError

TINY = """
[packing]
box = [0.008, 0.008, 0.010]
count = 40
radius_min = 0.0008
radius_max = 0.001
seed = 3

[material]
density = 2600.0
normal_stiffness = 1.0e3
friction_angle = 30.0
damping_ratio = 0.1

[test]
type = "oedometric_compression"
settle_steps = 6000
strain_rate = 10.0
final_strain = 0.1

[run]
record_every = 50
snapshots = 2
"""


def main(argv: list[str]) -> int:
    """``mesolab dem ARGV`` through the top-level entry point."""
    return mesolab_main(["dem", *argv])


def write(tmp_path, text=TINY, name="tiny.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def scenario_data(**changes):
    import tomllib

    data = tomllib.loads(TINY)
    for key, value in changes.items():
        table, field = key.split(".")
        if value is None:
            data[table].pop(field, None)
        else:
            data[table][field] = value
    return data


@pytest.mark.parametrize("change, key", [
    ({"packing.box": [0.01, -0.01, 0.01]}, "packing.box"),
    ({"packing.count": 0}, "packing.count"),
    ({"packing.radius": 0.001}, "packing"),
    ({"material.density": -1.0}, "material.density"),
    ({"material.normal_stiffness": 0.0}, "material.normal_stiffness"),
    ({"material.friction_angle": 95.0}, "material.friction_angle"),
    ({"material.damping_ratio": 1.0}, "material.damping_ratio"),
    ({"material.stiffness": 1.0}, "material.stiffness"),
    ({"material.dashpot_pulls": "often"}, "material.dashpot_pulls"),
    ({"test.type": "shear"}, "test.type"),
    ({"test.strain_rate": None}, "test"),
    ({"run.safety": 2.0}, "run.safety"),
    ({"run.time_step": -1.0}, "run.time_step"),
])
def test_bad_values_name_their_key(change, key):
    with pytest.raises(InputError) as error:
        load(scenario_data(**change))
    message = str(error.value)
    assert message.startswith(key) and "\n" not in message


def test_missing_table_and_unknown_table_are_named():
    data = scenario_data()
    del data["material"]
    with pytest.raises(InputError, match=r"\[material\]"):
        load(data)
    with pytest.raises(InputError, match="walls is not a known table"):
        load({**scenario_data(), "walls": {}})


@pytest.mark.parametrize("change, key", [
    ({"test.servo_fraction": 0.5}, "servo_fraction"),
    ({"test.consolidation_tolerance": 0.001}, "consolidation_tolerance"),
    ({"test.consolidation_checks": 10}, "consolidation_checks"),
    ({"test.consolidation_steps": 1000}, "consolidation_steps"),
    ({"material.interaction_range": 1.2}, "material.interaction_range"),
    ({"material.bond_friction_angle": 20.0}, "material.bond_friction_angle"),
])
def test_keys_that_the_test_would_not_read_are_refused(change, key):
    # an oedometric test of a frictional, non-cohesive packing has no servo walls and
    # makes no bonds: these keys were accepted and silently did nothing
    with pytest.raises(InputError, match=key) as error:
        load(scenario_data(**change))
    assert "\n" not in str(error.value)
    # the same keys are read, hence accepted, where the test uses them
    data = scenario_data(**change)
    data["material"].update(tensile_strength=0.1)
    data["test"] = {"type": "tension", "settle_steps": 0, "strain_rate": 1.0,
                    "final_strain": 0.01, "consolidation_pressure": 1e4,
                    "grip_layer": 0.001, **{k.split(".")[1]: v for k, v in change.items()
                                             if k.startswith("test.")}}
    load(data)


def test_cohesion_needs_a_loading_test():
    data = scenario_data(**{"material.tensile_strength": 0.1})
    data["test"] = {"type": "gravity_deposition", "settle_steps": 10}
    with pytest.raises(InputError, match="material.tensile_strength"):
        load(data)


def test_run_writes_all_outputs(tmp_path, capsys):
    out = tmp_path / "out"
    assert main([str(write(tmp_path)), "--out", str(out)]) == 0
    assert "results in" in capsys.readouterr().out
    summary = json.loads((out / "summary.json").read_text())
    for key in ("scenario", "spheres", "contacts", "steps", "time_step", "wall_time_s",
                "peak_stress", "final_stress"):
        assert key in summary
    assert summary["spheres"] == 40 and summary["steps"] > 6000
    assert summary["peak_stress"] > 0
    assert (out / "curve.csv").read_text().splitlines()[0] == \
        "step,strain,stress,kinetic_energy,contacts"
    curve = np.loadtxt(out / "curve.csv", delimiter=",", skiprows=1)
    assert curve[0, 0] == 6000 and curve[0, 1] == 0.0
    assert curve[-1, 1] == pytest.approx(0.1, abs=1e-3)
    assert (out / "curve.png").stat().st_size > 0 and (out / "settling.csv").exists()
    snapshots = sorted(out.glob("spheres_*.vtu"))
    assert len(snapshots) == 4 and snapshots[0].name == "spheres_000000.vtu"
    mesh = meshio.read(snapshots[-1])
    assert mesh.points.shape == (40, 3)
    assert set(mesh.point_data) >= {"radius", "velocity", "force_magnitude"}
    assert not (out / "checkpoint.npz").exists()


def test_deposition_settles(tmp_path):
    text = TINY.replace('type = "oedometric_compression"', 'type = "gravity_deposition"')
    text = text.replace("strain_rate = 10.0\nfinal_strain = 0.1\n", "")
    out = tmp_path / "out"
    assert main([str(write(tmp_path, text)), "--out", str(out), "--quiet"]) == 0
    curve = np.loadtxt(out / "curve.csv", delimiter=",", skiprows=1)
    assert curve[-1, 3] < 0.7 * curve[0, 3]                  # the packing came down
    assert curve[-1, 2] < 0.05 * curve[:, 2].max()          # and came to rest
    summary = json.loads((out / "summary.json").read_text())
    assert summary["test"] == "gravity_deposition" and summary["contacts"] > 40


def test_bad_input_exits_2_without_touching_results(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("x")
    bad = write(tmp_path, TINY.replace("density = 2600.0", "density = -1.0"), "bad.toml")
    assert main([str(bad), "--out", str(out), "--quiet"]) == 2
    assert main([str(tmp_path / "missing.toml"), "--out", str(out), "--quiet"]) == 2
    assert sorted(p.name for p in out.iterdir()) == ["keep.txt"]


def test_existing_results_need_resume_or_overwrite(tmp_path):
    path, out = write(tmp_path), tmp_path / "out"
    assert main([str(path), "--out", str(out), "--quiet"]) == 0
    assert main([str(path), "--out", str(out), "--quiet"]) == 2
    assert main([str(path), "--out", str(out), "--quiet", "--resume"]) == 2
    assert main([str(path), "--out", str(out), "--quiet", "--overwrite"]) == 0


@pytest.mark.parametrize("calls", [700, 6300])        # while settling; while compressing
def test_interrupted_run_resumes_to_the_same_curve(tmp_path, monkeypatch, calls):
    path = write(tmp_path)
    whole, parts = tmp_path / "whole", tmp_path / "parts"
    assert main([str(path), "--out", str(whole), "--quiet"]) == 0
    restore = interrupt_after(monkeypatch, calls)
    assert main([str(path), "--out", str(parts), "--quiet"]) == 130
    restore()
    assert (parts / "checkpoint.npz").exists() and not (parts / "summary.json").exists()
    assert main([str(path), "--out", str(parts), "--quiet", "--resume"]) == 0
    for name in ("curve.csv", "settling.csv"):
        assert (whole / name).read_bytes() == (parts / name).read_bytes(), name
    first = json.loads((whole / "summary.json").read_text())
    second = json.loads((parts / "summary.json").read_text())
    for key in ("steps", "contacts", "peak_stress", "final_stress", "snapshots"):
        assert first[key] == second[key]
    assert not (parts / "checkpoint.npz").exists()


def test_resume_refuses_another_scenario(tmp_path, monkeypatch):
    path, out = write(tmp_path), tmp_path / "out"
    original = NewtonIntegrator.apply

    def apply(self, state, simulation):
        original(self, state, simulation)
        if simulation.step == 300:
            os.kill(os.getpid(), signal.SIGINT)

    monkeypatch.setattr(NewtonIntegrator, "apply", apply)
    assert main([str(path), "--out", str(out), "--quiet"]) == 130
    monkeypatch.setattr(NewtonIntegrator, "apply", original)
    other = write(tmp_path, TINY.replace("seed = 3", "seed = 4"), "other.toml")
    assert main([str(other), "--out", str(out), "--quiet", "--resume"]) == 2


def test_overlaps_beyond_the_time_step_bounds_assumption_are_reported(tmp_path, capsys):
    """The proven time step assumes overlaps of at most 5 % of the smallest radius, hence
    a most number of contacts a sphere and a small geometric stiffness: the summary
    gives what the run saw of these and the bound recomputed with it, and a run whose
    time step that bound does not cover warns (once, in the summary and on stderr)."""
    short = TINY.replace("final_strain = 0.1", "final_strain = 0.02")
    assert main([str(write(tmp_path, short)), "--out", str(tmp_path / "stiff"),
                 "--quiet"]) == 0
    stiff = json.loads((tmp_path / "stiff" / "summary.json").read_text())
    assert 0.0 < stiff["largest_overlap"] < 0.05 and "warnings" not in stiff
    assert 0.0 < stiff["largest_contact_ratio"] <= 1.0
    assert stiff["critical_time_step_observed"] == stiff["critical_time_step"]
    # soft contacts at the full bound: overlaps past 5 %, so the geometric stiffness
    # exceeds the assumed one, and nothing of the 0.9 safety is left to cover it
    soft = short.replace("normal_stiffness = 1.0e3", "normal_stiffness = 2.0") \
                .replace("record_every = 50", "record_every = 50\nsafety = 1.0")
    capsys.readouterr()
    assert main([str(write(tmp_path, soft, "soft.toml")), "--out", str(tmp_path / "soft"),
                 "--quiet"]) == 0
    summary = json.loads((tmp_path / "soft" / "summary.json").read_text())
    assert summary["largest_overlap"] > 0.05
    assert summary["critical_time_step_observed"] < summary["time_step"]
    assert len(summary["warnings"]) == 1
    assert "proven critical time step" in summary["warnings"][0]
    # the warning names the premise that the run went past, judged alone
    assert summary["time_step_premises_exceeded"] == ["geometric"]
    assert summary["largest_contact_ratio"] <= 1.0
    assert "geometric stiffness |F| / d reached" in summary["warnings"][0]
    assert "times the contacts" not in summary["warnings"][0]
    assert capsys.readouterr().err.count("warning: the contacts went past") == 1
