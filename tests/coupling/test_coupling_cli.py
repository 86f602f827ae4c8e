"""Scenario validation, the ``mesolab couple`` command and ``--resume``."""

from __future__ import annotations

import copy
import json
import os
import signal
from pathlib import Path

import meshio
import pytest
from coupling_reference import cli_main

from mesolab.coupling.scenario import load
from mesolab.dem.engines import NewtonIntegrator
from mesolab.errors import InputError

TINY = """
[solid]
length = 0.02
width = 0.02
height = 0.01
divisions = [3, 3, 2]
young_modulus = 1.0e7
poisson_ratio = 0.25
density = 1000.0

[spheres]
positions = [[0.0105, 0.0095, 0.0125], [0.005, 0.005, 0.0135]]
radius = 0.002
density = 7800.0
velocity = [0.0, 0.0, -1.0]

[contact]
normal_stiffness = 1.0e3
damping_ratio = 0.1

[test]
type = "impact"

[run]
record_every = 20
snapshots = 2
"""


def write(tmp_path, text=TINY, name="tiny.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def data(**changes):
    import tomllib

    table = tomllib.loads(TINY)
    for key, value in changes.items():
        name, field = key.split(".")
        if value is None:
            table[name].pop(field, None)
        else:
            table[name][field] = value
    return table


@pytest.mark.parametrize("change, key", [
    ({"solid.young_modulus": -1.0}, "solid.young_modulus"),
    ({"solid.divisions": [2, 2]}, "solid.divisions"),
    ({"solid.support": "clamped"}, "solid.support"),
    ({"solid.stiffness": 1.0}, "solid.stiffness"),
    ({"spheres.radius": 0.0}, "spheres.radius"),
    ({"spheres.positions": [[0.01, 0.01, 0.005]]}, "spheres.positions"),
    ({"spheres.velocity": [1.0, 0.0]}, "spheres.velocity"),
    ({"contact.normal_stiffness": 0.0}, "contact.normal_stiffness"),
    ({"contact.damping_ratio": 1.0}, "contact.damping_ratio"),
    ({"contact.friction_angle": 90.0}, "contact.friction_angle"),
    ({"test.type": "shear"}, "test.type"),
    ({"test.settle_time": 1.0}, "test.settle_time"),
    ({"run.safety": 1.2}, "run.safety"),
    ({"contact.dashpot_pulls": "often"}, "contact.dashpot_pulls"),
    ({"run.time_step": 1.0}, "run.time_step"),
])
def test_bad_values_name_their_key(change, key):
    from mesolab.coupling.runner import prepare

    with pytest.raises(InputError) as error:
        prepare(load(data(**change)))
    message = str(error.value)
    assert message.startswith(key) and "\n" not in message


def test_tables_are_checked_per_test_type():
    table = data()
    with pytest.raises(InputError, match=r"walls is not a known table"):
        load({**table, "walls": {}})
    with pytest.raises(InputError, match=r"\[packing\] does not apply"):
        load({**table, "packing": {}})
    granular = copy.deepcopy(table)
    granular["test"] = {"type": "granular_load"}
    with pytest.raises(InputError, match=r"\[packing\] table is required"):
        load(granular)
    del table["contact"]
    with pytest.raises(InputError, match=r"\[contact\]"):
        load(table)


def test_run_writes_all_outputs(tmp_path):
    out = tmp_path / "out"
    assert cli_main([str(write(tmp_path)), "--out", str(out), "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    for key in ("restitution", "contact_duration", "momentum_error", "energy_error",
                "rebound_kinetic_fraction", "time_step", "wall_time_s"):
        assert key in summary
    assert summary["spheres"] == 2 and 0 < summary["restitution"] < 1
    header = (out / "curve.csv").read_text().splitlines()[0]
    assert header.startswith("step,time,velocity_x") and header.endswith("total_energy")
    assert (out / "curve.png").stat().st_size > 0
    spheres = meshio.read(out / "spheres_000000.vtu")
    assert spheres.points.shape == (2, 3) and "radius" in spheres.point_data
    solid = meshio.read(sorted(out.glob("solid_*.vtu"))[-1])
    assert "displacement" in solid.point_data and solid.cells[0].type == "tetra"
    assert not (out / "checkpoint.npz").exists()


def test_bad_input_exits_2_without_touching_results(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("x")
    bad = write(tmp_path, TINY.replace("radius = 0.002", "radius = -1.0"), "bad.toml")
    assert cli_main([str(bad), "--out", str(out), "--quiet"]) == 2
    assert cli_main([str(tmp_path / "missing.toml"), "--out", str(out), "--quiet"]) == 2
    path = write(tmp_path)
    assert cli_main([str(path), "--out", str(out), "--quiet", "--resume"]) == 2
    assert sorted(p.name for p in out.iterdir()) == ["keep.txt"]


def test_interrupted_run_resumes_to_the_same_files(tmp_path, monkeypatch):
    path = write(tmp_path)
    whole, parts = tmp_path / "whole", tmp_path / "parts"
    assert cli_main([str(path), "--out", str(whole), "--quiet"]) == 0
    middle = json.loads((whole / "summary.json").read_text())["steps"] // 2   # mid-impact
    original = NewtonIntegrator.apply
    seen = {"n": 0}

    def apply(self, state, simulation):
        original(self, state, simulation)
        seen["n"] += 1
        if seen["n"] == middle:
            os.kill(os.getpid(), signal.SIGINT)

    monkeypatch.setattr(NewtonIntegrator, "apply", apply)
    assert cli_main([str(path), "--out", str(parts), "--quiet"]) == 130
    monkeypatch.setattr(NewtonIntegrator, "apply", original)
    assert (parts / "checkpoint.npz").exists() and not (parts / "summary.json").exists()
    assert cli_main([str(path), "--out", str(parts), "--quiet", "--resume"]) == 0
    assert (whole / "curve.csv").read_bytes() == (parts / "curve.csv").read_bytes()
    for name in sorted(p.name for p in whole.glob("*.vtu")):
        assert (whole / name).read_bytes() == (parts / name).read_bytes(), name
    first = json.loads((whole / "summary.json").read_text())
    second = json.loads((parts / "summary.json").read_text())
    for key in ("steps", "restitution", "contact_steps", "energy_error", "snapshots",
                "surface_rebuilds"):
        assert first[key] == second[key], key
    other = write(tmp_path, TINY.replace("damping_ratio = 0.1", "damping_ratio = 0.2"), "o.toml")
    assert cli_main([str(path), "--out", str(parts), "--quiet"]) == 2      # has results
    assert cli_main([str(other), "--out", str(parts), "--quiet", "--overwrite"]) == 0


def test_a_mesh_file_beside_the_scenario_gives_the_box_run(tmp_path, monkeypatch):
    # the box mesh written to a .vtu file and named relative to the scenario: the same
    # solid, so the same curve as the box keys, wherever the run starts
    from mesolab.fem import box_mesh

    mesh = box_mesh(0.02, 0.02, 0.01, (3, 3, 2))
    folder = tmp_path / "case"
    folder.mkdir()
    meshio.write(folder / "block.vtu", meshio.Mesh(mesh.nodes, [("tetra", mesh.tetrahedra)]))
    box_keys = "length = 0.02\nwidth = 0.02\nheight = 0.01\ndivisions = [3, 3, 2]\n"
    assert box_keys in TINY
    write(folder, TINY.replace(box_keys, 'mesh = "block.vtu"\n'), "file.toml")
    monkeypatch.chdir(tmp_path)
    assert cli_main([str(write(tmp_path)), "--out", "box", "--quiet"]) == 0
    assert cli_main(["case/file.toml", "--out", "file", "--quiet"]) == 0
    assert (tmp_path / "box" / "curve.csv").read_bytes() == \
        (tmp_path / "file" / "curve.csv").read_bytes()


@pytest.mark.parametrize("change, message", [
    ({"solid.mesh": "block.vtu"}, r"^solid.length does not apply with solid.mesh"),
    ({"solid.mesh": "block.vtu", "solid.length": None, "solid.width": None,
      "solid.height": None, "solid.divisions": None, "solid.scheme": "five"},
     r"^solid.scheme does not apply with solid.mesh"),
    ({"solid.length": None}, r"^solid.length is required \(or give solid.mesh\)"),
    ({"solid.mesh": "missing.msh", "solid.length": None, "solid.width": None,
      "solid.height": None, "solid.divisions": None}, r"^solid.mesh 'missing.msh' does not"),
])
def test_the_solid_is_a_box_or_a_mesh_file(change, message):
    from mesolab.coupling.runner import prepare

    with pytest.raises(InputError, match=message):
        prepare(load(data(**change)))


def test_granular_load_refuses_a_mesh_file():
    table = data(**{"solid.length": None, "solid.width": None, "solid.height": None,
                    "solid.divisions": None, "solid.mesh": "column.msh"})
    del table["spheres"]
    table["packing"] = {"count": 3, "radius_min": 1e-3, "radius_max": 1e-3,
                        "density": 2600.0, "fill_height": 0.01}
    table["test"] = {"type": "granular_load"}
    with pytest.raises(InputError, match=r"^solid.mesh does not apply to test.type = "
                                         r"'granular_load' \(its column's top face"):
        load(table)


def test_a_single_balls_large_overlap_is_reported_without_a_warning(tmp_path):
    """The impact example's ball overlaps the block by a quarter of its radius (v
    sqrt(m / K_n) = 0.25 r): reported, but no warning, since one sphere's contacts are
    counted without the bounds' 5 % assumption (the granular example's packing is
    checked in the validation tests: 2.7 %)."""
    out = tmp_path / "impact"
    path = Path(__file__).parents[2] / "examples" / "coupling" / "impact.toml"
    assert cli_main([str(path), "--out", str(out), "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert 0.2 < summary["largest_overlap"] < 0.3 and "warnings" not in summary


def impact_summary(tmp_path, capsys, name, **changes):
    """Run one ball onto the stiff, heavy block of the rigid limit (E and rho 1e3 times
    the soft block's), held at its base; return the summary and the printed line."""
    table = data(**{"solid.young_modulus": 1e10, "solid.density": 1e6,
                    "solid.support": "base", "spheres.positions": [[0.0105, 0.0095, 0.0125]],
                    "run.record_every": 1, "run.snapshots": 0, **changes})
    path = tmp_path / f"{name}.toml"
    # JSON spells these tables' numbers, lists, strings and booleans as TOML does
    path.write_text("".join(f"[{title}]\n" + "".join(f"{key} = {json.dumps(value)}\n"
                                                     for key, value in rows.items())
                            for title, rows in table.items()))
    capsys.readouterr()
    assert cli_main([str(path), "--out", str(tmp_path / name)]) == 0
    summary = json.loads((tmp_path / name / "summary.json").read_text())
    return summary, capsys.readouterr().out


def test_impact_under_gravity_measures_the_rebound_not_the_flight(tmp_path, capsys):
    # undamped on a held, near-rigid block the ball leaves as fast as it came: gravity
    # slowing its flights before and after the contact is no loss, and its work no
    # energy error (before: restitution 0.968 and energy error 0.062 on the soft block;
    # here the rigid block gave 0.97 and 0.07), and a held base takes momentum through
    # its reaction (before: a momentum error of 2)
    summary, _ = impact_summary(tmp_path, capsys, "gravity",
                                **{"contact.damping_ratio": 0.0, "test.gravity": 9.81})
    assert summary["restitution"] == pytest.approx(1.0, abs=1e-3)
    assert summary["energy_error"] < 1e-3
    assert summary["momentum_error"] is None


def test_impact_rigid_references_follow_the_damping_and_the_dashpot(tmp_path, capsys):
    # the rigid-limit values must be what the near-rigid block gives: the damped half
    # period, and the pushing-only restitution of a dashpot that cannot pull (before:
    # pi sqrt(m / K_n) and exp(-zeta pi / sqrt(1 - zeta^2)) whatever the law)
    from dem_reference import pushing_only_restitution

    from mesolab.coupling.runner import rigid_rebound

    assert rigid_rebound(0.2, False)[1] == pytest.approx(pushing_only_restitution(0.2),
                                                         rel=1e-9)
    for pulls in (True, False):
        summary, _ = impact_summary(tmp_path, capsys, f"pulls{pulls}",
                                    **{"contact.damping_ratio": 0.2,
                                       "contact.dashpot_pulls": pulls})
        assert summary["restitution"] == pytest.approx(summary["rigid_restitution"],
                                                       rel=0.01)
        assert summary["contact_duration"] == pytest.approx(
            summary["rigid_contact_duration"], rel=0.01)
    assert summary["rigid_restitution"] == pytest.approx(pushing_only_restitution(0.2),
                                                         rel=1e-9)


def test_impact_without_initial_speed_reports_what_it_can(tmp_path, capsys):
    # a ball dropped from rest, undamped: no initial speed, which printed a traceback
    # (TypeError formatting None) after the run had written its results; its energy is
    # measured against the kinetic energy it gains, and it rebounds as fast as it fell
    summary, line = impact_summary(tmp_path, capsys, "dropped",
                                   **{"spheres.velocity": [0.0, 0.0, 0.0],
                                      "contact.damping_ratio": 0.0,
                                      "test.gravity": 9.81, "test.duration": 0.02})
    assert summary["energy_error"] < 1e-3 and "energy error 0.000" in line
    assert summary["contact_steps"] > 0
    assert summary["restitution"] == pytest.approx(1.0, abs=0.01)
