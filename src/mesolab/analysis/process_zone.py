"""Width of the fracture process zone from a strain map (Sect. 3.5, Eq. 3.7; Sect. 5.7).

The thesis reads the zone width off DIC strain maps of the surface (Figs. 3.20-3.24,
6-7 mm before failure) and checks it against a gauge through Eq. 3.7,
``Delta L = integral of eps dl ~ sum eps d``, with d the spacing of the measuring
points. Here, along every grid line perpendicular to the crack, the zone is the
contiguous stretch around the line's strain peak where the strain is at least
``threshold`` times that peak; its width is measured with linear interpolation of the
threshold crossings, so it is not quantised to the grid spacing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mesolab.errors import InputError


@dataclass(frozen=True)
class ProcessZone:
    """Process-zone widths along the lines of a strain map.

    Attributes
    ----------
    widths : ndarray, shape (lines,)
        Width on every line, m (NaN where the line has no positive peak).
    centres : ndarray, shape (lines,)
        Position of the peak along each line, m from the first grid point.
    opening : ndarray, shape (lines,)
        Eq. 3.7 on each line: sum of strain times spacing over the zone, m.
    width : float
        Median of the finite widths, m.
    """

    widths: np.ndarray
    centres: np.ndarray
    opening: np.ndarray
    width: float


def process_zone_width(strain: np.ndarray, spacing: float, threshold: float = 0.5,
                       crack_axis: int = 0) -> ProcessZone:
    """Process-zone width across a crack in a strain map on a regular grid.

    Parameters
    ----------
    strain : ndarray, shape (rows, columns)
        Strain normal to the crack (e.g. the horizontal strain above a notch).
    spacing : float
        Grid spacing (distance between measuring points), m.
    threshold : float
        Fraction (0, 1) of each line's peak that bounds the zone (0.5: full width at
        half maximum).
    crack_axis : int
        Array axis along which the crack runs: 0 when it crosses rows (a vertical crack
        in an image, lines are rows), 1 when it runs along a row.

    Returns
    -------
    ProcessZone
    """
    strain = np.asarray(strain, dtype=np.float64)
    if strain.ndim != 2 or min(strain.shape) < 1:
        raise InputError(f"strain must be a 2D grid (got shape {strain.shape})")
    if not spacing > 0:
        raise InputError(f"spacing must be > 0 m (got {spacing!r})")
    if not 0.0 < threshold < 1.0:
        raise InputError(f"threshold must be in (0, 1) (got {threshold!r})")
    if crack_axis not in (0, 1):
        raise InputError(f"crack_axis must be 0 or 1 (got {crack_axis!r})")
    lines = strain if crack_axis == 0 else strain.T
    widths = np.full(lines.shape[0], np.nan)
    centres = np.full(lines.shape[0], np.nan)
    opening = np.full(lines.shape[0], np.nan)
    for row, profile in enumerate(lines):
        if not np.any(np.isfinite(profile)):
            continue
        values = np.where(np.isfinite(profile), profile, -np.inf)
        peak_index = int(np.argmax(values))
        peak = values[peak_index]
        if not peak > 0:
            continue
        level = threshold * peak
        left = peak_index
        while left > 0 and values[left - 1] >= level:
            left -= 1
        right = peak_index
        while right < values.size - 1 and values[right + 1] >= level:
            right += 1
        # Sub-grid crossing points; at the grid's ends the zone stops at the last point.
        start = float(left)
        if left > 0:
            start = left - (values[left] - level) / (values[left] - values[left - 1])
        stop = float(right)
        if right < values.size - 1:
            stop = right + (values[right] - level) / (values[right] - values[right + 1])
        widths[row] = (stop - start) * spacing
        centres[row] = peak_index * spacing
        opening[row] = float(np.sum(values[left:right + 1])) * spacing
    finite = widths[np.isfinite(widths)]
    width = float(np.median(finite)) if finite.size else float("nan")
    return ProcessZone(widths, centres, opening, width)


def integrated_opening(strain: np.ndarray, spacing: float, axis: int = -1) -> np.ndarray:
    """Eq. 3.7: Delta L = sum of strain times point spacing along ``axis``, m."""
    if not spacing > 0:
        raise InputError(f"spacing must be > 0 m (got {spacing!r})")
    return np.nansum(np.asarray(strain, dtype=np.float64), axis=axis) * spacing
