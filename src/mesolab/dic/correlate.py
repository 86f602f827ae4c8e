"""The thesis's DIC method (Kozicki 2007, Sect. 3.2): integer search + peak interpolation.

For every subset of the reference image the deformed image is searched at integer
lags around an initial guess with the chosen criterion (Pearson R2, Eq. 3.3, or R1,
Eq. 3.2). The correlation plane around the best lag is then interpolated with spline36
(Eq. 3.4, 6x6 taps) or sinc256 (Eq. 3.5, 16x16 taps) and its maximum located on the
1/500 px lattice. Subsets only translate (no shape function), as in the thesis.

The initial guess of every point is, unless given, the rigid translation of the whole
region of interest found by FFT (phase) cross-correlation.
"""

from __future__ import annotations

import numpy as np

from mesolab.dic import _kernels_thesis as kt
from mesolab.dic import flags as flag_codes
from mesolab.dic.grid import DisplacementField, Grid
from mesolab.errors import InputError

CRITERIA = {"pearson": kt.PEARSON, "r1": kt.R1}
INTERPOLATIONS = {"spline36": kt.SPLINE36, "sinc256": kt.SINC256}


def check_pair(reference: np.ndarray, deformed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Both images as contiguous float64 (H, W) of one size."""
    reference = np.ascontiguousarray(reference, dtype=np.float64)
    deformed = np.ascontiguousarray(deformed, dtype=np.float64)
    if reference.ndim != 2 or deformed.ndim != 2:
        raise InputError(f"images must be 2-D grey arrays (got {reference.shape} and {deformed.shape})")
    if reference.shape != deformed.shape:
        raise InputError(f"deformed image must have the reference's size {reference.shape[1]}x"
                         f"{reference.shape[0]} px (got {deformed.shape[1]}x{deformed.shape[0]})")
    return reference, deformed


def check_search(search) -> int:
    if isinstance(search, bool) or not isinstance(search, (int, np.integer)) or search < 1:
        raise InputError(f"--search must be an integer >= 1 px (got {search})")
    return int(search)


def global_shift(reference: np.ndarray, deformed: np.ndarray,
                 roi: tuple[int, int, int, int] | None = None) -> tuple[int, int]:
    """Integer rigid translation (u, v) in px of the ROI by FFT phase correlation.

    A Hann window suppresses the wrap-around of the ROI edges; phase correlation
    (whitened cross-power spectrum) gives a sharp peak for speckle images.
    """
    if roi is None:
        roi = (0, 0, reference.shape[1], reference.shape[0])
    x0, y0, x1, y1 = roi
    a = reference[y0:y1, x0:x1]
    b = deformed[y0:y1, x0:x1]
    window = np.outer(np.hanning(a.shape[0]), np.hanning(a.shape[1]))
    fa = np.fft.rfft2((a - a.mean()) * window)
    fb = np.fft.rfft2((b - b.mean()) * window)
    cross = fb * np.conj(fa)
    cross /= np.abs(cross) + 1e-12 * np.abs(cross).max() + 1e-300
    plane = np.fft.irfft2(cross, s=a.shape)
    dy, dx = np.unravel_index(int(np.argmax(plane)), plane.shape)
    # Lags beyond half the ROI are negative shifts (periodic FFT plane).
    if dy > a.shape[0] // 2:
        dy -= a.shape[0]
    if dx > a.shape[1] // 2:
        dx -= a.shape[1]
    return int(dx), int(dy)


def correlate_thesis(reference: np.ndarray, deformed: np.ndarray, grid: Grid,
                     criterion: str = "pearson", interpolation: str = "sinc256",
                     search: int = 8, guess: np.ndarray | None = None,
                     min_quality: float = 0.5) -> DisplacementField:
    """Displacements by the thesis's method (Sect. 3.2).

    Parameters
    ----------
    reference, deformed : (H, W) arrays
        Grey levels of the two images.
    grid : Grid
        Subset centres (from :func:`mesolab.dic.grid.make_grid`).
    criterion : {"pearson", "r1"}
        Pearson R2 (Eq. 3.3, one-pass form) or R1 (Eq. 3.2).
    interpolation : {"sinc256", "spline36"}
        Correlation-plane interpolation, Eq. 3.5 or Eq. 3.4.
    search : int
        Integer search radius (px) around the initial guess.
    guess : (ny, nx, 2) array, optional
        Initial displacements (px); NaN entries use the FFT rigid translation.
    min_quality : float
        Peak criterion value below which a point is flagged ``low_correlation``.

    Returns
    -------
    DisplacementField
        Displacements in px, the 1/500 px lattice of the thesis; failed points NaN.
    """
    reference, deformed = check_pair(reference, deformed)
    if criterion not in CRITERIA:
        raise InputError(f"--criterion must be one of {', '.join(CRITERIA)} (got {criterion!r})")
    if interpolation not in INTERPOLATIONS:
        raise InputError(f"--interpolation must be one of {', '.join(INTERPOLATIONS)} "
                         f"(got {interpolation!r})")
    search = check_search(search)
    xs, ys = grid.points()
    n = xs.size
    rigid = global_shift(reference, deformed, grid.roi)
    gx = np.full(n, float(rigid[0]))
    gy = np.full(n, float(rigid[1]))
    if guess is not None:
        guess = np.asarray(guess, dtype=np.float64).reshape(n, -1)
        known = np.isfinite(guess[:, 0]) & np.isfinite(guess[:, 1])
        gx[known] = guess[known, 0]
        gy[known] = guess[known, 1]
    displacement = np.empty((n, 2))
    point_flags = np.empty(n, dtype=np.int8)
    quality = np.empty(n)
    kt.thesis_points(reference, deformed, xs, ys, gx, gy, grid.half, search,
                     CRITERIA[criterion], INTERPOLATIONS[interpolation], float(min_quality),
                     displacement, point_flags, quality)
    bad = point_flags != flag_codes.OK
    displacement[bad] = np.nan
    shape = grid.shape
    parameters = np.full((n, 6), np.nan)
    parameters[:, 0] = displacement[:, 0]
    parameters[:, 3] = displacement[:, 1]
    return DisplacementField(
        grid=grid, u=displacement[:, 0].reshape(shape), v=displacement[:, 1].reshape(shape),
        parameters=parameters.reshape(shape + (6,)), quality=quality.reshape(shape),
        flags=point_flags.reshape(shape), iterations=np.zeros(shape, dtype=np.int32),
        method="thesis",
        info={"criterion": criterion, "interpolation": interpolation, "search": search,
              "rigid_guess": list(rigid), "resolution_px": kt.SUBPIXEL_RESOLUTION})
