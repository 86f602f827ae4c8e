"""The cantilever under gravity: static equilibrium at rest, and the locking of linear
tetrahedra in bending, which vanishes as h^2 towards Timoshenko's deflection."""

from __future__ import annotations

import numpy as np
import pytest

from mesolab.core import Simulation
from mesolab.errors import InputError
from mesolab.fem import box_mesh, cantilever, internal_force
from mesolab.fem.cantilever import shear_coefficient, tip_deflection

E, RHO, G = 30e9, 2400.0, 9.81


def sag(divisions, poisson_ratio=0.0, length=1.0, height=0.1, gravity=(0.0, 0.0, -G)):
    """Run the cantilever setup to rest; returns the setup and its results."""
    mesh = box_mesh(length, height, height, divisions)
    setup = cantilever(mesh, E, poisson_ratio, RHO, gravity=gravity)
    simulation = Simulation(setup.state, setup.engines, safety=0.9)
    steps = int(np.ceil(setup.duration / simulation.time_step))
    every = max(1, steps // 50)
    rows = [(0, *setup.record(simulation))]
    while simulation.step < steps:
        simulation.run(min(every, steps - simulation.step))
        rows.append((simulation.step, *setup.record(simulation)))
    return setup, setup.results(np.array(rows), simulation.time_step)


def test_beam_at_rest_is_in_static_equilibrium():
    """After two damped periods the free nodes carry no net force, and the clamp's
    reactions hold the weight and its moment about the clamp (W L / 2)."""
    setup, results = sag((10, 2, 2), poisson_ratio=0.2)
    state = setup.state
    weight = state.mass * G                                    # (n,) [N], along -z
    free = ~state.constrained.any(axis=1)
    residual = internal_force(state)[free] + np.array([0.0, 0.0, -G]) * state.mass[free, None]
    assert np.abs(residual).max() < 1e-4 * weight.max()
    reaction = state.reaction
    assert reaction[:, 2].sum() == pytest.approx(weight.sum(), rel=1e-6)
    assert np.abs(reaction[:, :2].sum(axis=0)).max() < 1e-6 * weight.sum()
    # moments about the y axis: the clamp's (all at x = 0, from R_x at lever z) balance
    # the weight's, g sum(m x) = W L / 2
    x, z = state.initial_position[:, 0], state.initial_position[:, 2] - 0.05
    assert np.abs(x[state.constrained.any(axis=1)]).max() == 0.0
    assert (reaction[:, 0] * z).sum() == pytest.approx(-G * (state.mass * x).sum(), rel=1e-4)
    assert G * (state.mass * x).sum() == pytest.approx(0.5 * weight.sum() * 1.0, rel=1e-12)
    assert results["settling"] < 1e-4
    assert results["final_kinetic_energy"] < 1e-8 * results["peak_kinetic_energy"]
    assert results["tip_deflection"] > 0                     # it sags along g


def test_locking_vanishes_as_h_squared_towards_timoshenko():
    """Linear tetrahedra lock in bending: 1, 2, 4 cells through the height of an
    L / H = 10 beam (nu = 0, so the clamp restrains no Poisson contraction) give 25 %,
    55 % and 82 % of Timoshenko's deflection. The error falls monotonically, and the
    excess stiffness ``w_T / w_h - 1`` falls fourfold per halving of h (it was measured
    3.77 and 3.84): locking's spurious shear energy scales as h^2.

    Bound on the finest mesh, from the measured convergence of the coarser pair: with a
    reduction of the excess stiffness by at least 3 per halving (measured 3.8), the
    finest error is at most ``1 - 1 / (1 + (w_T / w_2 - 1) / 3)`` (21 %; measured
    17.5 %). The h^2 extrapolation of the two finest meshes, ``w_inf = 3 / (4 / w_4 -
    1 / w_2)``, lands within 2 % of Timoshenko (measured 1.1 % low: the 3D clamp also
    holds the section's warping, which Timoshenko's shear term of 0.8 % ignores)."""
    deflections = []
    for n in (1, 2, 4):
        _, results = sag((10 * n, n, n))
        deflections.append(results["tip_deflection"] / results["timoshenko_deflection"])
        assert results["settling"] < 1e-4                   # at rest: the static solution
    w1, w2, w4 = deflections
    errors = [1 - w for w in deflections]
    assert errors[0] > errors[1] > errors[2] > 0            # too stiff, less so when finer
    excess = [1 / w - 1 for w in deflections]
    for coarse, fine in zip(excess[:-1], excess[1:], strict=True):
        assert 3.0 < coarse / fine < 4.5
    assert errors[2] <= 1 - 1 / (1 + excess[1] / 3)
    extrapolated = 3 / (4 / w4 - 1 / w2)
    assert extrapolated == pytest.approx(1.0, abs=0.02)


def test_oblique_gravity_bends_about_both_axes_by_their_own_stiffness():
    """A section twice as high as wide: the second moments integrated over the
    tetrahedra are the rectangle's (I_z = H B^3 / 12 a quarter of I_y), and the
    reference deflection along an oblique g sums the two bendings' projections."""
    mesh = box_mesh(1.0, 0.05, 0.1, (20, 2, 4))
    g = np.array([0.0, -G, -G]) / np.sqrt(2)
    setup = cantilever(mesh, E, 0.0, RHO, gravity=g)
    i_y, i_z = setup.second_moments
    assert i_y == pytest.approx(0.05 * 0.1**3 / 12, rel=1e-12)
    assert i_z == pytest.approx(0.1 * 0.05**3 / 12, rel=1e-12)
    q = RHO * 0.05 * 0.1 * G / np.sqrt(2)
    expected = (tip_deflection(q, 1.0, E, 0.0, i_z, 0.005)
                + tip_deflection(q, 1.0, E, 0.0, i_y, 0.005)) / np.sqrt(2)
    assert setup.reference() == pytest.approx(expected, rel=1e-12)
    assert setup.reference(shear=False) < setup.reference()
    assert shear_coefficient(0.0) == pytest.approx(10 / 12)


@pytest.mark.parametrize("options, message", [
    ({"gravity": (9.81, 0.0, 0.0)}, "perpendicular to the beam axis"),
    ({"gravity": (0.0, 0.0, 0.0)}, "nonzero"),
    ({"periods": 0.0}, "test.periods"),
])
def test_bad_cantilever_values_name_the_parameter(options, message):
    with pytest.raises(InputError, match=message):
        cantilever(box_mesh(1.0, 0.1, 0.1, (4, 1, 1)), E, 0.0, RHO, **options)
