"""Compiled per-element passes of the 3D Lattice Geometrical Model (Sect. 4.3.3-4.3.4).

The same four gather passes as in 2D (see ``_kernels2d``), with quaternions:

1. springs, grouped by node: bending rotation about the plane normal p (Eq. 4.15);
   torsion and twist with the
   node-order sign f, the sin^2(alpha) projection and swirl counters (Eq. 4.16-4.17).
   Each beam end accumulates its springs' rotations in the node's pair order
   (``_springs3d``, where the pass is laid out for SIMD);
2. beams: fracture check, D, B (Eq. 4.9) and T terms, with DeltaB = B_A * B_B;
3. nodes: Eq. 4.10 and boundary conditions;
4. beams: new geometry; the second direction t is projected orthogonal to n and turned
   by the torsion angle omega (Fig. 4.15); W and R for the next step.

The plane normal p of each spring is kept with a continuous orientation: it follows
n_C x n_D (flipped when that points against the last p, which is the original's
180-degree flip flag) and is frozen while |n_C x n_D|^2 < 1e-4, and the planar angle is
the signed ``atan2((n_C x n_D).p, n_C.n_D)``. Away from a flip and from the
near-parallel zone this is the original algorithm exactly; the original instead took
``+-acos(n_C.n_D)``, which cannot tell the side of a near-straight pair (it corrected
bending of collinear beams, e.g. along box edges, in a fixed direction) and flipped the
off-plane angles of torsion by pi whenever the normal flipped.

Conventions follow the original code (``LatticeLaw.cpp``): inside the spring pass the
beam direction is ``u = -n``, pointing from node B to node A, so that the signs of all
torsional rotations are the original's. The off-plane angles beta are measured with
``atan2`` about u, which gives the sign the original obtained by trial rotation.
"""

from __future__ import annotations

import math

import numba
from numba import prange

from mesolab.geometry.quaternion import from_axis_angle, multiply, normalise, rotate
from mesolab.lattice._kernels2d import (
    ALONG_AXIS,
    CHI_MAX,
    FULL_VECTOR,
    K_L,
    K_T,
    LOCAL,
    TAU_MAX,
    bending_stiffness,
    end_angle_scale,
    exceeds_limits,
    has_angle_limits,
    local_strain_pass,
    removal_strain,
)
from mesolab.lattice._kernels_nonlocal import removal_criterion
from mesolab.lattice._springs3d import FAST, spring_pass

# FAST: the floating-point freedoms of the hot passes (fused multiply-add, reciprocal,
# no signed zeros), shared with the spring pass


@numba.njit(cache=True, inline="always")
def _end_rotation(per_end, i, vx, vy, vz):
    """The beam vector turned by the product of its two ends' rotations (end A first)."""
    q = multiply((per_end[i, 0, 0], per_end[i, 0, 1], per_end[i, 0, 2], per_end[i, 0, 3]),
                 (per_end[i, 1, 0], per_end[i, 1, 1], per_end[i, 1, 2], per_end[i, 1, 3]))
    return rotate(normalise(q), vx, vy, vz)


@numba.njit(cache=True, inline="always")
def _rotation_vector(per_end, i, end, scale):
    """``scale`` times the rotation vector (axis times angle, rad) of an end's bending
    quaternion, taking the shorter of q and -q."""
    w = per_end[i, end, 0]
    x = per_end[i, end, 1]
    y = per_end[i, end, 2]
    z = per_end[i, end, 3]
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    sine = math.sqrt(x * x + y * y + z * z)
    factor = scale * (2.0 * math.atan2(sine, w) / sine if sine > 1e-300 else 2.0)
    return x * factor, y * factor, z * factor


@numba.njit(cache=True, inline="always")
def _exceeds_angles(table, phase, bend, i, scale_a, scale_b):
    """Table 4.6 in 3D: |(alpha_A + alpha_B) / 2| > tau_max or |(alpha_A - alpha_B) / 2|
    > chi_max (Eq. 4.22-4.23), alpha the ends' bending rotation vectors."""
    ax, ay, az = _rotation_vector(bend, i, 0, scale_a)
    bx, by, bz = _rotation_vector(bend, i, 1, scale_b)
    shear = 0.5 * math.sqrt((ax + bx) ** 2 + (ay + by) ** 2 + (az + bz) ** 2)
    flex = 0.5 * math.sqrt((ax - bx) ** 2 + (ay - by) ** 2 + (az - bz) ** 2)
    return shear > table[phase, TAU_MAX] or flex > table[phase, CHI_MAX]


@numba.njit(cache=True, parallel=True, fastmath=FAST)
def beam_pass(step, fracture, torsion, node_a, node_b, initial_length, length, direction,
              alive, phase, table, live_degree, bend, twist, omega, align, weight,
              broken_step, omega_total, criterion):
    """Fracture check, then D, B and T terms; ``align`` is end B's share (A: minus).

    ``criterion``: strains that decide removal (the non-local strain, Sect. 4.6); an
    empty array means the local strain.
    """
    for i in prange(node_a.shape[0]):
        if not alive[i]:
            continue
        d0 = initial_length[i]
        d = length[i]
        strain = (d - d0) / d0
        m = phase[i]
        broken = fracture and exceeds_limits(table, m, removal_strain(criterion, i, strain))
        if fracture and not broken and has_angle_limits(table, m):
            scale_a, scale_b = end_angle_scale(live_degree, node_a, node_b, i)
            broken = _exceeds_angles(table, m, bend, i, scale_a, scale_b)
        if broken:
            alive[i] = False
            broken_step[i] = step
            omega_total[i] = 0.0
            continue
        nx = direction[i, 0]
        ny = direction[i, 1]
        nz = direction[i, 2]
        k_l = table[m, K_L]
        stretch = (d - d0) * k_l
        ax = -stretch * nx
        ay = -stretch * ny
        az = -stretch * nz
        total = k_l
        omega_total[i] = 0.0
        if live_degree[node_a[i]] + live_degree[node_b[i]] > 2:
            vx = d * nx
            vy = d * ny
            vz = d * nz
            k_b = bending_stiffness(table, m, strain)
            rx, ry, rz = _end_rotation(bend, i, vx, vy, vz)
            ax += (rx - vx) * k_b
            ay += (ry - vy) * k_b
            az += (rz - vz) * k_b
            total += k_b
            if torsion:
                k_t = table[m, K_T]
                rx, ry, rz = _end_rotation(twist, i, vx, vy, vz)
                ax += (rx - vx) * k_t
                ay += (ry - vy) * k_t
                az += (rz - vz) * k_t
                total += k_t
                omega_total[i] = omega[i, 0] + omega[i, 1]
        align[i, 0] = ax / d0
        align[i, 1] = ay / d0
        align[i, 2] = az / d0
        weight[i] = total / d0


@numba.njit(cache=True, parallel=True)
def node_pass(node_indptr, node_beams, node_a, alive, translation, rotation, align, weight,
              node_group, group_mode, group_vector, group_axis, group_centre, group_angle,
              position, displacement, live_degree):
    """Move every node by the averages of Eq. 4.10, then apply boundary conditions."""
    for node in prange(node_indptr.shape[0] - 1):
        count = 0
        inc = [0.0, 0.0, 0.0]
        al = [0.0, 0.0, 0.0]
        total = 0.0
        for p in range(node_indptr[node], node_indptr[node + 1]):
            i = node_beams[p]
            if not alive[i]:
                continue
            sign = -1.0 if node_a[i] == node else 1.0
            count += 1
            for k in range(3):
                inc[k] += translation[i, k] + sign * rotation[i, k]
                al[k] += sign * align[i, k]
            total += weight[i]
        live_degree[node] = count
        move = [0.0, 0.0, 0.0]
        if count > 0:
            for k in range(3):
                move[k] = inc[k] / count + al[k] / total
        g = node_group[node]
        if g >= 0:
            mode = group_mode[g]
            if mode == ALONG_AXIS:
                along = 0.0
                for k in range(3):
                    along += (group_vector[g, k] - move[k]) * group_axis[g, k]
                for k in range(3):
                    move[k] += along * group_axis[g, k]
            elif mode == FULL_VECTOR:
                for k in range(3):
                    move[k] = group_vector[g, k]
            else:  # rotation about group_axis through group_centre, plus translation
                q = from_axis_angle(group_axis[g, 0], group_axis[g, 1], group_axis[g, 2],
                                    group_angle[g])
                rx = position[node, 0] - group_centre[g, 0]
                ry = position[node, 1] - group_centre[g, 1]
                rz = position[node, 2] - group_centre[g, 2]
                sx, sy, sz = rotate(q, rx, ry, rz)
                move[0] = sx - rx + group_vector[g, 0]
                move[1] = sy - ry + group_vector[g, 1]
                move[2] = sz - rz + group_vector[g, 2]
        for k in range(3):
            position[node, k] += move[k]
            displacement[node, k] = move[k]


@numba.njit(cache=True, parallel=True, fastmath=FAST)
def geometry_pass(node_a, node_b, position, displacement, alive, length, direction, other,
                  omega_total, translation, rotation):
    """New length, n and t (turned by omega about u = -n, Fig. 4.15); W and R."""
    for i in prange(node_a.shape[0]):
        if not alive[i]:
            continue
        a = node_a[i]
        b = node_b[i]
        vx = position[b, 0] - position[a, 0]
        vy = position[b, 1] - position[a, 1]
        vz = position[b, 2] - position[a, 2]
        d = math.sqrt(vx * vx + vy * vy + vz * vz)
        nx = vx / d
        ny = vy / d
        nz = vz / d
        # old frame (u, t, u x t) with u = -n
        oux = -direction[i, 0]
        ouy = -direction[i, 1]
        ouz = -direction[i, 2]
        otx = other[i, 0]
        oty = other[i, 1]
        otz = other[i, 2]
        owx = ouy * otz - ouz * oty
        owy = ouz * otx - oux * otz
        owz = oux * oty - ouy * otx
        # new t: carried by the rotation that takes the old u to the new one (parallel
        # transport; the original projected t, equal to first order), then turned by
        # the torsion angle omega about the new u (Fig. 4.15)
        ux = -nx
        uy = -ny
        uz = -nz
        kx = ouy * uz - ouz * uy
        ky = ouz * ux - oux * uz
        kz = oux * uy - ouy * ux
        cos_turn = oux * ux + ouy * uy + ouz * uz
        tx, ty, tz = otx, oty, otz
        if cos_turn > -0.999999:
            # Rodrigues with k = u_old x u_new: t + k x t + k x (k x t) / (1 + cos)
            cx = ky * tz - kz * ty
            cy = kz * tx - kx * tz
            cz = kx * ty - ky * tx
            scale = 1.0 / (1.0 + cos_turn)
            tx = otx + cx + (ky * cz - kz * cy) * scale
            ty = oty + cy + (kz * cx - kx * cz) * scale
            tz = otz + cz + (kx * cy - ky * cx) * scale
        proj = ux * tx + uy * ty + uz * tz
        tx -= proj * ux
        ty -= proj * uy
        tz -= proj * uz
        tx, ty, tz = rotate(from_axis_angle(ux, uy, uz, omega_total[i]), tx, ty, tz)
        norm = math.sqrt(tx * tx + ty * ty + tz * tz)
        tx /= norm
        ty /= norm
        tz /= norm
        wx = uy * tz - uz * ty
        wy = uz * tx - ux * tz
        wz = ux * ty - uy * tx
        # R = M h - h with M = F_new F_old^T, h = d n / 2 (towards node B)
        hx = 0.5 * d * nx
        hy = 0.5 * d * ny
        hz = 0.5 * d * nz
        cu = oux * hx + ouy * hy + ouz * hz
        ct = otx * hx + oty * hy + otz * hz
        cw = owx * hx + owy * hy + owz * hz
        rotation[i, 0] = cu * ux + ct * tx + cw * wx - hx
        rotation[i, 1] = cu * uy + ct * ty + cw * wy - hy
        rotation[i, 2] = cu * uz + ct * tz + cw * wz - hz
        for k in range(3):
            translation[i, k] = 0.5 * (displacement[a, k] + displacement[b, k])
        length[i] = d
        direction[i, 0] = nx
        direction[i, 1] = ny
        direction[i, 2] = nz
        other[i, 0] = tx
        other[i, 1] = ty
        other[i, 2] = tz


@numba.njit(cache=True)
def run_steps(n_steps, first_step, fracture, torsion, node_indptr, node_beams,
              spring_indptr, angle0, last_cross, beta0, last_delta, swirl, node_a,
              node_b, initial_length, length, direction, other, translation, rotation,
              alive, phase, table, live_degree, bend, twist, omega, omega_total, align,
              weight, broken_step, node_group, group_mode, group_vector, group_axis,
              group_centre, group_angle, position, displacement):
    """Advance the 3D lattice by ``n_steps`` steps inside compiled code."""
    for k in range(n_steps):
        spring_pass(torsion, node_indptr, node_beams, spring_indptr, angle0, last_cross,
                    beta0, last_delta, swirl, node_a, node_b, direction, other, alive,
                    live_degree, bend, twist, omega)
        beam_pass(first_step + k, fracture, torsion, node_a, node_b, initial_length, length,
                  direction, alive, phase, table, live_degree, bend, twist, omega, align,
                  weight, broken_step, omega_total, LOCAL)
        node_pass(node_indptr, node_beams, node_a, alive, translation, rotation, align,
                  weight, node_group, group_mode, group_vector, group_axis, group_centre,
                  group_angle, position, displacement, live_degree)
        geometry_pass(node_a, node_b, position, displacement, alive, length, direction,
                      other, omega_total, translation, rotation)


@numba.njit(cache=True)
def run_steps_nonlocal(n_steps, first_step, fracture, torsion, node_indptr, node_beams,
                       spring_indptr, angle0, last_cross, beta0, last_delta, swirl, node_a,
                       node_b, initial_length, length, direction, other, translation,
                       rotation, alive, phase, table, live_degree, bend, twist, omega,
                       omega_total, align, weight, broken_step, node_group, group_mode,
                       group_vector, group_axis, group_centre, group_angle, position,
                       displacement, nl_indptr, nl_indices, nl_weight, eps_min,
                       eps_max, block_of, members_indptr, members, adj_indptr, adj, high,
                       low, memo, memo_valid, snapshot_strain,
                       snapshot_direction, alive_seen, block_drift, control, local,
                       criterion):
    """:func:`run_steps` with removal decided by the non-local strain (Sect. 4.6)."""
    for k in range(n_steps):
        spring_pass(torsion, node_indptr, node_beams, spring_indptr, angle0, last_cross,
                    beta0, last_delta, swirl, node_a, node_b, direction, other, alive,
                    live_degree, bend, twist, omega)
        local_strain_pass(initial_length, length, alive, local)
        removal_criterion(local, direction, alive, initial_length, nl_indptr, nl_indices,
                          nl_weight, phase, eps_min, eps_max, block_of, members_indptr,
                          members, adj_indptr, adj, high, low, memo, memo_valid,
                          snapshot_strain, snapshot_direction, alive_seen, block_drift,
                          control, criterion)
        beam_pass(first_step + k, fracture, torsion, node_a, node_b, initial_length, length,
                  direction, alive, phase, table, live_degree, bend, twist, omega, align,
                  weight, broken_step, omega_total, criterion)
        node_pass(node_indptr, node_beams, node_a, alive, translation, rotation, align,
                  weight, node_group, group_mode, group_vector, group_axis, group_centre,
                  group_angle, position, displacement, live_degree)
        geometry_pass(node_a, node_b, position, displacement, alive, length, direction,
                      other, omega_total, translation, rotation)
