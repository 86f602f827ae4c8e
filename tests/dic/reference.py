"""Plain NumPy/Python references that the compiled DIC kernels are checked against."""

from __future__ import annotations

import numpy as np
from scipy import ndimage


def subset(image, x, y, half):
    return image[y - half:y + half + 1, x - half:x + half + 1].astype(float)


def pearson(a, b):
    """Eq. 3.3 in its textbook two-pass form."""
    a = a.ravel() - a.mean()
    b = b.ravel() - b.mean()
    return float(np.sum(a * b) / np.sqrt(np.sum(a * a) * np.sum(b * b)))


def r1(a, b):
    """Eq. 3.2."""
    return float(np.sum(a * b) ** 2 / (np.sum(a * a) * np.sum(b * b)))


def spline36(a):
    a = np.abs(np.asarray(a, dtype=float))
    out = np.zeros_like(a)
    m = a < 1
    out[m] = ((13 / 11 * a[m] - 453 / 209) * a[m] - 3 / 209) * a[m] + 1
    m = (a >= 1) & (a < 2)
    t = a[m] - 1
    out[m] = ((-6 / 11 * t + 270 / 209) * t - 156 / 209) * t
    m = (a >= 2) & (a < 3)
    t = a[m] - 2
    out[m] = ((1 / 11 * t - 45 / 209) * t + 26 / 209) * t
    return out


def sinc256(a):
    a = np.abs(np.asarray(a, dtype=float))
    return np.where(a < 8, np.sinc(a) * np.sinc(a / 8), 0.0)


def interpolate_plane(plane, ox, oy, kernel):
    """Value of the interpolated correlation plane at offset (ox, oy) from its centre."""
    p = plane.shape[0] // 2
    lags = np.arange(-p, p + 1)
    w = spline36 if kernel == "spline36" else sinc256
    return float(w(oy - lags) @ plane @ w(ox - lags))


def brute_peak(plane, kernel, resolution=0.002):
    """Maximum of the interpolated plane by exhaustive search on a 1/500 lattice near the
    best 0.01 px point of a 0.01 px scan (enough to check the nested search)."""
    grid = np.arange(-1.0, 1.0 + 1e-9, 0.02)
    values = [[interpolate_plane(plane, x, y, kernel) for x in grid] for y in grid]
    j, i = np.unravel_index(np.argmax(values), (grid.size, grid.size))
    fine = np.arange(-0.03, 0.03 + 1e-9, resolution)
    best, bx, by = -np.inf, 0.0, 0.0
    for y in grid[j] + fine:
        for x in grid[i] + fine:
            v = interpolate_plane(plane, x, y, kernel)
            if v > best:
                best, bx, by = v, x, y
    return bx, by, best


def bspline(image, xs, ys):
    """Bicubic B-spline interpolation by SciPy (mirror boundaries)."""
    return ndimage.map_coordinates(np.asarray(image, float), [ys, xs], order=3, mode="mirror")


def icgn_point(reference, deformed, x0, y0, half, guess, iterations=40, tolerance=1e-6):
    """A readable IC-GN (ZNSSD, affine) with SciPy interpolation; returns p and ZNCC."""
    dy, dx = np.mgrid[-half:half + 1, -half:half + 1]
    dx, dy = dx.ravel().astype(float), dy.ravel().astype(float)
    coeff = ndimage.spline_filter(np.asarray(reference, float), order=3, mode="mirror")
    f = subset(reference, x0, y0, half).ravel()
    # Gradients of the reference B-spline at the pixel centres.
    eps = 1e-4
    xs, ys = x0 + dx, y0 + dy
    fx = (ndimage.map_coordinates(coeff, [ys, xs + eps], order=3, mode="mirror", prefilter=False)
          - ndimage.map_coordinates(coeff, [ys, xs - eps], order=3, mode="mirror",
                                    prefilter=False)) / (2 * eps)
    fy = (ndimage.map_coordinates(coeff, [ys + eps, xs], order=3, mode="mirror", prefilter=False)
          - ndimage.map_coordinates(coeff, [ys - eps, xs], order=3, mode="mirror",
                                    prefilter=False)) / (2 * eps)
    jac = np.column_stack([fx, fx * dx, fx * dy, fy, fy * dx, fy * dy])
    hess = jac.T @ jac
    fc = f - f.mean()
    p = np.array(guess, dtype=float)
    zncc = np.nan
    for _ in range(iterations):
        u, ux, uy, v, vx, vy = p
        g = bspline(deformed, x0 + dx + u + ux * dx + uy * dy, y0 + dy + v + vx * dx + vy * dy)
        gc = g - g.mean()
        r = fc - np.linalg.norm(fc) / np.linalg.norm(gc) * gc
        zncc = 1 - 0.5 * np.sum(r * r) / np.sum(fc * fc)
        dp = -np.linalg.solve(hess, jac.T @ r)
        warp = np.array([[1 + p[1], p[2], p[0]], [p[4], 1 + p[5], p[3]], [0, 0, 1]])
        dwarp = np.array([[1 + dp[1], dp[2], dp[0]], [dp[4], 1 + dp[5], dp[3]], [0, 0, 1]])
        w = warp @ np.linalg.inv(dwarp)
        p = np.array([w[0, 2], w[0, 0] - 1, w[0, 1], w[1, 2], w[1, 0], w[1, 1] - 1])
        if np.linalg.norm(dp) < tolerance:
            break
    return p, zncc


def plane_fit(u, v, step, half_window, min_points):
    """Gradients (ux, uy, vx, vy) by numpy least squares, NaN-aware."""
    ny, nx = u.shape
    out = np.full((ny, nx, 4), np.nan)
    for j in range(ny):
        for i in range(nx):
            if np.isnan(u[j, i]) or np.isnan(v[j, i]):
                continue
            rows = []
            for jj in range(max(0, j - half_window), min(ny, j + half_window + 1)):
                for ii in range(max(0, i - half_window), min(nx, i + half_window + 1)):
                    if np.isfinite(u[jj, ii]) and np.isfinite(v[jj, ii]):
                        rows.append(((ii - i) * step, (jj - j) * step, u[jj, ii], v[jj, ii]))
            if len(rows) < min_points:
                continue
            a = np.array(rows)
            design = np.column_stack([np.ones(len(a)), a[:, 0], a[:, 1]])
            cu = np.linalg.lstsq(design, a[:, 2], rcond=None)[0]
            cv = np.linalg.lstsq(design, a[:, 3], rcond=None)[0]
            out[j, i] = (cu[1], cu[2], cv[1], cv[2])
    return out
