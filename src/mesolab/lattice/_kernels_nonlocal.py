"""Compiled kernel of the non-local beam strain (Sect. 4.6, Eq. 4.20).

Gather form: every beam sums over its own CSR neighbour list and writes only its own
entry, so the result is bit-identical for any number of threads.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, parallel=True, fastmath=False)
def nonlocal_strain(strain, direction, alive, indptr, indices, weight, out):  # pragma: no cover
    """Eq. 4.20 for every beam k: sum_i w_ki e_i |cos a_ki| / sum_i w_ki |cos a_ki|.

    Parameters
    ----------
    strain : float64[M]
        Local beam strains.
    direction : float64[M, 2 or 3]
        Current unit directions of the beams (|cos a_ki| = |n_k . n_i|).
    alive : bool[M]
        Only live beams contribute.
    indptr, indices : int64[M + 1], int32[nnz]
        CSR neighbour lists (each beam's list contains the beam itself).
    weight : float64[nnz]
        w(r_ki) d_i of every listed pair.
    out : float64[M]
        Non-local strains; a beam whose neighbourhood has no weight (dead, or every
        neighbour perpendicular) keeps its local strain.
    """
    for beam in numba.prange(strain.shape[0]):
        out[beam] = _weighted_mean(beam, strain, direction, alive, indptr, indices, weight)


@numba.njit(cache=True, inline="always")
def _weighted_mean(beam, strain, direction, alive, indptr, indices, weight):  # pragma: no cover
    """Eq. 4.20 for one beam (its local strain when its neighbourhood has no weight)."""
    value, _, _ = _weighted_sums(beam, strain, direction, alive, indptr, indices, weight)
    return value


@numba.njit(cache=True, inline="always")
def _weighted_sums(beam, strain, direction, alive, indptr, indices, weight):  # pragma: no cover
    """Eq. 4.20 for one beam with its denominator sum_i w_ki |cos a_ki| and the plain
    weight sum_i w_ki over the live neighbours (the local strain and 0.0, 0.0 where the
    mean is not taken: a dead beam, or no weight). The mean is formed exactly as in
    every other caller."""
    numerator = 0.0
    denominator = 0.0
    weight_sum = 0.0
    for slot in range(indptr[beam], indptr[beam + 1]):
        other = indices[slot]
        if not alive[other]:
            continue
        cosine = 0.0
        for axis in range(direction.shape[1]):
            cosine += direction[beam, axis] * direction[other, axis]
        factor = weight[slot] * np.abs(cosine)
        numerator += factor * strain[other]
        denominator += factor
        weight_sum += weight[slot]
    if denominator > 0.0 and alive[beam]:
        return numerator / denominator, denominator, weight_sum
    return strain[beam], 0.0, 0.0


@numba.njit(cache=True)
def csr_from_pairs(first, second, count):  # pragma: no cover
    """Symmetric CSR lists (self included, each row sorted) from unordered pairs i < j.

    A counting sort, O(M + pairs), instead of a global sort of all pairs.
    """
    indptr = np.zeros(count + 1, np.int64)
    for index in range(count):
        indptr[index + 1] = 1
    for slot in range(first.shape[0]):
        indptr[first[slot] + 1] += 1
        indptr[second[slot] + 1] += 1
    for index in range(count):
        indptr[index + 1] += indptr[index]
    indices = np.empty(indptr[count], np.int32)
    fill = indptr[:-1].copy()
    for index in range(count):
        indices[fill[index]] = index
        fill[index] += 1
    for slot in range(first.shape[0]):
        a = first[slot]
        b = second[slot]
        indices[fill[a]] = b
        fill[a] += 1
        indices[fill[b]] = a
        fill[b] += 1
    for index in range(count):
        indices[indptr[index]:indptr[index + 1]].sort()
    return indptr, indices


@numba.njit(cache=True, parallel=True)
def pair_weights(centres, length, indptr, indices, length_scale):  # pragma: no cover
    """w(r_ki) d_i of every CSR pair, Eq. 4.21 (gather: row by row)."""
    weight = np.empty(indices.shape[0])
    norm = 1.0 / (length_scale * np.sqrt(np.pi))
    dimension = centres.shape[1]
    for beam in numba.prange(indptr.shape[0] - 1):
        for slot in range(indptr[beam], indptr[beam + 1]):
            other = indices[slot]
            distance2 = 0.0
            for axis in range(dimension):
                delta = centres[beam, axis] - centres[other, axis]
                distance2 += delta * delta
            weight[slot] = norm * np.exp(-distance2 / (length_scale * length_scale)) \
                * length[other]
    return weight


@numba.njit(cache=True)
def block_adjacency(block_of, n_blocks, indptr, indices):  # pragma: no cover
    """Members of each block and the blocks adjacent to it, both as CSR.

    Returns ``members_indptr, members`` (the beams of each block) and ``adj_indptr,
    adj``: the blocks holding a neighbour of some beam of the block (sorted, the block
    itself included). Built from the neighbour lists, so they cover them by
    construction, whatever the blocks' shape.
    """
    mark = np.full(n_blocks, -1, np.int64)
    members_indptr = np.zeros(n_blocks + 1, np.int64)
    for beam in range(block_of.shape[0]):
        members_indptr[block_of[beam] + 1] += 1
    for block in range(n_blocks):
        members_indptr[block + 1] += members_indptr[block]
    members = np.empty(block_of.shape[0], np.int64)
    fill = members_indptr[:-1].copy()
    for beam in range(block_of.shape[0]):
        members[fill[block_of[beam]]] = beam
        fill[block_of[beam]] += 1
    # two passes over the same loops: count each block's row, then fill it
    adj_indptr = np.zeros(n_blocks + 1, np.int64)
    adj = np.empty(0, np.int64)
    for fill_pass in range(2):
        mark[:] = -1
        for block in range(n_blocks):
            count = 0
            start = adj_indptr[block]
            for slot in range(members_indptr[block], members_indptr[block + 1]):
                beam = members[slot]
                for pair in range(indptr[beam], indptr[beam + 1]):
                    other = block_of[indices[pair]]
                    if mark[other] != block:
                        mark[other] = block
                        if fill_pass == 1:
                            adj[start + count] = other
                        count += 1
            if fill_pass == 0:
                adj_indptr[block + 1] = adj_indptr[block] + count
            else:
                adj[start:start + count].sort()
        if fill_pass == 0:
            adj = np.empty(adj_indptr[n_blocks], np.int64)
    return members_indptr, members, adj_indptr, adj


#: columns of the per-beam memo of :func:`removal_criterion`: the last exact Eq. 4.20
#: value, its denominator sum w |cos|, the plain weight sum, the drifts (rise and fall
#: of the strains, turn of the directions, since the snapshot) and the largest and least
#: strain of the adjacent blocks when it was taken, and the weight of the neighbours
#: removed since
(MEMO_VALUE, MEMO_DENOMINATOR, MEMO_WEIGHT, MEMO_RISE, MEMO_FALL, MEMO_TURN, MEMO_TOP,
 MEMO_BOTTOM, MEMO_REMOVED) = range(MEMO_COLUMNS := 9)
#: entries of ``control``: a snapshot is due, the share of the live beams summed in one
#: step above which it is, the rounding allowance of a computed |cos|, the number of
#: beams summed in the last call (a diagnostic)
CONTROL_REFRESH, CONTROL_FRACTION, CONTROL_ROUNDING, CONTROL_SUMMED = range(
    CONTROL_ENTRIES := 4)


@numba.njit(cache=True, parallel=True, fastmath=False)
def removal_criterion(strain, direction, alive, length, indptr, indices, weight, phase,
                      eps_min,
                      eps_max, block_of, members_indptr, members, adj_indptr, adj, high,
                      low, memo, memo_valid, snapshot_strain, snapshot_direction,
                      alive_seen, block_drift, control, out):  # pragma: no cover
    """The strain that decides each beam's removal: Eq. 4.20 where it could remove it.

    A beam gets exactly :func:`nonlocal_strain`'s value (same loop, same order) unless
    one of two bounds shows that value inside its phase's limits (``eps_min``,
    ``-eps_max`` by phase, with a 1e-9 relative margin for rounding); then it gets 0.0,
    a strain that removes nothing, and its sum is skipped. So removals, and the run,
    are bit-identical to summing every beam.

    1. **Space.** Eq. 4.20 is a mean of the live neighbours' strains with weights >= 0,
       so it lies between their least and largest strain. Those bounds are taken over
       blocks of beams (``high``/``low``: per block, then over each block's adjacent
       blocks, which hold every neighbour of its beams). This skips the beams far from
       any strain near a limit: most of the specimen early on and all of it but the
       fracture zone after the crack.
    2. **Time.** Where (1) fails (in a random lattice from about a third of the peak
       strain on: some beam of every neighbourhood is near a limit), the beam's last
       exact value m, taken at step t, bounds the present one. With e, f the strains and
       factors w |cos| at t and e', f' now (f'_j = 0 for a neighbour j removed since,
       whose e'_j is taken as e_j), m'' = sum f e' / sum f differs from m by at most the
       largest change e'_i - e_i of a live neighbour, and the present mean
       m' = sum f' e' / sum f' from m'' by at most sum |f' - f| * spread / sum f', the
       spread covering the neighbours' strains now and at t. |f'_i - f_i| <= 2 r w_i
       for a live neighbour (|cos| moves by at most the two directions' turns r) and
       <= w_ij for a removed one. The changes are measured against a snapshot of every
       strain and direction (``snapshot_*``): e'_i - e_i <= rise now + fall at t, and
       r <= turn now + turn at t, each the largest over the beam's adjacent blocks
       (``block_drift``), with a rounding allowance for the computed |cos|
       (``control``). A removed beam j is listed by exactly the beams in its own
       (symmetric) list; each adds w_ij = w_ji d_j / d_i (the weights hold the initial
       ``length`` of the listed beam) to its memo (``alive_seen`` tells which beams were
       removed since the last call). When more than ``control[CONTROL_FRACTION]`` of the
       beams had to be summed, the next call takes a new snapshot and sums every beam
       once, so the drifts start again from zero.

    The memo (``memo``, ``memo_valid``) persists between calls and steps; a fresh one
    (all invalid, as after a restart) only costs one full sum.
    """
    n_beams = strain.shape[0]
    n_blocks = members_indptr.shape[0] - 1
    rounding = control[CONTROL_ROUNDING]
    # removals since the last call: the beams that list a removed one add its weight
    # (a hair more: the removed factor w |cos| may exceed w by the rounding of a
    # computed |cos|, and the length ratio rounds); its own memo goes
    for beam in range(n_beams):
        if alive_seen[beam] and not alive[beam]:
            for slot in range(indptr[beam], indptr[beam + 1]):
                other = indices[slot]
                memo[other, MEMO_REMOVED] += weight[slot] * (length[beam] / length[other]) \
                    * (1.0 + rounding + 1e-12)
            memo_valid[beam] = 0
            alive_seen[beam] = False
    refresh = control[CONTROL_REFRESH] != 0.0
    if refresh:
        for beam in numba.prange(n_beams):
            snapshot_strain[beam] = strain[beam]
            for axis in range(direction.shape[1]):
                snapshot_direction[beam, axis] = direction[beam, axis]
            memo_valid[beam] = 0
        control[CONTROL_REFRESH] = 0.0
    for block in numba.prange(n_blocks):
        top = -np.inf
        bottom = np.inf
        rise = 0.0
        fall = 0.0
        turn = 0.0
        for slot in range(members_indptr[block], members_indptr[block + 1]):
            beam = members[slot]
            if alive[beam]:
                top = max(top, strain[beam])
                bottom = min(bottom, strain[beam])
                change = strain[beam] - snapshot_strain[beam]
                rise = max(rise, change)
                fall = max(fall, -change)
                moved = 0.0
                for axis in range(direction.shape[1]):
                    delta = direction[beam, axis] - snapshot_direction[beam, axis]
                    moved += delta * delta
                turn = max(turn, moved)
        high[block, 0] = top
        low[block, 0] = bottom
        block_drift[block, 0] = rise
        block_drift[block, 1] = fall
        block_drift[block, 2] = np.sqrt(turn)
    for block in numba.prange(n_blocks):
        top = -np.inf
        bottom = np.inf
        rise = 0.0
        fall = 0.0
        turn = 0.0
        for slot in range(adj_indptr[block], adj_indptr[block + 1]):
            other = adj[slot]
            top = max(top, high[other, 0])
            bottom = min(bottom, low[other, 0])
            rise = max(rise, block_drift[other, 0])
            fall = max(fall, block_drift[other, 1])
            turn = max(turn, block_drift[other, 2])
        high[block, 1] = top
        low[block, 1] = bottom
        block_drift[block, 3] = rise
        block_drift[block, 4] = fall
        block_drift[block, 5] = turn
    summed = 0
    for beam in numba.prange(n_beams):
        block = block_of[beam]
        top = high[block, 1]
        bottom = low[block, 1]
        margin = 1e-9 * max(abs(top), abs(bottom)) if top >= bottom else 0.0
        m = phase[beam]
        skip = top + margin < eps_min[m] and bottom - margin > -eps_max[m]
        if not skip and memo_valid[beam] != 0 and top >= bottom:
            rise = block_drift[block, 3] + memo[beam, MEMO_FALL]
            fall = block_drift[block, 4] + memo[beam, MEMO_RISE]
            factor = 2.0 * (block_drift[block, 5] + memo[beam, MEMO_TURN] + rounding) \
                * memo[beam, MEMO_WEIGHT] + memo[beam, MEMO_REMOVED]
            rest = memo[beam, MEMO_DENOMINATOR] - factor
            if rest > 0.0:
                spread = max(top, memo[beam, MEMO_TOP]) - min(bottom, memo[beam, MEMO_BOTTOM])
                reweighting = factor * spread / rest
                value = memo[beam, MEMO_VALUE]
                margin = 1e-9 * (abs(value) + rise + fall + spread)
                skip = (value + rise + reweighting + margin < eps_min[m]
                        and value - fall - reweighting - margin > -eps_max[m])
        if skip:
            out[beam] = 0.0
        else:
            value, denominator, weight_sum = _weighted_sums(beam, strain, direction, alive,
                                                            indptr, indices, weight)
            out[beam] = value
            summed += 1
            if denominator > 0.0:
                memo[beam, MEMO_VALUE] = value
                memo[beam, MEMO_DENOMINATOR] = denominator
                memo[beam, MEMO_WEIGHT] = weight_sum
                memo[beam, MEMO_RISE] = block_drift[block, 3]
                memo[beam, MEMO_FALL] = block_drift[block, 4]
                memo[beam, MEMO_TURN] = block_drift[block, 5]
                memo[beam, MEMO_TOP] = top
                memo[beam, MEMO_BOTTOM] = bottom
                memo[beam, MEMO_REMOVED] = 0.0
                memo_valid[beam] = 1
            else:
                memo_valid[beam] = 0
    control[CONTROL_SUMMED] = summed
    # (a snapshot's own call sums every beam the blocks do not skip: no new one from it)
    if not refresh and summed > control[CONTROL_FRACTION] * n_beams:
        control[CONTROL_REFRESH] = 1.0
