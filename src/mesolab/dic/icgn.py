"""A modern local DIC: inverse-compositional Gauss–Newton (IC-GN) on ZNSSD.

Per subset: first-order (affine) shape function, bicubic B-spline interpolation of the
deformed image with coefficients precomputed once (:func:`scipy.ndimage.spline_filter`),
reference gradients from the reference image's B-spline at the pixel centres, and the
constant IC-GN Hessian (Pan et al., Exp. Mech. 2013). Initial guesses:

1. seeds on a coarse sub-grid (spacing about half a subset): integer ZNCC search around
   the FFT rigid translation of the ROI, then IC-GN;
2. every point starts from its nearest good seed, extrapolated with the seed's
   displacement gradients, and runs IC-GN (in parallel);
3. reliability-guided repair: a failed point restarts from its best-correlated good
   neighbour, a few rounds.

Each point ends with a flag (:mod:`mesolab.dic.flags`); failed points have NaN
displacements.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage
from scipy.spatial import cKDTree

from mesolab.dic import _kernels_icgn as ki
from mesolab.dic import _kernels_thesis as kt
from mesolab.dic import flags as flag_codes
from mesolab.dic.correlate import check_pair, check_search, global_shift
from mesolab.dic.grid import DisplacementField, Grid
from mesolab.errors import InputError

PAD = 3


def bspline_coefficients(image: np.ndarray, pad: int = 0) -> np.ndarray:
    """Bicubic B-spline coefficients (mirror boundaries), float64 (H + 2 pad, W + 2 pad).

    With ``pad > 0`` the image is first mirrored outwards by ``pad`` px, so that the
    4x4 stencil of points up to the image border stays inside the array.
    """
    image = np.asarray(image, dtype=np.float64)
    if pad:
        image = np.pad(image, pad, mode="reflect")
    return np.ascontiguousarray(ndimage.spline_filter(image, order=3, mode="mirror"))


def bspline_gradients(coefficients: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exact gradients (d/dx, d/dy) of the bicubic B-spline at the pixel centres.

    At a knot the cubic B-spline has value weights (1, 4, 1)/6 and derivative weights
    (-1, 0, 1)/2 on the three neighbouring coefficients.
    """
    c = np.pad(coefficients, 1, mode="reflect")
    smooth_rows = (c[:-2, :] + 4.0 * c[1:-1, :] + c[2:, :]) / 6.0
    smooth_cols = (c[:, :-2] + 4.0 * c[:, 1:-1] + c[:, 2:]) / 6.0
    gx = 0.5 * (smooth_rows[:, 2:] - smooth_rows[:, :-2])
    gy = 0.5 * (smooth_cols[2:, :] - smooth_cols[:-2, :])
    return np.ascontiguousarray(gx), np.ascontiguousarray(gy)


class PreparedReference:
    """Reference image with its B-spline gradients, reused across deformed images."""

    def __init__(self, reference: np.ndarray):
        self.image = np.ascontiguousarray(reference, dtype=np.float64)
        self.gradient_x, self.gradient_y = bspline_gradients(bspline_coefficients(self.image))


def _run(prepared, coefficients, xs, ys, half, guesses, settings):
    n = xs.size
    parameters = np.empty((n, 6))
    point_flags = np.empty(n, dtype=np.int8)
    quality = np.empty(n)
    iterations = np.empty(n, dtype=np.int32)
    ki.icgn_points(prepared.image, prepared.gradient_x, prepared.gradient_y, coefficients, PAD,
                   xs, ys, half, np.ascontiguousarray(guesses), settings["max_iterations"],
                   settings["tolerance"], settings["min_quality"], settings["max_jump"],
                   parameters, point_flags, quality, iterations)
    return parameters, point_flags, quality, iterations


def _extrapolate(parameters: np.ndarray, dx: np.ndarray, dy: np.ndarray) -> np.ndarray:
    """Affine extrapolation of shape parameters by offsets (dx, dy) px."""
    guess = parameters.copy()
    guess[:, 0] += parameters[:, 1] * dx + parameters[:, 2] * dy
    guess[:, 3] += parameters[:, 4] * dx + parameters[:, 5] * dy
    return guess


# A denser seed grid is tried while no seed succeeds, up to this many seeds: enough for
# any small ROI, while a hopeless pair (a blank frame) stays cheap on a large grid.
MAX_FALLBACK_SEEDS = 4096


def _seed_indices(shape: tuple[int, int], stride: int) -> np.ndarray:
    """Flat indices of a sub-grid of points ``stride`` apart, centred in the grid.

    Centred, so that a single seed (a small ROI) is the middle point, whose subset is
    the last to leave the image, rather than the corner one.
    """
    ny, nx = shape
    rows = np.arange(((ny - 1) % stride) // 2, ny, stride)
    cols = np.arange(((nx - 1) % stride) // 2, nx, stride)
    return (rows[:, None] * nx + cols[None, :]).ravel()


def _seed_guesses(prepared, deformed, coefficients, grid, xs, ys, search, settings):
    """Guesses for all points from a coarse grid of integer-searched, IC-GN-refined seeds.

    Seeds are about two subsets apart; while none of them succeeds (e.g. every seed's
    subset leaves the image), the seed grid is made denser, up to
    ``MAX_FALLBACK_SEEDS`` seeds or every point.

    Returns the (n, 6) guesses (NaN where no good seed exists) and seed counts.
    """
    # Seeds about two subsets apart: the integer search is the costly part, and the
    # affine extrapolation from a converged seed is good over that distance.
    stride = max(1, int(round(2.0 * grid.subset / grid.step)))
    rigid = global_shift(prepared.image, deformed, grid.roi)
    tried = 0
    while True:
        index = _seed_indices(grid.shape, stride)
        sx, sy, parameters, good = _seed_run(prepared, deformed, coefficients, grid, xs, ys,
                                             index, rigid, search, settings)
        tried += int(index.size)
        if np.any(good) or stride == 1:
            break
        stride = max(1, stride // 2)
        if _seed_indices(grid.shape, stride).size > MAX_FALLBACK_SEEDS:
            break
    guesses = np.full((xs.size, 6), np.nan)
    if not np.any(good):
        return guesses, tried, 0
    tree = cKDTree(np.column_stack([sx[good], sy[good]]))
    _, nearest = tree.query(np.column_stack([xs, ys]))
    source = parameters[good][nearest]
    guesses = _extrapolate(source, xs - sx[good][nearest], ys - sy[good][nearest])
    return guesses, tried, int(good.sum())


def _seed_run(prepared, deformed, coefficients, grid, xs, ys, index, rigid, search, settings):
    """Integer search around the rigid translation, then IC-GN, at the points ``index``.

    Returns the seeds' coordinates, IC-GN parameters and good-seed mask.
    """
    sx, sy = xs[index], ys[index]
    displacement = np.empty((index.size, 2))
    quality = np.empty(index.size)
    on_edge = np.empty(index.size, dtype=np.bool_)
    kt.integer_points(kt.PEARSON, prepared.image, deformed, sx, sy,
                      np.full(index.size, float(rigid[0])), np.full(index.size, float(rigid[1])),
                      grid.half, search, displacement, quality, on_edge)
    seed_guess = np.zeros((index.size, 6))
    seed_guess[:, 0] = displacement[:, 0]
    seed_guess[:, 3] = displacement[:, 1]
    # A peak on the search boundary means the true match may lie outside: no seed.
    seed_guess[on_edge, 0] = np.nan
    parameters, seed_flags, _, _ = _run(prepared, coefficients, sx, sy, grid.half, seed_guess,
                                        settings)
    return sx, sy, parameters, seed_flags == flag_codes.OK


def _repair(prepared, coefficients, grid, xs, ys, result, settings, rounds):
    """Reliability-guided repair: restart failed points from their best good neighbour."""
    parameters, point_flags, quality, iterations = result
    ny, nx = grid.shape
    for _ in range(rounds):
        bad = np.flatnonzero(point_flags != flag_codes.OK)
        if bad.size == 0:
            break
        score = np.where(point_flags == flag_codes.OK, quality, -np.inf).reshape(ny, nx)
        padded = np.pad(score, 1, constant_values=-np.inf)
        j, i = np.divmod(bad, nx)
        best = np.full(bad.size, -np.inf)
        source = np.full(bad.size, -1)
        for dj in (-1, 0, 1):
            for di in (-1, 0, 1):
                if dj == 0 and di == 0:
                    continue
                s = padded[j + 1 + dj, i + 1 + di]
                take = s > best
                best[take] = s[take]
                source[take] = ((j + dj) * nx + (i + di))[take]
        has = source >= 0
        if not np.any(has):
            break
        bad, source = bad[has], source[has]
        guess = _extrapolate(parameters[source], xs[bad] - xs[source], ys[bad] - ys[source])
        p, f, q, it = _run(prepared, coefficients, xs[bad], ys[bad], grid.half, guess, settings)
        fixed = f == flag_codes.OK
        if not np.any(fixed):
            break
        target = bad[fixed]
        parameters[target], point_flags[target] = p[fixed], f[fixed]
        quality[target], iterations[target] = q[fixed], it[fixed]
    return parameters, point_flags, quality, iterations


def correlate_icgn(reference: np.ndarray | PreparedReference, deformed: np.ndarray, grid: Grid,
                   search: int = 8, guess: np.ndarray | None = None, min_quality: float = 0.9,
                   max_iterations: int = 40, tolerance: float = 1e-4,
                   max_jump: float | None = None, repair_rounds: int = 3) -> DisplacementField:
    """Displacements and their gradients by IC-GN with an affine shape function.

    Parameters
    ----------
    reference : (H, W) array or PreparedReference
        Reference grey levels (prepare once to reuse across a sequence).
    deformed : (H, W) array
        Deformed grey levels.
    grid : Grid
        Subset centres.
    search : int
        Integer search radius (px) of the seeds around the FFT rigid translation.
    guess : (ny, nx, 6) or (ny, nx, 2) array, optional
        Initial parameters (u, ux, uy, v, vx, vy) or displacements, e.g. the previous
        image's result; points whose guess is NaN or fails fall back to the seeds.
    min_quality : float
        ZNCC below which a converged point is flagged ``low_correlation``.
    max_iterations, tolerance : int, float
        Gauss–Newton stops when |dp| < tolerance, with the gradient terms scaled by the
        subset half-width (px), or flags ``not_converged`` after ``max_iterations``.
    max_jump : float, optional
        A point moving further than this (px) from its guess is flagged ``diverged``
        (default: half the subset).

    Returns
    -------
    DisplacementField
        ``u, v`` in px; ``parameters`` holds the affine parameters; ``quality`` is ZNCC.
    """
    prepared = reference if isinstance(reference, PreparedReference) else PreparedReference(reference)
    _, deformed = check_pair(prepared.image, deformed)
    search = check_search(search)
    if not (isinstance(max_iterations, (int, np.integer)) and max_iterations >= 1):
        raise InputError(f"max_iterations must be an integer >= 1 (got {max_iterations})")
    if not tolerance > 0:
        raise InputError(f"tolerance must be > 0 px (got {tolerance})")
    settings = {"max_iterations": int(max_iterations), "tolerance": float(tolerance),
                "min_quality": float(min_quality),
                "max_jump": float(0.5 * grid.subset if max_jump is None else max_jump)}
    coefficients = bspline_coefficients(deformed, PAD)
    xs, ys = grid.points()
    n = xs.size
    info = {"interpolation": "bicubic B-spline", "criterion": "ZNSSD", "shape_function": "affine",
            "search": search, "tolerance": float(tolerance), "min_quality": float(min_quality)}
    if guess is not None:
        given = np.asarray(guess, dtype=np.float64).reshape(n, -1)
        start = np.zeros((n, 6))
        if given.shape[1] == 6:
            start[:] = given
        elif given.shape[1] == 2:
            start[:, 0], start[:, 3] = given[:, 0], given[:, 1]
        else:
            raise InputError(f"guess must have 2 or 6 values per point (got {given.shape[1]})")
        result = _run(prepared, coefficients, xs, ys, grid.half, start, settings)
        info["guess"] = "given"
        retry = np.flatnonzero(result[1] != flag_codes.OK)
        if retry.size > 0.2 * n:
            # The given guess is poor for many points: restart those from fresh seeds.
            seeds, seed_count, good_seeds = _seed_guesses(prepared, deformed, coefficients, grid,
                                                          xs, ys, search, settings)
            p, f, q, it = _run(prepared, coefficients, xs[retry], ys[retry], grid.half,
                               seeds[retry], settings)
            fixed = f == flag_codes.OK
            for array, new in zip(result, (p, f, q, it), strict=True):
                array[retry[fixed]] = new[fixed]
            info.update(seeds=seed_count, good_seeds=good_seeds)
    else:
        seeds, seed_count, good_seeds = _seed_guesses(prepared, deformed, coefficients, grid,
                                                      xs, ys, search, settings)
        result = _run(prepared, coefficients, xs, ys, grid.half, seeds, settings)
        info.update(guess="seeds", seeds=seed_count, good_seeds=good_seeds)
    parameters, point_flags, quality, iterations = _repair(prepared, coefficients, grid, xs, ys,
                                                           list(result), settings, repair_rounds)
    parameters[point_flags != flag_codes.OK] = np.nan
    shape = grid.shape
    parameters = parameters.reshape(shape + (6,))
    return DisplacementField(
        grid=grid, u=parameters[..., 0].copy(), v=parameters[..., 3].copy(),
        parameters=parameters, quality=quality.reshape(shape), flags=point_flags.reshape(shape),
        iterations=iterations.reshape(shape), method="icgn", info=info)
