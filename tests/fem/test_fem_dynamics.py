"""Explicit dynamics: the stable time step, energy conservation, the axial frequency."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from mesolab.core import Simulation
from mesolab.fem import (
    CentralDifference,
    InternalForce,
    box_mesh,
    elastic_state,
    internal_force,
    kinetic_energy,
    strain_energy,
)

E, RHO = 30e9, 2400.0


def omega_max(state):
    """Highest angular frequency of the free mesh, sqrt(max eig M^-1 K) [rad/s]."""
    n = state.nodes
    stiffness = np.empty((3 * n, 3 * n))
    for column in range(3 * n):
        state.displacement[:] = 0.0
        state.displacement.reshape(-1)[column] = 1.0
        stiffness[:, column] = -internal_force(state).reshape(-1)
    state.displacement[:] = 0.0
    mass = np.repeat(state.mass, 3)
    scaled = stiffness / np.sqrt(mass)[:, None] / np.sqrt(mass)[None, :]
    return np.sqrt(scipy.linalg.eigvalsh(0.5 * (scaled + scaled.T)).max())


@pytest.mark.parametrize("scheme, distortion", [("six", 0.0), ("six", 0.25), ("five", 0.0),
                                                ("five", 0.25)])
def test_critical_time_step_is_below_the_exact_stability_limit(scheme, distortion):
    mesh = box_mesh(0.3, 0.2, 0.1, (3, 2, 2), scheme=scheme, distortion=distortion, seed=6)
    state = elastic_state(mesh, E, 0.3, RHO)
    exact = 2.0 / omega_max(state)
    estimate = InternalForce().critical_time_step(state)
    assert 0.4 * exact < estimate <= exact


def energies(simulation, state, steps, every=1):
    """(standard, shadow) total energies at integer steps: strain energy of u_n plus
    kinetic energy of the mean of v_(n -+ 1/2), or of their product."""
    standard, shadow = [], []
    for step in range(steps):
        if step % every == 0:
            elastic = strain_energy(state)
            before = state.velocity.copy()
            simulation.advance()
            mean = 0.5 * (before + state.velocity)
            standard.append(elastic + kinetic_energy(state, mean))
            shadow.append(elastic + 0.5 * float(np.einsum("n,ni,ni->", state.mass, before,
                                                          state.velocity)))
        else:
            simulation.advance()
    return np.array(standard), np.array(shadow)


def test_undamped_free_vibration_conserves_energy():
    mesh = box_mesh(1.0, 0.1, 0.1, (20, 2, 2), scheme="five", distortion=0.2, seed=2)
    state = elastic_state(mesh, E, 0.25, RHO)
    x = state.initial_position[:, 0]
    state.displacement[:, 0] = 1e-6 * np.cos(np.pi * x)          # first axial mode
    simulation = Simulation(state, [InternalForce(), CentralDifference()], safety=0.9)
    period = 2.0 / np.sqrt(E / RHO)
    steps = int(20 * period / simulation.time_step)               # 20 periods
    standard, shadow = energies(simulation, state, steps, every=10)
    assert standard[0] > 0
    # the mode shape of the continuum excites a little of the mesh's higher modes, whose
    # O((omega dt)^2) energy oscillation is bounded; no drift over the 20 periods
    relative = standard / standard[0] - 1
    assert np.abs(relative).max() < 1e-2
    half = len(relative) // 2
    assert abs(relative[half:].mean() - relative[:half].mean()) < 1e-3
    # the leapfrog's own invariant, 1/2 v(-).M v(+) + 1/2 u.K u, is kept to round-off
    assert np.abs(shadow / shadow[0] - 1).max() < 1e-10


def test_random_motion_keeps_the_leapfrog_energy_exactly_and_blows_up_past_the_limit():
    mesh = box_mesh(0.3, 0.2, 0.1, (3, 2, 2), scheme="six", distortion=0.2, seed=9)
    state = elastic_state(mesh, E, 0.3, RHO)
    limit = 2.0 / omega_max(state)
    start = np.random.default_rng(1).normal(0.0, 1e-3, state.velocity.shape)
    state.velocity[:] = start
    simulation = Simulation(state, [InternalForce(), CentralDifference()], time_step=0.95 * limit)
    standard, shadow = energies(simulation, state, 2000)
    assert np.abs(shadow / shadow[0] - 1).max() < 1e-9
    assert standard.max() < 20 * standard[0]                          # bounded, no drift
    # past the limit the highest mode grows exponentially
    state = elastic_state(mesh, E, 0.3, RHO)
    state.velocity[:] = start
    simulation = Simulation(state, [InternalForce(), CentralDifference()], time_step=1.05 * limit)
    simulation.run(300)
    assert kinetic_energy(state) > 1e6 * 0.5 * float(np.sum(state.mass[:, None] * start**2))


def axial_frequency(divisions, poisson_ratio, periods):
    """First axial frequency of a free 1 x 0.1 x 0.1 m bar from zero crossings of its
    elongation, started in the shape cos(pi x / L) [Hz]; also returns the time step."""
    mesh = box_mesh(1.0, 0.1, 0.1, divisions)
    state = elastic_state(mesh, E, poisson_ratio, RHO)
    x = state.initial_position[:, 0]
    state.displacement[:, 0] = 1e-6 * np.cos(np.pi * x)
    simulation = Simulation(state, [InternalForce(), CentralDifference()], safety=0.9)
    left, right = np.flatnonzero(x < 1e-9), np.flatnonzero(x > 1 - 1e-9)
    steps = int(periods * 2.0 / np.sqrt(E / RHO) / simulation.time_step)
    elongation = np.empty(steps + 1)
    for step in range(steps + 1):
        elongation[step] = state.displacement[right, 0].mean() - state.displacement[left, 0].mean()
        simulation.advance()
    i = np.flatnonzero(np.sign(elongation[:-1]) != np.sign(elongation[1:]))
    crossing = (i - elongation[i] / (elongation[i + 1] - elongation[i])) * simulation.time_step
    return (len(crossing) - 1) / (2 * (crossing[-1] - crossing[0])), simulation.time_step


def test_axial_frequency_of_a_free_bar_converges_to_c_over_2l():
    """f = c_0 / (2 L) (1 - nu^2 pi^2 r^2 / (2 L^2)) (Rayleigh-Love, r^2 = (B^2 + H^2)/12)."""
    nu = 0.25
    exact = np.sqrt(E / RHO) / 2.0 * (1 - 0.5 * nu**2 * np.pi**2 * 0.02 / 12)
    errors = [abs(axial_frequency((10 * n, n, n), nu, 10.2)[0] / exact - 1) for n in (1, 2, 4)]
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 5e-4


@pytest.mark.parametrize("n", [1, 2])
def test_bar_without_lateral_coupling_follows_the_discrete_dispersion_relation(n):
    """With nu = 0 every Kuhn tetrahedron spans its cell's length, so the bar is an exact
    lumped 1D chain: sin(omega dt / 2) = (c dt / h) sin(k h / 2), k = pi / L."""
    frequency, dt = axial_frequency((10 * n, n, n), 0.0, 3.2)
    c, h = np.sqrt(E / RHO), 1.0 / (10 * n)
    omega = 2 / dt * np.arcsin(c * dt / h * np.sin(np.pi * h / 2))
    continuum = c / 2.0
    assert frequency / continuum - 1 == pytest.approx(omega / (2 * np.pi) / continuum - 1,
                                                      abs=2e-4)
    assert frequency < continuum                   # lumped mass: below the continuum


def test_gravity_accelerates_a_free_body_rigidly():
    from mesolab.fem import Gravity

    mesh = box_mesh(0.3, 0.2, 0.1, (3, 2, 2), scheme="five", distortion=0.2, seed=1)
    state = elastic_state(mesh, E, 0.3, RHO)
    g = np.array([0.0, 0.0, -9.81])
    simulation = Simulation(state, [InternalForce(), Gravity(g), CentralDifference()],
                            safety=0.9)
    simulation.run(50)
    # leapfrog from rest: v = g n dt, u = g dt^2 n (n + 1) / 2, the same at every node
    dt = simulation.time_step
    np.testing.assert_allclose(state.velocity, np.broadcast_to(50 * dt * g, state.velocity.shape),
                               rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(state.displacement[:, 2], -9.81 * dt**2 * 50 * 51 / 2, rtol=1e-9)
    assert strain_energy(state) < 1e-20
