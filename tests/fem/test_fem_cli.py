"""``mesolab fem``: scenario validation, outputs, exit statuses, ``--resume``."""

from __future__ import annotations

import json
import os
import signal

import numpy as np
import pytest

from mesolab import cli
from mesolab.core import Simulation
from mesolab.errors import InputError
from mesolab.fem.scenario import load

SCENARIO = """
[mesh]
length = 0.2
width = 0.05
height = 0.05
divisions = [6, 2, 2]
{mesh}
[material]
young_modulus = 30e9
poisson_ratio = 0.2
density = 2400.0
{material}
[test]
strain = 1e-3
{test}
[run]
snapshots = 3
record_every = 25
{run}
"""


@pytest.fixture
def main():
    """The top-level ``mesolab`` entry point."""
    return cli.main


def write(tmp_path, name="scenario.toml", **tables):
    path = tmp_path / name
    text = SCENARIO.format(**{key: tables.get(key, "") for key in
                              ("mesh", "material", "test", "run")})
    if "type =" in tables.get("test", ""):
        text = text.replace("strain = 1e-3\n", "")         # a key of uniaxial_extension only
    path.write_text(text)
    return path


WAVE = """
[mesh]
length = 1.0
width = 0.05
height = 0.05
divisions = [50, 1, 1]
[material]
young_modulus = 30e9
poisson_ratio = 0.0
density = 2400.0
[test]
type = "wave"
far_end = "{far_end}"
stations = [0.3, 0.6]
[run]
snapshots = 2
"""

CANTILEVER = """
[mesh]
length = 0.5
width = 0.05
height = 0.05
divisions = [10, 1, 1]
[material]
young_modulus = 30e9
poisson_ratio = 0.2
density = 2400.0
[test]
type = "cantilever"
gravity = [0.0, -9.81, 0.0]
[run]
snapshots = 0
"""


def parse(text):
    from mesolab.config import tomllib

    return tomllib.loads(text)


@pytest.mark.parametrize("old, new, message", [
    ("scheme", "colour = 'red'\nscheme", "mesh.colour is not a known key"),
    ("[6, 2, 2]", "[6, 2]", "mesh.divisions: must be 3 integers"),
    ("[6, 2, 2]", "[2000, 2000, 2000]",            # refused at load, not after allocating
     r"mesh.divisions: would make about 4e\+10 tetrahedra, which need at least"),
    ("length = 0.2", "length = 0.2\nfile = 'beam.msh'", "mesh.length does not apply with mesh.file"),
    ("length = 0.2", "", "mesh.length is required"),
    ("density = 2400.0", "density = -1.0", "material.density"),
    ("poisson_ratio = 0.2", "poisson_ratio = 0.5", "material.poisson_ratio"),
    ("strain = 1e-3", "strain = 0.0", "test.strain: must be nonzero"),
    ("strain = 1e-3", "gravity = [0.0, -9.81]", "test.gravity: must be 3 numbers"),
    ("strain = 1e-3", "type = 'torsion'", "test.type"),
    ("snapshots = 3", "safety = 1.5", "run.safety"),
    ("record_every = 25", "record_every = 0", "run.record_every"),
    ("strain = 1e-3", "type = 'wave'\nstrain = 1e-3", "test.strain is not a known key"),
    ("strain = 1e-3", "type = 'wave'\nfar_end = 'sticky'", "test.far_end"),
    ("strain = 1e-3", "type = 'wave'\nstations = [0.5, 1.5]", "test.stations: must be fractions"),
    ("strain = 1e-3", "type = 'wave'\npulse_stress = 0.0", "test.pulse_stress: must be nonzero"),
    ("strain = 1e-3", "type = 'wave'\npulse_duration = -1e-5", "test.pulse_duration"),
    ("strain = 1e-3", "type = 'cantilever'\nperiods = 0", "test.periods"),
    ("strain = 1e-3", "type = 'cantilever'\ngravity = [0, 1]", "test.gravity: must be 3"),
    ("strain = 1e-3", "type = 'cantilever'\nstrain = 1e-3", "test.strain is not a known key"),
])
def test_scenario_errors_name_the_key(old, new, message):
    text = SCENARIO.format(mesh="scheme = 'six'", material="", test="", run="")
    assert old in text
    with pytest.raises(InputError, match=message) as error:
        load(parse(text.replace(old, new)))
    assert "\n" not in str(error.value)


@pytest.mark.parametrize("key", ["scheme = 'five'", "distortion = 0.1", "seed = 3"])
def test_box_mesher_keys_are_refused_with_a_mesh_file(key):
    # a mesh file is read as it is: these keys were accepted and silently ignored
    text = ("[mesh]\nfile = 'beam.msh'\n" + key + "\n[material]\nyoung_modulus = 30e9\n"
            "poisson_ratio = 0.2\ndensity = 2400.0\n")
    name = key.split(" ")[0]
    with pytest.raises(InputError, match=f"^mesh.{name} does not apply with mesh.file"):
        load(parse(text))


def test_scenario_needs_mesh_and_material_and_known_tables():
    with pytest.raises(InputError, match=r"\[material\] table is required"):
        load({"mesh": {"length": 1, "width": 1, "height": 1, "divisions": [1, 1, 1]}})
    with pytest.raises(InputError, match="solver is not a known table"):
        load({"solver": {}})
    assert load(parse(SCENARIO.format(mesh="", material="", test="", run=""))).mesh.scheme == "six"


def test_run_writes_all_outputs(tmp_path, main):
    out = tmp_path / "out"
    assert main(["fem", str(write(tmp_path)), "--out", str(out), "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["young_modulus"] == pytest.approx(30e9, rel=1e-2)
    assert summary["poisson_ratio"] == pytest.approx(0.2, rel=1e-2)
    assert summary["nodes"] == 7 * 3 * 3 and summary["elements"] == 6 * 6 * 2 * 2
    assert summary["time_step"] <= summary["critical_time_step"]
    assert summary["scenario"]["material"]["young_modulus"] == 30e9
    assert (out / "curve.csv").read_text().startswith("step,strain,stress,lateral_strain\n")
    curve = np.loadtxt(out / "curve.csv", delimiter=",", skiprows=1)
    assert curve[-1, 0] == summary["steps"] and curve[-1, 1] == pytest.approx(1e-3, rel=1e-2)
    assert (curve[1:, 2] > 0).all() and (curve[1:, 3] < 0).all()   # tension, contraction
    assert (out / "curve.png").is_file() and not (out / "checkpoint.npz").exists()
    snapshots = sorted(p.name for p in out.glob("mesh_*.vtu"))
    assert snapshots == summary["snapshots"] and len(snapshots) == 3
    import meshio

    last = meshio.read(out / snapshots[-1])
    assert last.point_data["displacement"].shape == (summary["nodes"], 3)
    stress = last.cell_data["stress"][0]
    assert stress.shape == (summary["elements"], 9)
    assert stress[:, 0].mean() == pytest.approx(summary["final_stress"], rel=1e-2)


@pytest.mark.parametrize("tables, message", [
    ({"material": "colour = 1"}, "material.colour"),
    ({"mesh": "distortion = 0.1\nseed = -1"}, "mesh.seed"),
    ({"run": "time_step = 1.0"}, "run.time_step must be <="),
    ({"test": "type = 'cantilever'\ngravity = [9.81, 0.0, 0.0]"},
     "test.gravity must be nonzero and perpendicular to the beam axis x"),
    ({"test": "type = 'wave'\npulse_duration = 1e-4"}, "test.pulse_duration must be < 2 (L - x_last)"),
])
def test_bad_input_exits_2_without_touching_results(tmp_path, capsys, main, tables, message):
    out = tmp_path / "out"
    out.mkdir()
    (out / "summary.json").write_text("precious")
    assert main(["fem", str(write(tmp_path, **tables)), "--out", str(out), "--quiet"]) == 2
    error = capsys.readouterr().err.strip()
    assert message in error and "\n" not in error
    assert sorted(p.name for p in out.iterdir()) == ["summary.json"]
    assert (out / "summary.json").read_text() == "precious"


@pytest.mark.parametrize("test, message", [
    ("", "past the fit's start"),
    ("type = 'cantilever'\ngravity = [0.0, 0.0, -9.81]", "in the run's last tenth"),
])
def test_records_too_sparse_for_the_measure_exit_2(tmp_path, capsys, main, test, message):
    # one record per run left E and nu NaN (uniaxial) or the cantilever's settling 0, a
    # beam "at rest", from a run that had printed success
    text = SCENARIO.format(mesh="", material="", test="", run="")
    text = text.replace("record_every = 25", "record_every = 100000")
    if test:
        text = text.replace("strain = 1e-3", test)
    path = tmp_path / "sparse.toml"
    path.write_text(text)
    assert main(["fem", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    error = capsys.readouterr().err.strip()
    assert "run.record_every 100000 leaves" in error and message in error
    assert "\n" not in error and not (tmp_path / "out").exists()


@pytest.mark.parametrize("far_end, sign", [("free", -1.0), ("fixed", 1.0)])
def test_wave_run_writes_station_histories_and_the_front_speed(tmp_path, main, far_end, sign):
    path = tmp_path / "wave.toml"
    path.write_text(WAVE.format(far_end=far_end))
    out = tmp_path / "out"
    assert main(["fem", str(path), "--out", str(out), "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert (out / "curve.csv").read_text().startswith("step,time,stress_1,stress_2\n")
    curve = np.loadtxt(out / "curve.csv", delimiter=",", skiprows=1)
    assert curve[-1, 0] == summary["steps"] and len(curve) == summary["steps"] + 1
    assert summary["test"] == "wave" and summary["far_end"] == far_end
    assert summary["stations"] == pytest.approx([0.3, 0.6])
    assert summary["bar_speed"] == pytest.approx(np.sqrt(30e9 / 2400.0))
    assert summary["front_speed_relative_error"] == pytest.approx(0.0, abs=0.02)
    assert summary["arrivals_within_tolerance"]
    assert min(curve[:, 2]) == pytest.approx(-1e6, rel=0.05)        # the compressive pulse
    for ratio in summary["reflection_ratio"]:
        assert np.sign(ratio) == sign
    assert (out / "curve.png").is_file() and len(summary["snapshots"]) == 2


def test_cantilever_run_reports_the_deflection_against_timoshenko(tmp_path, main, capsys):
    path = tmp_path / "cantilever.toml"
    path.write_text(CANTILEVER)
    out = tmp_path / "out"
    assert main(["fem", str(path), "--out", str(out)]) == 0
    assert "against Timoshenko's" in capsys.readouterr().out
    summary = json.loads((out / "summary.json").read_text())
    assert (out / "curve.csv").read_text().startswith("step,time,tip_deflection,kinetic_energy\n")
    # q L^4 / (8 E I) for the load along y
    q, length, inertia = 2400.0 * 9.81 * 0.05**2, 0.5, 0.05**4 / 12
    assert summary["euler_bernoulli_deflection"] == pytest.approx(
        q * length**4 / (8 * 30e9 * inertia), rel=1e-9)
    assert summary["timoshenko_deflection"] > summary["euler_bernoulli_deflection"]
    # one cell through the height: locked, a quarter of the deflection, and at rest
    assert -0.9 < summary["relative_error"] < -0.5
    assert summary["settling"] < 1e-4
    assert summary["mass_damping"] == pytest.approx(
        4 * np.pi * summary["first_bending_frequency"])


def test_missing_file_and_occupied_folder_exit_2(tmp_path, main):
    assert main(["fem", str(tmp_path / "nope.toml"), "--quiet"]) == 2
    out = tmp_path / "out"
    path = write(tmp_path)
    assert main(["fem", str(path), "--out", str(out), "--quiet"]) == 0
    assert main(["fem", str(path), "--out", str(out), "--quiet"]) == 2          # results there
    assert main(["fem", str(path), "--out", str(out), "--quiet", "--resume"]) == 2  # complete
    assert main(["fem", str(path), "--out", str(out), "--quiet", "--overwrite"]) == 0


@pytest.mark.parametrize("kind", ["uniaxial_extension", "wave"])
def test_interrupted_run_resumes_to_the_same_curve(tmp_path, monkeypatch, main, kind):
    if kind == "wave":
        path = tmp_path / "wave.toml"
        path.write_text(WAVE.format(far_end="free"))
    else:
        path = write(tmp_path)
    whole, parts = tmp_path / "whole", tmp_path / "parts"
    assert main(["fem", str(path), "--out", str(whole), "--quiet"]) == 0
    original = Simulation.run
    calls = {"n": 0}

    def run(self, *args, **kwargs):
        taken = original(self, *args, **kwargs)
        calls["n"] += 1
        if calls["n"] == 7:
            os.kill(os.getpid(), signal.SIGINT)     # Ctrl-C in the middle of the run
        return taken

    monkeypatch.setattr(Simulation, "run", run)
    assert main(["fem", str(path), "--out", str(parts), "--quiet"]) == 130
    monkeypatch.setattr(Simulation, "run", original)
    assert (parts / "checkpoint.npz").exists() and not (parts / "summary.json").exists()
    partial = np.loadtxt(parts / "curve.csv", delimiter=",", skiprows=1)
    total = json.loads((whole / "summary.json").read_text())["steps"]
    assert 0 < partial[-1, 0] < total
    assert main(["fem", str(path), "--out", str(parts), "--quiet", "--resume"]) == 0
    assert (parts / "curve.csv").read_text() == (whole / "curve.csv").read_text()
    one, two = (json.loads((folder / "summary.json").read_text()) for folder in (whole, parts))
    for summary in (one, two):
        del summary["wall_time_s"], summary["element_updates_per_s"]
    assert one == two
    assert sorted(p.name for p in parts.glob("*.vtu")) == sorted(p.name for p in whole.glob("*.vtu"))
    assert not (parts / "checkpoint.npz").exists()


def run_example(tmp_path, main, name):
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "examples" / "fem" / name
    out = tmp_path / "out"
    assert main(["fem", str(path), "--out", str(out), "--quiet"]) == 0
    return json.loads((out / "summary.json").read_text())


@pytest.mark.parametrize("name, far_end", [("wave_free_end.toml", "free"),
                                           ("wave_fixed_end.toml", "fixed")])
def test_wave_examples_run_at_the_bar_speed(tmp_path, main, name, far_end):
    summary = run_example(tmp_path, main, name)
    assert summary["far_end"] == far_end and summary["arrivals_within_tolerance"]
    assert abs(summary["front_speed_relative_error"]) < 0.02
    assert np.sign(summary["reflection_ratio"][-1]) == (-1 if far_end == "free" else 1)


@pytest.mark.validation
def test_cantilever_example_is_within_its_locking_error(tmp_path, main):
    """4 cells through the height: 18.5 % too stiff (see test_fem_cantilever)."""
    summary = run_example(tmp_path, main, "cantilever_gravity.toml")
    assert -0.21 < summary["relative_error"] < -0.15
    assert summary["settling"] < 1e-4


@pytest.mark.parametrize("name", ["uniaxial_extension.toml", "uniaxial_distorted.toml"])
def test_example_scenarios_return_the_input_constants(tmp_path, main, name):
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "examples" / "fem" / name
    out = tmp_path / "out"
    assert main(["fem", str(path), "--out", str(out), "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    material = summary["scenario"]["material"]
    assert summary["young_modulus"] == pytest.approx(material["young_modulus"], rel=1e-2)
    assert summary["poisson_ratio"] == pytest.approx(material["poisson_ratio"], rel=1e-2)


def test_mesh_file_scenario_runs(tmp_path, main, monkeypatch):
    import meshio

    from mesolab.fem import box_mesh

    mesh = box_mesh(0.2, 0.05, 0.05, (6, 2, 2), scheme="five")
    meshio.write(tmp_path / "beam.vtu", meshio.Mesh(mesh.nodes, [("tetra", mesh.tetrahedra)]))
    text = SCENARIO.format(mesh="", material="", test="", run="")
    for line in ("length = 0.2\n", "width = 0.05\n", "height = 0.05\n", "divisions = [6, 2, 2]\n"):
        text = text.replace(line, "")
    cases = tmp_path / "cases"
    cases.mkdir()
    (tmp_path / "beam.vtu").rename(cases / "beam.vtu")
    (cases / "file.toml").write_text(text.replace("[mesh]\n", "[mesh]\nfile = 'beam.vtu'\n"))
    monkeypatch.chdir(tmp_path)     # mesh.file is relative to the scenario file, not here
    assert main(["fem", "cases/file.toml", "--out", "out", "--quiet"]) == 0
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["elements"] == len(mesh.tetrahedra)
    assert summary["young_modulus"] == pytest.approx(30e9, rel=1e-2)
