"""Connecting lattice points into beams (Sect. 4.5.1, Table 4.5).

Two methods, as in the thesis:

* ``delaunay``: the edges of the Delaunay triangulation (tetrahedralisation in 3D);
* ``grid``: every pair of points closer than ``r_max``, accepted only if it makes an
  angle larger than ``min_angle`` with every beam already accepted at either end
  (``checkMinimumAngle`` of the original code). Candidates are visited shortest first, a
  deterministic order the original left to the container.
"""

from __future__ import annotations

import numba
import numpy as np
from scipy.spatial import Delaunay, cKDTree

from mesolab.errors import InputError, require


def _unique_edges(simplices: np.ndarray) -> np.ndarray:
    corners = simplices.shape[1]
    pairs = [simplices[:, [a, b]] for a in range(corners) for b in range(a + 1, corners)]
    edges = np.sort(np.concatenate(pairs), axis=1)
    return np.unique(edges, axis=0)


def delaunay_beams(points: np.ndarray, max_length: float | None = None) -> np.ndarray:
    """Beams along the edges of the Delaunay triangulation of ``points``.

    Parameters
    ----------
    points : ndarray, shape (N, dim)
        Node positions, m.
    max_length : float, optional
        Edges longer than this (m) are dropped: flat faces of the box make Qhull add
        sliver simplices whose long edges are not meaningful beams.

    Returns
    -------
    ndarray of int32, shape (B, 2)
        Node indices of each beam, smaller index first, sorted.
    """
    try:
        triangulation = Delaunay(points, qhull_options="Qbb Qc Qz Q12")
    except Exception as error:  # Qhull raises its own error types
        raise InputError(f"specimen: Delaunay triangulation failed ({error})") from None
    edges = _unique_edges(triangulation.simplices)
    if max_length is not None:
        length = np.linalg.norm(points[edges[:, 1]] - points[edges[:, 0]], axis=1)
        edges = edges[length <= max_length]
    return edges.astype(np.int32)


@numba.njit(cache=True)
def _filter_min_angle(points, candidates, n_nodes, cos_limit, max_degree):
    # Accepted beams per node, as unit vectors pointing away from the node.
    degree = np.zeros(n_nodes, dtype=np.int64)
    directions = np.zeros((n_nodes, max_degree, points.shape[1]))
    accepted = np.zeros(candidates.shape[0], dtype=np.bool_)
    dim = points.shape[1]
    for c in range(candidates.shape[0]):
        a = candidates[c, 0]
        b = candidates[c, 1]
        vector = points[b] - points[a]
        norm = np.sqrt(np.sum(vector * vector))
        vector = vector / norm
        ok = degree[a] < max_degree and degree[b] < max_degree
        for k in range(degree[a]):
            if not ok:
                break
            dot = 0.0
            for d in range(dim):
                dot += directions[a, k, d] * vector[d]
            if dot > cos_limit:
                ok = False
        for k in range(degree[b]):
            if not ok:
                break
            dot = 0.0
            for d in range(dim):
                dot -= directions[b, k, d] * vector[d]
            if dot > cos_limit:
                ok = False
        if ok:
            accepted[c] = True
            directions[a, degree[a]] = vector
            directions[b, degree[b]] = -vector
            degree[a] += 1
            degree[b] += 1
    return accepted


def proximity_beams(points: np.ndarray, r_max: float, min_angle_deg: float) -> np.ndarray:
    """Beams between points closer than ``r_max`` keeping a minimum angle at each node.

    Parameters
    ----------
    points : ndarray, shape (N, dim)
        Node positions, m.
    r_max : float
        Maximum beam length, m (the thesis uses 1.9 g - 2 g).
    min_angle_deg : float
        Minimum angle between two beams meeting at a node, degrees (thesis: 20).

    Returns
    -------
    ndarray of int32, shape (B, 2)
        Node indices of each beam, smaller index first.
    """
    require(r_max > 0, f"specimen.r_max must be > 0 (got {r_max})")
    require(0 <= min_angle_deg < 90,
            f"specimen.min_angle must be in [0, 90) degrees (got {min_angle_deg})")
    tree = cKDTree(points)
    candidates = tree.query_pairs(r_max, output_type="ndarray").astype(np.int64)
    if len(candidates) == 0:
        raise InputError(f"specimen.r_max {r_max} m connects no points; use a larger r_max")
    candidates.sort(axis=1)
    length = np.linalg.norm(points[candidates[:, 1]] - points[candidates[:, 0]], axis=1)
    order = np.lexsort((candidates[:, 1], candidates[:, 0], length))
    candidates = candidates[order]
    max_degree = int(np.bincount(candidates.ravel(), minlength=len(points)).max())
    accepted = _filter_min_angle(points, candidates, len(points),
                                 np.cos(np.radians(min_angle_deg)), max_degree)
    edges = candidates[accepted]
    edges = edges[np.lexsort((edges[:, 1], edges[:, 0]))]
    return edges.astype(np.int32)
