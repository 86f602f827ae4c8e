"""Seeded random loose packings of non-overlapping spheres in a box (specimens).

Random sequential addition: spheres, largest first, are tried at uniform random
positions inside the box and kept where they overlap no sphere placed before (a cell
list finds the neighbours). Such packings are loose (solid fractions up to about 0.3);
gravity deposition or compression (:mod:`mesolab.dem.runner`) densifies them.
"""

from __future__ import annotations

import math

import numpy as np

from mesolab.dem._kernels_packing import place_spheres
from mesolab.errors import InputError


def draw_radii(count: int, radius_min: float, radius_max: float,
               rng: np.random.Generator) -> np.ndarray:
    """``count`` radii uniform in [radius_min, radius_max] [m], shape (count,)."""
    if int(count) != count or count < 1:
        raise InputError(f"packing.count must be an integer >= 1 (got {count})")
    if not 0 < radius_min <= radius_max:
        raise InputError(f"packing radii must satisfy 0 < radius_min <= radius_max (got "
                         f"{radius_min}, {radius_max})")
    return rng.uniform(radius_min, radius_max, int(count))


def random_packing(lower, upper, radius, seed: int, attempts: int = 2000) -> np.ndarray:
    """Centres of non-overlapping spheres inside the box ``[lower, upper]``.

    Parameters
    ----------
    lower, upper : (3,) array_like, m
        Box corners.
    radius : (n,) array_like, m
        The radii; placed in decreasing order (the returned centres follow the given
        order).
    seed : int
        Seed of the ``numpy.random.Generator`` of the candidate positions.
    attempts : int
        Candidates tried per sphere on average before giving up.

    Returns
    -------
    (n, 3) float64
        Centres [m]; every sphere inside the box, no two overlapping.
    """
    lower = np.asarray(lower, np.float64).reshape(3)
    upper = np.asarray(upper, np.float64).reshape(3)
    radius = np.asarray(radius, np.float64).reshape(-1)
    if radius.size == 0 or not np.all(radius > 0):
        raise InputError("packing radii must be > 0 m")
    if not np.all(upper - lower > 2 * radius.max()):
        raise InputError(f"packing box {(upper - lower).tolist()} m must exceed the largest "
                         f"diameter {2 * radius.max()} m along every axis")
    order = np.argsort(-radius, kind="stable")
    sorted_radius = np.ascontiguousarray(radius[order])
    cell = 2.0 * float(sorted_radius[0])
    dims = np.maximum(np.floor((upper - lower) / cell).astype(np.int64), 1)
    cell = float(np.max((upper - lower) / dims))        # cells cover the box exactly
    small = float(sorted_radius[-1])
    # spheres of radius >= small with centres in a cube of side `cell` lie inside the
    # cube grown by `small`: their volumes bound how many fit
    capacity = int(math.ceil((cell + 2 * small) ** 3 / (4.0 / 3.0 * math.pi * small**3))) + 1
    cells = int(np.prod(dims))
    cell_count = np.zeros(cells, np.int64)
    cell_member = np.zeros((cells, capacity), np.int64)
    position = np.zeros((radius.size, 3))
    rng = np.random.default_rng(seed)
    placed, tried = 0, 0
    budget = attempts * radius.size
    while placed < radius.size and tried < budget:
        batch = rng.random((min(max(1024, 4 * (radius.size - placed)), budget - tried), 3))
        placed, used = place_spheres(batch, sorted_radius, placed, lower, upper, cell, dims,
                                     capacity, cell_count, cell_member, position)
        if placed < 0:
            raise RuntimeError("packing cell overflow (capacity bound violated)")
        tried += used
    if placed < radius.size:
        raise InputError(f"packing: only {placed} of {radius.size} spheres fit in the box "
                         f"{(upper - lower).tolist()} m after {tried} tries; enlarge the box "
                         "or reduce packing.count")
    result = np.empty_like(position)
    result[order] = position
    return result
