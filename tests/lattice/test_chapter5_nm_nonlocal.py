"""Force control, the Nooru-Mohamed setup and the non-local fracture criterion (fast)."""

from __future__ import annotations

import csv

import numpy as np
import pytest
from lattice_helpers import make_lattice

from mesolab.lattice.material import Material
from mesolab.lattice.model import Lattice
from mesolab.lattice.nonlocal_ import build_neighbours, nonlocal_strain
from mesolab.lattice.runner import LatticeRun, prepare_output
from mesolab.lattice.scenario import NonlocalConfig, parse_scenario
from mesolab.lattice.setup_from_scenario import materials_and_phases
from mesolab.loading.control import ForceControl


def test_force_control_reaches_and_holds_the_target_on_a_linear_spring():
    stiffness, target = 2.0e6, 500.0
    control = ForceControl(target, ramp_increment=1e-6)
    u = 0.0
    history = []
    for _ in range(400):
        force = stiffness * u
        history.append(force)
        u += control.next_increment(force, u, steps=10) * 10
    assert control.phase == "hold"
    assert history[-1] == pytest.approx(target, rel=0.01)
    # the softening plant (stiffness halves): the loop keeps the force
    for _ in range(400):
        force = 0.5 * stiffness * u
        u += control.next_increment(force, u, steps=10) * 10
    assert 0.5 * stiffness * u == pytest.approx(target, rel=0.01)


NM = {
    "specimen": {"dimension": 2, "cell": 0.0025, "seed": 1},
    "material": {"eps_min": 0.002, "p": 0.6},
    "loading": {"test": "nooru_mohamed", "depth": 0.05, "notch_depth": 0.00625,
                "thickness": 0.05, "shear_force": 2000.0, "max_strain": 0.0005,
                "max_steps": 6000},
    "output": {"every": 20, "vtk_every": 0},
}


def test_nooru_mohamed_holds_the_shear_force_while_pulling(tmp_path):
    scenario = parse_scenario(NM)
    assert scenario.specimen.size == [0.05, 0.05]
    assert len(scenario.specimen.notches) == 2
    prepare_output(tmp_path, resume=False)
    specimen, materials, phase = materials_and_phases(scenario)
    run = LatticeRun(scenario, tmp_path, quiet=True, materials=materials, phase=phase,
                     specimen=specimen)
    summary = run.run()
    with open(tmp_path / "curve.csv") as handle:
        rows = list(csv.reader(handle))
    assert rows[0] == ["step", "tension_displacement", "tension_force",
                       "shear_displacement", "shear_force", "broken_beams"]
    data = np.array(rows[1:], float)
    assert summary["control_phase"] == "hold"
    held = data[data[:, 0] > summary["tension_start_step"]]  # tension started
    assert len(held) > 10
    # the lattice oscillates step to step (Sect. 4.9.1); the mean over 5 rows is held
    window = np.convolve(held[:, 4], np.ones(5) / 5, mode="valid")
    assert np.all(np.abs(window - 2000.0) < 0.1 * 2000.0)
    assert held[-1, 2] > 0  # pulling the top face needs a positive force
    assert summary["shear_force_held_mean"] == pytest.approx(2000.0, rel=0.05)


def test_nooru_mohamed_needs_a_path():
    data = {"loading": {"test": "nooru_mohamed"}}
    with pytest.raises(Exception, match="loading.path"):
        parse_scenario(data)


def test_nonlocal_with_only_itself_in_range_is_the_local_model():
    local, _ = make_lattice(size=[6.0, 6.0], increment=2e-3)
    other, _ = make_lattice(size=[6.0, 6.0], increment=2e-3)
    nl = Lattice(other.state, other.materials, other.boundary,
                 nonlocal_=NonlocalConfig(length=1e-3, radius_factor=1.0))
    local.advance(600)
    nl.advance(600)
    assert np.count_nonzero(~local.state.alive) > 0
    np.testing.assert_array_equal(local.state.alive, nl.state.alive)
    np.testing.assert_array_equal(local.state.position, nl.state.position)


def test_nonlocal_step_removes_exactly_the_beams_over_the_threshold():
    """Reference: the non-local strains from the Python API before a step decide which
    beams the compiled step removes."""
    material = Material(eps_min=2e-3, p=0.6)
    lattice, _ = make_lattice(size=[6.0, 6.0], increment=2e-3, material=material)
    config = NonlocalConfig(length=0.8)
    nl = Lattice(lattice.state, lattice.materials, lattice.boundary, nonlocal_=config)
    s = nl.state
    centres = 0.5 * (s.position[s.node_a] + s.position[s.node_b])
    neighbours = build_neighbours(centres, s.initial_length, 0.8)
    checked = 0
    for _ in range(800):
        strain = (s.length - s.initial_length) / s.initial_length
        expected = nonlocal_strain(strain, s.direction, s.alive, neighbours)
        should_break = s.alive & (expected > material.eps_min)
        alive_before = s.alive.copy()
        nl.advance(1)
        np.testing.assert_array_equal(alive_before & ~s.alive, should_break)
        checked += int(should_break.sum())
    assert checked > 0


def test_nonlocal_scenario_key_and_validation():
    scenario = parse_scenario({"nonlocal": {"length": 0.002}})
    assert scenario.nonlocal_.length == 0.002
    with pytest.raises(Exception, match="nonlocal.length"):
        parse_scenario({"nonlocal": {"length": -1.0}})


def _crack_snapshot(folder, points, cell):
    """A last snapshot whose broken beams are short segments centred at ``points``,
    plus one live beam (crack_spread reads only the snapshot)."""
    from mesolab.record.vtk import write_snapshot

    points = np.asarray(points, float)
    half = np.array([0.25 * cell, 0.0])
    position = np.vstack((points - half, points + half, [[0.0, 0.0], [cell, 0.0]]))
    k = len(points)
    node_a = np.concatenate((np.arange(k), [2 * k]))
    node_b = np.concatenate((np.arange(k, 2 * k), [2 * k + 1]))
    alive = np.zeros(k + 1, bool)
    alive[-1] = True
    write_snapshot(folder / "lattice_000100.vtu", position, position, node_a, node_b,
                   np.zeros(k + 1), np.zeros(k + 1, int), alive)


def _tip_crack(side, notch, cell, slope):
    """Two cracks from the notch tips, offset slope x distance in the shear sense (the
    left one down, the right one up), centres half a cell apart, with a zigzag."""
    s = np.arange(0.5 * cell, 0.4 * side, 0.5 * cell)
    zig = 0.2 * cell * (-1.0) ** np.arange(len(s))
    left = np.column_stack((notch + s, side / 2 - slope * s + zig))
    right = np.column_stack((side - notch - s, side / 2 + slope * s + zig))
    return np.vstack((left, right))


def test_crack_spread_measures_the_inclination_of_the_cracks_from_the_notch_tips(tmp_path):
    """cracks.crack_spread: 0 deg for cracks along the notch line, atan(slope) for
    cracks inclined in the shear sense; scattered damage away from the tips is left
    out of the macro-cracks (it only moves the former all-beams RMS)."""
    from mesolab.analysis.cracks import crack_spread

    side, notch, cell = 0.1, 0.0125, 0.0025
    for slope in (0.0, 0.5):
        folder = tmp_path / f"slope{slope}"
        folder.mkdir()
        cracks = _tip_crack(side, notch, cell, slope)
        debris = np.array([[0.004, 0.001], [0.02, 0.002], [0.09, 0.095]])
        _crack_snapshot(folder, np.vstack((cracks, debris)), cell)
        m = crack_spread(folder, side, notch, cell)
        expected = np.degrees(np.arctan(slope))
        assert m["angle_left"] == pytest.approx(expected, abs=1.0)
        assert m["angle_right"] == pytest.approx(expected, abs=1.0)
        assert m["macro"] == len(cracks)
        assert m["broken"] == len(cracks) + len(debris)
    # the same cracks mirrored (inclined against the shear sense): negative angles
    folder = tmp_path / "mirrored"
    folder.mkdir()
    _crack_snapshot(folder, _tip_crack(side, notch, cell, -0.5), cell)
    assert crack_spread(folder, side, notch, cell)["angle"] == pytest.approx(
        -np.degrees(np.arctan(0.5)), abs=1.0)


def test_crack_spread_tells_a_curved_crack_from_a_straight_inclined_one(tmp_path):
    """cracks.crack_spread's curvature (Fig. 5.11 c "curvilinear" vs b "not
    curvilinear"): a straight crack at 27 deg turns by 0 deg; a parabola
    o = c s^2 over reach L turns from atan(cL/2) (near half) to atan(3cL/2) (far half),
    by both the two-halves fit (``turn``) and the quadratic (``bend``)."""
    from mesolab.analysis.cracks import crack_spread

    side, notch, cell = 0.1, 0.0125, 0.0025
    folder = tmp_path / "straight"
    folder.mkdir()
    _crack_snapshot(folder, _tip_crack(side, notch, cell, 0.5), cell)
    m = crack_spread(folder, side, notch, cell)
    for name in ("left", "right"):
        assert m[f"near_{name}"] == pytest.approx(np.degrees(np.arctan(0.5)), abs=1.0)
        assert abs(m[f"turn_{name}"]) < 1.0
        assert abs(m[f"bend_{name}"]) < 1.0
    # curved: each crack steepens away from its tip, in the shear sense
    s = np.arange(0.5 * cell, 0.4 * side, 0.5 * cell)
    reach = s.max()
    c = 0.5 / reach  # slopes 0.25 near, 0.75 far (steeper ends would leave the link)
    zig = 0.2 * cell * (-1.0) ** np.arange(len(s))
    left = np.column_stack((notch + s, side / 2 - c * s**2 + zig))
    right = np.column_stack((side - notch - s, side / 2 + c * s**2 + zig))
    folder = tmp_path / "curved"
    folder.mkdir()
    _crack_snapshot(folder, np.vstack((left, right)), cell)
    m = crack_spread(folder, side, notch, cell)
    expected = np.degrees(np.arctan(1.5 * c * reach) - np.arctan(0.5 * c * reach))
    for name in ("left", "right"):
        assert m[f"turn_{name}"] == pytest.approx(expected, abs=1.0)
        assert m[f"bend_{name}"] == pytest.approx(expected, abs=1.0)
    assert m["turn"] > 10.0 and m["bend"] > 10.0
    # a few beams at a tip are too short to have a curvature
    folder = tmp_path / "short"
    folder.mkdir()
    _crack_snapshot(folder, np.column_stack((notch + s[:6], side / 2 - 0.5 * s[:6])), cell)
    assert np.isnan(crack_spread(folder, side, notch, cell)["turn_left"])
