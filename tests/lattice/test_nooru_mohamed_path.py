"""Nooru-Mohamed load path 4a-4c (Sect. 5.1): "first the shear force F_s is increased
up to a certain value, while tensile force F_T is kept zero. Afterwards, the shear force
is kept constant while tensile force is applied under displacement control", and the
stop rules that let the run go through the softening despite the explicit scheme's
force swings."""

from __future__ import annotations

import numpy as np
import pytest

from mesolab.lattice.runner import LatticeRun, prepare_output
from mesolab.lattice.scenario import parse_scenario
from mesolab.lattice.setup_from_scenario import materials_and_phases
from mesolab.loading.control import ForceControl, fallen_below

SHEAR = 20e3  # N: about 0.4 of this small prism's first-failure shear

ELASTIC = {
    "specimen": {"dimension": 2, "cell": 0.0025, "seed": 1},
    "material": {"eps_min": 0.002, "p": 0.6},
    "loading": {"test": "nooru_mohamed", "depth": 0.05, "notch_depth": 0.00625,
                "thickness": 0.05, "shear_force": SHEAR, "max_strain": 0.0003,
                "fracture": False, "max_steps": 20000},
    "output": {"every": 20, "vtk_every": 0},
}


def _run(tmp_path, normal_gain=None):
    scenario = parse_scenario(ELASTIC)
    prepare_output(tmp_path, resume=False)
    specimen, materials, phase = materials_and_phases(scenario)
    run = LatticeRun(scenario, tmp_path, quiet=True, materials=materials, phase=phase,
                     specimen=specimen)
    if normal_gain is not None:
        run.normal_controller.gain = normal_gain
    summary = run.run()
    return run, summary, np.asarray(run.force_rows, float)


@pytest.fixture(scope="module")
def controlled(tmp_path_factory):
    return _run(tmp_path_factory.mktemp("nm_ft0"))


def test_shear_phase_holds_the_normal_force_at_zero(controlled, tmp_path):
    """While the shear rises, F_T stays near zero; with the top group's normal
    displacement held instead (the former boundary: the feedback's gain set to 0),
    the same prism is confined by a compressive F_T of several per cent of F_s
    (measured: -7.1 % held; -1.0 % mean, -2.1 % at worst controlled, the lag of the
    integral feedback behind the rising shear on this small, fast-ramped prism)."""
    run, summary, rows = controlled
    start = summary["tension_start_step"]
    assert start is not None and summary["control_phase"] == "hold"
    shear = rows[(rows[:, 0] <= start) & (rows[:, 4] > 0.25 * SHEAR)]
    assert len(shear) > 20
    ratio = shear[:, 2] / shear[:, 4]
    assert np.max(np.abs(ratio)) < 0.03
    assert np.mean(np.abs(ratio)) < 0.015
    # the top moved (F_T = 0 is not a held face)
    assert abs(summary["shear_phase_tension_displacement"]) > 0
    held_run, held_summary, held_rows = _run(tmp_path, normal_gain=0.0)
    held = held_rows[(held_rows[:, 0] <= held_summary["tension_start_step"])
                     & (held_rows[:, 4] > 0.25 * SHEAR)]
    assert np.all(held[:, 1] == 0.0)
    confinement = np.mean(held[:, 2] / held[:, 4])
    assert confinement < -0.03
    assert np.max(np.abs(ratio)) < 0.35 * abs(confinement)


def test_tension_phase_is_displacement_controlled_with_the_shear_held(controlled):
    """After the shear target: the top moves by one increment per step (exactly, the
    group is imposed), F_T grows from zero, and the shear stays at its target."""
    run, summary, rows = controlled
    start = summary["tension_start_step"]
    at_start = rows[rows[:, 0] == start][0]
    tension = rows[rows[:, 0] > start]
    assert len(tension) > 20
    expected = at_start[1] + (tension[:, 0] - start) * run.increment
    np.testing.assert_allclose(tension[:, 1], expected, rtol=1e-9, atol=1e-15)
    # elastic prism: the tension force rises with the displacement
    assert tension[-1, 2] > 10 * abs(at_start[2])
    assert np.polyfit(tension[:, 1], tension[:, 2], 1)[0] > 0
    window = np.convolve(tension[:, 4], np.ones(5) / 5, mode="valid")
    assert np.all(np.abs(window - SHEAR) < 0.1 * SHEAR)
    assert summary["stop_reason"] == "max_strain"


def _history(rows_up=60, peak=100.0):
    """A tension force rising linearly to ``peak`` over ``rows_up`` rows."""
    return list(np.linspace(0.0, peak, rows_up))


def test_summary_stress_is_the_nominal_tension_stress(controlled):
    """F_T / (side x thickness) at the tension peak, strain the tension displacement over
    the side: a section stress calibrated on the shear phase (where no tension face
    moves) came out with a negative modulus and lambda, and was reported uncalibrated.
    The elastic prism's apparent modulus is then near E (two 1/8-deep, 5 mm notches
    soften it; measured 0.90 E)."""
    run, summary, rows = controlled
    side, thickness = ELASTIC["loading"]["depth"], ELASTIC["loading"]["thickness"]
    assert summary["peak_stress"] == pytest.approx(summary["peak_force"] / (side * thickness))
    assert summary["strain_at_peak"] == pytest.approx(
        summary["tension_displacement_at_peak"] / side)
    young = run.materials[0].young
    assert 0.7 * young < summary["peak_stress"] / summary["strain_at_peak"] < 1.0 * young
    assert np.isnan(summary["young_modulus"]) and np.isnan(summary["stress_scale_lambda"])


def test_a_swing_after_the_peak_does_not_stop_but_a_true_drop_does():
    window, fraction = 10, 0.1
    rng = np.random.default_rng(1)
    # swing: beams break, the force dives to -40 % for three rows and comes back
    swing = _history() + [60.0, -40.0, -30.0, -20.0, 70.0, 80.0] + [75.0] * 12
    assert not fallen_below(swing, fraction, window)
    # true drop that stays down (with the scheme's +-3 % noise)
    drop = _history() + list(3.0 + 3.0 * rng.standard_normal(2 * window))
    assert fallen_below(drop, fraction, window)
    # the same drop, only window - 1 rows old: not yet
    assert not fallen_below(drop[:len(_history()) + window - 1], fraction, window)
    # a single-row spike does not set the peak: 30 is below 0.1 of the spike, not of 100
    spike = _history() + [1000.0] + [30.0] * (2 * window)
    assert not fallen_below(spike, fraction, window)
    # shear failure while ramping: judged on the recent window too
    control = ForceControl(1e9, ramp_increment=1e-8)
    control.next_increment(100.0, 1e-6, 20)
    assert not control.failed([90.0, 50.0, 95.0])
    assert control.failed([70.0, 50.0, 75.0])


def test_runner_stop_rule_goes_through_the_swings(controlled):
    """The runner's Nooru-Mohamed rule on synthetic rows (step, u_T, F_T, u_s, F_s,
    broken): no stop on a swing after the peak, a stop once F_T stayed below the
    fraction; during the shear phase F_T (held at zero) never stops the run."""
    run, _, _ = controlled
    every = run.scenario.output.every
    window = run.stop_window
    fraction = run.scenario.loading.stop_at_fraction_of_peak
    run.state.step = 0  # leave max_steps out of it

    def rows(force, phase="hold"):
        run.controller.phase = phase
        run.tension_start = 0 if phase == "hold" else None
        n = len(force)
        table = np.zeros((n, 6))
        table[:, 0] = every * np.arange(1, n + 1)
        table[:, 1] = 1e-9 * np.arange(n)
        table[:, 2] = force
        table[:, 4] = SHEAR
        return run._should_stop_nm(table, broken=5)

    peak = 1e4
    rise = list(np.linspace(0.0, peak, 5 * window))
    swing = rise + [-0.5 * peak] * (window // 2) + [0.8 * peak] * window
    assert rows(swing) is None
    drop = rise + [0.5 * fraction * peak] * (2 * window)
    assert rows(drop) == "force_below_fraction_of_peak"
    # shear phase: F_T swings about zero, far below any fraction of its noise "peak"
    noise = list(50.0 * np.sin(np.arange(10 * window)))
    assert rows(noise, phase="ramp") is None


def test_holding_controller_needs_a_positive_stiffness():
    from mesolab.errors import InputError

    with pytest.raises(InputError, match="stiffness must be > 0"):
        ForceControl.holding(0.0, 1e-8, 0.0)


def test_resume_in_the_tension_phase_gives_the_same_curve(controlled, tmp_path,
                                                           monkeypatch):
    """A run interrupted after the shear target (the tension start and both
    controllers in the checkpoint) resumes to the uninterrupted run's curve.csv."""
    from mesolab.lattice.model import Lattice

    run, summary, _ = controlled
    chunk = summary["tension_start_step"] // run.scenario.output.every + 20
    original = Lattice.advance
    calls = {"n": 0}

    def interrupted(self, n_steps):
        calls["n"] += 1
        if calls["n"] == chunk:
            raise KeyboardInterrupt
        return original(self, n_steps)

    scenario = parse_scenario(ELASTIC)
    specimen, materials, phase = materials_and_phases(scenario)
    prepare_output(tmp_path, resume=False)
    monkeypatch.setattr(Lattice, "advance", interrupted)
    first = LatticeRun(scenario, tmp_path, quiet=True, materials=materials, phase=phase,
                       specimen=specimen)
    with pytest.raises(KeyboardInterrupt):
        first.run()
    monkeypatch.setattr(Lattice, "advance", original)
    specimen, materials, phase = materials_and_phases(scenario)
    second = LatticeRun(scenario, tmp_path, quiet=True, materials=materials, phase=phase,
                        specimen=specimen)
    resumed = second.run(resume=True)
    assert resumed["tension_start_step"] == summary["tension_start_step"]
    assert (tmp_path / "curve.csv").read_text() == (run.out / "curve.csv").read_text()
