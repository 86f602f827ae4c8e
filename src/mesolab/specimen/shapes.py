"""Notches and other geometric cuts of a lattice (Sect. 4.5.1, 5.1).

A notch is an axis-aligned box; every beam whose segment passes through its interior is
removed, and nodes left without beams are dropped.
"""

from __future__ import annotations

import numpy as np


def segments_cross_box(start: np.ndarray, end: np.ndarray, lower: np.ndarray,
                       upper: np.ndarray) -> np.ndarray:
    """Whether each segment ``start -> end`` passes through the open box ``(lower, upper)``.

    Slab clipping (Liang-Barsky): the segment's parameter interval inside every slab is
    intersected; a non-empty open interval means the segment enters the box.

    Parameters
    ----------
    start, end : ndarray, shape (B, dim)
        Segment end points, m.
    lower, upper : ndarray, shape (dim,)
        Box corners, m.

    Returns
    -------
    ndarray of bool, shape (B,)
    """
    t_enter = np.zeros(len(start))
    t_leave = np.ones(len(start))
    delta = end - start
    for axis in range(start.shape[1]):
        d = delta[:, axis]
        s = start[:, axis]
        with np.errstate(divide="ignore", invalid="ignore"):
            t1 = (lower[axis] - s) / d
            t2 = (upper[axis] - s) / d
        parallel = np.abs(d) < 1e-300
        inside = (s > lower[axis]) & (s < upper[axis])
        lo = np.where(parallel, np.where(inside, -np.inf, np.inf), np.minimum(t1, t2))
        hi = np.where(parallel, np.where(inside, np.inf, -np.inf), np.maximum(t1, t2))
        t_enter = np.maximum(t_enter, lo)
        t_leave = np.minimum(t_leave, hi)
    return t_leave - t_enter > 1e-12


def remove_beams_in_boxes(points: np.ndarray, beams: np.ndarray,
                          boxes: list[tuple[np.ndarray, np.ndarray]]) -> np.ndarray:
    """Beams that do not pass through any of the ``boxes`` (list of (lower, upper))."""
    keep = np.ones(len(beams), dtype=bool)
    for lower, upper in boxes:
        keep &= ~segments_cross_box(points[beams[:, 0]], points[beams[:, 1]],
                                    np.asarray(lower, float), np.asarray(upper, float))
    return beams[keep]


def drop_orphan_nodes(points: np.ndarray, beams: np.ndarray,
                      *extra: np.ndarray) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    """Remove nodes that belong to no beam and renumber the beams' node indices.

    ``extra`` per-node arrays are filtered alongside the points.
    """
    used = np.zeros(len(points), dtype=bool)
    used[beams.ravel()] = True
    new_index = np.cumsum(used) - 1
    return (points[used], new_index[beams].astype(np.int32),
            [array[used] for array in extra])
