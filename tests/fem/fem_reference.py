"""Plain NumPy statements of the FEM kernels (the readable references of
:mod:`mesolab.fem._kernels`): Voigt-notation B matrices, element-by-element scatter."""

from __future__ import annotations

import numpy as np


def geometry(position, tetrahedra):
    """Gradients (m, 4, 3) and volumes (m,) from the inverse Jacobian."""
    gradient = np.empty((len(tetrahedra), 4, 3))
    volume = np.empty(len(tetrahedra))
    for e, corners in enumerate(tetrahedra):
        x = position[corners]
        jacobian = (x[1:] - x[0]).T                 # columns: edges from corner 0
        inverse = np.linalg.inv(jacobian)
        gradient[e, 1:] = inverse                   # rows: grad N_1, N_2, N_3
        gradient[e, 0] = -inverse.sum(axis=0)
        volume[e] = np.linalg.det(jacobian) / 6.0
    return gradient, volume


def elasticity_matrix(young_modulus, poisson_ratio):
    """6 x 6 isotropic D for Voigt strains (xx, yy, zz, yz, xz, xy), engineering shears."""
    nu = poisson_ratio
    factor = young_modulus / ((1 + nu) * (1 - 2 * nu))
    d = np.zeros((6, 6))
    d[:3, :3] = nu
    d[np.arange(3), np.arange(3)] = 1 - nu
    d[np.arange(3, 6), np.arange(3, 6)] = (1 - 2 * nu) / 2
    return factor * d


def b_matrix(gradient):
    """6 x 12 strain-displacement matrix of one element, from its (4, 3) gradients."""
    b = np.zeros((6, 12))
    for a, (gx, gy, gz) in enumerate(gradient):
        b[:, 3 * a:3 * a + 3] = [[gx, 0, 0], [0, gy, 0], [0, 0, gz],
                                 [0, gz, gy], [gz, 0, gx], [gy, gx, 0]]
    return b


def element_stiffness(corners_position, young_modulus, poisson_ratio):
    """K_e = V B^T D B (12 x 12) of one tetrahedron with corners (4, 3)."""
    gradient, volume = geometry(corners_position, np.array([[0, 1, 2, 3]]))
    b = b_matrix(gradient[0])
    return volume[0] * b.T @ elasticity_matrix(young_modulus, poisson_ratio) @ b


def internal_force(position, tetrahedra, displacement, young_modulus, poisson_ratio):
    """-K u assembled element by element (scatter with np.add.at)."""
    gradient, volume = geometry(position, tetrahedra)
    d = elasticity_matrix(young_modulus, poisson_ratio)
    force = np.zeros_like(displacement)
    for e, corners in enumerate(tetrahedra):
        b = b_matrix(gradient[e])
        k = volume[e] * b.T @ d @ b
        np.add.at(force, corners, -(k @ displacement[corners].ravel()).reshape(4, 3))
    return force


def strain_stress(position, tetrahedra, displacement, young_modulus, poisson_ratio):
    """Element strain and stress tensors (m, 3, 3) through Voigt vectors."""
    gradient, _ = geometry(position, tetrahedra)
    d = elasticity_matrix(young_modulus, poisson_ratio)
    strain = np.empty((len(tetrahedra), 3, 3))
    stress = np.empty((len(tetrahedra), 3, 3))
    for e, corners in enumerate(tetrahedra):
        voigt = b_matrix(gradient[e]) @ displacement[corners].ravel()
        for tensor, vector in ((strain, voigt * [1, 1, 1, 0.5, 0.5, 0.5]), (stress, d @ voigt)):
            xx, yy, zz, yz, xz, xy = vector
            tensor[e] = [[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]
    return strain, stress


def lumped_mass(position, tetrahedra, density):
    """rho V / 4 added to each corner."""
    _, volume = geometry(position, tetrahedra)
    mass = np.zeros(len(position))
    np.add.at(mass, tetrahedra.ravel(), np.repeat(density * volume / 4, 4))
    return mass


def central_difference(displacement, velocity, force, mass, constrained, prescribed, dt,
                       mass_damping, local_damping):
    """One leapfrog step, returning new (displacement, velocity)."""
    damped = force - mass_damping * mass[:, None] * velocity
    damped = damped * (1 - local_damping * np.sign(damped * velocity))
    new_velocity = np.where(constrained, prescribed, velocity + dt * damped / mass[:, None])
    return displacement + dt * new_velocity, new_velocity


def group_axial_stress(position, tetrahedra, displacement, young_modulus, poisson_ratio, groups):
    """Volume-weighted mean sigma_xx of each group (a list of element index lists)."""
    _, volume = geometry(position, tetrahedra)
    _, stress = strain_stress(position, tetrahedra, displacement, young_modulus, poisson_ratio)
    return np.array([np.average(stress[group, 0, 0], weights=volume[group]) for group in groups])


def face_area_shares(position, tetrahedra, axis, value):
    """Area / 3 of every boundary triangle in the plane x[axis] = value, per corner:
    faces found by counting each element's 4 faces in a dictionary."""
    count = {}
    for corners in tetrahedra:
        for drop in range(4):
            face = tuple(sorted(int(c) for i, c in enumerate(corners) if i != drop))
            count[face] = count.get(face, 0) + 1
    share = np.zeros(len(position))
    for face, times in count.items():
        x = position[list(face)]
        if times == 1 and np.allclose(x[:, axis], value):
            area = 0.5 * np.linalg.norm(np.cross(x[1] - x[0], x[2] - x[0]))
            share[list(face)] += area / 3
    return share
