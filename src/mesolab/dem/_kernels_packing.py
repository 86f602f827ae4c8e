"""Compiled random sequential addition of non-overlapping spheres (a cell list).

Candidates come from the caller's seeded generator, so the packing depends on the seed
only. Cells have a side of at least the largest diameter, so a new sphere can overlap
only spheres of its own and the 26 neighbouring cells.
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True)
def place_spheres(candidate, radius, start, lower, upper, cell, dims, capacity, cell_count,
                  cell_member, position):
    """Place spheres ``start, start+1, ...`` at the first candidates that fit.

    Parameters
    ----------
    candidate : (a, 3) float64
        Uniform draws in [0, 1): a sphere of radius r is tried at
        ``lower + r + u (upper - lower - 2 r)`` (inside the box).
    radius : (n,) float64, m
    start : int
        First sphere still to place.
    lower, upper : (3,) float64, m
        Box corners.
    cell : float, m
    dims : (3,) int64
    capacity : int
        Spheres a cell can hold (a bound from the volumes).
    cell_count : (cells,) int64, cell_member : (cells, capacity) int64
        The cell list, updated in place.
    position : (n, 3) float64
        Out: the placed centres.

    Returns
    -------
    placed, used : int
        The next sphere to place and how many candidates were consumed.
    """
    used = 0
    sphere = start
    while sphere < radius.shape[0] and used < candidate.shape[0]:
        r = radius[sphere]
        x = np.empty(3)
        c = np.empty(3, np.int64)
        for axis in range(3):
            x[axis] = lower[axis] + r + candidate[used, axis] * (upper[axis] - lower[axis] - 2 * r)
            c[axis] = min(max(int(math.floor((x[axis] - lower[axis]) / cell)), 0), dims[axis] - 1)
        used += 1
        free = True
        for a in range(max(c[0] - 1, 0), min(c[0] + 2, dims[0])):
            for b in range(max(c[1] - 1, 0), min(c[1] + 2, dims[1])):
                for d in range(max(c[2] - 1, 0), min(c[2] + 2, dims[2])):
                    linear = (a * dims[1] + b) * dims[2] + d
                    for k in range(cell_count[linear]):
                        other = cell_member[linear, k]
                        dx = x[0] - position[other, 0]
                        dy = x[1] - position[other, 1]
                        dz = x[2] - position[other, 2]
                        reach = r + radius[other]
                        if dx * dx + dy * dy + dz * dz < reach * reach:
                            free = False
                            break
                    if not free:
                        break
                if not free:
                    break
            if not free:
                break
        if free:
            linear = (c[0] * dims[1] + c[1]) * dims[2] + c[2]
            if cell_count[linear] >= capacity:        # cannot happen with a volume bound
                return -1, used
            cell_member[linear, cell_count[linear]] = sphere
            cell_count[linear] += 1
            for axis in range(3):
                position[sphere, axis] = x[axis]
            sphere += 1
    return sphere, used
