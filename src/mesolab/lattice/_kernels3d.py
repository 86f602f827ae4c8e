"""Compiled per-element passes of the 3D Lattice Geometrical Model (Sect. 4.3.3-4.3.4).

The same four gather passes as in 2D (see ``_kernels2d``), with quaternions:

1. springs, grouped by node: bending rotation about the plane normal p (Eq. 4.15);
   torsion and twist with the
   node-order sign f, the sin^2(alpha) projection and swirl counters (Eq. 4.16-4.17).
   Each beam end accumulates its springs' rotations in the node's pair order;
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
import numpy as np
from numba import prange

from mesolab.geometry.quaternion import from_axis_angle, multiply, normalise, rotate
from mesolab.lattice._kernels2d import (
    ALONG_AXIS,
    FULL_VECTOR,
    K_L,
    K_T,
    LOCAL,
    angle_from,
    bending_stiffness,
    exceeds_limits,
    local_strain_pass,
    removal_strain,
    wrap_angle,
)
from mesolab.lattice._kernels_nonlocal import nonlocal_strain

#: |n_C x n_D|^2 below which the plane normal is kept from the last step (original: 1e-4).
PARALLEL_THRESHOLD = 1e-4
#: A jump of the off-plane angle difference across +-pi counts one swirl (original: 3 rad).
SWIRL_JUMP = 3.0
#: Floating-point freedoms for the hot passes: fused multiply-add, reciprocal instead of
#: division, no signed zeros. Results change in the last bits only, stay independent of
#: the thread count (every element is computed by one thread in a fixed order) and
#: match the reference to 1e-11; no approximate functions and no reassociation.
FAST = {"contract", "arcp", "nsz"}
#: Columns of the per-thread scratch rows of the spring pass.
_U, _T, _INVERSE, _LIVE, _END, _BEND, _TWIST, _OMEGA, _WIDTH = 0, 3, 6, 7, 8, 9, 13, 17, 18


@numba.njit(cache=True, inline="always")
def off_plane(ux, uy, uz, px, py, pz, tx, ty, tz):
    """(cos, sin) of the angle that turns p into t about the unit axis u, not normalised
    (p is in effect projected on the plane normal to u)."""
    cx = py * tz - pz * ty
    cy = pz * tx - px * tz
    cz = px * ty - py * tx
    return px * tx + py * ty + pz * tz, ux * cx + uy * cy + uz * cz


@numba.njit(cache=True, parallel=True, fastmath=FAST)
def spring_pass(torsion, node_indptr, node_beams, spring_indptr, angle0, last_cross,
                beta0, last_delta, swirl, node_a, node_b, direction, other, alive,
                live_degree, bend, twist, omega):
    """Bending and torsion rotations at every beam end, node by node (Eq. 4.15-4.17).

    A node's beams are first copied into small local arrays (direction u, t, 1/b_sum)
    and their rotations accumulated there, so that the pair loop touches only data in
    cache; each beam end is written once, by its node.
    """
    n_nodes = node_indptr.shape[0] - 1
    max_degree = 0
    for node in range(n_nodes):
        max_degree = max(max_degree, node_indptr[node + 1] - node_indptr[node])
    # one scratch block per thread instead of allocations per node
    scratch = np.empty((numba.config.NUMBA_NUM_THREADS, max_degree, _WIDTH))
    for node in prange(n_nodes):
        start = node_indptr[node]
        degree = node_indptr[node + 1] - start
        work = scratch[numba.get_thread_id()]
        u = work[:degree, _U:_U + 3]
        t = work[:degree, _T:_T + 3]
        inverse_count = work[:degree, _INVERSE]
        live = work[:degree, _LIVE]
        ends = work[:degree, _END]
        q_bend = work[:degree, _BEND:_BEND + 4]
        q_twist = work[:degree, _TWIST:_TWIST + 4]
        om = work[:degree, _OMEGA]
        for k in range(degree):
            beam = node_beams[start + k]
            ends[k] = 0.0 if node_a[beam] == node else 1.0
            live[k] = 1.0 if alive[beam] else 0.0
            count = live_degree[node_a[beam]] + live_degree[node_b[beam]] - 2
            inverse_count[k] = 1.0 / count if count > 0 else 0.0
            for j in range(3):
                u[k, j] = -direction[beam, j]  # original direction u = -n
                t[k, j] = other[beam, j]
            q_bend[k, 0] = 1.0
            q_twist[k, 0] = 1.0
            om[k] = 0.0
            for j in range(1, 4):
                q_bend[k, j] = 0.0
                q_twist[k, j] = 0.0
        s = spring_indptr[node] - 1
        for kc in range(degree):
            ucx = u[kc, 0]
            ucy = u[kc, 1]
            ucz = u[kc, 2]
            for kd in range(kc + 1, degree):
                s += 1
                if live[kc] == 0.0 or live[kd] == 0.0:
                    continue
                udx = u[kd, 0]
                udy = u[kd, 1]
                udz = u[kd, 2]
                crx = ucy * udz - ucz * udy
                cry = ucz * udx - ucx * udz
                crz = ucx * udy - ucy * udx
                dot = ucx * udx + ucy * udy + ucz * udz
                sin2 = crx * crx + cry * cry + crz * crz
                side = crx * last_cross[s, 0] + cry * last_cross[s, 1] + crz * last_cross[s, 2]
                if sin2 > PARALLEL_THRESHOLD:
                    # keep the normal's orientation continuous through a flip (original:
                    # the sign flag s of Table 4.4); stored in float32, used in float64
                    norm = (-1.0 if side < 0.0 else 1.0) / math.sqrt(sin2)
                    px = crx * norm
                    py = cry * norm
                    pz = crz * norm
                    last_cross[s, 0] = px
                    last_cross[s, 1] = py
                    last_cross[s, 2] = pz
                else:
                    px = float(last_cross[s, 0])
                    py = float(last_cross[s, 1])
                    pz = float(last_cross[s, 2])
                    norm = 1.0 / math.sqrt(px * px + py * py + pz * pz)
                    px *= norm
                    py *= norm
                    pz *= norm
                if sin2 > PARALLEL_THRESHOLD:
                    # signed planar angle about the continuous normal p
                    delta = angle_from(crx * px + cry * py + crz * pz, dot, angle0[s, 0],
                                       angle0[s, 1])
                    ax, ay, az = px, py, pz
                elif sin2 > 0.0:
                    # near-parallel pair: the unsigned angle, corrected about the actual
                    # bending axis n_C x n_D (the original used +-acos about the frozen p,
                    # which turns with the specimen no more and points anywhere after a
                    # large rotation)
                    radius = math.sqrt(sin2)
                    delta = angle_from(radius, dot, angle0[s, 0], angle0[s, 1])
                    ax = crx / radius
                    ay = cry / radius
                    az = crz / radius
                else:
                    delta = 0.0
                    ax, ay, az = px, py, pz
                rotation_c = from_axis_angle(ax, ay, az, delta * inverse_count[kc])
                rotation_d = from_axis_angle(ax, ay, az, -delta * inverse_count[kd])
                b_c = multiply((q_bend[kc, 0], q_bend[kc, 1], q_bend[kc, 2], q_bend[kc, 3]),
                               rotation_c)
                b_d = multiply((q_bend[kd, 0], q_bend[kd, 1], q_bend[kd, 2], q_bend[kd, 3]),
                               rotation_d)
                for j in range(4):
                    q_bend[kc, j] = b_c[j]
                    q_bend[kd, j] = b_d[j]
                if not torsion:
                    continue
                # node order (Fig. 4.11): the original's "same flow" (id1 != id1 and
                # id2 != id2) is, for two beams sharing this node, meeting by unlike ends
                f = -1.0 if ends[kc] != ends[kd] else 1.0
                cos_c, sin_c = off_plane(ucx, ucy, ucz, px, py, pz, t[kc, 0], t[kc, 1],
                                         t[kc, 2])
                cos_d, sin_d = off_plane(udx, udy, udz, px, py, pz, t[kd, 0], t[kd, 1],
                                         t[kd, 2])
                # beta_init - beta, from the stored (cos, sin) of beta_init
                diff_c = -angle_from(sin_c, cos_c, beta0[s, 0], beta0[s, 1])
                diff_d = -angle_from(sin_d, cos_d, beta0[s, 2], beta0[s, 3])
                # both differences lie in (-pi, pi]: one correction wraps their sum
                torsion_c = diff_c + f * diff_d
                if torsion_c > math.pi:
                    torsion_c -= 2.0 * math.pi
                elif torsion_c <= -math.pi:
                    torsion_c += 2.0 * math.pi
                torsion_d = wrap_angle(f * torsion_c)
                if last_delta[s, 0] > SWIRL_JUMP and diff_c < -SWIRL_JUMP:
                    swirl[s, 0] += 1
                if last_delta[s, 0] < -SWIRL_JUMP and diff_c > SWIRL_JUMP:
                    swirl[s, 0] -= 1
                if last_delta[s, 1] > SWIRL_JUMP and diff_d < -SWIRL_JUMP:
                    swirl[s, 1] += 1
                if last_delta[s, 1] < -SWIRL_JUMP and diff_d > SWIRL_JUMP:
                    swirl[s, 1] -= 1
                last_delta[s, 0] = diff_c
                last_delta[s, 1] = diff_d
                twist_c = (diff_c + 2.0 * math.pi * swirl[s, 0]) * sin2
                twist_d = (diff_d + 2.0 * math.pi * swirl[s, 1]) * sin2
                om[kc] += 0.5 * (twist_c + torsion_c) * inverse_count[kc]
                om[kd] += 0.5 * (twist_d + torsion_d) * inverse_count[kd]
                t_c = from_axis_angle(udx, udy, udz, (f * twist_c - torsion_d) * inverse_count[kc])
                t_d = from_axis_angle(ucx, ucy, ucz, (f * twist_d - torsion_c) * inverse_count[kd])
                r_c = multiply((q_twist[kc, 0], q_twist[kc, 1], q_twist[kc, 2], q_twist[kc, 3]),
                               t_c)
                r_d = multiply((q_twist[kd, 0], q_twist[kd, 1], q_twist[kd, 2], q_twist[kd, 3]),
                               t_d)
                for j in range(4):
                    q_twist[kc, j] = r_c[j]
                    q_twist[kd, j] = r_d[j]
        for k in range(degree):
            beam = node_beams[start + k]
            end = int(ends[k])
            for j in range(4):
                bend[beam, end, j] = q_bend[k, j]
                twist[beam, end, j] = q_twist[k, j]
            omega[beam, end] = om[k]


@numba.njit(cache=True, inline="always")
def _end_rotation(per_end, i, vx, vy, vz):
    """The beam vector turned by the product of its two ends' rotations (end A first)."""
    q = multiply((per_end[i, 0, 0], per_end[i, 0, 1], per_end[i, 0, 2], per_end[i, 0, 3]),
                 (per_end[i, 1, 0], per_end[i, 1, 1], per_end[i, 1, 2], per_end[i, 1, 3]))
    return rotate(normalise(q), vx, vy, vz)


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
        if fracture and exceeds_limits(table, m, removal_strain(criterion, i, strain)):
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
                       displacement, nl_indptr, nl_indices, nl_weight, local, criterion):
    """:func:`run_steps` with removal decided by the non-local strain (Sect. 4.6)."""
    for k in range(n_steps):
        spring_pass(torsion, node_indptr, node_beams, spring_indptr, angle0, last_cross,
                    beta0, last_delta, swirl, node_a, node_b, direction, other, alive,
                    live_degree, bend, twist, omega)
        local_strain_pass(initial_length, length, alive, local)
        nonlocal_strain(local, direction, alive, nl_indptr, nl_indices, nl_weight, criterion)
        beam_pass(first_step + k, fracture, torsion, node_a, node_b, initial_length, length,
                  direction, alive, phase, table, live_degree, bend, twist, omega, align,
                  weight, broken_step, omega_total, criterion)
        node_pass(node_indptr, node_beams, node_a, alive, translation, rotation, align,
                  weight, node_group, group_mode, group_vector, group_axis, group_centre,
                  group_angle, position, displacement, live_degree)
        geometry_pass(node_a, node_b, position, displacement, alive, length, direction,
                      other, omega_total, translation, rotation)
