"""Compiled kernels of the linear tetrahedron (thesis App. B.2: "a simple tetrahedron FEM
element ... a FEMLaw engine with classical explicit FEM formulation").

Constant-strain element, small strain, isotropic Hooke's law. The internal force is
computed in two passes so that no two threads ever add into the same node:

1. element pass: each element writes its 4 nodal forces ``-V sigma grad N_a`` into its
   own 4 slots of ``element_force`` (shape (m, 4, 3), slot ``4 e + a``);
2. node pass: each node gathers its slots through the node -> slot CSR
   (``node_start``, ``node_slot``), in the CSR's fixed order.

Both passes are race-free and their sums run in a fixed order, so the result is
bit-identical for any thread count. The plain NumPy statements of the same operations are
in ``tests/fem/fem_reference.py``.
"""

from __future__ import annotations

import numba
from numba import prange


@numba.njit(cache=True, parallel=True)
def element_geometry(position, tetrahedra, gradient, volume):
    """Shape-function gradients (m, 4, 3) [1/m] and volumes (m,) [m^3] of linear tetrahedra.

    With edges ``a, b, c`` from corner 0 (the columns of the Jacobian J), the rows of
    ``J^-1`` are ``(b x c, c x a, a x b) / det J``: the gradients of N_1, N_2, N_3;
    ``grad N_0 = -(grad N_1 + grad N_2 + grad N_3)``; ``V = det J / 6``.
    """
    for e in prange(tetrahedra.shape[0]):
        n0 = tetrahedra[e, 0]
        a0 = position[tetrahedra[e, 1], 0] - position[n0, 0]
        a1 = position[tetrahedra[e, 1], 1] - position[n0, 1]
        a2 = position[tetrahedra[e, 1], 2] - position[n0, 2]
        b0 = position[tetrahedra[e, 2], 0] - position[n0, 0]
        b1 = position[tetrahedra[e, 2], 1] - position[n0, 1]
        b2 = position[tetrahedra[e, 2], 2] - position[n0, 2]
        c0 = position[tetrahedra[e, 3], 0] - position[n0, 0]
        c1 = position[tetrahedra[e, 3], 1] - position[n0, 1]
        c2 = position[tetrahedra[e, 3], 2] - position[n0, 2]
        bc0 = b1 * c2 - b2 * c1
        bc1 = b2 * c0 - b0 * c2
        bc2 = b0 * c1 - b1 * c0
        ca0 = c1 * a2 - c2 * a1
        ca1 = c2 * a0 - c0 * a2
        ca2 = c0 * a1 - c1 * a0
        ab0 = a1 * b2 - a2 * b1
        ab1 = a2 * b0 - a0 * b2
        ab2 = a0 * b1 - a1 * b0
        det = a0 * bc0 + a1 * bc1 + a2 * bc2
        volume[e] = det / 6.0
        inverse = 1.0 / det
        gradient[e, 1, 0] = bc0 * inverse
        gradient[e, 1, 1] = bc1 * inverse
        gradient[e, 1, 2] = bc2 * inverse
        gradient[e, 2, 0] = ca0 * inverse
        gradient[e, 2, 1] = ca1 * inverse
        gradient[e, 2, 2] = ca2 * inverse
        gradient[e, 3, 0] = ab0 * inverse
        gradient[e, 3, 1] = ab1 * inverse
        gradient[e, 3, 2] = ab2 * inverse
        for i in range(3):
            gradient[e, 0, i] = -(gradient[e, 1, i] + gradient[e, 2, i] + gradient[e, 3, i])


@numba.njit(cache=True, inline="always")
def _strain(displacement, tetrahedra, gradient, e):
    """Small strain of element e: sym(sum_a u_a (x) grad N_a), as its 6 components."""
    h00 = h01 = h02 = h10 = h11 = h12 = h20 = h21 = h22 = 0.0
    for a in range(4):
        node = tetrahedra[e, a]
        u0 = displacement[node, 0]
        u1 = displacement[node, 1]
        u2 = displacement[node, 2]
        g0 = gradient[e, a, 0]
        g1 = gradient[e, a, 1]
        g2 = gradient[e, a, 2]
        h00 += u0 * g0
        h01 += u0 * g1
        h02 += u0 * g2
        h10 += u1 * g0
        h11 += u1 * g1
        h12 += u1 * g2
        h20 += u2 * g0
        h21 += u2 * g1
        h22 += u2 * g2
    return h00, h11, h22, 0.5 * (h12 + h21), 0.5 * (h02 + h20), 0.5 * (h01 + h10)


@numba.njit(cache=True, parallel=True)
def element_forces(displacement, tetrahedra, gradient, volume, lame_lambda, lame_mu,
                   element_force):
    """Element pass: ``element_force[e, a] = -V_e sigma_e grad N_a`` [N] (B^T D B V u)."""
    for e in prange(tetrahedra.shape[0]):
        e00, e11, e22, e12, e02, e01 = _strain(displacement, tetrahedra, gradient, e)
        trace = e00 + e11 + e22
        s00 = lame_lambda * trace + 2.0 * lame_mu * e00
        s11 = lame_lambda * trace + 2.0 * lame_mu * e11
        s22 = lame_lambda * trace + 2.0 * lame_mu * e22
        s12 = 2.0 * lame_mu * e12
        s02 = 2.0 * lame_mu * e02
        s01 = 2.0 * lame_mu * e01
        v = volume[e]
        for a in range(4):
            g0 = gradient[e, a, 0]
            g1 = gradient[e, a, 1]
            g2 = gradient[e, a, 2]
            element_force[e, a, 0] = -v * (s00 * g0 + s01 * g1 + s02 * g2)
            element_force[e, a, 1] = -v * (s01 * g0 + s11 * g1 + s12 * g2)
            element_force[e, a, 2] = -v * (s02 * g0 + s12 * g1 + s22 * g2)


@numba.njit(cache=True, parallel=True)
def gather_nodes(slot_value, node_start, node_slot, result):
    """Node pass: ``result[n] = sum of slot_value[s]`` over the slots s of node n.

    ``slot_value`` has shape (4 m, 3) (``element_force`` flattened over its first two
    axes); the CSR order fixes the order of the sum.
    """
    for n in prange(result.shape[0]):
        f0 = 0.0
        f1 = 0.0
        f2 = 0.0
        for k in range(node_start[n], node_start[n + 1]):
            s = node_slot[k]
            f0 += slot_value[s, 0]
            f1 += slot_value[s, 1]
            f2 += slot_value[s, 2]
        result[n, 0] = f0
        result[n, 1] = f1
        result[n, 2] = f2


@numba.njit(cache=True, parallel=True)
def lumped_mass(volume, density, node_start, node_slot, mass):
    """Row-sum lumped mass [kg]: each node gathers rho V_e / 4 of its elements."""
    for n in prange(mass.shape[0]):
        total = 0.0
        for k in range(node_start[n], node_start[n + 1]):
            total += volume[node_slot[k] // 4]
        mass[n] = 0.25 * density * total


@numba.njit(cache=True, parallel=True)
def strain_stress(displacement, tetrahedra, gradient, lame_lambda, lame_mu, strain, stress):
    """Element strain [-] and stress [Pa] tensors, each of shape (m, 3, 3)."""
    for e in prange(tetrahedra.shape[0]):
        e00, e11, e22, e12, e02, e01 = _strain(displacement, tetrahedra, gradient, e)
        trace = e00 + e11 + e22
        strain[e, 0, 0] = e00
        strain[e, 1, 1] = e11
        strain[e, 2, 2] = e22
        strain[e, 1, 2] = strain[e, 2, 1] = e12
        strain[e, 0, 2] = strain[e, 2, 0] = e02
        strain[e, 0, 1] = strain[e, 1, 0] = e01
        stress[e, 0, 0] = lame_lambda * trace + 2.0 * lame_mu * e00
        stress[e, 1, 1] = lame_lambda * trace + 2.0 * lame_mu * e11
        stress[e, 2, 2] = lame_lambda * trace + 2.0 * lame_mu * e22
        stress[e, 1, 2] = stress[e, 2, 1] = 2.0 * lame_mu * e12
        stress[e, 0, 2] = stress[e, 2, 0] = 2.0 * lame_mu * e02
        stress[e, 0, 1] = stress[e, 1, 0] = 2.0 * lame_mu * e01


@numba.njit(cache=True, parallel=True)
def central_difference(displacement, velocity, force, mass, constrained, prescribed_velocity,
                       time_step, mass_damping, local_damping):
    """One leapfrog step: v(t + dt/2) = v(t - dt/2) + dt F / m, u(t + dt) = u(t) + dt v.

    Free components feel the damped force ``F - alpha m v`` (mass-proportional,
    ``alpha`` [1/s]) times ``1 - beta sign(F v)`` (Cundall's local damping, ``beta`` in
    [0, 1)); constrained components take their prescribed velocity.
    """
    for n in prange(displacement.shape[0]):
        for i in range(3):
            if constrained[n, i]:
                v = prescribed_velocity[n, i]
            else:
                v = velocity[n, i]
                f = force[n, i] - mass_damping * mass[n] * v
                if local_damping > 0.0 and f * v != 0.0:
                    f *= 1.0 - local_damping * (1.0 if f * v > 0.0 else -1.0)
                v += time_step * f / mass[n]
            velocity[n, i] = v
            displacement[n, i] += time_step * v


@numba.njit(cache=True, parallel=True)
def group_axial_stress(displacement, tetrahedra, gradient, volume, lame_lambda, lame_mu,
                       group_start, group_element, result):
    """Volume-weighted mean axial stress sigma_xx [Pa] of element groups (wave stations).

    Group g holds the elements ``group_element[group_start[g]:group_start[g + 1]]``; each
    group gathers its own elements, so no two threads write the same slot.
    """
    for g in prange(result.shape[0]):
        total = 0.0
        weight = 0.0
        for k in range(group_start[g], group_start[g + 1]):
            e = group_element[k]
            e00, e11, e22, _, _, _ = _strain(displacement, tetrahedra, gradient, e)
            total += volume[e] * (lame_lambda * (e00 + e11 + e22) + 2.0 * lame_mu * e00)
            weight += volume[e]
        result[g] = total / weight
