"""Compiled kernels of the thesis's DIC method (Kozicki 2007, Sect. 3.2).

Private module; the public entry point is :func:`mesolab.dic.correlate.correlate_thesis`.
Per-point loops run under ``prange`` and write only their own output slots.

Criteria (``criterion`` argument): 0 = Pearson R2 (Eq. 3.3), 1 = R1 (Eq. 3.2).
Interpolation kernels (``kernel`` argument): 0 = spline36 (Eq. 3.4, 6x6 taps),
1 = sinc256 (Eq. 3.5, 16x16 taps).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from mesolab.dic._kernels_icgn import (
    FLAG_LOW_CORRELATION,
    FLAG_NO_TEXTURE,
    FLAG_OK,
    FLAG_OUTSIDE,
    FLAG_SEARCH_EDGE,
)

PEARSON = 0
R1 = 1
SPLINE36 = 0
SINC256 = 1
# Half-support of each kernel in px: spline36 uses 6 taps, sinc256 uses 16.
KERNEL_RADIUS = (3, 8)
# Sub-pixel search: three nested grids ending on the thesis's 1/500 px lattice.
SUBPIXEL_RESOLUTION = 0.002


@numba.njit(cache=True)
def spline36(a):
    """spline36 weight of Eq. 3.4 at distance a (px); zero for |a| >= 3."""
    a = abs(a)
    if a < 1.0:
        return ((13.0 / 11.0 * a - 453.0 / 209.0) * a - 3.0 / 209.0) * a + 1.0
    if a < 2.0:
        a -= 1.0
        return ((-6.0 / 11.0 * a + 270.0 / 209.0) * a - 156.0 / 209.0) * a
    if a < 3.0:
        a -= 2.0
        return ((1.0 / 11.0 * a - 45.0 / 209.0) * a + 26.0 / 209.0) * a
    return 0.0


@numba.njit(cache=True)
def sinc256(a):
    """sinc256 weight of Eq. 3.5 (sinc windowed by sinc(a/8)); zero for |a| >= 8."""
    a = abs(a)
    if a < 1e-12:
        return 1.0
    if a >= 8.0:
        return 0.0
    pa = math.pi * a
    return math.sin(pa) / pa * math.sin(pa / 8.0) / (pa / 8.0)


@numba.njit(cache=True)
def kernel_weight(kernel, a):
    if kernel == SPLINE36:
        return spline36(a)
    return sinc256(a)


@numba.njit(cache=True)
def onepass_tables(n):
    """Per-pixel factors 1/i and (i-1)/i of the one-pass algorithm, i = 1..n."""
    inverse = np.empty(n + 1)
    sweep = np.empty(n + 1)
    inverse[0] = 0.0
    sweep[0] = 0.0
    for i in range(1, n + 1):
        inverse[i] = 1.0 / i
        sweep[i] = (i - 1.0) / i
    return inverse, sweep


@numba.njit(cache=True)
def pearson_onepass(reference, deformed, x0, y0, xd, yd, half, inverse, sweep):
    """Pearson R2 (Eq. 3.3) by the thesis's one-pass, numerically stable algorithm.

    Subset of (2*half+1)^2 px centred at (x0, y0) in ``reference`` against the one
    centred at (xd, yd) in ``deformed``. ``inverse`` and ``sweep`` are the tables of
    :func:`onepass_tables` (the pseudocode's 1/i and (i-1)/i, precomputed because the
    same subset size is used for every lag).
    """
    sum_sq_x = 0.0
    sum_sq_y = 0.0
    sum_coproduct = 0.0
    mean_x = reference[y0 - half, x0 - half]
    mean_y = deformed[yd - half, xd - half]
    i = 0
    for dy in range(-half, half + 1):
        for dx in range(-half, half + 1):
            i += 1
            if i == 1:
                continue
            delta_x = reference[y0 + dy, x0 + dx] - mean_x
            delta_y = deformed[yd + dy, xd + dx] - mean_y
            w = sweep[i]
            sum_sq_x += delta_x * delta_x * w
            sum_sq_y += delta_y * delta_y * w
            sum_coproduct += delta_x * delta_y * w
            mean_x += delta_x * inverse[i]
            mean_y += delta_y * inverse[i]
    denominator = math.sqrt(sum_sq_x * sum_sq_y)
    if denominator <= 0.0:
        return np.nan
    # The 1/N factors of the pseudocode cancel between covariance and deviations.
    return sum_coproduct / denominator


@numba.njit(cache=True)
def r1_value(reference, deformed, x0, y0, xd, yd, half):
    """R1 of Eq. 3.2: (sum x y)^2 / (sum x^2 sum y^2), grey levels as they are."""
    sxy = 0.0
    sxx = 0.0
    syy = 0.0
    for dy in range(-half, half + 1):
        for dx in range(-half, half + 1):
            a = reference[y0 + dy, x0 + dx]
            b = deformed[yd + dy, xd + dx]
            sxy += a * b
            sxx += a * a
            syy += b * b
    if sxx <= 0.0 or syy <= 0.0:
        return np.nan
    return sxy * sxy / (sxx * syy)


@numba.njit(cache=True)
def criterion_value(criterion, reference, deformed, x0, y0, xd, yd, half, inverse, sweep):
    if criterion == PEARSON:
        return pearson_onepass(reference, deformed, x0, y0, xd, yd, half, inverse, sweep)
    return r1_value(reference, deformed, x0, y0, xd, yd, half)


@numba.njit(cache=True)
def _inside(xd, yd, half, margin, width, height):
    return (xd - half - margin >= 0 and yd - half - margin >= 0
            and xd + half + margin < width and yd + half + margin < height)


@numba.njit(cache=True)
def integer_search_point(criterion, reference, deformed, x0, y0, cx, cy, half, radius):
    """Best integer lag of one subset within +-radius px of (cx, cy).

    Uses the criterion in its fast two-sum form (same value as Eq. 3.2/3.3 up to
    rounding); returns (best_x, best_y, best_value, on_edge).
    """
    height, width = deformed.shape
    n = (2 * half + 1) * (2 * half + 1)
    f = np.empty(n)
    k = 0
    f_sum = 0.0
    for dy in range(-half, half + 1):
        for dx in range(-half, half + 1):
            f[k] = reference[y0 + dy, x0 + dx]
            f_sum += f[k]
            k += 1
    f_mean = f_sum / n
    f_norm2 = 0.0
    f_raw2 = 0.0
    for k in range(n):
        f_raw2 += f[k] * f[k]
        if criterion == PEARSON:
            f[k] -= f_mean
        f_norm2 += f[k] * f[k]
    best = -np.inf
    best_x = cx
    best_y = cy
    if f_norm2 <= 0.0 or f_raw2 <= 0.0:
        return best_x, best_y, np.nan, False
    for sy in range(cy - radius, cy + radius + 1):
        for sx in range(cx - radius, cx + radius + 1):
            if not _inside(sx, sy, half, 0, width, height):
                continue
            sfg = 0.0
            sg = 0.0
            sgg = 0.0
            k = 0
            for dy in range(-half, half + 1):
                for dx in range(-half, half + 1):
                    gv = deformed[sy + dy, sx + dx]
                    sfg += f[k] * gv
                    sg += gv
                    sgg += gv * gv
                    k += 1
            if criterion == PEARSON:
                var = sgg - sg * sg / n
                if var <= 0.0:
                    continue
                value = sfg / math.sqrt(f_norm2 * var)
            else:
                if sgg <= 0.0:
                    continue
                value = sfg * sfg / (f_norm2 * sgg)
            if value > best:
                best = value
                best_x = sx
                best_y = sy
    on_edge = abs(best_x - cx) == radius or abs(best_y - cy) == radius
    if best == -np.inf:
        return best_x, best_y, np.nan, False
    return best_x, best_y, best, on_edge


@numba.njit(cache=True)
def _stage_weights(kernel, radius, centre, step, count, lags, out):
    """out[c, l] = w(candidate_c - lag_l) for candidates centre + (c - count//2)*step."""
    for c in range(count):
        s = centre + (c - count // 2) * step
        for m in range(lags.shape[0]):
            a = s - lags[m]
            out[c, m] = kernel_weight(kernel, a) if abs(a) < radius else 0.0


@numba.njit(cache=True)
def subpixel_peak(plane, kernel):
    """Sub-pixel maximum of a correlation plane by separable kernel interpolation.

    ``plane`` holds the criterion at integer lags -P..P (P = kernel radius + 1) around
    the integer peak (index P, P). The interpolated plane is searched on three nested
    grids (0.1, 0.01, 0.002 px), so the result lies on the 1/500 px lattice of the
    thesis (Sect. 3.2). Returns (offset_x, offset_y, peak_value).
    """
    radius = KERNEL_RADIUS[kernel]
    size = plane.shape[0]
    p = size // 2
    lags = np.empty(size)
    for m in range(size):
        lags[m] = m - p
    cx = 0.0
    cy = 0.0
    best = plane[p, p]
    steps = (0.1, 0.01, SUBPIXEL_RESOLUTION)
    counts = (21, 21, 11)
    for stage in range(3):
        step = steps[stage]
        count = counts[stage]
        wx = np.empty((count, size))
        wy = np.empty((count, size))
        _stage_weights(kernel, radius, cx, step, count, lags, wx)
        _stage_weights(kernel, radius, cy, step, count, lags, wy)
        rows = np.zeros((size, count))
        for j in range(size):
            for c in range(count):
                s = 0.0
                for i in range(size):
                    s += plane[j, i] * wx[c, i]
                rows[j, c] = s
        best = -np.inf
        bx = cx
        by = cy
        for r in range(count):
            for c in range(count):
                s = 0.0
                for j in range(size):
                    s += wy[r, j] * rows[j, c]
                if s > best:
                    best = s
                    bx = cx + (c - count // 2) * step
                    by = cy + (r - count // 2) * step
        cx = bx
        cy = by
    # Keep to +-1 px: beyond that the integer search, not the interpolation, is wrong.
    cx = min(1.0, max(-1.0, cx))
    cy = min(1.0, max(-1.0, cy))
    return cx, cy, best


@numba.njit(cache=True, parallel=True)
def thesis_points(reference, deformed, xs, ys, guess_x, guess_y, half, radius, criterion,
                  kernel, min_quality, displacement, flags, quality):
    """Integer search, correlation plane and sub-pixel peak for every point."""
    height, width = deformed.shape
    p = KERNEL_RADIUS[kernel] + 1
    size = 2 * p + 1
    inverse, sweep = onepass_tables((2 * half + 1) * (2 * half + 1))
    for k in numba.prange(xs.shape[0]):
        displacement[k, 0] = np.nan
        displacement[k, 1] = np.nan
        quality[k] = np.nan
        x0 = xs[k]
        y0 = ys[k]
        if np.isnan(guess_x[k]) or np.isnan(guess_y[k]):
            flags[k] = FLAG_OUTSIDE
            continue
        cx = x0 + int(round(guess_x[k]))
        cy = y0 + int(round(guess_y[k]))
        bx, by, value, on_edge = integer_search_point(criterion, reference, deformed,
                                                      x0, y0, cx, cy, half, radius)
        if np.isnan(value):
            flags[k] = FLAG_NO_TEXTURE
            continue
        if not _inside(bx, by, half, p, width, height):
            flags[k] = FLAG_OUTSIDE
            quality[k] = value
            continue
        plane = np.empty((size, size))
        for j in range(size):
            for i in range(size):
                plane[j, i] = criterion_value(criterion, reference, deformed, x0, y0,
                                              bx + i - p, by + j - p, half, inverse, sweep)
        if np.isnan(plane).any():
            # A flat deformed subset somewhere on the plane: the peak is undetermined.
            flags[k] = FLAG_NO_TEXTURE
            quality[k] = value
            continue
        ox, oy, peak = subpixel_peak(plane, kernel)
        displacement[k, 0] = bx - x0 + ox
        displacement[k, 1] = by - y0 + oy
        quality[k] = peak
        if on_edge:
            flags[k] = FLAG_SEARCH_EDGE
        elif peak < min_quality:
            flags[k] = FLAG_LOW_CORRELATION
        else:
            flags[k] = FLAG_OK


@numba.njit(cache=True, parallel=True)
def integer_points(criterion, reference, deformed, xs, ys, guess_x, guess_y, half, radius,
                   displacement, quality, on_edge):
    """Integer-pixel search of every point (prange); NaN displacement if undetermined."""
    for k in numba.prange(xs.shape[0]):
        cx = xs[k] + int(round(guess_x[k]))
        cy = ys[k] + int(round(guess_y[k]))
        bx, by, value, edge = integer_search_point(criterion, reference, deformed, xs[k],
                                                   ys[k], cx, cy, half, radius)
        quality[k] = value
        on_edge[k] = edge
        if np.isnan(value):
            displacement[k, 0] = np.nan
            displacement[k, 1] = np.nan
        else:
            displacement[k, 0] = bx - xs[k]
            displacement[k, 1] = by - ys[k]
