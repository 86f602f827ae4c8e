"""Points of interest and the displacement field they carry.

A grid of subset centres with spacing ``step`` px covers the region of interest (ROI),
so that every square subset of ``subset`` px (odd) lies inside it (Sect. 3.2, Fig. 3.1).
The ROI is the pixel rectangle ``x0 <= x < x1``, ``y0 <= y < y1`` (x = column, y = row).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from mesolab.dic import flags as flag_codes
from mesolab.errors import InputError


def check_subset(subset) -> int:
    """Validate a subset size: an odd integer >= 5 px."""
    if isinstance(subset, bool) or not isinstance(subset, (int, np.integer)) or subset < 5 \
            or subset % 2 == 0:
        raise InputError(f"--subset must be an odd integer >= 5 px (got {subset})")
    return int(subset)


def check_step(step) -> int:
    """Validate a grid step: an integer >= 1 px."""
    if isinstance(step, bool) or not isinstance(step, (int, np.integer)) or step < 1:
        raise InputError(f"--step must be an integer >= 1 px (got {step})")
    return int(step)


def parse_roi(text: str) -> tuple[int, int, int, int]:
    """Parse ``"x0,y0,x1,y1"`` (px, integers) into a tuple."""
    parts = str(text).split(",")
    try:
        values = tuple(int(p) for p in parts)
    except ValueError:
        values = ()
    if len(values) != 4:
        raise InputError(f"--roi must be four integers x0,y0,x1,y1 px (got {text!r})")
    return values  # type: ignore[return-value]


@dataclass
class Grid:
    """Subset centres ``xs`` (nx,) and ``ys`` (ny,) in px (integers)."""

    xs: np.ndarray
    ys: np.ndarray
    subset: int
    step: int
    roi: tuple[int, int, int, int]

    @property
    def shape(self) -> tuple[int, int]:
        return (self.ys.size, self.xs.size)

    @property
    def half(self) -> int:
        return self.subset // 2

    def points(self) -> tuple[np.ndarray, np.ndarray]:
        """Flattened centre coordinates (x, y), row-major, int64."""
        gx, gy = np.meshgrid(self.xs, self.ys)
        return gx.ravel().astype(np.int64), gy.ravel().astype(np.int64)


def make_grid(image_shape: tuple[int, int], subset: int, step: int,
              roi: tuple[int, int, int, int] | None = None) -> Grid:
    """Grid of subset centres over ``roi`` (the whole image by default).

    Raises
    ------
    InputError
        For a bad subset or step, an ROI outside the image, or a subset larger than it.
    """
    subset = check_subset(subset)
    step = check_step(step)
    height, width = int(image_shape[0]), int(image_shape[1])
    if roi is None:
        roi = (0, 0, width, height)
    x0, y0, x1, y1 = (int(r) for r in roi)
    if not (0 <= x0 < x1 <= width and 0 <= y0 < y1 <= height):
        raise InputError(f"--roi must satisfy 0 <= x0 < x1 <= {width} and 0 <= y0 < y1 <= "
                         f"{height} px (got {x0},{y0},{x1},{y1})")
    if subset > min(x1 - x0, y1 - y0):
        raise InputError(f"--subset must fit the region of interest of {x1 - x0}x{y1 - y0} px "
                         f"(got {subset})")
    half = subset // 2
    xs = np.arange(x0 + half, x1 - half, step, dtype=np.int64)
    ys = np.arange(y0 + half, y1 - half, step, dtype=np.int64)
    # Centre the points in the ROI so that the margins left and right are equal.
    xs += (x1 - half - 1 - xs[-1]) // 2
    ys += (y1 - half - 1 - ys[-1]) // 2
    return Grid(xs=xs, ys=ys, subset=subset, step=step, roi=(x0, y0, x1, y1))


@dataclass
class DisplacementField:
    """Displacements at the grid points (px) with per-point diagnostics.

    Attributes
    ----------
    grid : Grid
    u, v : (ny, nx) float64
        Displacement (px); NaN where the point failed (``flags != 0``).
    parameters : (ny, nx, 6) float64
        Shape-function parameters (u, du/dx, du/dy, v, dv/dx, dv/dy); for the thesis
        method only translations, gradients NaN.
    quality : (ny, nx) float64
        Correlation at the match: ZNCC for IC-GN, the criterion value (R2 or R1) for the
        thesis method.
    flags : (ny, nx) int8
        :mod:`mesolab.dic.flags` codes; 0 is a good point.
    iterations : (ny, nx) int32
        Gauss–Newton iterations (0 for the thesis method).
    """

    grid: Grid
    u: np.ndarray
    v: np.ndarray
    parameters: np.ndarray
    quality: np.ndarray
    flags: np.ndarray
    iterations: np.ndarray
    method: str
    info: dict = field(default_factory=dict)

    @property
    def x(self) -> np.ndarray:
        return np.broadcast_to(self.grid.xs[None, :], self.grid.shape).astype(np.float64)

    @property
    def y(self) -> np.ndarray:
        return np.broadcast_to(self.grid.ys[:, None], self.grid.shape).astype(np.float64)

    def valid(self) -> np.ndarray:
        """Boolean mask of good points."""
        return self.flags == flag_codes.OK

    def flag_counts(self) -> dict[str, int]:
        return flag_codes.count(self.flags)
