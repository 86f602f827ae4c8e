"""Projection of the aggregate structure onto the lattice: beam phases (Sect. 2.2, 4.5.2).

A beam with both nodes inside one aggregate is AGGREGATE; a beam with one node inside
an aggregate and the other in the matrix *or in another aggregate* is BOND (Sect. 2.2:
"a bond is defined as a beam that has one node inside an aggregate and other node
inside cement matrix or other aggregates"); every other beam is MATRIX.

The node -> aggregate lookup uses a uniform grid in which each aggregate is registered
in the cells its bounding box covers (CSR form); a node checks the few aggregates of its
own cell, so the cost is O(nodes + aggregates).
"""

from __future__ import annotations

import numba
import numpy as np

from mesolab.errors import InputError
from mesolab.lattice.material import AGGREGATE, BOND, MATRIX

_MAX_CELLS = 1 << 22


@numba.njit(cache=True)
def _cell_range(centre, radius, origin, cell_size, shape, low, high):
    for axis in range(3):
        low[axis] = min(max(int(np.floor((centre[axis] - radius - origin[axis]) / cell_size)),
                            0), shape[axis] - 1)
        high[axis] = min(max(int(np.floor((centre[axis] + radius - origin[axis]) / cell_size)),
                             0), shape[axis] - 1)


@numba.njit(cache=True)
def _build_cells(centres, radii, origin, cell_size, shape):
    """CSR lists of the aggregates whose bounding box touches each cell."""
    n_cells = shape[0] * shape[1] * shape[2]
    start = np.zeros(n_cells + 1, np.int64)
    low = np.zeros(3, np.int64)
    high = np.zeros(3, np.int64)
    items = np.empty(0, np.int32)
    fill = np.zeros(n_cells, np.int64)
    for pass_number in range(2):
        if pass_number == 1:
            for cell in range(n_cells):
                start[cell + 1] += start[cell]
            items = np.empty(start[n_cells], np.int32)
            fill = start[:-1].copy()
        for index in range(centres.shape[0]):
            _cell_range(centres[index], radii[index], origin, cell_size, shape, low, high)
            for i in range(low[0], high[0] + 1):
                for j in range(low[1], high[1] + 1):
                    for k in range(low[2], high[2] + 1):
                        cell = (i * shape[1] + j) * shape[2] + k
                        if pass_number == 0:
                            start[cell + 1] += 1
                        else:
                            items[fill[cell]] = index
                            fill[cell] += 1
    return start, items


@numba.njit(cache=True)
def _locate(positions, centres, radii, origin, cell_size, shape, start, items, owner):
    for node in range(positions.shape[0]):
        owner[node] = -1
        cell = 0
        outside = False
        for axis in range(3):
            position = int(np.floor((positions[node, axis] - origin[axis]) / cell_size))
            if position < 0 or position >= shape[axis]:
                outside = True
            cell = cell * shape[axis] + min(max(position, 0), shape[axis] - 1)
        if outside:
            continue
        for slot in range(start[cell], start[cell + 1]):
            index = items[slot]
            distance2 = 0.0
            for axis in range(3):
                delta = positions[node, axis] - centres[index, axis]
                distance2 += delta * delta
            if distance2 < radii[index] * radii[index]:
                owner[node] = index
                break


def aggregate_of_nodes(positions: np.ndarray, centres: np.ndarray,
                       diameters: np.ndarray) -> np.ndarray:
    """Index of the aggregate that contains each node, -1 for matrix nodes.

    Parameters
    ----------
    positions : ndarray, shape (N, 2) or (N, 3)
        Node coordinates, m. With 2D aggregates (centres of shape (n, 2)) only x, y
        are used, so a 2D lattice stored with z = 0 works as it is.
    centres : ndarray, shape (n, 2) or (n, 3)
        Aggregate centres, m.
    diameters : ndarray, shape (n,)
        Aggregate diameters, m. A node is inside when its distance to the centre is
        strictly less than D / 2.

    Returns
    -------
    ndarray of int32, shape (N,)
        When aggregates overlap (not produced by :mod:`~mesolab.specimen.aggregates`),
        a node in several gets the lowest index.
    """
    positions = np.asarray(positions, dtype=np.float64)
    centres = np.asarray(centres, dtype=np.float64)
    diameters = np.asarray(diameters, dtype=np.float64).ravel()
    if positions.ndim != 2 or positions.shape[1] not in (2, 3):
        raise InputError(f"positions must have shape (N, 2) or (N, 3) (got {positions.shape})")
    if centres.size == 0:
        return np.full(positions.shape[0], -1, dtype=np.int32)
    if centres.ndim != 2 or centres.shape[1] not in (2, 3) \
            or centres.shape[1] > positions.shape[1]:
        raise InputError(f"centres must have shape (n, 2) or (n, 3) matching positions "
                         f"{positions.shape} (got {centres.shape})")
    if diameters.shape[0] != centres.shape[0]:
        raise InputError(f"diameters must have one entry per centre ({centres.shape[0]}) "
                         f"(got {diameters.shape[0]})")
    if not np.all(diameters > 0):
        raise InputError("diameters must be > 0 m")
    dimension = centres.shape[1]
    points = np.zeros((positions.shape[0], 3))
    points[:, :dimension] = positions[:, :dimension]
    spheres = np.zeros((centres.shape[0], 3))
    spheres[:, :dimension] = centres
    radii = 0.5 * diameters
    origin = np.zeros(3)
    origin[:dimension] = (spheres[:, :dimension] - radii[:, None]).min(axis=0)
    extent = (spheres[:, :dimension] + radii[:, None]).max(axis=0) - origin[:dimension]
    # Cells of about half the median diameter keep a few candidates per node.
    cell_size = max(0.5 * float(np.median(diameters)),
                    float((np.prod(extent) / _MAX_CELLS) ** (1.0 / dimension)))
    shape = np.ones(3, dtype=np.int64)
    shape[:dimension] = np.maximum(np.ceil(extent / cell_size).astype(np.int64), 1)
    start, items = _build_cells(spheres, radii, origin, cell_size, shape)
    owner = np.empty(points.shape[0], dtype=np.int32)
    _locate(points, spheres, radii, origin, cell_size, shape, start, items, owner)
    return owner


def assign_phases(positions: np.ndarray, node_a: np.ndarray, node_b: np.ndarray,
                  centres: np.ndarray, diameters: np.ndarray) -> np.ndarray:
    """Phase of every beam from the aggregates its end nodes lie in (Sect. 2.2).

    Parameters
    ----------
    positions : ndarray, shape (N, 2) or (N, 3)
        Node coordinates, m.
    node_a, node_b : ndarray of int, shape (M,)
        End nodes of each beam.
    centres : ndarray, shape (n, 2) or (n, 3)
        Aggregate centres, m.
    diameters : ndarray, shape (n,)
        Aggregate diameters, m.

    Returns
    -------
    ndarray of int8, shape (M,)
        ``AGGREGATE`` (both nodes in the same aggregate), ``BOND`` (one node in an
        aggregate, the other in the matrix or in a different aggregate) or ``MATRIX``
        (ids from :mod:`mesolab.lattice.material`).
    """
    node_a = np.asarray(node_a)
    node_b = np.asarray(node_b)
    count = np.asarray(positions).shape[0]
    if node_a.shape != node_b.shape or node_a.ndim != 1:
        raise InputError(f"node_a and node_b must be 1D arrays of equal length "
                         f"(got {node_a.shape} and {node_b.shape})")
    if node_a.size and (min(node_a.min(), node_b.min()) < 0
                        or max(node_a.max(), node_b.max()) >= count):
        raise InputError(f"node_a, node_b must index the {count} nodes (got values outside "
                         f"[0, {count - 1}])")
    owner = aggregate_of_nodes(positions, centres, diameters)
    owner_a = owner[node_a]
    owner_b = owner[node_b]
    phase = np.full(node_a.shape[0], MATRIX, dtype=np.int8)
    phase[(owner_a >= 0) | (owner_b >= 0)] = BOND
    phase[(owner_a >= 0) & (owner_a == owner_b)] = AGGREGATE
    return phase


def phase_counts(phase: np.ndarray) -> dict[str, int]:
    """Number of matrix, aggregate and bond beams (for summaries and reports)."""
    counts = np.bincount(np.asarray(phase, dtype=np.int64), minlength=3)
    return {"matrix": int(counts[MATRIX]), "aggregate": int(counts[AGGREGATE]),
            "bond": int(counts[BOND])}
