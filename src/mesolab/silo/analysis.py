"""Measurements on silo flow: flow type by region, discharge rate, kinematic spreading,
density spectra and the angle of repose (thesis Sect. A.3, A.5; REFERENCES.md silo
section)."""

from __future__ import annotations

import numpy as np

#: a silo flows as mass flow when at least this fraction of the near-wall fill has moved
#: once a third of the fill has been discharged (EN 1991-4's "all material in motion")
MASS_FLOW_WALL_FRACTION = 0.8


def moved_fractions(flow: np.ndarray, regions: dict[str, np.ndarray]) -> dict[str, float | None]:
    """Fraction of each region's cells through which at least one particle moved.

    A region without cells (``hopper_wall`` of a flat-bottomed bin, ``wall`` of a silo
    narrower than a third of its width) has no fraction: None, not 0, which would read
    as a stagnant zone.
    """
    return {name: (float(np.count_nonzero(flow[mask] > 0) / np.count_nonzero(mask))
                   if mask.any() else None)
            for name, mask in regions.items()}


def flow_type(fractions: dict[str, float | None]) -> str:
    """``"mass"`` when the near-wall fill moved (fraction >= 0.8), else ``"funnel"``;
    ``"undetermined"`` when the silo has no near-wall region."""
    wall = fractions.get("wall")
    if wall is None:
        return "undetermined"
    return "mass" if wall >= MASS_FLOW_WALL_FRACTION else "funnel"


def discharge_rate(steps: np.ndarray, discharged: np.ndarray, initial: int,
                   window: tuple[float, float] = (0.2, 0.6)) -> dict[str, float]:
    """Mean discharge rate (particles/step) in the middle of the discharge (Fig. A.13).

    Parameters
    ----------
    steps, discharged : arrays
        Record steps and cumulative discharged particles.
    initial : int
        Particles at the start.
    window : (float, float)
        Fractions of ``initial`` discharged that delimit the middle of the discharge.

    Returns
    -------
    dict
        ``rate`` (slope of a straight-line fit), ``relative_spread`` (standard deviation
        of the rate over four equal sub-windows divided by the rate) and
        ``linearity_r2``.
    """
    steps = np.asarray(steps, dtype=np.float64)
    discharged = np.asarray(discharged, dtype=np.float64)
    inside = (discharged >= window[0] * initial) & (discharged <= window[1] * initial)
    if np.count_nonzero(inside) < 8:
        return {"rate": float("nan"), "relative_spread": float("nan"), "linearity_r2": float("nan")}
    x, y = steps[inside], discharged[inside]
    slope, intercept = np.polyfit(x, y, 1)
    residual = y - (slope * x + intercept)
    r2 = 1.0 - residual.var() / y.var() if y.var() > 0 else 1.0
    parts = np.array_split(np.arange(x.size), 4)
    rates = [(y[p[-1]] - y[p[0]]) / (x[p[-1]] - x[p[0]]) for p in parts if x[p[-1]] > x[p[0]]]
    spread = float(np.std(rates) / slope) if slope > 0 else float("nan")
    return {"rate": float(slope), "relative_spread": spread, "linearity_r2": float(r2)}


def kinematic_fit(flow: np.ndarray, x: np.ndarray, height: np.ndarray,
                  rows: np.ndarray) -> dict[str, float]:
    """Fit the kinematic model to the mean vertical velocity above a point outlet.

    The number of particles that moved into each cell is proportional to the mean
    downward velocity there. The kinematic model (Nedderman & Tuzun 1979) predicts a
    Gaussian profile across x of variance ``2 B z`` at height z above the outlet.

    Parameters
    ----------
    flow : ndarray (rows, columns)
        Particle arrivals per cell (2D).
    x, height : ndarray like ``flow``
        Cell-centre coordinates, m.
    rows : int array
        Row indices to use (away from the outlet and the free surface).

    Returns
    -------
    dict
        ``diffusion_length`` B (m) from the slope of variance against height,
        ``exponent`` of width against height (0.5 for the kinematic model),
        ``heights`` and ``variances`` of the profiles (m, m^2).
    """
    variances, heights = [], []
    for row in rows:
        weight = flow[row].astype(np.float64)
        total = weight.sum()
        if total <= 0:
            continue
        mean = (weight * x[row]).sum() / total
        variances.append(float((weight * (x[row] - mean) ** 2).sum() / total))
        heights.append(float(height[row, 0]))
    heights, variances = np.array(heights), np.array(variances)
    slope, _ = np.polyfit(heights, variances, 1)
    exponent, _ = np.polyfit(np.log(heights), np.log(np.sqrt(variances)), 1)
    return {"diffusion_length": float(slope / 2.0), "exponent": float(exponent),
            "heights": heights.tolist(), "variances": variances.tolist()}


def density_spectrum(density: np.ndarray, spacing: float = 1.0) -> dict[str, object]:
    """Time-averaged power spectrum of density along a channel (Sect. A.5, Fig. A.42).

    Parameters
    ----------
    density : ndarray (times, positions)
        Particles per site averaged across the channel, one profile per record.

    Returns
    -------
    dict
        ``wavenumber`` (1/m), ``power``, the fitted log-log ``slope`` of power against
        wavenumber over the lower half of the spectrum, and ``variance`` of the density
        along the channel (mean over time).
    """
    density = np.asarray(density, dtype=np.float64)
    fluctuation = density - density.mean(axis=1, keepdims=True)
    power = (np.abs(np.fft.rfft(fluctuation, axis=1)) ** 2).mean(axis=0) / density.shape[1]
    wavenumber = np.fft.rfftfreq(density.shape[1], d=spacing)
    band = slice(1, max(3, wavenumber.size // 2))
    slope = np.polyfit(np.log(wavenumber[band]), np.log(power[band] + 1e-300), 1)[0]
    return {"wavenumber": wavenumber.tolist(), "power": power.tolist(), "slope": float(slope),
            "variance": float(fluctuation.var(axis=1).mean())}


def repose_angle(surface: np.ndarray, spacing: float, row_spacing: float,
                 fraction: tuple[float, float] = (0.25, 0.85)) -> float:
    """Angle of repose (degrees) of a heap from its surface height per column.

    Straight lines are fitted to both flanks between ``fraction`` of the heap height
    (excluding the rounded top and the tail); the angle is the mean of the two slopes.
    """
    surface = np.asarray(surface, dtype=np.float64) * row_spacing
    x = np.arange(surface.size) * spacing
    top = surface.max()
    if top <= 0:
        return 0.0
    peak = int(np.argmax(surface))
    angles = []
    for flank in (slice(0, peak + 1), slice(peak, surface.size)):
        h, xs = surface[flank], x[flank]
        keep = (h >= fraction[0] * top) & (h <= fraction[1] * top)
        if np.count_nonzero(keep) >= 3:
            angles.append(abs(np.degrees(np.arctan(np.polyfit(xs[keep], h[keep], 1)[0]))))
    return float(np.mean(angles)) if angles else float("nan")
