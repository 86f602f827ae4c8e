"""Patch tests on distorted meshes: linear fields are exact, rigid motions strain-free."""

from __future__ import annotations

import numpy as np
import pytest

from mesolab.fem import box_mesh, elastic_state, internal_force, strain_stress

E, NU, RHO = 30e9, 0.2, 2400.0
GRADIENT = np.array([[2.0, -0.5, 0.3], [0.7, -1.0, 0.2], [-0.4, 0.6, 1.5]]) * 1e-4
OFFSET = np.array([1e-5, -2e-5, 3e-6])


@pytest.fixture(params=["six", "five"])
def state(request):
    mesh = box_mesh(0.3, 0.2, 0.25, (3, 3, 3), scheme=request.param, distortion=0.25, seed=8)
    return elastic_state(mesh, E, NU, RHO)


def boundary(state):
    x = state.initial_position
    return ((np.abs(x - x.min(axis=0)) < 1e-12) | (np.abs(x - x.max(axis=0)) < 1e-12)).any(axis=1)


def test_linear_field_gives_exact_strain_and_no_interior_force(state):
    state.displacement[:] = state.initial_position @ GRADIENT.T + OFFSET
    strain, stress = strain_stress(state)
    exact = 0.5 * (GRADIENT + GRADIENT.T)
    np.testing.assert_allclose(strain, np.broadcast_to(exact, strain.shape), rtol=0,
                               atol=1e-12 * np.abs(exact).max())
    lame_lambda, lame_mu = state.lame
    exact_stress = lame_lambda * np.trace(exact) * np.eye(3) + 2 * lame_mu * exact
    np.testing.assert_allclose(stress, np.broadcast_to(exact_stress, stress.shape), rtol=1e-10)
    force = internal_force(state)
    scale = np.abs(force).max()
    interior = ~boundary(state)
    assert interior.sum() == 8
    assert np.abs(force[interior]).max() < 1e-10 * scale
    # the boundary forces are the tractions of the uniform stress: they balance
    np.testing.assert_allclose(force.sum(axis=0), 0.0, atol=1e-10 * scale)


def test_interior_nodes_solved_from_the_boundary_follow_the_linear_field(state):
    """Patch test form B: K_ii u_i = -K_ib u_b, with K from the force kernel."""
    interior = np.flatnonzero(~boundary(state))
    columns = (3 * interior[:, None] + np.arange(3)).ravel()
    exact = state.initial_position @ GRADIENT.T + OFFSET
    state.displacement[:] = np.where(boundary(state)[:, None], exact, 0.0)
    right = internal_force(state).reshape(-1)[columns]        # -K_ib u_b
    stiffness = np.empty((len(columns), len(columns)))
    for k, column in enumerate(columns):
        state.displacement[:] = 0.0
        state.displacement.reshape(-1)[column] = 1.0
        stiffness[:, k] = -internal_force(state).reshape(-1)[columns]
    solved = np.linalg.solve(stiffness, right)
    np.testing.assert_allclose(solved, exact.reshape(-1)[columns], rtol=1e-9)


def test_rigid_translation_gives_no_force(state):
    state.displacement[:] = [3e-3, -1e-3, 2e-3]
    strain, _ = strain_stress(state)
    assert np.abs(strain).max() < 1e-15
    # a force scale: the same nodes under a strain of 1e-3
    state.displacement[:] = 1e-3 * state.initial_position
    scale = np.abs(internal_force(state)).max()
    state.displacement[:] = [3e-3, -1e-3, 2e-3]
    assert np.abs(internal_force(state)).max() < 1e-12 * scale


def test_small_rigid_rotation_strains_only_to_second_order(state):
    axis = np.array([1.0, 2.0, -0.5]) / np.linalg.norm([1.0, 2.0, -0.5])
    cross = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    largest = []
    for angle in (1e-3, 5e-4):
        rotation = np.eye(3) + np.sin(angle) * cross + (1 - np.cos(angle)) * cross @ cross
        centre = state.initial_position.mean(axis=0)
        state.displacement[:] = (state.initial_position - centre) @ (rotation - np.eye(3)).T
        strain, _ = strain_stress(state)
        largest.append(np.abs(strain).max())
        # the small strain of a rigid rotation is exactly sym(R - I) = (1 - cos)(n n - I)
        exact = (1 - np.cos(angle)) * (np.outer(axis, axis) - np.eye(3))
        np.testing.assert_allclose(strain, np.broadcast_to(exact, strain.shape), rtol=0,
                                   atol=1e-6 * np.abs(exact).max())
    assert largest[0] / largest[1] == pytest.approx(4.0, rel=1e-3)   # O(angle^2), not O(angle)
