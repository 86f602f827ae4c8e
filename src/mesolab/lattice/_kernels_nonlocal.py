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
    count = strain.shape[0]
    dimension = direction.shape[1]
    for beam in numba.prange(count):
        numerator = 0.0
        denominator = 0.0
        for slot in range(indptr[beam], indptr[beam + 1]):
            other = indices[slot]
            if not alive[other]:
                continue
            cosine = 0.0
            for axis in range(dimension):
                cosine += direction[beam, axis] * direction[other, axis]
            factor = weight[slot] * np.abs(cosine)
            numerator += factor * strain[other]
            denominator += factor
        if denominator > 0.0 and alive[beam]:
            out[beam] = numerator / denominator
        else:
            out[beam] = strain[beam]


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
