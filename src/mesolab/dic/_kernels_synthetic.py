"""Compiled kernel for rendering synthetic speckle (private; see mesolab.dic.synthetic)."""

from __future__ import annotations

import math

import numba


@numba.njit(cache=True, parallel=True)
def speckle_intensity(xs, ys, cell_start, cell_items, centres, cells_x, cells_y, cell,
                      radius, period_x, period_y, out):
    """Sum of Gaussian speckles exp(-d^2/radius^2) at points (xs, ys), periodic box.

    Speckles are binned in square cells of ``cell`` px (CSR lists ``cell_start`` /
    ``cell_items``); each point gathers the 3x3 cells around it (cutoff = cell).
    """
    inv = 1.0 / (radius * radius)
    cut2 = cell * cell
    for k in numba.prange(xs.shape[0]):
        x = xs[k] % period_x
        y = ys[k] % period_y
        ci = int(math.floor(x / cell))
        cj = int(math.floor(y / cell))
        total = 0.0
        for dj in range(-1, 2):
            jj = (cj + dj) % cells_y
            for di in range(-1, 2):
                ii = (ci + di) % cells_x
                c = jj * cells_x + ii
                for m in range(cell_start[c], cell_start[c + 1]):
                    s = cell_items[m]
                    dx = x - centres[s, 0]
                    dy = y - centres[s, 1]
                    # minimum-image distance: the pattern tiles the plane
                    dx -= period_x * round(dx / period_x)
                    dy -= period_y * round(dy / period_y)
                    d2 = dx * dx + dy * dy
                    if d2 < cut2:
                        total += math.exp(-d2 * inv)
        out[k] = total
