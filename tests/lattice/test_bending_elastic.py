"""Elastic three-point bending (Sect. 5.7) against beam theory and statics: fast checks.

A notch-free one-phase beam must follow Timoshenko's simply supported beam,
delta / F = S^3 / (48 E I) + S / (4 kappa G A), with the lattice's own E and nu (measured
here in uniaxial tension with the same force definition); the load must equal the sum of
the support reactions (statics); and geometrically similar beams must have the same
stiffness F/delta (it scales as E b, not with D).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from lattice_helpers import make_lattice

from mesolab.analysis.forces import GroupForce, force_area
from mesolab.lattice.material import Material
from mesolab.lattice.runner import LatticeRun, prepare_output
from mesolab.lattice.scenario import parse_scenario
from mesolab.lattice.setup_from_scenario import materials_and_phases

CELL = 0.004
THICKNESS = 0.04
ONE_PHASE = {"eps_min": 0.0005, "p": 0.6, "p_compression": 0.6}
UP = np.array([0.0, 1.0])


def elastic_beam(tmp: Path, depth: float, material=None, phases=None, steps=6000):
    """An elastic notch-free beam loaded ``steps`` steps; (runner, F, deflection, R_L, R_R)."""
    data = {"specimen": {"dimension": 2, "cell": CELL, "seed": 2, "notches": []},
            "loading": {"test": "three_point_bending", "depth": depth,
                        "thickness": THICKNESS, "fracture": False},
            "output": {"every": 100, "vtk_every": 0}}
    if phases is None:
        data["material"] = material or ONE_PHASE
    else:
        data.update(phases)
    scenario = parse_scenario(data)
    prepare_output(tmp, resume=False, overwrite=True)
    specimen, materials, phase = materials_and_phases(scenario)
    run = LatticeRun(scenario, tmp, quiet=True, materials=materials, phase=phase,
                     specimen=specimen)
    s, boundary = run.state, run.lattice.boundary
    supports = [GroupForce(s, run.lattice.table, np.flatnonzero(boundary.node_group == k),
                           UP, run.force_factor) for k in (0, 1)]
    run.lattice.advance(steps)
    return (run, run.meters["load"].measure(), run.group_displacement("load"),
            supports[0].measure(), supports[1].measure())


def lattice_modulus(size_cells=10):
    """E (force units of mesolab.analysis.forces) and nu of the one-phase lattice in
    uniaxial tension: a square of the same cell, irregularity and material."""
    material = Material(**ONE_PHASE)
    side = size_cells * CELL
    lattice, setup = make_lattice(size=[side, side], cell=CELL, fracture=False,
                                  material=material, seed=2)
    s = lattice.state
    area = side * THICKNESS
    factor = force_area(s, lattice.table, setup.section_point, setup.face_normal, area)
    meter = GroupForce(s, lattice.table, setup.moving, setup.face_normal, factor)
    from mesolab.analysis.stress import SpecimenGauge

    gauge = SpecimenGauge(lattice, setup)
    lattice.advance(4000)
    row = gauge.measure()
    return meter.measure() / area / row.strain, -row.lateral_strain / row.strain


def timoshenko_stiffness(young, poisson, span, depth, thickness):
    """F / delta of a simply supported rectangular beam under a mid-span load, N/m."""
    inertia = thickness * depth**3 / 12
    shear = young / (2 * (1 + poisson))
    kappa = 10 * (1 + poisson) / (12 + 11 * poisson)  # rectangle (Cowper)
    return 1.0 / (span**3 / (48 * young * inertia)
                  + span / (4 * kappa * shear * thickness * depth))


@pytest.fixture(scope="module")
def beam40(tmp_path_factory):
    return elastic_beam(tmp_path_factory.mktemp("elastic40"), 0.04)


def test_load_equals_the_support_reactions(beam40):
    run, force, deflection, left, right = beam40
    assert force > 0 and deflection > 0
    assert left + right == pytest.approx(force, rel=0.01)
    # lever rule with the actual node positions (the mesh puts the support nodes and the
    # load group's centre up to 2 mm off the nominal lines): no end moment at either
    # support, pin or roller
    x = run.initial_position[:, 0]
    group = run.lattice.boundary.node_group
    x_left, x_right, x_load = (float(np.mean(x[group == k])) for k in (0, 1, 2))
    assert left / right == pytest.approx((x_right - x_load) / (x_load - x_left), rel=0.05)


def test_elastic_slope_follows_timoshenko(beam40):
    """Point supports free to rotate: the slope is that of a simply supported beam."""
    run, force, deflection, *_ = beam40
    young, poisson = lattice_modulus()
    assert 0.8 * ONE_PHASE_E < young < 1.4 * ONE_PHASE_E  # the lattice's, not E itself
    assert -0.1 < poisson < 0.3
    x = run.initial_position[:, 0]
    group = run.lattice.boundary.node_group
    span = float(np.mean(x[group == 1]) - np.mean(x[group == 0]))
    expected = timoshenko_stiffness(young, poisson, span, 0.04, THICKNESS)
    # a clamp (the former 3 g wide supports) was 31 % stiffer than this
    assert force / deflection == pytest.approx(expected, rel=0.1)


ONE_PHASE_E = Material(**ONE_PHASE).young


def test_similar_beams_have_the_same_stiffness(tmp_path, beam40):
    """F/delta of geometrically similar beams scales as E b: equal for D = 40 and 80 mm.
    (The force once weighted each beam by k_l E and gave a 2.4x lower slope at 80 mm.)"""
    concrete = {"phases": {"preset": "three-phase"},
                "aggregates": {"grading": "fig5.17", "fraction": 0.4, "d_min": 0.004,
                               "d_max": 0.008, "seed": 1}}
    slopes = []
    for depth in (0.04, 0.08):
        run, force, deflection, left, right = elastic_beam(tmp_path / f"{depth}", depth,
                                                           phases=concrete, steps=8000)
        assert left + right == pytest.approx(force, rel=0.02)
        slopes.append(force / deflection)
    assert slopes[1] == pytest.approx(slopes[0], rel=0.15)
