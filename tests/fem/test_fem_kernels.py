"""Fast kernels against the NumPy references; the element stiffness B^T D B V."""

from __future__ import annotations

import fem_reference as reference
import numpy as np
import pytest

from mesolab.errors import InputError
from mesolab.fem import _kernels, box_mesh, elastic_state, internal_force, strain_stress
from mesolab.fem.state import element_geometry

E, NU, RHO = 30e9, 0.2, 2400.0


@pytest.fixture(scope="module")
def distorted():
    mesh = box_mesh(0.3, 0.2, 0.1, (3, 2, 2), scheme="five", distortion=0.25, seed=11)
    state = elastic_state(mesh, E, NU, RHO)
    state.displacement[:] = np.random.default_rng(5).normal(0, 1e-5, state.displacement.shape)
    return mesh, state


def test_geometry_matches_reference(distorted):
    mesh, state = distorted
    gradient, volume = reference.geometry(mesh.nodes, mesh.tetrahedra)
    np.testing.assert_allclose(state.gradient, gradient, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(state.volume, volume, rtol=1e-12)
    # the gradients of a partition of unity sum to zero
    np.testing.assert_allclose(state.gradient.sum(axis=1), 0.0, atol=1e-9)


def test_internal_force_matches_reference(distorted):
    mesh, state = distorted
    expected = reference.internal_force(mesh.nodes, mesh.tetrahedra, state.displacement, E, NU)
    np.testing.assert_allclose(internal_force(state), expected, rtol=1e-10,
                               atol=1e-12 * np.abs(expected).max())


def test_strain_stress_matches_reference(distorted):
    mesh, state = distorted
    strain, stress = strain_stress(state)
    expected_strain, expected_stress = reference.strain_stress(
        mesh.nodes, mesh.tetrahedra, state.displacement, E, NU)
    np.testing.assert_allclose(strain, expected_strain, rtol=1e-10, atol=1e-18)
    np.testing.assert_allclose(stress, expected_stress, rtol=1e-10,
                               atol=1e-12 * np.abs(expected_stress).max())


def test_group_axial_stress_matches_reference(distorted):
    from mesolab.fem import element_groups, mean_axial_stress

    mesh, state = distorted
    rng = np.random.default_rng(2)
    groups = [rng.choice(state.elements, size, replace=False) for size in (1, 5, 17)]
    groups.append(np.arange(state.elements))
    start, element = element_groups(groups, state.elements)
    expected = reference.group_axial_stress(mesh.nodes, mesh.tetrahedra, state.displacement,
                                            E, NU, groups)
    np.testing.assert_allclose(mean_axial_stress(state, start, element), expected, rtol=1e-10,
                               atol=1e-12 * np.abs(expected).max())
    with pytest.raises(InputError, match="element group 1 is empty"):
        element_groups([[0], []], state.elements)


@pytest.mark.parametrize("axis, side", [(0, 0), (0, 1), (1, 0), (2, 1)])
def test_face_area_shares_match_reference(distorted, axis, side):
    mesh, _ = distorted
    value = mesh.nodes[:, axis].max() if side else mesh.nodes[:, axis].min()
    expected = reference.face_area_shares(mesh.nodes, mesh.tetrahedra, axis, value)
    np.testing.assert_allclose(mesh.face_area_shares(axis, value, 1e-12), expected, rtol=1e-12,
                               atol=1e-18)
    size = np.ptp(mesh.nodes, axis=0)
    assert expected.sum() == pytest.approx(np.prod(np.delete(size, axis)), rel=1e-12)


def test_lumped_mass_matches_reference_and_sums_to_rho_v(distorted):
    mesh, state = distorted
    np.testing.assert_allclose(state.mass, reference.lumped_mass(mesh.nodes, mesh.tetrahedra,
                                                                 RHO), rtol=1e-13)
    assert state.mass.sum() == pytest.approx(RHO * 0.3 * 0.2 * 0.1, rel=1e-12)
    assert (state.mass > 0).all()


def test_central_difference_matches_reference():
    rng = np.random.default_rng(3)
    n = 30
    displacement, velocity, force = (rng.normal(size=(n, 3)) for _ in range(3))
    mass = rng.uniform(1, 2, n)
    constrained = rng.random((n, 3)) < 0.3
    prescribed = rng.normal(size=(n, 3))
    for alpha, beta in ((0.0, 0.0), (50.0, 0.0), (0.0, 0.4), (20.0, 0.7)):
        expected = reference.central_difference(displacement, velocity, force, mass,
                                                constrained, prescribed, 1e-3, alpha, beta)
        u, v = displacement.copy(), velocity.copy()
        _kernels.central_difference(u, v, force, mass, constrained, prescribed, 1e-3, alpha, beta)
        np.testing.assert_allclose(u, expected[0], rtol=1e-14)
        np.testing.assert_allclose(v, expected[1], rtol=1e-14)


def stiffness_from_kernel(corners_position):
    """K_e column by column: minus the kernel's force for each unit displacement."""
    tetrahedra = np.array([[0, 1, 2, 3]], np.int32)
    gradient, volume = element_geometry(corners_position, tetrahedra)
    lame_lambda = E * NU / ((1 + NU) * (1 - 2 * NU))
    lame_mu = E / (2 * (1 + NU))
    stiffness = np.empty((12, 12))
    element_force = np.empty((1, 4, 3))
    for column in range(12):
        displacement = np.zeros((4, 3))
        displacement.reshape(-1)[column] = 1.0
        _kernels.element_forces(displacement, tetrahedra, gradient, volume, lame_lambda, lame_mu,
                                element_force)
        stiffness[:, column] = -element_force.reshape(-1)
    return stiffness


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_element_stiffness_is_btdbv_symmetric_psd_with_six_rigid_modes(seed):
    rng = np.random.default_rng(seed)
    corners = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]]) * 0.05
    corners += rng.uniform(-0.01, 0.01, (4, 3))
    if np.linalg.det((corners[1:] - corners[0]).T) < 0:
        corners = corners[[0, 2, 1, 3]]
    stiffness = stiffness_from_kernel(corners)
    expected = reference.element_stiffness(corners, E, NU)
    scale = np.abs(expected).max()
    np.testing.assert_allclose(stiffness, expected, rtol=1e-10, atol=1e-12 * scale)
    np.testing.assert_allclose(stiffness, stiffness.T, rtol=0, atol=1e-12 * scale)
    eigenvalues = np.linalg.eigvalsh(0.5 * (stiffness + stiffness.T))
    largest = eigenvalues.max()
    assert eigenvalues.min() > -1e-12 * largest                    # positive semi-definite
    zero = np.abs(eigenvalues) < 1e-10 * largest
    assert zero.sum() == 6                                         # 3 translations, 3 rotations
    assert eigenvalues[~zero].min() > 1e-3 * largest               # the 6 strain modes are stiff
