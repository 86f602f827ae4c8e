"""Compiled per-element passes of the 2D Lattice Geometrical Model (Sect. 4.2-4.3).

One step is four parallel passes, each in gather form (every element writes only its
own slots), so results are bit-identical for any number of threads:

1. springs, grouped by the node they sit at: bending angle per beam end (Eq. 4.7);
2. beams: fracture check (Eq. 4.12) and the deformation terms D and B (Eq. 4.6, 4.8);
3. nodes: the averages of Eq. 4.10 over live beams, then boundary conditions;
4. beams: new length, direction and last-step translation W and rotation R (Eq. 4.11,
   4.13, 4.14).

In 2D every flexural spring's plane normal is +-z, so the quaternion product of
Eq. 4.15 is a sum of signed angles about z; the signed angle from ``atan2`` replaces the
original's flip tracking of the plane normal (it is continuous through +-pi).
Direction vectors point from node A to node B.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba import prange

from mesolab.lattice._kernels_nonlocal import removal_criterion

# Columns of the material table (see mesolab.lattice.material.TABLE_COLUMNS).
K_L, K_B_TENSION, K_B_COMPRESSION, K_T, EPS_MIN, EPS_MAX, YOUNG, TAU_MAX, CHI_MAX = range(9)
# Boundary group modes.
ALONG_AXIS, FULL_VECTOR, ROTATION = 0, 1, 2
#: ``criterion`` of beam_pass for the local fracture rule (no non-local strain)
LOCAL = np.zeros(0)


@numba.njit(cache=True, inline="always")
def wrap_angle(angle):
    """Wrap an angle to (-pi, pi]."""
    while angle > math.pi:
        angle -= 2.0 * math.pi
    while angle <= -math.pi:
        angle += 2.0 * math.pi
    return angle


#: Below this tangent atan comes from its Taylor series (exact: next term t^7/7 < 2e-22).
SMALL_TANGENT = 1e-3
#: Below this angle (rad) cos and sin come from their Taylor series (exact to double).
SMALL_ANGLE = 2e-3


@numba.njit(cache=True, inline="always")
def angle_from(sin_value, cos_value, cos_reference, sin_reference):
    """Angle of the direction (cos, sin) measured from a reference direction, (-pi, pi].

    The inputs need not be normalised. Springs store their initial angle as (cos, sin),
    so the small per-step change comes from a few products and, nearly always, the
    Taylor series of atan instead of ``atan2``, the most expensive part of a spring.
    """
    y = sin_value * cos_reference - cos_value * sin_reference
    x = cos_value * cos_reference + sin_value * sin_reference
    if x > 0.0 and abs(y) < SMALL_TANGENT * x:
        t = y / x
        t2 = t * t
        return t * (1.0 - t2 * (1.0 / 3.0 - t2 * (1.0 / 5.0)))
    return math.atan2(y, x)


@numba.njit(cache=True, inline="always")
def cos_sin(angle):
    """(cos, sin) of an angle, by Taylor series when it is small (exact to double)."""
    if abs(angle) < SMALL_ANGLE:
        a2 = angle * angle
        return (1.0 - a2 * (0.5 - a2 * (1.0 / 24.0)),
                angle * (1.0 - a2 * (1.0 / 6.0 - a2 * (1.0 / 120.0))))
    return (math.cos(angle), math.sin(angle))


@numba.njit(cache=True, inline="always")
def removal_strain(criterion, i, strain):
    """Strain that decides removal: the non-local one when given (Sect. 4.6)."""
    return criterion[i] if criterion.shape[0] > 0 else strain


@numba.njit(cache=True, inline="always")
def exceeds_limits(table, phase, strain):
    """Eq. 4.12 and Table 4.6: above eps_min in tension or below -eps_max."""
    return strain > table[phase, EPS_MIN] or strain < -table[phase, EPS_MAX]


@numba.njit(cache=True, inline="always")
def has_angle_limits(table, phase):
    """Whether the phase sets tau_max or chi_max (Table 4.6)."""
    return table[phase, TAU_MAX] < math.inf or table[phase, CHI_MAX] < math.inf


@numba.njit(cache=True, inline="always")
def end_angle_scale(live_degree, node_a, node_b, i):
    """Factors that turn the bending corrections of beam ``i``'s ends into the ends'
    angles alpha_A, alpha_B of Eq. 4.22-4.23.

    An end's correction sums its springs' angle changes divided by the beam's neighbour
    count n_A + n_B - 2 (Eq. 4.9); alpha is their mean over that end's own springs,
    the angle by which the end would return to its initial angles with its neighbours.
    """
    count = live_degree[node_a[i]] + live_degree[node_b[i]] - 2
    own_a = live_degree[node_a[i]] - 1
    own_b = live_degree[node_b[i]] - 1
    return (count / own_a if own_a > 0 else 0.0), (count / own_b if own_b > 0 else 0.0)


@numba.njit(cache=True, inline="always")
def exceeds_angles(table, phase, alpha_a, alpha_b):
    """Table 4.6: shearing |tau| = |(alpha_A + alpha_B) / 2| above tau_max (Eq. 4.22) or
    bending |chi| = |(alpha_A - alpha_B) / 2| above chi_max (Eq. 4.23); alpha in rad."""
    return (abs(0.5 * (alpha_a + alpha_b)) > table[phase, TAU_MAX]
            or abs(0.5 * (alpha_a - alpha_b)) > table[phase, CHI_MAX])


@numba.njit(cache=True, inline="always")
def bending_stiffness(table, phase, strain):
    """k_b depending on beam strain (Fig. 5.13): compression value below -eps_min/3,
    tension value above +eps_min/3, linear in between."""
    tension = table[phase, K_B_TENSION]
    compression = table[phase, K_B_COMPRESSION]
    limit = table[phase, EPS_MIN] / 3.0
    if strain <= -limit:
        return compression
    if strain >= limit:
        return tension
    return 0.5 * (tension + compression) + 0.5 * (tension - compression) * strain / limit


# rows of the 2D spring pass's scratch, one slot per beam of the node
_DX, _DY, _LIVE, _COUNT, _BEND = range(5)
#: doubles of slack after each scratch row: scratch blocks written by two threads at once
#: must not share cache lines (a layout without it ran 2 threads 1.6x slower than 1)
_SCRATCH_PAD = 64
#: nodes per parallel chunk; each chunk allocates its own scratch. Sizing one scratch
#: block per thread by ``numba.config.NUMBA_NUM_THREADS`` is wrong in a cached kernel:
#: Numba freezes that value into the machine code, so a kernel cached by a one-thread
#: process (``NUMBA_NUM_THREADS=1`` in its environment) and loaded by a two-thread
#: one wrote past its scratch (heap corruption)
NODES_PER_CHUNK = 64


@numba.njit(cache=True, parallel=True)
def spring_pass(node_indptr, node_beams, spring_indptr, spring_angle0, node_a, node_b,
                direction, alive, live_degree, bend_end):
    """Sum of bending-angle corrections Delta alpha / b_sum at each beam end (Eq. 4.7).

    Each node first copies its beams' direction, liveness and b_sum (the live beams at
    both ends, minus the beam itself twice) into its chunk's scratch, then runs its pairs
    on those local copies and writes each end's sum once: the pairs used to gather the
    same values again for every pair and add into the scattered ``bend_end``. The
    additions and divisions are the same, in the same order, so the result is
    bit-identical to the pair-by-pair form (``tests/lattice``: against the reference).
    """
    n_nodes = node_indptr.shape[0] - 1
    degree_max = 1
    for node in range(n_nodes):
        degree_max = max(degree_max, node_indptr[node + 1] - node_indptr[node])
    for chunk in prange((n_nodes + NODES_PER_CHUNK - 1) // NODES_PER_CHUNK):
        work = np.empty((5, degree_max + _SCRATCH_PAD))
        for node in range(chunk * NODES_PER_CHUNK,
                          min(n_nodes, (chunk + 1) * NODES_PER_CHUNK)):
            _node_springs(node, work, node_indptr, node_beams, spring_indptr, spring_angle0,
                          node_a, node_b, direction, alive, live_degree, bend_end)


@numba.njit(cache=True, inline="always")
def _node_springs(node, work, node_indptr, node_beams, spring_indptr, spring_angle0, node_a,
                  node_b, direction, alive, live_degree, bend_end):
    """The 2D spring pass of one node, in the chunk's scratch ``work`` (5, >= degree)."""
    start = node_indptr[node]
    degree = node_indptr[node + 1] - start
    for k in range(degree):
        beam = node_beams[start + k]
        work[_DX, k] = direction[beam, 0]
        work[_DY, k] = direction[beam, 1]
        work[_LIVE, k] = 1.0 if alive[beam] else 0.0
        work[_COUNT, k] = live_degree[node_a[beam]] + live_degree[node_b[beam]] - 2
        work[_BEND, k] = 0.0
    spring = spring_indptr[node]
    for kc in range(degree):
        cx = work[_DX, kc]
        cy = work[_DY, kc]
        live_c = work[_LIVE, kc] > 0.0
        count_c = work[_COUNT, kc]
        for kd in range(kc + 1, degree):
            if live_c and work[_LIVE, kd] > 0.0:
                dx = work[_DX, kd]
                dy = work[_DY, kd]
                delta = angle_from(cx * dy - cy * dx, cx * dx + cy * dy,
                                   spring_angle0[spring, 0], spring_angle0[spring, 1])
                work[_BEND, kc] += delta / count_c
                work[_BEND, kd] -= delta / work[_COUNT, kd]
            spring += 1
    for k in range(degree):
        beam = node_beams[start + k]
        bend_end[beam, 0 if node_a[beam] == node else 1] = work[_BEND, k]


@numba.njit(cache=True, parallel=True)
def beam_pass(step, fracture, node_a, node_b, initial_length, length, direction, alive,
              phase, table, live_degree, bend_end, align, weight, broken_step, criterion):
    """Fracture check, then longitudinal D and bending B terms of each beam (Eq. 4.6-4.12).

    ``align[i]`` is the weighted deformation displacement of end B; end A gets minus it.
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
            broken = exceeds_angles(table, m, bend_end[i, 0] * scale_a,
                                    bend_end[i, 1] * scale_b)
        if broken:
            alive[i] = False
            broken_step[i] = step
            continue
        nx = direction[i, 0]
        ny = direction[i, 1]
        k_l = table[m, K_L]
        ax = -(d - d0) * nx * k_l
        ay = -(d - d0) * ny * k_l
        total = k_l
        if live_degree[node_a[i]] + live_degree[node_b[i]] > 2:
            k_b = bending_stiffness(table, m, strain)
            phi = bend_end[i, 0] + bend_end[i, 1]
            cos_phi, sin_phi = cos_sin(phi)
            vx = d * nx
            vy = d * ny
            ax += (cos_phi * vx - sin_phi * vy - vx) * k_b
            ay += (sin_phi * vx + cos_phi * vy - vy) * k_b
            total += k_b
        align[i, 0] = ax / d0
        align[i, 1] = ay / d0
        weight[i] = total / d0


@numba.njit(cache=True, parallel=True)
def node_pass(node_indptr, node_beams, node_a, alive, translation, rotation, align, weight,
              node_group, group_mode, group_vector, group_axis, group_centre, group_angle,
              position, displacement, live_degree):
    """Move every node by the averages of Eq. 4.10, then apply boundary conditions."""
    for node in prange(node_indptr.shape[0] - 1):
        count = 0
        inc_x = 0.0
        inc_y = 0.0
        al_x = 0.0
        al_y = 0.0
        total = 0.0
        for p in range(node_indptr[node], node_indptr[node + 1]):
            i = node_beams[p]
            if not alive[i]:
                continue
            sign = -1.0 if node_a[i] == node else 1.0
            count += 1
            inc_x += translation[i, 0] + sign * rotation[i, 0]
            inc_y += translation[i, 1] + sign * rotation[i, 1]
            al_x += sign * align[i, 0]
            al_y += sign * align[i, 1]
            total += weight[i]
        live_degree[node] = count
        move_x = 0.0
        move_y = 0.0
        if count > 0:
            move_x = inc_x / count + al_x / total
            move_y = inc_y / count + al_y / total
        g = node_group[node]
        if g >= 0:
            mode = group_mode[g]
            if mode == ALONG_AXIS:  # smooth edge: only the loaded direction is imposed
                ex = group_axis[g, 0]
                ey = group_axis[g, 1]
                along = (group_vector[g, 0] - move_x) * ex + (group_vector[g, 1] - move_y) * ey
                move_x += along * ex
                move_y += along * ey
            elif mode == FULL_VECTOR:  # rough edge: all directions imposed
                move_x = group_vector[g, 0]
                move_y = group_vector[g, 1]
            else:  # rotation about the group centre (z axis in 2D)
                rx = position[node, 0] - group_centre[g, 0]
                ry = position[node, 1] - group_centre[g, 1]
                c = math.cos(group_angle[g])
                s = math.sin(group_angle[g])
                move_x = c * rx - s * ry - rx + group_vector[g, 0]
                move_y = s * rx + c * ry - ry + group_vector[g, 1]
        position[node, 0] += move_x
        position[node, 1] += move_y
        displacement[node, 0] = move_x
        displacement[node, 1] = move_y


@numba.njit(cache=True, parallel=True)
def geometry_pass(node_a, node_b, position, displacement, alive, length, direction,
                  translation, rotation):
    """New length and direction; W (Eq. 4.13) and R (Eq. 4.14) for the next step."""
    for i in prange(node_a.shape[0]):
        if not alive[i]:
            continue
        a = node_a[i]
        b = node_b[i]
        vx = position[b, 0] - position[a, 0]
        vy = position[b, 1] - position[a, 1]
        d = math.sqrt(vx * vx + vy * vy)
        nx = vx / d
        ny = vy / d
        ox = direction[i, 0]
        oy = direction[i, 1]
        # the turn from the old to the new direction: cos = o.n, sin = o x n (unit vectors)
        c = ox * nx + oy * ny
        s = ox * ny - oy * nx
        hx = 0.5 * d * nx
        hy = 0.5 * d * ny
        rotation[i, 0] = c * hx - s * hy - hx
        rotation[i, 1] = s * hx + c * hy - hy
        translation[i, 0] = 0.5 * (displacement[a, 0] + displacement[b, 0])
        translation[i, 1] = 0.5 * (displacement[a, 1] + displacement[b, 1])
        length[i] = d
        direction[i, 0] = nx
        direction[i, 1] = ny


@numba.njit(cache=True)
def run_steps(n_steps, first_step, fracture, node_indptr, node_beams, spring_indptr,
              spring_angle0, node_a, node_b, initial_length, length, direction, translation,
              rotation, alive, phase, table, live_degree, bend_end, align, weight,
              broken_step, node_group, group_mode, group_vector, group_axis, group_centre,
              group_angle, position, displacement):
    """Advance the 2D lattice by ``n_steps`` steps inside compiled code."""
    for k in range(n_steps):
        spring_pass(node_indptr, node_beams, spring_indptr, spring_angle0, node_a, node_b,
                    direction, alive, live_degree, bend_end)
        beam_pass(first_step + k, fracture, node_a, node_b, initial_length, length,
                  direction, alive, phase, table, live_degree, bend_end, align, weight,
                  broken_step, LOCAL)
        node_pass(node_indptr, node_beams, node_a, alive, translation, rotation, align,
                  weight, node_group, group_mode, group_vector, group_axis, group_centre,
                  group_angle, position, displacement, live_degree)
        geometry_pass(node_a, node_b, position, displacement, alive, length, direction,
                      translation, rotation)


@numba.njit(cache=True, parallel=True)
def local_strain_pass(initial_length, length, alive, out):
    """Local strain (d - d0)/d0 of every live beam into ``out`` (float64)."""
    for i in prange(initial_length.shape[0]):
        out[i] = (length[i] - initial_length[i]) / initial_length[i] if alive[i] else 0.0


@numba.njit(cache=True)
def run_steps_nonlocal(n_steps, first_step, fracture, node_indptr, node_beams,
                       spring_indptr, spring_angle0, node_a, node_b, initial_length, length,
                       direction, translation, rotation, alive, phase, table, live_degree,
                       bend_end, align, weight, broken_step, node_group, group_mode,
                       group_vector, group_axis, group_centre, group_angle, position,
                       displacement, nl_indptr, nl_indices, nl_weight, eps_min,
                       eps_max, block_of, members_indptr, members, adj_indptr, adj, high,
                       low, memo, memo_valid, snapshot_strain,
                       snapshot_direction, alive_seen, block_drift, control, local,
                       criterion):
    """:func:`run_steps` with removal decided by the non-local strain (Sect. 4.6, Eq. 4.20),
    recomputed every step from the current lengths and directions just before the beam
    pass (``local`` and ``criterion`` are float64 scratch arrays of one entry per beam)."""
    for k in range(n_steps):
        spring_pass(node_indptr, node_beams, spring_indptr, spring_angle0, node_a, node_b,
                    direction, alive, live_degree, bend_end)
        local_strain_pass(initial_length, length, alive, local)
        removal_criterion(local, direction, alive, initial_length, nl_indptr, nl_indices,
                          nl_weight, phase, eps_min, eps_max, block_of, members_indptr,
                          members, adj_indptr, adj, high, low, memo, memo_valid,
                          snapshot_strain, snapshot_direction, alive_seen, block_drift,
                          control, criterion)
        beam_pass(first_step + k, fracture, node_a, node_b, initial_length, length,
                  direction, alive, phase, table, live_degree, bend_end, align, weight,
                  broken_step, criterion)
        node_pass(node_indptr, node_beams, node_a, alive, translation, rotation, align,
                  weight, node_group, group_mode, group_vector, group_axis, group_centre,
                  group_angle, position, displacement, live_degree)
        geometry_pass(node_a, node_b, position, displacement, alive, length, direction,
                      translation, rotation)


@numba.njit(cache=True)
def initial_spring_angles(node_indptr, node_beams, node_a, direction):
    """Initial signed angle of every spring (beam pair at a node) as (cos, sin),
    node-major."""
    n_nodes = node_indptr.shape[0] - 1
    indptr = np.zeros(n_nodes + 1, dtype=np.int64)
    for node in range(n_nodes):
        degree = node_indptr[node + 1] - node_indptr[node]
        indptr[node + 1] = indptr[node] + degree * (degree - 1) // 2
    angle0 = np.empty((indptr[n_nodes], 2))
    for node in range(n_nodes):
        spring = indptr[node]
        for p in range(node_indptr[node], node_indptr[node + 1]):
            c = node_beams[p]
            for q in range(p + 1, node_indptr[node + 1]):
                d = node_beams[q]
                sin_value = direction[c, 0] * direction[d, 1] - direction[c, 1] * direction[d, 0]
                cos_value = direction[c, 0] * direction[d, 0] + direction[c, 1] * direction[d, 1]
                norm = math.sqrt(sin_value * sin_value + cos_value * cos_value)
                angle0[spring, 0] = cos_value / norm
                angle0[spring, 1] = sin_value / norm
                spring += 1
    return indptr, angle0
