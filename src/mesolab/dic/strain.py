"""Strain from a displacement grid: plane fits (virtual strain gauge) and Eq. 3.7.

The displacement gradients at each grid point come from least-squares planes fitted to
u and v over a window of ``window x window`` grid points. The virtual strain gauge
(iDICs Good Practices Guide) of that choice is
``L_VSG = (window - 1) * step + subset`` px; it is reported with every strain field.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mesolab.dic._kernels_strain import plane_fit_gradients
from mesolab.errors import InputError

MEASURES = ("small", "green-lagrange")


@dataclass
class StrainField:
    """Strain components on the displacement grid (dimensionless).

    ``exy`` is the tensorial shear strain (half the engineering shear). ``gauge`` is the
    virtual strain gauge size in px; ``window`` the fit window in grid points.
    """

    exx: np.ndarray
    eyy: np.ndarray
    exy: np.ndarray
    gradients: np.ndarray
    measure: str
    window: int
    gauge: float


def gauge_size(window: int, step: int, subset: int) -> int:
    """Virtual strain gauge size ``(window - 1) * step + subset`` in px."""
    return (window - 1) * step + subset


def displacement_gradients(u: np.ndarray, v: np.ndarray, step: float, window: int = 5,
                           min_fraction: float = 1.0 / 3.0) -> np.ndarray:
    """Gradients (du/dx, du/dy, dv/dx, dv/dy) by local plane fits, shape (ny, nx, 4).

    Points whose window holds fewer than ``min_fraction`` of its points valid (not NaN)
    get NaN, as do failed points themselves: a strain is never made up from too few data.
    """
    if not (isinstance(window, (int, np.integer)) and window >= 3 and window % 2 == 1):
        raise InputError(f"--window must be an odd integer >= 3 grid points (got {window})")
    if not step > 0:
        raise InputError(f"step must be > 0 px (got {step})")
    u = np.ascontiguousarray(u, dtype=np.float64)
    v = np.ascontiguousarray(v, dtype=np.float64)
    if u.shape != v.shape or u.ndim != 2:
        raise InputError(f"u and v must be 2-D grids of one shape (got {u.shape}, {v.shape})")
    half = window // 2
    min_points = max(3, int(np.ceil(min_fraction * window * window)))
    gradients = np.empty(u.shape + (4,))
    plane_fit_gradients(u, v, float(step), half, min_points, gradients)
    return gradients


def compute_strain(u: np.ndarray, v: np.ndarray, step: int, subset: int, window: int = 5,
                   measure: str = "small") -> StrainField:
    """Strain field from displacements on a grid of spacing ``step`` px.

    Parameters
    ----------
    u, v : (ny, nx) arrays
        Displacements (px); NaN marks failed points.
    step, subset : int
        Grid step and subset size (px), for the gauge size.
    window : int
        Plane-fit window in grid points (odd; 5 gives a 5x5 fit).
    measure : {"small", "green-lagrange"}
        Small strain ``exx = du/dx, eyy = dv/dy, exy = (du/dy + dv/dx)/2`` or
        Green–Lagrange ``E = (F^T F - I)/2`` with ``F = I + grad u``.
    """
    if measure not in MEASURES:
        raise InputError(f"--strain must be one of {', '.join(MEASURES)} (got {measure!r})")
    g = displacement_gradients(u, v, step, window)
    ux, uy, vx, vy = g[..., 0], g[..., 1], g[..., 2], g[..., 3]
    if measure == "small":
        exx, eyy, exy = ux, vy, 0.5 * (uy + vx)
    else:
        exx = ux + 0.5 * (ux * ux + vx * vx)
        eyy = vy + 0.5 * (uy * uy + vy * vy)
        exy = 0.5 * (uy + vx + ux * uy + vx * vy)
    return StrainField(exx=exx, eyy=eyy, exy=exy, gradients=g, measure=measure,
                       window=int(window), gauge=float(gauge_size(window, step, subset)))


@dataclass
class LocalizedZone:
    """Localized zone along a line (Eq. 3.7): ``elongation = integral of strain``."""

    width: float        # px (or the unit of the positions), where strain >= threshold
    elongation: float   # Delta L = sum(eps * d), same unit as the positions
    mean_strain: float  # elongation / width
    start: float
    end: float


def localized_zone_width(position: np.ndarray, strain: np.ndarray,
                         fraction: float = 0.5, background: float | None = None) -> LocalizedZone:
    """Width of a localized zone along a line and its elongation by Eq. 3.7.

    The zone is the contiguous run around the strain maximum where the strain exceeds
    ``background + fraction * (max - background)``; its ends are found by linear
    interpolation between samples. The elongation ``Delta L = integral eps dl ~ sum eps d``
    (Eq. 3.7) is integrated by the trapezoidal rule over the zone, after subtracting the
    background strain (median of the line unless given).

    Parameters
    ----------
    position : (n,) increasing positions along the line (px or mm).
    strain : (n,) strain samples; NaN samples are dropped.
    """
    position = np.asarray(position, dtype=np.float64)
    strain = np.asarray(strain, dtype=np.float64)
    if position.shape != strain.shape or position.ndim != 1:
        raise InputError(f"position and strain must be 1-D of one length (got {position.shape}, {strain.shape})")
    if not 0.0 < fraction < 1.0:
        raise InputError(f"fraction must be in (0, 1) (got {fraction})")
    keep = np.isfinite(strain) & np.isfinite(position)
    position, strain = position[keep], strain[keep]
    if position.size < 3:
        raise InputError(f"strain line must have >= 3 finite samples (got {position.size})")
    base = float(np.median(strain)) if background is None else float(background)
    excess = strain - base
    peak = int(np.argmax(excess))
    level = fraction * excess[peak]
    if excess[peak] <= 0:
        return LocalizedZone(0.0, 0.0, 0.0, float(position[peak]), float(position[peak]))
    lo = peak
    while lo > 0 and excess[lo - 1] >= level:
        lo -= 1
    hi = peak
    while hi < position.size - 1 and excess[hi + 1] >= level:
        hi += 1

    def crossing(a: int, b: int) -> float:
        # linear interpolation of the level crossing between samples a and b
        ea, eb = excess[a], excess[b]
        t = (level - ea) / (eb - ea) if eb != ea else 0.5
        return float(position[a] + t * (position[b] - position[a]))

    start = crossing(lo - 1, lo) if lo > 0 else float(position[lo])
    end = crossing(hi + 1, hi) if hi < position.size - 1 else float(position[hi])
    inside = (position >= start) & (position <= end)
    xs = np.concatenate(([start], position[inside], [end]))
    es = np.interp(xs, position, excess)
    elongation = float(np.sum(0.5 * (es[1:] + es[:-1]) * np.diff(xs)))  # trapezoidal rule
    width = end - start
    return LocalizedZone(width=width, elongation=elongation,
                         mean_strain=elongation / width if width > 0 else 0.0,
                         start=start, end=end)
