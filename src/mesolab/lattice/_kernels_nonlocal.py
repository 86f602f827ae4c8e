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
    numerator = 0.0
    denominator = 0.0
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
    if denominator > 0.0 and alive[beam]:
        return numerator / denominator
    return strain[beam]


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


@numba.njit(cache=True, parallel=True, fastmath=False)
def removal_criterion(strain, direction, alive, indptr, indices, weight, phase, eps_min,
                      eps_max, block_of, members_indptr, members, adj_indptr, adj, high,
                      low, out):  # pragma: no cover
    """The strain that decides each beam's removal: Eq. 4.20 where it could remove it.

    Eq. 4.20 is a mean of the live neighbours' strains with weights >= 0, so it lies
    between their least and largest strain. Those bounds are taken over blocks of beams
    (``high``/``low``: per block, then over each block's adjacent blocks, which hold
    every neighbour of its beams). A beam whose bounds lie inside its phase's limits
    (``eps_min``, ``-eps_max`` by phase, with a 1e-9 relative margin for the rounding of
    the mean) cannot be removed this step: it gets 0.0, a strain that removes nothing,
    and its sum is skipped. Every other beam gets exactly :func:`nonlocal_strain`'s
    value (same loop, same order), so removals, and the run, are bit-identical to it.
    Skipped are the beams far from any strain near a limit: most of the specimen before
    the peak and all of it but the fracture zone after.
    """
    n_blocks = members_indptr.shape[0] - 1
    for block in numba.prange(n_blocks):
        top = -np.inf
        bottom = np.inf
        for slot in range(members_indptr[block], members_indptr[block + 1]):
            beam = members[slot]
            if alive[beam]:
                top = max(top, strain[beam])
                bottom = min(bottom, strain[beam])
        high[block, 0] = top
        low[block, 0] = bottom
    for block in numba.prange(n_blocks):
        top = -np.inf
        bottom = np.inf
        for slot in range(adj_indptr[block], adj_indptr[block + 1]):
            top = max(top, high[adj[slot], 0])
            bottom = min(bottom, low[adj[slot], 0])
        high[block, 1] = top
        low[block, 1] = bottom
    for beam in numba.prange(strain.shape[0]):
        block = block_of[beam]
        top = high[block, 1]
        bottom = low[block, 1]
        margin = 1e-9 * max(abs(top), abs(bottom)) if top >= bottom else 0.0
        m = phase[beam]
        if top + margin < eps_min[m] and bottom - margin > -eps_max[m]:
            out[beam] = 0.0
        else:
            out[beam] = _weighted_mean(beam, strain, direction, alive, indptr, indices,
                                       weight)
