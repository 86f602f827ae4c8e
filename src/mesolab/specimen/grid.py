"""Random lattice points on a triangular (2D) or tetrahedral (3D) grid (Sect. 4.5.1).

One point per grid node, displaced at random inside a square (cube) of side
``s = irregularity * g`` centred on the node (Fig. 4.21, and ``createNode`` of the
original code). Points within 0.3 g of a face of the box (or pushed outside it) are
projected onto that face, so every face of the specimen is flat and carries nodes that
boundary conditions can hold: the original cut the grid at the box and left ragged
edges, which made "smooth" and "rough" edges depend on the random draw.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from mesolab.errors import require

#: Points closer than this fraction of g to a face are projected onto it.
FACE_SNAP = 0.3
#: Points closer than this fraction of g to an earlier point are dropped.
MIN_SPACING = 0.25


def _axis_nodes(length: float, spacing: float) -> tuple[int, float]:
    """Number of layers and their exact spacing so that first and last lie on the faces."""
    count = max(1, int(round(length / spacing)))
    return count, length / count


def triangular_points(size: tuple[float, float], cell: float) -> np.ndarray:
    """Nodes of a regular triangular grid of side ``cell`` covering a rectangle, (N, 2) m."""
    width, height = size
    rows, dy = _axis_nodes(height, cell * np.sqrt(3.0) / 2.0)
    columns, dx = _axis_nodes(width, cell)
    points = []
    for row in range(rows + 1):
        y = row * dy
        if row % 2 == 0:
            x = np.arange(columns + 1) * dx
        else:  # staggered row; its half-cells at both ends are closed by edge nodes
            x = np.concatenate(([0.0], (np.arange(columns) + 0.5) * dx, [width]))
        points.append(np.column_stack((x, np.full_like(x, y))))
    return np.concatenate(points)


def tetrahedral_points(size: tuple[float, float, float], cell: float) -> np.ndarray:
    """Nodes of a close-packed (tetrahedral) grid of side ``cell`` covering a box, (N, 3) m.

    Triangular layers spaced ``cell*sqrt(2/3)`` apart, stacked A-B-C as in the original
    generator (``triangularBaseGrid3D``), so that every node has 12 neighbours at ``cell``.
    """
    width, depth, height = size
    layers, dz = _axis_nodes(height, cell * np.sqrt(2.0 / 3.0))
    rows, dy = _axis_nodes(depth, cell * np.sqrt(3.0) / 2.0)
    columns, dx = _axis_nodes(width, cell)
    shifts = ((0.0, 0.0), (0.5 * dx, dy / 3.0), (0.0, 2.0 * dy / 3.0))
    points = []
    for layer in range(layers + 1):
        sx, sy = shifts[layer % 3]
        for row in range(rows + 1):
            y = row * dy + sy
            x = np.arange(columns + 1) * dx + sx + (0.5 * dx if row % 2 else 0.0)
            x = x[x <= width + 1e-12 * width]
            if y > depth + 1e-12 * depth:
                continue
            points.append(np.column_stack((x, np.full_like(x, y), np.full_like(x, layer * dz))))
    return np.concatenate(points)


def random_points(size, cell: float, irregularity: float,
                  rng: np.random.Generator) -> np.ndarray:
    """Grid nodes displaced at random inside squares (cubes) of side ``irregularity*cell``.

    Parameters
    ----------
    size : sequence of 2 or 3 floats
        Specimen extent along x, y (and z), m.
    cell : float
        Grid side g, m.
    irregularity : float
        s/g, the side of the square (cube) of random placement relative to g (0: regular).
    rng : numpy.random.Generator
        Source of randomness.

    Returns
    -------
    ndarray, shape (N, dim)
        Node positions, m, all inside the closed box ``[0, size]``; nodes near a face lie on it.
    """
    size = tuple(float(v) for v in size)
    dimension = len(size)
    require(dimension in (2, 3), f"specimen.size must have 2 or 3 entries (got {len(size)})")
    require(all(v > 0 for v in size), f"specimen.size must be > 0 m (got {list(size)})")
    require(cell > 0, f"specimen.cell must be > 0 m (got {cell})")
    require(min(size) >= 2 * cell,
            f"specimen.cell must be at most half the smallest side {min(size)} m (got {cell})")
    require(0 <= irregularity <= 2,
            f"specimen.irregularity must be in [0, 2] (got {irregularity})")
    base = triangular_points(size, cell) if dimension == 2 else tetrahedral_points(size, cell)
    jitter = rng.uniform(-0.5, 0.5, size=base.shape) * irregularity * cell
    points = base + jitter
    upper = np.asarray(size)
    snap = FACE_SNAP * cell
    points = np.where(points < snap, 0.0, points)
    points = np.where(points > upper - snap, upper, points)
    return _thin(points, MIN_SPACING * cell)


def _thin(points: np.ndarray, spacing: float) -> np.ndarray:
    """Drop points closer than ``spacing`` to an earlier point.

    Projection onto the faces can bring two nodes very close (a staggered row's edge
    node and its neighbour); a beam between them would be so short that the first
    increment breaks it.
    """
    pairs = cKDTree(points).query_pairs(spacing, output_type="ndarray")
    if len(pairs) == 0:
        return points
    keep = np.ones(len(points), dtype=bool)
    for a, b in pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]:
        if keep[a] and keep[b]:
            keep[b] = False
    return points[keep]
