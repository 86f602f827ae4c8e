"""Synthetic speckle images deformed exactly (never by the solver's interpolation).

Patterns are continuous functions of the reference position (X, Y) in px:

* :class:`GrainPattern`: random grey "grains" of g x g px (g = 1 or 3 in Fig. 3.6 b, d);
* :class:`SpecklePattern`: Gaussian speckles of a chosen diameter (periodic, smooth).

A deformed image is ``g(x) = f(X(x))`` with ``x = X + u(X)``; :func:`render` solves for X
by fixed-point iteration at ``supersample^2`` points per pixel and averages them (render
at high resolution, bin down: the camera's pixel integration). Pure translations of a
periodic image can also be made by :func:`fourier_shift` (exact for band-limited data).
Displacement fields: :func:`translation`, :func:`uniform_strain`, :func:`stripes`
(300 px stripes stretched to 301 px, Sect. 3.3) and :func:`sinusoid`.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from mesolab.dic._kernels_synthetic import speckle_intensity
from mesolab.errors import InputError

Displacement = Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]


class GrainPattern:
    """Random grains: uniform grey levels 0..255 on g x g px blocks, tiled periodically."""

    def __init__(self, shape: tuple[int, int], grain: int = 1, seed: int = 0):
        if grain < 1:
            raise InputError(f"grain must be >= 1 px (got {grain})")
        rng = np.random.default_rng(seed)
        height, width = shape
        self.grain = int(grain)
        self.values = rng.uniform(0.0, 255.0, size=(-(-height // grain), -(-width // grain)))

    def evaluate(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        # Pixel (j, i) covers [i - 0.5, i + 0.5): grain index from the pixel's left edge.
        gi = np.floor((x + 0.5) / self.grain).astype(np.int64) % self.values.shape[1]
        gj = np.floor((y + 0.5) / self.grain).astype(np.int64) % self.values.shape[0]
        return self.values[gj, gi]


class SpecklePattern:
    """Gaussian speckles of diameter ``size`` px (exp(-r^2/(size/2)^2)), periodic.

    Grey level ``background + contrast * (1 - exp(-S))`` with ``S`` the sum of speckles:
    bright dots on a dark ground, saturating smoothly where dots overlap.
    """

    def __init__(self, shape: tuple[int, int], size: float = 4.0, coverage: float = 0.5,
                 seed: int = 0, background: float = 30.0, contrast: float = 200.0):
        if not size > 0:
            raise InputError(f"speckle size must be > 0 px (got {size})")
        rng = np.random.default_rng(seed)
        self.height, self.width = int(shape[0]), int(shape[1])
        self.radius = 0.5 * float(size)
        count = max(1, int(round(coverage * self.height * self.width
                                 / (np.pi * self.radius ** 2))))
        self.centres = np.column_stack([rng.uniform(0, self.width, count),
                                        rng.uniform(0, self.height, count)])
        self.background, self.contrast = float(background), float(contrast)
        # Cells of the cutoff (4 radii: exp(-16) is below one grey level in 1e6).
        cells_x = max(3, int(self.width // (4 * self.radius)))
        cells_y = max(3, int(self.height // (4 * self.radius)))
        self.cell = max(self.width / cells_x, self.height / cells_y)
        cells_x = max(3, int(np.ceil(self.width / self.cell)))
        cells_y = max(3, int(np.ceil(self.height / self.cell)))
        self.cells_x, self.cells_y = cells_x, cells_y
        index = ((np.floor(self.centres[:, 1] / self.cell).astype(np.int64) % cells_y) * cells_x
                 + np.floor(self.centres[:, 0] / self.cell).astype(np.int64) % cells_x)
        order = np.argsort(index, kind="stable")
        self.cell_items = order.astype(np.int64)
        self.cell_start = np.searchsorted(index[order], np.arange(cells_x * cells_y + 1)).astype(np.int64)

    def evaluate(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        xs = np.ascontiguousarray(x, dtype=np.float64).ravel()
        ys = np.ascontiguousarray(y, dtype=np.float64).ravel()
        out = np.empty(xs.size)
        speckle_intensity(xs, ys, self.cell_start, self.cell_items, self.centres, self.cells_x,
                          self.cells_y, self.cell, self.radius, float(self.width),
                          float(self.height), out)
        return (self.background + self.contrast * (1.0 - np.exp(-1.5 * out))).reshape(np.shape(x))


def translation(u: float, v: float) -> Displacement:
    """Rigid translation (u, v) px."""
    return lambda x, y: (np.full_like(x, u), np.full_like(y, v))


def uniform_strain(exx: float = 0.0, eyy: float = 0.0, exy: float = 0.0,
                   centre: tuple[float, float] = (0.0, 0.0)) -> Displacement:
    """Homogeneous small strain about ``centre``: u = exx dX + exy dY, v = exy dX + eyy dY."""
    cx, cy = centre
    return lambda x, y: (exx * (x - cx) + exy * (y - cy), exy * (x - cx) + eyy * (y - cy))


def stripes(width: float = 300.0, strain: float = 1.0 / 300.0, origin: float = 0.0) -> Displacement:
    """Stripes of ``width`` px alternately strained and unstrained along x (Sect. 3.3).

    With the defaults every other 300 px stripe is stretched into 301 px, so exx
    oscillates between ``strain`` (stripes starting at origin, origin + 2 width, ...)
    and 0. u is continuous and piecewise linear in X.
    """
    def field(x, y):
        s = (x - origin) / (2.0 * width)
        period = np.floor(s)
        inside = np.minimum((s - period) * 2.0 * width, width)
        u = strain * (period * width + inside)
        return u, np.zeros_like(y)
    return field


def stripes_strain(x: np.ndarray, width: float = 300.0, strain: float = 1.0 / 300.0,
                   origin: float = 0.0) -> np.ndarray:
    """Exact exx of :func:`stripes` at reference positions x."""
    phase = np.mod(np.asarray(x, dtype=np.float64) - origin, 2.0 * width)
    return np.where(phase < width, strain, 0.0)


def sinusoid(amplitude: float, period: float, component: str = "u",
             along: str = "x") -> Displacement:
    """Sinusoidal displacement ``amplitude * sin(2 pi s / period)`` px of one component."""
    if component not in ("u", "v") or along not in ("x", "y"):
        raise InputError(f"component must be u|v and along x|y (got {component!r}, {along!r})")

    def field(x, y):
        s = x if along == "x" else y
        w = amplitude * np.sin(2.0 * np.pi * s / period)
        zero = np.zeros_like(w)
        return (w, zero) if component == "u" else (zero, w)
    return field


def _invert(displacement: Displacement, x: np.ndarray, y: np.ndarray, iterations: int = 50):
    """Reference positions X with X + u(X) = x by fixed-point iteration."""
    bx, by = x.copy(), y.copy()
    for _ in range(iterations):
        u, v = displacement(bx, by)
        nx, ny = x - u, y - v
        change = max(float(np.max(np.abs(nx - bx))), float(np.max(np.abs(ny - by))))
        bx, by = nx, ny
        if change < 1e-11:
            break
    return bx, by


def render(pattern, shape: tuple[int, int], displacement: Displacement | None = None,
           supersample: int = 4, rows_per_chunk: int = 64) -> np.ndarray:
    """Render ``pattern`` deformed by ``displacement`` into an (H, W) float64 image.

    Each pixel averages ``supersample^2`` point samples of ``f(X(x))`` over its area.
    """
    if supersample < 1:
        raise InputError(f"supersample must be >= 1 (got {supersample})")
    height, width = int(shape[0]), int(shape[1])
    offsets = (np.arange(supersample) + 0.5) / supersample - 0.5
    image = np.empty((height, width))
    for j0 in range(0, height, rows_per_chunk):
        j1 = min(height, j0 + rows_per_chunk)
        ys = (np.arange(j0, j1)[:, None] + offsets[None, :]).ravel()
        xs = (np.arange(width)[:, None] + offsets[None, :]).ravel()
        gx, gy = np.meshgrid(xs, ys)
        if displacement is not None:
            gx, gy = _invert(displacement, gx, gy)
        values = pattern.evaluate(gx, gy)
        image[j0:j1] = values.reshape(j1 - j0, supersample, width, supersample).mean(axis=(1, 3))
    return image


def fourier_shift(image: np.ndarray, u: float, v: float) -> np.ndarray:
    """Translate a periodic image by (u, v) px exactly in the Fourier domain.

    ``out(x) = image(x - (u, v))`` for the image's band-limited periodic interpolant, so
    a reference point X appears at X + (u, v).
    """
    image = np.asarray(image, dtype=np.float64)
    ky = np.fft.fftfreq(image.shape[0])[:, None]
    kx = np.fft.rfftfreq(image.shape[1])[None, :]
    spectrum = np.fft.rfft2(image) * np.exp(-2j * np.pi * (kx * u + ky * v))
    return np.fft.irfft2(spectrum, s=image.shape)


def add_noise(image: np.ndarray, sigma: float, seed: int = 0, bits: int | None = None) -> np.ndarray:
    """Gaussian noise of ``sigma`` grey levels; optionally rounded and clipped to ``bits``."""
    rng = np.random.default_rng(seed)
    noisy = np.asarray(image, dtype=np.float64) + rng.normal(0.0, sigma, np.shape(image))
    if bits is not None:
        noisy = np.clip(np.rint(noisy), 0, 2 ** bits - 1)
    return noisy


def colour_speckle(grey: np.ndarray, sigma: float = 0.0, seed: int = 0) -> np.ndarray:
    """RGB image of a yellow-and-black spray speckle from grey levels 0..255.

    Yellow paint reflects red and green, little blue (the thesis's black/yellow spray,
    Sect. 3.4); each channel gets its own sensor noise ``sigma``, so the matching
    component (Y, R or the mean, Fig. 3.7) changes the signal-to-noise ratio.
    """
    t = np.clip(np.asarray(grey, dtype=np.float64) / 255.0, 0.0, 1.0)
    rgb = np.stack([255.0 * t, 220.0 * t, 20.0 + 10.0 * t], axis=-1)
    if sigma > 0:
        rng = np.random.default_rng(seed)
        rgb = rgb + rng.normal(0.0, sigma, rgb.shape)
    return rgb
