"""The spring pass of the 3D lattice: bending and torsion at every beam end (Eq. 4.15-4.17).

A node's flexural-torsional springs are the pairs (C, D) of its beams, numbered row by
row (C < D). Each pair gives four small rotations: bending of C and D about the plane
normal p (Eq. 4.15), torsion/twist of C about u_D and of D about u_C (Eq. 4.16-4.17),
and two torsion angles omega. Each beam end composes its pairs' rotations in spring
order, as in the original code (``LatticeLaw.cpp``).

The pass works node by node in three loops, so that the costly part runs in SIMD lanes:

1. every pair of the node on the *fast path*: no branch, no call - the planar and
   off-plane angle changes by the Taylor series of atan, the rotations by those of sin
   and cos (exact to double precision where they are used). Pairs that need ``atan2``,
   ``sin``/``cos``, an angle wrap or a swirl count are flagged; nothing of theirs is
   stored. LLVM vectorises this loop (AVX2 / AVX-512 with gathers);
2. the flagged pairs again, one by one, on the exact path (the scalar algorithm);
3. the composition: every beam end multiplies its pairs' quaternions in spring order.

The two paths agree to round-off where both apply, and the composition order is the
original's, so results match the plain reference to 1e-11 and are independent of the
thread count (each node is computed by one thread, in a fixed order).

Conventions (see ``_kernels3d``): inside this pass the beam direction is ``u = -n``,
from node B to node A, so that the signs of all torsional rotations are the original's.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba import prange

from mesolab.geometry.quaternion import SMALL_HALF_ANGLE, from_axis_angle, multiply
from mesolab.lattice._kernels2d import NODES_PER_CHUNK, SMALL_TANGENT, angle_from, wrap_angle

#: |n_C x n_D|^2 below which the plane normal is kept from the last step (original: 1e-4).
PARALLEL_THRESHOLD = 1e-4
#: A jump of the off-plane angle difference across +-pi counts one swirl (original: 3 rad).
SWIRL_JUMP = 3.0
#: Floating-point freedoms: fused multiply-add, reciprocal instead of division, no signed
#: zeros. Results change in the last bits only; no approximate functions, no reassociation.
FAST = {"contract", "arcp", "nsz"}

#: Most beams at one node (larger degrees are refused when the state is built).
MAX_DEGREE = 128
#: Pairs handled per block (whole rows of the pair triangle; a row has < MAX_DEGREE).
_BLOCK = 128
# One flat scratch row set per chunk of nodes, at offsets known when compiling: per beam end
# (MAX_DEGREE long) u, t, 1/b_sum, live, end (0: A, 1: B), the composed bending and
# twist quaternions and omega; then per pair (_BLOCK long) the inputs (beam C's u, t,
# 1/b_sum; beam D's; the node-order sign; swirl counters), the outputs (quaternions of
# C and D for bending and twist, the two torsion angles, the normal p, sin^2, the
# off-plane differences), the pair's path and its two beam numbers. Offsets fixed at
# compile time let LLVM see that rows never overlap, so the fast loops need no
# run-time alias checks.
_UX, _UY, _UZ, _TX, _TY, _TZ, _INVERSE, _LIVE, _END = range(9)
_B0, _T0, _OMEGA, _END_ROWS = 9, 13, 17, 18
_C, _D, _SIGN, _SWIRL_C, _SWIRL_D = 0, 7, 14, 15, 16
_RC, _RD, _TC, _TD, _OC, _OD = 17, 21, 25, 29, 33, 34
_PX, _PY, _PZ, _SIN2, _DIFF_C, _DIFF_D, _PATH, _FIRST, _SECOND = range(35, 44)
_PAIR_ROWS = 44
_PAIRS_START = _END_ROWS * MAX_DEGREE
SCRATCH = _PAIRS_START + _PAIR_ROWS * _BLOCK
_FAST_PATH, _EXACT_PATH, _DEAD = 0.0, 1.0, 2.0


@numba.njit(cache=True, inline="always")
def _e(row, k):
    """Scratch index of beam end ``k`` in an end row."""
    return row * MAX_DEGREE + k


@numba.njit(cache=True, inline="always")
def _p(row, j):
    """Scratch index of pair ``j`` of the block in a pair row. The fast loops use only
    indices that LLVM can see are non-negative (a constant plus a loop counter), so
    Numba's negative-index wrap folds away; an index it cannot bound (unsigned, or
    with an unknown offset) keeps the loops from vectorising."""
    return _PAIRS_START + row * _BLOCK + j


@numba.njit(cache=True, inline="always")
def off_plane(ux, uy, uz, px, py, pz, tx, ty, tz):
    """(cos, sin) of the angle that turns p into t about the unit axis u, not normalised
    (p is in effect projected on the plane normal to u)."""
    cx = py * tz - pz * ty
    cy = pz * tx - px * tz
    cz = px * ty - py * tx
    return px * tx + py * ty + pz * tz, ux * cx + uy * cy + uz * cz


@numba.njit(cache=True, inline="always")
def _small_angle(y, x):
    """The angle of a unit direction (x, y) when it is small, and whether it is
    (x > 0, |y| < 1e-3): the fast-path twin of ``angle_from``.

    For a unit direction y = sin(angle), so the angle is asin(y), whose Taylor series
    needs no division (next term 5 y^7 / 112: relative 5e-20). The directions here are
    unit to round-off: (|n_C x n_D|, n_C . n_D) for unit beam vectors, and
    (p . t, u . (p x t)) with p, t unit and normal to u.
    """
    y2 = y * y
    return (y * (1.0 + y2 * (1.0 / 6.0 + y2 * (3.0 / 40.0))),
            x > 0.0 and abs(y) < SMALL_TANGENT)


@numba.njit(cache=True, inline="always")
def _small_half(half):
    """(cos, sin) of a half angle by their Taylor series, as in ``from_axis_angle``."""
    h2 = half * half
    return (1.0 - h2 * (0.5 - h2 * (1.0 / 24.0)),
            half * (1.0 - h2 * (1.0 / 6.0 - h2 * (1.0 / 120.0))))



@numba.njit(cache=True, inline="always")
def _store_small_rotation(work, row, j, half, ax, ay, az):
    """Store the rotation by ``2 half`` (small) about the unit axis a as pair ``j``'s
    quaternion in rows ``row`` to ``row + 3`` (Taylor series, as ``from_axis_angle``)."""
    cos_half, sin_half = _small_half(half)
    work[_p(row, j)] = cos_half
    work[_p(row + 1, j)] = ax * sin_half
    work[_p(row + 2, j)] = ay * sin_half
    work[_p(row + 3, j)] = az * sin_half


@numba.njit(cache=True, inline="always")
def _store_quaternion(work, row, j, q):
    for r in range(4):
        work[_p(row + r, j)] = q[r]


@numba.njit(cache=True, inline="always")
def _exact_pair(torsion, work, j, s, angle0, last_cross, beta0, last_delta, swirl):
    """Pair ``j`` of the block (spring ``s``) by the scalar algorithm: every branch, atan2,
    sin and cos, angle wraps and swirl counts. Writes the pair's outputs and its spring
    state."""
    c = int(work[_p(_FIRST, j)])
    d = int(work[_p(_SECOND, j)])
    ucx, ucy, ucz = work[_e(_UX, c)], work[_e(_UY, c)], work[_e(_UZ, c)]
    udx, udy, udz = work[_e(_UX, d)], work[_e(_UY, d)], work[_e(_UZ, d)]
    crx = ucy * udz - ucz * udy
    cry = ucz * udx - ucx * udz
    crz = ucx * udy - ucy * udx
    dot = ucx * udx + ucy * udy + ucz * udz
    sin2 = crx * crx + cry * cry + crz * crz
    side = crx * last_cross[s, 0] + cry * last_cross[s, 1] + crz * last_cross[s, 2]
    if sin2 > PARALLEL_THRESHOLD:
        # keep the normal's orientation continuous through a flip (original: the sign
        # flag s of Table 4.4); stored in float32, used in float64
        norm = (-1.0 if side < 0.0 else 1.0) / math.sqrt(sin2)
        px = crx * norm
        py = cry * norm
        pz = crz * norm
        last_cross[s, 0] = px
        last_cross[s, 1] = py
        last_cross[s, 2] = pz
        # signed planar angle about the continuous normal p
        delta = angle_from(crx * px + cry * py + crz * pz, dot, angle0[s, 0], angle0[s, 1])
        ax, ay, az = px, py, pz
    else:
        px = float(last_cross[s, 0])
        py = float(last_cross[s, 1])
        pz = float(last_cross[s, 2])
        norm = 1.0 / math.sqrt(px * px + py * py + pz * pz)
        px *= norm
        py *= norm
        pz *= norm
        ax, ay, az = px, py, pz
        delta = 0.0
        if sin2 > 0.0:
            # near-parallel pair: the unsigned angle, corrected about the actual bending
            # axis n_C x n_D (the original used +-acos about the frozen p, which no
            # longer turns with the specimen and points anywhere after a large rotation)
            radius = math.sqrt(sin2)
            delta = angle_from(radius, dot, angle0[s, 0], angle0[s, 1])
            ax = crx / radius
            ay = cry / radius
            az = crz / radius
    inverse_c = work[_e(_INVERSE, c)]
    inverse_d = work[_e(_INVERSE, d)]
    _store_quaternion(work, _RC, j, from_axis_angle(ax, ay, az, delta * inverse_c))
    _store_quaternion(work, _RD, j, from_axis_angle(ax, ay, az, -delta * inverse_d))
    if not torsion:
        return
    f = work[_p(_SIGN, j)]
    cos_c, sin_c = off_plane(ucx, ucy, ucz, px, py, pz, work[_e(_TX, c)], work[_e(_TY, c)],
                             work[_e(_TZ, c)])
    cos_d, sin_d = off_plane(udx, udy, udz, px, py, pz, work[_e(_TX, d)], work[_e(_TY, d)],
                             work[_e(_TZ, d)])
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
    work[_p(_OC, j)] = 0.5 * (twist_c + torsion_c) * inverse_c
    work[_p(_OD, j)] = 0.5 * (twist_d + torsion_d) * inverse_d
    _store_quaternion(work, _TC, j, from_axis_angle(udx, udy, udz,
                                                    (f * twist_c - torsion_d) * inverse_c))
    _store_quaternion(work, _TD, j, from_axis_angle(ucx, ucy, ucz,
                                                    (f * twist_d - torsion_c) * inverse_d))


@numba.njit(cache=True, parallel=True, fastmath=FAST)
def spring_pass(torsion, node_indptr, node_beams, spring_indptr, angle0, last_cross,
                beta0, last_delta, swirl, node_a, node_b, direction, other, alive,
                live_degree, bend, twist, omega):
    """Bending and torsion rotations at every beam end, node by node (see module).

    Writes ``bend`` and ``twist`` (B, 2, 4), the products of each end's quaternions,
    and ``omega`` (B, 2), each end's torsion angle; updates the spring state
    (``last_cross``, ``last_delta``, ``swirl``). Nodes may have at most ``MAX_DEGREE``
    beams.
    """
    # one scratch block per chunk of nodes, as in 2D (_kernels2d.NODES_PER_CHUNK says why
    # not one per thread)
    n_nodes = node_indptr.shape[0] - 1
    for chunk in prange((n_nodes + NODES_PER_CHUNK - 1) // NODES_PER_CHUNK):
        work = np.empty(SCRATCH)
        for node in range(chunk * NODES_PER_CHUNK,
                          min(n_nodes, (chunk + 1) * NODES_PER_CHUNK)):
            _node_springs(node, torsion, node_indptr, node_beams, spring_indptr, angle0,
                          last_cross, beta0, last_delta, swirl, node_a, node_b, direction,
                          other, alive, live_degree, bend, twist, omega, work)


@numba.njit(cache=True, fastmath=FAST, error_model="numpy")
def _node_springs(node, torsion, node_indptr, node_beams, spring_indptr, angle0, last_cross,
                  beta0, last_delta, swirl, node_a, node_b, direction, other, alive,
                  live_degree, bend, twist, omega, work):
    """The spring pass of one node with its chunk's flat scratch ``work`` (see module).

    ``error_model="numpy"``: a division by zero gives inf instead of raising, so the
    loops have no exception branch (they would not vectorise); the fast path never
    uses such a value.
    """
    start = node_indptr[node]
    degree = node_indptr[node + 1] - start
    for k in range(degree):
        beam = node_beams[start + k]
        work[_e(_END, k)] = 0.0 if node_a[beam] == node else 1.0
        work[_e(_LIVE, k)] = 1.0 if alive[beam] else 0.0
        count = live_degree[node_a[beam]] + live_degree[node_b[beam]] - 2
        work[_e(_INVERSE, k)] = 1.0 / count if count > 0 else 0.0
        work[_e(_UX, k)] = -direction[beam, 0]  # original direction u = -n
        work[_e(_UY, k)] = -direction[beam, 1]
        work[_e(_UZ, k)] = -direction[beam, 2]
        work[_e(_TX, k)] = other[beam, 0]
        work[_e(_TY, k)] = other[beam, 1]
        work[_e(_TZ, k)] = other[beam, 2]
        for r in range(4):
            work[_e(_B0 + r, k)] = 1.0 if r == 0 else 0.0
            work[_e(_T0 + r, k)] = 1.0 if r == 0 else 0.0
        work[_e(_OMEGA, k)] = 0.0
    row_start = 0
    s_block = spring_indptr[node]
    while row_start < degree - 1:
        # whole rows of the pair triangle, as many as fit in a block
        row_end = row_start
        n_pairs = 0
        while row_end < degree - 1 and n_pairs + degree - 1 - row_end <= _BLOCK:
            n_pairs += degree - 1 - row_end
            row_end += 1
        _fill_pairs(work, degree, row_start, row_end, swirl, s_block)
        # flat views of the block's springs: the 2D arrays' strides are run-time
        # values (LLVM versions the vector loop on a unit stride, so it would never
        # run), and an offset spring index could be negative as far as LLVM knows
        end = s_block + n_pairs
        _fast_bending(work, n_pairs, last_cross.reshape(-1)[3 * s_block:3 * end],
                      angle0.reshape(-1)[2 * s_block:2 * end])
        if torsion:
            _fast_torsion(work, n_pairs, beta0.reshape(-1)[4 * s_block:4 * end])
        for j in range(n_pairs):
            if work[_p(_PATH, j)] == _EXACT_PATH:
                _exact_pair(torsion, work, j, s_block + j, angle0, last_cross, beta0,
                            last_delta, swirl)
        _compose_rows(work, torsion, degree, row_start, row_end)
        # the fast path's spring state
        for j in range(n_pairs):
            if work[_p(_PATH, j)] == _FAST_PATH:
                s = s_block + j
                last_cross[s, 0] = work[_p(_PX, j)]
                last_cross[s, 1] = work[_p(_PY, j)]
                last_cross[s, 2] = work[_p(_PZ, j)]
                if torsion:
                    last_delta[s, 0] = work[_p(_DIFF_C, j)]
                    last_delta[s, 1] = work[_p(_DIFF_D, j)]
        row_start = row_end
        s_block += n_pairs
    for k in range(degree):
        beam = node_beams[start + k]
        end = int(work[_e(_END, k)])
        for r in range(4):
            bend[beam, end, r] = work[_e(_B0 + r, k)]
            twist[beam, end, r] = work[_e(_T0 + r, k)]
        omega[beam, end] = work[_e(_OMEGA, k)]


@numba.njit(cache=True, fastmath=FAST, error_model="numpy", inline="always")
def _fill_pairs(work, degree, row_start, row_end, swirl, s_block):
    """Copy the beam data of the pairs of rows ``row_start`` to ``row_end`` into pair rows.

    Per row, ``pair`` and ``other`` are views starting at the row's first pair and at
    its first D end, so that the inner loops index from zero (vectorised)."""
    j0 = 0
    for kc in range(row_start, row_end):
        n = degree - 1 - kc
        pair = work[_PAIRS_START + j0:]
        other = work[kc + 1:]
        for r in range(7):
            value = work[_e(_UX + r, kc)]
            for i in range(n):
                pair[(_C + r) * _BLOCK + i] = value
                pair[(_D + r) * _BLOCK + i] = other[(_UX + r) * MAX_DEGREE + i]
        end_c = work[_e(_END, kc)]
        live_c = work[_e(_LIVE, kc)]
        for i in range(n):
            # node order (Fig. 4.11): the original's "same flow" is, for two beams
            # sharing this node, meeting by unlike ends
            pair[_SIGN * _BLOCK + i] = -1.0 if end_c != other[_END * MAX_DEGREE + i] else 1.0
            live = live_c * other[_LIVE * MAX_DEGREE + i]
            pair[_PATH * _BLOCK + i] = _FAST_PATH if live > 0.0 else _DEAD
            pair[_FIRST * _BLOCK + i] = kc
            pair[_SECOND * _BLOCK + i] = kc + 1 + i
        j0 += n
    for j in range(j0):
        work[_p(_SWIRL_C, j)] = swirl[s_block + j, 0]
        work[_p(_SWIRL_D, j)] = swirl[s_block + j, 1]


@numba.njit(cache=True, inline="always")
def _pair_directions(work, j):
    """u_C and u_D of pair ``j`` of the block, from its pair rows."""
    return (work[_p(_C, j)], work[_p(_C + 1, j)], work[_p(_C + 2, j)],
            work[_p(_D, j)], work[_p(_D + 1, j)], work[_p(_D + 2, j)])


@numba.njit(cache=True, fastmath=FAST, error_model="numpy", inline="always")
def _fast_bending(work, n_pairs, last_cross, angle0):
    """Bending rotations of the block's pairs on the fast path (branch-free, vectorised);
    flags the pairs that need the exact path. Dead pairs get identity rotations.
    ``last_cross`` and ``angle0``: flat views of the block's springs, (3 n,) and (2 n,)."""
    for j in range(n_pairs):
        ucx, ucy, ucz, udx, udy, udz = _pair_directions(work, j)
        crx = ucy * udz - ucz * udy
        cry = ucz * udx - ucx * udz
        crz = ucx * udy - ucy * udx
        dot = ucx * udx + ucy * udy + ucz * udz
        sin2 = crx * crx + cry * cry + crz * crz
        big = sin2 > PARALLEL_THRESHOLD
        side = (crx * float(last_cross[3 * j]) + cry * float(last_cross[3 * j + 1])
                + crz * float(last_cross[3 * j + 2]))
        norm = (-1.0 if side < 0.0 else 1.0) / math.sqrt(sin2 if big else 1.0)
        px = crx * norm
        py = cry * norm
        pz = crz * norm
        sin_value = crx * px + cry * py + crz * pz
        planar, ok = _small_angle(sin_value * angle0[2 * j] - dot * angle0[2 * j + 1],
                                 dot * angle0[2 * j] + sin_value * angle0[2 * j + 1])
        half_c = 0.5 * (planar * work[_p(_C + _INVERSE, j)])
        half_d = 0.5 * (-planar * work[_p(_D + _INVERSE, j)])
        # the near-parallel zone takes the exact path (its own axis and angle)
        fast = (big and ok and abs(half_c) < SMALL_HALF_ANGLE
                and abs(half_d) < SMALL_HALF_ANGLE)
        path = work[_p(_PATH, j)]
        live = path != _DEAD
        _store_small_rotation(work, _RC, j, half_c if live else 0.0, px, py, pz)
        _store_small_rotation(work, _RD, j, half_d if live else 0.0, px, py, pz)
        work[_p(_PX, j)] = px
        work[_p(_PY, j)] = py
        work[_p(_PZ, j)] = pz
        work[_p(_SIN2, j)] = sin2
        work[_p(_PATH, j)] = path if (fast or not live) else _EXACT_PATH


@numba.njit(cache=True, fastmath=FAST, error_model="numpy", inline="always")
def _fast_torsion(work, n_pairs, beta0):
    """Torsion and twist of the block's pairs on the fast path (vectorised), with the
    normal p of ``_fast_bending``; flags the pairs that need the exact path. ``beta0``:
    a flat view of the block's springs, (4 n,)."""
    for j in range(n_pairs):
        px = work[_p(_PX, j)]
        py = work[_p(_PY, j)]
        pz = work[_p(_PZ, j)]
        sin2 = work[_p(_SIN2, j)]
        ucx, ucy, ucz, udx, udy, udz = _pair_directions(work, j)
        f = work[_p(_SIGN, j)]
        cos_c, sin_c = off_plane(ucx, ucy, ucz, px, py, pz, work[_p(_C + _TX, j)],
                                 work[_p(_C + _TY, j)], work[_p(_C + _TZ, j)])
        cos_d, sin_d = off_plane(udx, udy, udz, px, py, pz, work[_p(_D + _TX, j)],
                                 work[_p(_D + _TY, j)], work[_p(_D + _TZ, j)])
        # beta_init - beta, from the stored (cos, sin) of beta_init
        minus_c, ok_c = _small_angle(sin_c * beta0[4 * j] - cos_c * beta0[4 * j + 1],
                                    cos_c * beta0[4 * j] + sin_c * beta0[4 * j + 1])
        minus_d, ok_d = _small_angle(sin_d * beta0[4 * j + 2] - cos_d * beta0[4 * j + 3],
                                    cos_d * beta0[4 * j + 2] + sin_d * beta0[4 * j + 3])
        diff_c = -minus_c
        diff_d = -minus_d
        # |diff| < 1e-3 on this path: no wrap and no swirl change can occur
        torsion_c = diff_c + f * diff_d
        torsion_d = f * torsion_c
        twist_c = (diff_c + 2.0 * math.pi * work[_p(_SWIRL_C, j)]) * sin2
        twist_d = (diff_d + 2.0 * math.pi * work[_p(_SWIRL_D, j)]) * sin2
        inverse_c = work[_p(_C + _INVERSE, j)]
        inverse_d = work[_p(_D + _INVERSE, j)]
        half_c = 0.5 * ((f * twist_c - torsion_d) * inverse_c)
        half_d = 0.5 * ((f * twist_d - torsion_c) * inverse_d)
        fast = (ok_c and ok_d and abs(half_c) < SMALL_HALF_ANGLE
                and abs(half_d) < SMALL_HALF_ANGLE)
        path = work[_p(_PATH, j)]
        live = path != _DEAD
        work[_p(_OC, j)] = 0.5 * (twist_c + torsion_c) * inverse_c if live else 0.0
        work[_p(_OD, j)] = 0.5 * (twist_d + torsion_d) * inverse_d if live else 0.0
        work[_p(_DIFF_C, j)] = diff_c
        work[_p(_DIFF_D, j)] = diff_d
        _store_small_rotation(work, _TC, j, half_c if live else 0.0, udx, udy, udz)
        _store_small_rotation(work, _TD, j, half_d if live else 0.0, ucx, ucy, ucz)
        work[_p(_PATH, j)] = path if (fast or not live) else _EXACT_PATH


@numba.njit(cache=True, fastmath=FAST, error_model="numpy", inline="always")
def _compose(ends, end_row, k, pairs, pair_row, j):
    """Quaternion of end ``k`` times that of pair ``j`` (Hamilton product: the pair's
    rotation first); ``ends``, ``pairs``: views of the scratch whose rows are
    MAX_DEGREE and _BLOCK long."""
    e = end_row * MAX_DEGREE + k
    p = pair_row * _BLOCK + j
    aw = ends[e]
    ax = ends[e + MAX_DEGREE]
    ay = ends[e + 2 * MAX_DEGREE]
    az = ends[e + 3 * MAX_DEGREE]
    bw = pairs[p]
    bx = pairs[p + _BLOCK]
    by = pairs[p + 2 * _BLOCK]
    bz = pairs[p + 3 * _BLOCK]
    ends[e] = aw * bw - ax * bx - ay * by - az * bz
    ends[e + MAX_DEGREE] = aw * bx + ax * bw + ay * bz - az * by
    ends[e + 2 * MAX_DEGREE] = aw * by - ax * bz + ay * bw + az * bx
    ends[e + 3 * MAX_DEGREE] = aw * bz + ax * by - ay * bx + az * bw


@numba.njit(cache=True, inline="always")
def _pair_quaternion(pairs, row, j):
    """The quaternion in rows ``row`` to ``row + 3`` of pair ``j`` of a pair view."""
    return (pairs[row * _BLOCK + j], pairs[(row + 1) * _BLOCK + j],
            pairs[(row + 2) * _BLOCK + j], pairs[(row + 3) * _BLOCK + j])


@numba.njit(cache=True, fastmath=FAST, error_model="numpy", inline="always")
def _compose_rows(work, torsion, degree, row_start, row_end):
    """Every beam end composes its pairs' rotations in spring order (the original's).

    Rows are taken in order: end C of row kc has received all its pairs with smaller C
    (as D) in earlier rows, so it now composes its own row in order (serial); the D ends
    of the row each get one rotation, independent of each other (vectorised).
    Dead pairs carry identity rotations, which change nothing.
    """
    j0 = 0
    for kc in range(row_start, row_end):
        n = degree - 1 - kc
        pair = work[_PAIRS_START + j0:]
        other = work[kc + 1:]
        # end C: its row's rotations in order, as two half chains kept in registers
        # (twice the instruction-level parallelism of one chain; the product is
        # associative, so only the rounding changes), bending and twist interleaved
        half = n // 2
        bend_1 = bend_2 = twist_1 = twist_2 = (1.0, 0.0, 0.0, 0.0)
        omega = work[_e(_OMEGA, kc)]
        for i in range(n - half):
            if i < half:
                bend_1 = multiply(bend_1, _pair_quaternion(pair, _RC, i))
            bend_2 = multiply(bend_2, _pair_quaternion(pair, _RC, half + i))
            if torsion:
                if i < half:
                    twist_1 = multiply(twist_1, _pair_quaternion(pair, _TC, i))
                twist_2 = multiply(twist_2, _pair_quaternion(pair, _TC, half + i))
        if torsion:
            for i in range(n):
                omega += pair[_OC * _BLOCK + i]
        bend = (work[_e(_B0, kc)], work[_e(_B0 + 1, kc)], work[_e(_B0 + 2, kc)],
                work[_e(_B0 + 3, kc)])
        twist = (work[_e(_T0, kc)], work[_e(_T0 + 1, kc)], work[_e(_T0 + 2, kc)],
                 work[_e(_T0 + 3, kc)])
        bend = multiply(multiply(bend, bend_1), bend_2)
        twist = multiply(multiply(twist, twist_1), twist_2)
        for r in range(4):
            work[_e(_B0 + r, kc)] = bend[r]
            work[_e(_T0 + r, kc)] = twist[r]
        work[_e(_OMEGA, kc)] = omega
        # the D ends: one rotation each, independent of each other
        for i in range(n):
            _compose(other, _B0, i, pair, _RD, i)
        if torsion:
            for i in range(n):
                _compose(other, _T0, i, pair, _TD, i)
                other[_OMEGA * MAX_DEGREE + i] += pair[_OD * _BLOCK + i]
        j0 += n
