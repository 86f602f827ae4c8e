"""Random placement of aggregates, largest first (Sect. 2.2, Eq. 2.4, Sect. 4.5.2).

Circles (2D) or spheres (3D) are dropped at random points of the specimen, largest
first; a candidate is accepted when its centre is farther than ``1.1 (D1 + D2) / 2``
from every placed centre (Eq. 2.4) and it lies inside the specimen with the same margin
(centre at least ``1.1 D / 2`` from every face: the face acts like a mirror neighbour of
equal size, so no aggregate touches the boundary, where the lattice has its loaded
nodes). Each particle gets a bounded number of attempts; a particle that does not fit is
skipped, smaller ones still try.

Neighbour tests use a uniform grid in which every placed particle is registered in all
cells its largest exclusion zone (radius ``1.1 D_j``: the candidate is never larger,
because of the ordering) overlaps, so a candidate checks the few particles of the one
cell its centre falls in: O(1) per attempt, no all-pairs search. The loop is compiled
with Numba and draws from the caller's :class:`numpy.random.Generator`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numba
import numpy as np
from pydantic import Field, field_validator, model_validator

from mesolab.config import Strict
from mesolab.errors import InputError
from mesolab.specimen.grading import D_MIN_DEFAULT, aggregate_diameters, make_grading, measure

#: Spacing factor of Eq. 2.4.
SPACING = 1.1
_MAX_CELLS = 1 << 21


class AggregatesConfig(Strict):
    """Scenario table ``[aggregates]``: keyword arguments of :func:`generate_aggregates`.

    Attributes
    ----------
    grading : str or list of (size m, passing %)
        Preset name (``"sand"``, ``"gravel"``, ``"fig5.17"``, ``"fig5.18"``),
        ``"fuller"``, ``"walraven"``, or a sieve table.
    fraction : float
        Target area (2D) / volume (3D) fraction of discretised aggregate, (0, 0.75].
    d_min, d_max : float
        Smallest and largest diameter, m; d_max defaults to the grading's top size
        (required for ``"fuller"`` / ``"walraven"``).
    seed : int
        Seed of the generator that draws diameters and positions.
    max_attempts : int
        Random positions tried per particle before it is skipped.
    margin : float
        Centres at least ``margin D / 2`` from every face (1.1: Eq. 2.4 against the face;
        1.0: just inside).
    tolerance : float
        Largest accepted shortfall of the reached fraction below the target (absolute).
    """

    grading: str | list[tuple[float, float]] = "fuller"
    fraction: float = Field(0.4, gt=0, le=0.75)
    d_min: float = Field(D_MIN_DEFAULT, gt=0)
    d_max: float | None = Field(None, gt=0)
    seed: int = Field(0, ge=0)
    max_attempts: int = Field(20000, ge=1)
    margin: float = Field(SPACING, ge=0)
    tolerance: float = Field(0.01, ge=0, lt=1)

    @field_validator("grading")
    @classmethod
    def _known_grading(cls, value: str | list[tuple[float, float]]
                       ) -> str | list[tuple[float, float]]:
        try:
            make_grading(value, 1.0 if value in ("fuller", "walraven") else None)
        except InputError as error:
            raise ValueError(str(error)) from None
        return value

    @model_validator(mode="after")
    def _sizes(self) -> AggregatesConfig:
        if self.grading in ("fuller", "walraven") and self.d_max is None:
            raise ValueError(f"d_max is required for grading {self.grading!r}")
        if self.d_max is not None and self.d_max <= self.d_min:
            raise ValueError(f"d_max must be > d_min = {self.d_min} m (got {self.d_max})")
        return self


@dataclass(frozen=True)
class Aggregates:
    """Placed aggregates.

    Attributes
    ----------
    centres : ndarray, shape (n, dimension)
        Centres, m.
    diameters : ndarray, shape (n,)
        Diameters, m, largest first.
    fraction : float
        Area (2D) / volume (3D) fraction reached.
    target : float
        Fraction asked for (NaN when none was given).
    size : tuple of float
        Specimen size, m.
    skipped : int
        Number of particles of the input list that did not fit.
    """

    centres: np.ndarray
    diameters: np.ndarray
    fraction: float
    target: float
    size: tuple[float, ...]
    skipped: int

    @property
    def dimension(self) -> int:
        """2 or 3."""
        return len(self.size)


@numba.njit(cache=True)
def _stamp(index, centres, diameters, spacing, cell_size, shape,
           cell_count, cell_items):
    """Register particle ``index`` in every cell its exclusion box covers.

    Returns False when a cell is full (the caller grows the table and re-stamps).
    """
    reach = spacing * diameters[index]
    low = np.zeros(3, np.int64)
    high = np.zeros(3, np.int64)
    for axis in range(3):
        low[axis] = max(int(np.floor((centres[index, axis] - reach) / cell_size)), 0)
        high[axis] = min(int(np.floor((centres[index, axis] + reach) / cell_size)),
                         shape[axis] - 1)
    capacity = cell_items.shape[1]
    fits = True
    for i in range(low[0], high[0] + 1):
        for j in range(low[1], high[1] + 1):
            for k in range(low[2], high[2] + 1):
                cell = (i * shape[1] + j) * shape[2] + k
                if cell_count[cell] < capacity:
                    cell_items[cell, cell_count[cell]] = index
                    cell_count[cell] += 1
                else:
                    fits = False
    return fits


@numba.njit(cache=True)
def _place(start, diameters, box, dimension, spacing, margin, cell_size, shape,
           max_attempts, rng, centres, placed, cell_count, cell_items):
    """Place particles ``start..n-1`` (largest first); stop early on a full cell.

    Returns the index of the next particle to place (n when done) and whether the
    cell table overflowed while stamping the particle before it.
    """
    n = diameters.shape[0]
    candidate = np.zeros(3)
    for index in range(start, n):
        diameter = diameters[index]
        half = margin * 0.5 * diameter
        free = True
        for axis in range(dimension):
            if box[axis] - 2.0 * half <= 0.0:
                free = False
        if not free:
            continue
        for _ in range(max_attempts):
            for axis in range(dimension):
                candidate[axis] = half + rng.random() * (box[axis] - 2.0 * half)
            cell = 0
            for axis in range(3):
                position = min(int(candidate[axis] / cell_size), shape[axis] - 1)
                cell = cell * shape[axis] + position
            accepted = True
            for slot in range(cell_count[cell]):
                other = cell_items[cell, slot]
                limit = spacing * 0.5 * (diameter + diameters[other])
                distance2 = 0.0
                for axis in range(dimension):
                    delta = candidate[axis] - centres[other, axis]
                    distance2 += delta * delta
                if distance2 <= limit * limit:
                    accepted = False
                    break
            if accepted:
                for axis in range(3):
                    centres[index, axis] = candidate[axis]
                placed[index] = True
                if not _stamp(index, centres, diameters, spacing, cell_size,
                              shape, cell_count, cell_items):
                    return index + 1, True
                break
    return n, False


def place_aggregates(diameters: np.ndarray, size: Sequence[float], rng: np.random.Generator,
                     target: float | None = None, spacing: float = SPACING,
                     margin: float = SPACING, max_attempts: int = 20000,
                     tolerance: float = 0.01) -> Aggregates:
    """Place circles (2D) / spheres (3D) at random, largest first (Eq. 2.4).

    Parameters
    ----------
    diameters : array_like, shape (n,)
        Diameters, m (sorted here, largest first).
    size : sequence of 2 or 3 floats
        Specimen size, m; the specimen spans [0, size[i]] on axis i.
    rng : numpy.random.Generator
        Source of the random positions.
    target : float, optional
        Target fraction; when given, a reached fraction below ``target - tolerance``
        raises :class:`InputError`.
    spacing : float
        Factor of Eq. 2.4: centres farther apart than ``spacing (D1 + D2) / 2``.
    margin : float
        Centres at least ``margin D / 2`` from every face.
    max_attempts : int
        Random positions tried per particle before it is skipped.
    tolerance : float
        Accepted absolute shortfall of the fraction reached.

    Returns
    -------
    Aggregates
        Only the placed particles, largest first.
    """
    box = np.asarray(size, dtype=np.float64)
    if box.ndim != 1 or box.size not in (2, 3) or not np.all(box > 0):
        raise InputError(f"size must be 2 or 3 positive lengths in m (got {list(size)!r})")
    dimension = int(box.size)
    diameters = np.sort(np.asarray(diameters, dtype=np.float64).ravel())[::-1].copy()
    if diameters.size and not (np.all(np.isfinite(diameters)) and diameters[-1] > 0):
        raise InputError("diameters must be positive and finite, m")
    if spacing < 1.0:
        raise InputError(f"spacing must be >= 1 so aggregates do not overlap (got {spacing})")
    if margin < 0:
        raise InputError(f"margin must be >= 0 (got {margin})")
    if max_attempts < 1:
        raise InputError(f"max_attempts must be >= 1 (got {max_attempts})")
    n = diameters.size
    volume = float(np.prod(box))
    box3 = np.zeros(3)
    box3[:dimension] = box
    # Cells about the smallest diameter, but not more than _MAX_CELLS in all.
    smallest = diameters[-1] if n else float(box.min())
    cell_size = max(smallest, (volume / _MAX_CELLS) ** (1.0 / dimension))
    shape = np.ones(3, dtype=np.int64)
    shape[:dimension] = np.maximum(np.ceil(box / cell_size).astype(np.int64), 1)
    cell_count = np.zeros(int(np.prod(shape)), dtype=np.int32)
    cell_items = np.empty((cell_count.size, 16), dtype=np.int32)
    centres = np.zeros((n, 3))
    placed = np.zeros(n, dtype=np.bool_)
    start = 0
    while start < n:
        start, overflow = _place(start, diameters, box3, dimension, float(spacing),
                                 float(margin), cell_size, shape, int(max_attempts), rng,
                                 centres, placed, cell_count, cell_items)
        if overflow:
            # Grow the per-cell table and re-register every particle placed so far.
            cell_items = np.empty((cell_count.size, 2 * cell_items.shape[1]), dtype=np.int32)
            cell_count[:] = 0
            for index in np.flatnonzero(placed):
                _stamp(index, centres, diameters, float(spacing), cell_size,
                       shape, cell_count, cell_items)
    reached = float(measure(diameters[placed], dimension).sum() / volume)
    result = Aggregates(np.ascontiguousarray(centres[placed, :dimension]),
                        diameters[placed], reached,
                        float("nan") if target is None else float(target),
                        tuple(float(v) for v in box), int(n - placed.sum()))
    if target is not None and reached < target - tolerance:
        kind = "area" if dimension == 2 else "volume"
        raise InputError(
            f"aggregates.fraction: target {kind} fraction {target:.4g} cannot be reached in a "
            f"{' x '.join(f'{v:g}' for v in box)} m specimen with spacing {spacing} "
            f"(Eq. 2.4): placement reached {reached:.4g}, {result.skipped} of {n} "
            f"aggregates did not fit in {max_attempts} attempts each")
    return result


def generate_aggregates(size: Sequence[float], grading: str | Sequence[Sequence[float]]
                        = "fuller", fraction: float = 0.4, d_min: float = D_MIN_DEFAULT,
                        d_max: float | None = None, seed: int = 0, max_attempts: int = 20000,
                        margin: float = SPACING, tolerance: float = 0.01,
                        rng: np.random.Generator | None = None) -> Aggregates:
    """Diameters from a grading curve, placed at random (Sect. 4.5.2).

    The keyword arguments are those of :class:`AggregatesConfig` (scenario table
    ``[aggregates]``): ``generate_aggregates(size, **config.model_dump())``.

    Parameters
    ----------
    size : sequence of 2 or 3 floats
        Specimen size, m.
    grading, fraction, d_min, d_max, max_attempts, margin, tolerance
        See :class:`AggregatesConfig`, :func:`~mesolab.specimen.grading.aggregate_diameters`
        and :func:`place_aggregates`.
    seed : int
        Seed of ``numpy.random.default_rng`` when ``rng`` is not given.
    rng : numpy.random.Generator, optional
        Generator used instead of ``seed``.

    Returns
    -------
    Aggregates

    Raises
    ------
    InputError
        When the fraction reached is below ``fraction - tolerance``.
    """
    if not 0.0 < fraction < 1.0:
        raise InputError(f"aggregates.fraction must be in (0, 1) (got {fraction!r})")
    generator = np.random.default_rng(seed) if rng is None else rng
    diameters = aggregate_diameters(grading, size, fraction, generator, d_min=d_min,
                                    d_max=d_max)
    return place_aggregates(diameters, size, generator, target=fraction, margin=margin,
                            max_attempts=max_attempts, tolerance=tolerance)
