"""Compiled IC-GN kernels: bicubic B-spline interpolation and per-subset Gauss–Newton.

Private module. The public entry point is :func:`mesolab.dic.icgn.correlate_icgn`, which
validates its input. Every kernel here loops over points of interest with ``prange``
and writes only that point's own output slots (gather, no races), so results do not
depend on the thread count.

Parameter vector of the first-order (affine) shape function, per point::

    p = (u, du/dx, du/dy, v, dv/dx, dv/dy)

and the warp of a subset pixel at local offset (dx, dy) from the subset centre is
``x' = x0 + dx + u + ux*dx + uy*dy``, ``y' = y0 + dy + v + vx*dx + vy*dy``.
"""

from __future__ import annotations

import math

import numba
import numpy as np

# Per-point flags shared with the thesis method (see mesolab.dic.flags).
FLAG_OK = 0
FLAG_NOT_CONVERGED = 1
FLAG_LOW_CORRELATION = 2
FLAG_OUTSIDE = 3
FLAG_NO_TEXTURE = 4
FLAG_DIVERGED = 5
FLAG_SEARCH_EDGE = 6
FLAG_NO_GUESS = 7


# Reassociation lets LLVM vectorise the per-subset sums; NaN/inf semantics are kept
# (no "nnan"/"ninf"), because NaN marks failed points. Each point is computed by one
# thread in a fixed order, so results stay independent of the thread count.
FAST = {"reassoc", "contract", "arcp", "nsz"}


@numba.njit(cache=True, fastmath=FAST, inline="always")
def bspline_value(coefficients, x, y):
    """Bicubic B-spline interpolant at (x, y) (x = column, y = row, px).

    The caller guarantees 1 <= x < width - 2 and 1 <= y < height - 2 (array indices).
    """
    i = int(math.floor(x))
    j = int(math.floor(y))
    tx = x - i
    ty = y - j
    tx2 = tx * tx
    ty2 = ty * ty
    tx3 = tx2 * tx
    ty3 = ty2 * ty
    sx = 1.0 - tx
    sy = 1.0 - ty
    # Cubic B-spline weights of taps -1, 0, +1, +2 (sum to one).
    wx0 = sx * sx * sx * (1.0 / 6.0)
    wx1 = (3.0 * tx3 - 6.0 * tx2 + 4.0) * (1.0 / 6.0)
    wx3 = tx3 * (1.0 / 6.0)
    wx2 = 1.0 - wx0 - wx1 - wx3
    wy0 = sy * sy * sy * (1.0 / 6.0)
    wy1 = (3.0 * ty3 - 6.0 * ty2 + 4.0) * (1.0 / 6.0)
    wy3 = ty3 * (1.0 / 6.0)
    wy2 = 1.0 - wy0 - wy1 - wy3
    r0 = (wx0 * coefficients[j - 1, i - 1] + wx1 * coefficients[j - 1, i]
          + wx2 * coefficients[j - 1, i + 1] + wx3 * coefficients[j - 1, i + 2])
    r1 = (wx0 * coefficients[j, i - 1] + wx1 * coefficients[j, i]
          + wx2 * coefficients[j, i + 1] + wx3 * coefficients[j, i + 2])
    r2 = (wx0 * coefficients[j + 1, i - 1] + wx1 * coefficients[j + 1, i]
          + wx2 * coefficients[j + 1, i + 1] + wx3 * coefficients[j + 1, i + 2])
    r3 = (wx0 * coefficients[j + 2, i - 1] + wx1 * coefficients[j + 2, i]
          + wx2 * coefficients[j + 2, i + 1] + wx3 * coefficients[j + 2, i + 2])
    return wy0 * r0 + wy1 * r1 + wy2 * r2 + wy3 * r3


@numba.njit(cache=True, parallel=True)
def bspline_sample(coefficients, xs, ys):
    """Interpolate many points; NaN where the 4x4 stencil leaves the image."""
    height, width = coefficients.shape
    out = np.empty(xs.shape[0])
    for k in numba.prange(xs.shape[0]):
        x = xs[k]
        y = ys[k]
        if x >= 1.0 and y >= 1.0 and x < width - 2.0 and y < height - 2.0:
            out[k] = bspline_value(coefficients, x, y)
        else:
            out[k] = np.nan
    return out


@numba.njit(cache=True)
def _cholesky_solve(h, b, n, lower):
    """Solve h x = b for a symmetric positive definite 6x6 h; False if not SPD."""
    for i in range(n):
        for j in range(i + 1):
            s = h[i, j]
            for k in range(j):
                s -= lower[i, k] * lower[j, k]
            if i == j:
                if s <= 1e-12 * (abs(h[i, i]) + 1e-300):
                    return False
                lower[i, i] = math.sqrt(s)
            else:
                lower[i, j] = s / lower[j, j]
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= lower[i, k] * b[k]
        b[i] = s / lower[i, i]
    for i in range(n - 1, -1, -1):
        s = b[i]
        for k in range(i + 1, n):
            s -= lower[k, i] * b[k]
        b[i] = s / lower[i, i]
    return True


@numba.njit(cache=True, fastmath=FAST)
def icgn_point(reference, gradient_x, gradient_y, coefficients, pad, x0, y0, half,
               guess, max_iterations, tolerance, min_quality, max_jump, out_p):
    """IC-GN on the ZNSSD criterion for one subset.

    Parameters
    ----------
    reference, gradient_x, gradient_y : (H, W) float64
        Reference image (grey levels) and its B-spline gradients at pixel centres.
    coefficients : (H + 2 pad, W + 2 pad) float64
        Bicubic B-spline coefficients of the deformed image padded by ``pad`` px.
    pad : int
        Padding of ``coefficients`` (>= 3), so subsets may reach the image border.
    x0, y0 : int
        Subset centre (px). half : int, subset half-width, subset = 2*half + 1 px.
    guess : (6,) float64
        Initial parameters (u, ux, uy, v, vx, vy).
    out_p : (6,) float64
        Receives the final parameters.

    Returns
    -------
    flag, zncc, iterations
    """
    height, width = reference.shape
    n = (2 * half + 1) * (2 * half + 1)
    f = np.empty(n)
    g = np.empty(n)
    jac = np.empty((n, 6))
    hess = np.zeros((6, 6))
    lower = np.zeros((6, 6))
    b = np.empty(6)
    for q in range(6):
        out_p[q] = guess[q]
    # Reference subset, its mean and its norm: the ZNSSD normalisation.
    f_sum = 0.0
    k = 0
    for dy in range(-half, half + 1):
        for dx in range(-half, half + 1):
            f[k] = reference[y0 + dy, x0 + dx]
            f_sum += f[k]
            k += 1
    f_mean = f_sum / n
    f_norm2 = 0.0
    for k in range(n):
        f[k] -= f_mean
        f_norm2 += f[k] * f[k]
    if f_norm2 <= 1e-10 * n:
        return FLAG_NO_TEXTURE, np.nan, 0
    f_norm = math.sqrt(f_norm2)
    # Steepest-descent images and Hessian, computed once: the point of IC-GN.
    k = 0
    for dy in range(-half, half + 1):
        for dx in range(-half, half + 1):
            fx = gradient_x[y0 + dy, x0 + dx]
            fy = gradient_y[y0 + dy, x0 + dx]
            jac[k, 0] = fx
            jac[k, 1] = fx * dx
            jac[k, 2] = fx * dy
            jac[k, 3] = fy
            jac[k, 4] = fy * dx
            jac[k, 5] = fy * dy
            k += 1
    for k in range(n):
        for a in range(6):
            ja = jac[k, a]
            for c in range(a + 1):
                hess[a, c] += ja * jac[k, c]
    for a in range(6):
        for c in range(a):
            hess[c, a] = hess[a, c]
    # Factor once by solving with a unit test vector; reuse the factor below.
    for q in range(6):
        b[q] = 0.0
    if not _cholesky_solve(hess, b, 6, lower):
        return FLAG_NO_TEXTURE, np.nan, 0
    zncc = np.nan
    scale = float(half)
    for iteration in range(1, max_iterations + 1):
        u, ux, uy, v, vx, vy = out_p[0], out_p[1], out_p[2], out_p[3], out_p[4], out_p[5]
        # Warp the subset into the deformed image and interpolate it.
        g_sum = 0.0
        k = 0
        for dy in range(-half, half + 1):
            for dx in range(-half, half + 1):
                x = x0 + dx + u + ux * dx + uy * dy
                y = y0 + dy + v + vx * dx + vy * dy
                # Only within the image's pixel area: beyond it would be extrapolation.
                if not (x >= -0.5 and y >= -0.5 and x <= width - 0.5 and y <= height - 0.5):
                    return FLAG_OUTSIDE, np.nan, iteration
                g[k] = bspline_value(coefficients, x + pad, y + pad)
                g_sum += g[k]
                k += 1
        g_mean = g_sum / n
        g_norm2 = 0.0
        for k in range(n):
            g[k] -= g_mean
            g_norm2 += g[k] * g[k]
        if g_norm2 <= 1e-10 * n:
            return FLAG_NO_TEXTURE, np.nan, iteration
        g_norm = math.sqrt(g_norm2)
        ratio = f_norm / g_norm
        for q in range(6):
            b[q] = 0.0
        znssd = 0.0
        for k in range(n):
            r = f[k] - ratio * g[k]
            znssd += r * r
            for q in range(6):
                b[q] += jac[k, q] * r
        znssd /= f_norm2
        zncc = 1.0 - 0.5 * znssd
        # Solve H dp = -b with the stored Cholesky factor.
        for i in range(6):
            s = -b[i]
            for kk in range(i):
                s -= lower[i, kk] * b[kk]
            b[i] = s / lower[i, i]
        for i in range(5, -1, -1):
            s = b[i]
            for kk in range(i + 1, 6):
                s -= lower[kk, i] * b[kk]
            b[i] = s / lower[i, i]
        du, dux, duy, dv, dvx, dvy = b[0], b[1], b[2], b[3], b[4], b[5]
        # Inverse-compositional update W(p) <- W(p) o W(dp)^-1 on 3x3 affine matrices.
        a11 = 1.0 + dux
        a12 = duy
        a21 = dvx
        a22 = 1.0 + dvy
        det = a11 * a22 - a12 * a21
        if abs(det) < 1e-12:
            return FLAG_DIVERGED, zncc, iteration
        i11 = a22 / det
        i12 = -a12 / det
        i21 = -a21 / det
        i22 = a11 / det
        i13 = -(i11 * du + i12 * dv)
        i23 = -(i21 * du + i22 * dv)
        p11 = 1.0 + ux
        p12 = uy
        p21 = vx
        p22 = 1.0 + vy
        out_p[0] = p11 * i13 + p12 * i23 + u
        out_p[1] = p11 * i11 + p12 * i21 - 1.0
        out_p[2] = p11 * i12 + p12 * i22
        out_p[3] = p21 * i13 + p22 * i23 + v
        out_p[4] = p21 * i11 + p22 * i21
        out_p[5] = p21 * i12 + p22 * i22 - 1.0
        step = math.sqrt(du * du + dv * dv + scale * scale
                         * (dux * dux + duy * duy + dvx * dvx + dvy * dvy))
        if (abs(out_p[0] - guess[0]) > max_jump or abs(out_p[3] - guess[3]) > max_jump):
            return FLAG_DIVERGED, zncc, iteration
        if step < tolerance:
            if zncc < min_quality:
                return FLAG_LOW_CORRELATION, zncc, iteration
            return FLAG_OK, zncc, iteration
    return FLAG_NOT_CONVERGED, zncc, max_iterations


@numba.njit(cache=True, parallel=True)
def icgn_points(reference, gradient_x, gradient_y, coefficients, pad, xs, ys, half, guesses,
                max_iterations, tolerance, min_quality, max_jump, parameters, flags,
                quality, iterations):
    """Run :func:`icgn_point` for every point (prange; each point writes its own row)."""
    for k in numba.prange(xs.shape[0]):
        p = np.empty(6)
        g = guesses[k].copy()
        if np.isnan(g[0]) or np.isnan(g[3]):
            flags[k] = FLAG_NO_GUESS
            quality[k] = np.nan
            iterations[k] = 0
            for q in range(6):
                parameters[k, q] = np.nan
            continue
        flag, zncc, its = icgn_point(reference, gradient_x, gradient_y, coefficients, pad,
                                     xs[k], ys[k], half, g, max_iterations, tolerance,
                                     min_quality, max_jump, p)
        flags[k] = flag
        quality[k] = zncc
        iterations[k] = its
        for q in range(6):
            parameters[k, q] = p[q]
