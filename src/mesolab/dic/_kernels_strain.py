"""Compiled kernel of the strain computation: local least-squares plane fits.

Private module; the public entry point is :func:`mesolab.dic.strain.compute_strain`.
Each grid point gathers its own window of neighbours (no scatter), so results do not
depend on the thread count.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, parallel=True)
def plane_fit_gradients(u, v, spacing, half_window, min_points, gradients):
    """Displacement gradients by plane fits u ~ a + b dx + c dy over a window.

    Parameters
    ----------
    u, v : (ny, nx) float64
        Displacements (px) on a regular grid; NaN marks a failed point (skipped).
    spacing : float
        Grid step (px).
    half_window : int
        The window is (2*half_window + 1)^2 grid points centred on each point.
    min_points : int
        Fewer valid neighbours than this (or a degenerate layout) gives NaN.
    gradients : (ny, nx, 4) float64
        Receives du/dx, du/dy, dv/dx, dv/dy (dimensionless).
    """
    ny, nx = u.shape
    for j in numba.prange(ny):
        for i in range(nx):
            for q in range(4):
                gradients[j, i, q] = np.nan
            if np.isnan(u[j, i]) or np.isnan(v[j, i]):
                continue
            # Normal equations of the 3-parameter plane in local coordinates.
            s0 = 0.0
            sx = 0.0
            sy = 0.0
            sxx = 0.0
            sxy = 0.0
            syy = 0.0
            su = 0.0
            sux = 0.0
            suy = 0.0
            sv = 0.0
            svx = 0.0
            svy = 0.0
            for jj in range(max(0, j - half_window), min(ny, j + half_window + 1)):
                for ii in range(max(0, i - half_window), min(nx, i + half_window + 1)):
                    uu = u[jj, ii]
                    vv = v[jj, ii]
                    if np.isnan(uu) or np.isnan(vv):
                        continue
                    dx = (ii - i) * spacing
                    dy = (jj - j) * spacing
                    s0 += 1.0
                    sx += dx
                    sy += dy
                    sxx += dx * dx
                    sxy += dx * dy
                    syy += dy * dy
                    su += uu
                    sux += uu * dx
                    suy += uu * dy
                    sv += vv
                    svx += vv * dx
                    svy += vv * dy
            if s0 < min_points:
                continue
            # Solve [[s0 sx sy][sx sxx sxy][sy sxy syy]] (a b c) = rhs by Cramer's rule.
            det = (s0 * (sxx * syy - sxy * sxy) - sx * (sx * syy - sxy * sy)
                   + sy * (sx * sxy - sxx * sy))
            scale = s0 * (sxx * syy + 1e-300)
            if abs(det) <= 1e-9 * abs(scale):
                continue
            for q in range(2):
                r0 = su if q == 0 else sv
                r1 = sux if q == 0 else svx
                r2 = suy if q == 0 else svy
                db = (s0 * (r1 * syy - sxy * r2) - r0 * (sx * syy - sxy * sy)
                      + sy * (sx * r2 - r1 * sy))
                dc = (s0 * (sxx * r2 - r1 * sxy) - sx * (sx * r2 - r1 * sy)
                      + r0 * (sx * sxy - sxx * sy))
                gradients[j, i, 2 * q] = db / det
                gradients[j, i, 2 * q + 1] = dc / det
