"""Three-point bending under CMOD control (loading.control = "cmod"): the crack-mouth
opening gauge, the controller that makes the opening grow at a constant rate through
and past the peak (the load point may go back up), its checkpoint, and bad input.

The beam is small and one-phase (D = 40 mm, g = 4 mm, elastic-brittle): a run takes
seconds.
"""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from mesolab.errors import InputError
from mesolab.lattice.runner import LatticeRun, prepare_output
from mesolab.lattice.scenario import parse_scenario
from mesolab.lattice.setup_from_scenario import materials_and_phases

BEAM = {
    "specimen": {"dimension": 2, "cell": 0.004, "seed": 2},
    "material": {"eps_min": 0.0005, "p": 0.6, "p_compression": 0.2},
    "loading": {"test": "three_point_bending", "depth": 0.04, "thickness": 0.04,
                "stop_at_fraction_of_peak": 0.3, "control": "cmod", "max_steps": 60000},
    "output": {"every": 100, "vtk_every": 0},
}


def scenario_with(**loading):
    data = json.loads(json.dumps(BEAM))
    data["loading"].update(loading)
    return data


def runner(data, out):
    scenario = parse_scenario(data)
    prepare_output(out, resume=False, overwrite=True)
    specimen, materials, phase = materials_and_phases(scenario)
    return LatticeRun(scenario, out, quiet=True, materials=materials, phase=phase,
                      specimen=specimen)


def curve(out):
    with open(out / "curve.csv") as handle:
        rows = list(csv.reader(handle))
    return rows[0], np.array(rows[1:], float)


@pytest.fixture(scope="module")
def controlled(tmp_path_factory):
    out = tmp_path_factory.mktemp("cmod")
    run = runner(BEAM, out)
    return run, run.run(), out


def test_gauge_spans_the_notch_mouth():
    scenario = parse_scenario(BEAM)
    specimen, materials, phase = materials_and_phases(scenario)
    from mesolab.loading.setups import build_setup

    setup = build_setup("three_point_bending", specimen.position, specimen.size, "y",
                        "smooth", 4e-9, 0.004, loading=scenario.loading)
    left, right, direction = setup.gauges["cmod"]
    mouth = (specimen.size[0] - 0.003) / 2, (specimen.size[0] + 0.003) / 2
    assert len(left) and len(right)
    assert np.all(specimen.position[left, 1] == 0) and np.all(specimen.position[right, 1] == 0)
    assert np.all((specimen.position[left, 0] <= mouth[0])
                  & (specimen.position[left, 0] >= mouth[0] - 1.5 * 0.004))
    assert np.all((specimen.position[right, 0] >= mouth[1])
                  & (specimen.position[right, 0] <= mouth[1] + 1.5 * 0.004))
    assert direction == pytest.approx([1.0, 0.0])


def test_gauge_reads_zero_under_rigid_motion(tmp_path):
    """A translation and a small rotation of the whole beam do not open the mouth
    (to first order in the angle: the gauge nodes lie on one horizontal line)."""
    run = runner(scenario_with(control="deflection", fracture=False), tmp_path)
    x0 = run.initial_position
    angle = 1e-5
    rotation = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    centre = x0.mean(axis=0)
    run.state.position[...] = (x0 - centre) @ rotation.T + centre + [3e-6, -2e-6]
    # second order: (1 - cos a) times the gauge span, about 1e-10 * 1e-2 m
    assert abs(run.cmod()) < 1e-12
    run.state.position[...] = x0 + [5e-5, 1e-5]
    assert abs(run.cmod()) < 1e-15


def test_gauge_grows_linearly_with_deflection_when_elastic(tmp_path):
    run = runner(scenario_with(control="deflection", fracture=False), tmp_path)
    ratios = []
    for _ in range(4):
        run.lattice.advance(2000)
        ratios.append(run.cmod() / run.group_displacement("load"))
    ratios = np.array(ratios)
    assert np.all(ratios > 0)
    assert np.ptp(ratios) < 0.05 * ratios.mean()


def test_deflection_control_records_cmod_and_keeps_its_curve(tmp_path):
    """The cmod column is appended; the deflection column is still one increment a
    step (control absent = the former displacement control)."""
    run = runner(scenario_with(control="deflection", max_steps=3000), tmp_path)
    summary = run.run()
    header, data = curve(tmp_path)
    assert header == ["step", "deflection", "force", "cmod"]
    assert data[:, 1] == pytest.approx(data[:, 0] * run.increment, rel=1e-9, abs=1e-15)
    assert np.all(data[1:, 3] > 0)
    assert summary["control"] == "deflection" and summary["snap_back"] is False
    assert summary["cmod_at_peak"] == pytest.approx(data[np.argmax(data[:, 2]), 3])


def test_cmod_grows_through_and_past_the_peak(controlled):
    run, summary, out = controlled
    header, data = curve(out)
    step, deflection, force, cmod = data.T
    peak = int(np.argmax(force))
    assert summary["control"] == "cmod"
    assert summary["stop_reason"] == "force_below_fraction_of_peak"
    assert 0 < peak < len(data) - 1
    # the force falls below 70 % of its peak after it
    assert force[peak:].min() < 0.7 * force[peak]
    # elastic rate: the calibration's ratio times the ordinary increment
    assert summary["cmod_rate_per_step"] == pytest.approx(
        summary["cmod_elastic_ratio"] * run.increment)
    # while the beam is intact the opening follows its target closely; a burst of
    # breaking beams before the peak puts it ahead (here 18 -> 27 um in 400 steps, the
    # load point then waits), and by the peak the controller has caught up again
    target = summary["cmod_rate_per_step"] * step
    first_break = np.loadtxt(out / "broken.csv", delimiter=",", skiprows=1, ndmin=2)[0, 0]
    intact = (step >= summary["cmod_calibration_steps"]) & (step < first_break)
    assert intact.sum() >= 5
    assert np.all(np.abs(cmod[intact] - target[intact]) < 0.05 * target[intact])
    assert abs(cmod[peak] - target[peak]) < 0.2 * target[peak]
    # after the peak the mouth never closes below its opening at the peak, and never
    # by more than a quarter of its running maximum (near-monotonic)
    assert np.all(cmod[peak:] >= cmod[peak])
    running = np.maximum.accumulate(cmod)
    assert np.all(running - cmod <= 0.25 * running)
    # the load point goes back up after the peak, which displacement control cannot
    assert summary["min_post_peak_deflection"] < deflection[peak]
    assert summary["cmod_at_peak"] == pytest.approx(cmod[peak])


def test_max_cmod_stops_the_run(tmp_path):
    run = runner(scenario_with(max_cmod=1e-5), tmp_path)
    summary = run.run()
    _, data = curve(tmp_path)
    assert summary["stop_reason"] == "max_cmod"
    assert data[-1, 3] >= 1e-5 > data[-2, 3]


def test_resume_gives_the_same_curve(controlled, tmp_path, monkeypatch):
    """Interrupted after the controller's calibration, near the peak; the resumed run
    (controller state in the checkpoint) writes the uninterrupted run's curve.csv."""
    run, summary, out = controlled
    chunk = 180
    original = LatticeRun._advance
    calls = {"n": 0}

    def interrupted(self, steps):
        calls["n"] += 1
        if calls["n"] == chunk:
            raise KeyboardInterrupt
        return original(self, steps)

    monkeypatch.setattr(LatticeRun, "_advance", interrupted)
    first = runner(BEAM, tmp_path)
    assert first.opening.calibration_steps < chunk * BEAM["output"]["every"]
    with pytest.raises(KeyboardInterrupt):
        first.run()
    monkeypatch.setattr(LatticeRun, "_advance", original)
    scenario = parse_scenario(BEAM)
    specimen, materials, phase = materials_and_phases(scenario)
    second = LatticeRun(scenario, tmp_path, quiet=True, materials=materials, phase=phase,
                        specimen=specimen)
    resumed = second.run(resume=True)
    assert resumed["steps"] == summary["steps"]
    assert (tmp_path / "curve.csv").read_text() == (out / "curve.csv").read_text()
    assert (tmp_path / "broken.csv").read_text() == (out / "broken.csv").read_text()


@pytest.mark.parametrize("loading, message", [
    ({"test": "tension", "control": "cmod"}, "loading.control = 'cmod' needs test"),
    ({"test": "tension", "max_cmod": 1e-4}, "loading.max_cmod applies only"),
    ({"test": "three_point_bending", "depth": 0.04, "control": "force"},
     "loading.control"),
    ({"test": "three_point_bending", "depth": 0.04, "max_cmod": -1.0},
     "loading.max_cmod"),
])
def test_bad_control_keys_are_refused(loading, message):
    with pytest.raises(InputError, match=message):
        parse_scenario({"loading": loading})
