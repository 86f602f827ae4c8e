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
from numba import prange

from mesolab.geometry.quaternion import from_axis_angle, multiply, normalise, rotate
from mesolab.lattice._kernels2d import (
    ALONG_AXIS,
    EPS_MAX,
    EPS_MIN,
    FULL_VECTOR,
    K_L,
    K_T,
    bending_stiffness,
    wrap_angle,
)

#: |n_C x n_D|^2 below which the plane normal is kept from the last step (original: 1e-4).
PARALLEL_THRESHOLD = 1e-4
#: A jump of the off-plane angle difference across +-pi counts one swirl (original: 3 rad).
SWIRL_JUMP = 3.0


@numba.njit(cache=True, inline="always")
def _signed_angle(ux, uy, uz, px, py, pz, tx, ty, tz):
    """Angle that turns p into t about the unit axis u (p, t orthogonal to u)."""
    cx = py * tz - pz * ty
    cy = pz * tx - px * tz
    cz = px * ty - py * tx
    return math.atan2(ux * cx + uy * cy + uz * cz, px * tx + py * ty + pz * tz)


@numba.njit(cache=True, parallel=True)
def spring_pass(torsion, node_indptr, node_beams, spring_indptr, angle0, last_cross,
                beta0, last_delta, swirl, node_a, node_b, direction, other, alive,
                live_degree, bend, twist, omega):
    for node in prange(node_indptr.shape[0] - 1):
        start = node_indptr[node]
        stop = node_indptr[node + 1]
        for p in range(start, stop):
            beam = node_beams[p]
            end = 0 if node_a[beam] == node else 1
            bend[beam, end, 0] = 1.0
            twist[beam, end, 0] = 1.0
            for k in range(1, 4):
                bend[beam, end, k] = 0.0
                twist[beam, end, k] = 0.0
            omega[beam, end] = 0.0
        spring = spring_indptr[node]
        for p in range(start, stop):
            c = node_beams[p]
            for q in range(p + 1, stop):
                d = node_beams[q]
                s = spring
                spring += 1
                if not (alive[c] and alive[d]):
                    continue
                end_c = 0 if node_a[c] == node else 1
                end_d = 0 if node_a[d] == node else 1
                count_c = live_degree[node_a[c]] + live_degree[node_b[c]] - 2
                count_d = live_degree[node_a[d]] + live_degree[node_b[d]] - 2
                # original directions u = -n
                ucx = -direction[c, 0]
                ucy = -direction[c, 1]
                ucz = -direction[c, 2]
                udx = -direction[d, 0]
                udy = -direction[d, 1]
                udz = -direction[d, 2]
                crx = ucy * udz - ucz * udy
                cry = ucz * udx - ucx * udz
                crz = ucx * udy - ucy * udx
                dot = ucx * udx + ucy * udy + ucz * udz
                sin2 = crx * crx + cry * cry + crz * crz
                side = crx * last_cross[s, 0] + cry * last_cross[s, 1] + crz * last_cross[s, 2]
                if sin2 > PARALLEL_THRESHOLD:
                    # keep the normal's orientation continuous through a flip (original:
                    # the sign flag s of Table 4.4)
                    norm = (-1.0 if side < 0.0 else 1.0) / math.sqrt(sin2)
                    last_cross[s, 0] = crx * norm
                    last_cross[s, 1] = cry * norm
                    last_cross[s, 2] = crz * norm
                px = last_cross[s, 0]
                py = last_cross[s, 1]
                pz = last_cross[s, 2]
                # signed planar angle about p, also inside the near-parallel zone
                angle = math.atan2(crx * px + cry * py + crz * pz, dot)
                delta = wrap_angle(angle - angle0[s])
                q_c = from_axis_angle(px, py, pz, delta / count_c)
                q_d = from_axis_angle(px, py, pz, -delta / count_d)
                b_c = (bend[c, end_c, 0], bend[c, end_c, 1], bend[c, end_c, 2], bend[c, end_c, 3])
                b_d = (bend[d, end_d, 0], bend[d, end_d, 1], bend[d, end_d, 2], bend[d, end_d, 3])
                b_c = multiply(b_c, q_c)
                b_d = multiply(b_d, q_d)
                for k in range(4):
                    bend[c, end_c, k] = b_c[k]
                    bend[d, end_d, k] = b_d[k]
                if not torsion:
                    continue
                same_flow = not (node_a[c] == node_a[d] or node_b[c] == node_b[d])
                f = -1.0 if same_flow else 1.0
                off_c = _signed_angle(ucx, ucy, ucz, px, py, pz,
                                      other[c, 0], other[c, 1], other[c, 2])
                off_d = _signed_angle(udx, udy, udz, px, py, pz,
                                      other[d, 0], other[d, 1], other[d, 2])
                diff_c = wrap_angle(beta0[s, 0] - off_c)
                diff_d = wrap_angle(beta0[s, 1] - off_d)
                torsion_c = wrap_angle(diff_c + f * diff_d)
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
                omega[c, end_c] += 0.5 * (twist_c + torsion_c) / count_c
                omega[d, end_d] += 0.5 * (twist_d + torsion_d) / count_d
                t_c = from_axis_angle(udx, udy, udz, (f * twist_c - torsion_d) / count_c)
                t_d = from_axis_angle(ucx, ucy, ucz, (f * twist_d - torsion_c) / count_d)
                r_c = (twist[c, end_c, 0], twist[c, end_c, 1], twist[c, end_c, 2],
                       twist[c, end_c, 3])
                r_d = (twist[d, end_d, 0], twist[d, end_d, 1], twist[d, end_d, 2],
                       twist[d, end_d, 3])
                r_c = multiply(r_c, t_c)
                r_d = multiply(r_d, t_d)
                for k in range(4):
                    twist[c, end_c, k] = r_c[k]
                    twist[d, end_d, k] = r_d[k]


@numba.njit(cache=True, parallel=True)
def beam_pass(step, fracture, torsion, node_a, node_b, initial_length, length, direction,
              alive, phase, table, live_degree, bend, twist, omega, align, weight,
              broken_step, omega_total):
    """Fracture check, then D, B and T terms; ``align`` is end B's share (A: minus)."""
    for i in prange(node_a.shape[0]):
        if not alive[i]:
            continue
        d0 = initial_length[i]
        d = length[i]
        strain = (d - d0) / d0
        m = phase[i]
        if fracture and (strain > table[m, EPS_MIN] or strain < -table[m, EPS_MAX]):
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
            q = multiply((bend[i, 0, 0], bend[i, 0, 1], bend[i, 0, 2], bend[i, 0, 3]),
                         (bend[i, 1, 0], bend[i, 1, 1], bend[i, 1, 2], bend[i, 1, 3]))
            q = normalise(q)
            rx, ry, rz = rotate(q, vx, vy, vz)
            ax += (rx - vx) * k_b
            ay += (ry - vy) * k_b
            az += (rz - vz) * k_b
            total += k_b
            if torsion:
                k_t = table[m, K_T]
                q = multiply((twist[i, 0, 0], twist[i, 0, 1], twist[i, 0, 2], twist[i, 0, 3]),
                             (twist[i, 1, 0], twist[i, 1, 1], twist[i, 1, 2], twist[i, 1, 3]))
                q = normalise(q)
                rx, ry, rz = rotate(q, vx, vy, vz)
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


@numba.njit(cache=True, parallel=True)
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
        # new t: orthogonalise, turn by omega about the new u, normalise
        ux = -nx
        uy = -ny
        uz = -nz
        proj = ux * otx + uy * oty + uz * otz
        tx = otx - proj * ux
        ty = oty - proj * uy
        tz = otz - proj * uz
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
                  weight, broken_step, omega_total)
        node_pass(node_indptr, node_beams, node_a, alive, translation, rotation, align,
                  weight, node_group, group_mode, group_vector, group_axis, group_centre,
                  group_angle, position, displacement, live_degree)
        geometry_pass(node_a, node_b, position, displacement, alive, length, direction,
                      other, omega_total, translation, rotation)
