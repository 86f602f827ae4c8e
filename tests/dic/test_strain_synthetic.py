"""Strain measures, Eq. 3.7 and the synthetic image generators."""

from __future__ import annotations

import numpy as np
import pytest

from mesolab.dic import synthetic
from mesolab.dic.strain import compute_strain, gauge_size, localized_zone_width
from mesolab.errors import InputError


def test_small_and_green_lagrange_strain_of_an_affine_field():
    step = 5
    ys, xs = np.mgrid[0:9, 0:11] * step
    grad = np.array([[0.02, 0.01], [-0.005, 0.03]])  # [[ux, uy], [vx, vy]]
    u = grad[0, 0] * xs + grad[0, 1] * ys + 1.0
    v = grad[1, 0] * xs + grad[1, 1] * ys - 2.0
    small = compute_strain(u, v, step, 21, window=3)
    assert np.allclose(small.exx, 0.02) and np.allclose(small.eyy, 0.03)
    assert np.allclose(small.exy, 0.5 * (0.01 - 0.005))
    gl = compute_strain(u, v, step, 21, window=3, measure="green-lagrange")
    f = np.eye(2) + grad
    e = 0.5 * (f.T @ f - np.eye(2))
    assert np.allclose(gl.exx, e[0, 0]) and np.allclose(gl.eyy, e[1, 1])
    assert np.allclose(gl.exy, e[0, 1])
    assert gl.gauge == gauge_size(3, 5, 21) == 31


def test_strain_marks_nan_neighbourhoods():
    u = np.zeros((7, 7))
    u[:, :] = np.nan
    u[3, 3] = 0.0
    s = compute_strain(u, u.copy(), 5, 21, window=3)
    assert np.all(np.isnan(s.exx))
    with pytest.raises(InputError, match="--strain"):
        compute_strain(u, u, 5, 21, measure="log")


def test_zone_width_eq_3_7():
    x = np.arange(0.0, 600.0, 2.0)
    strain = np.where((x >= 200) & (x < 300), 0.004, 0.0001)
    zone = localized_zone_width(x, strain)
    assert abs(zone.width - 100.0) < 2.5
    # Delta L = sum(eps d) over the zone, background removed.
    assert abs(zone.elongation - (0.004 - 0.0001) * 100.0) < 0.01
    with pytest.raises(InputError):
        localized_zone_width(x, strain, fraction=1.5)


def test_fourier_shift_is_exact_for_band_limited_images():
    n = 64
    x = np.arange(n)
    image = np.cos(2 * np.pi * 3 * x / n)[None, :] * np.sin(2 * np.pi * 5 * x / n)[:, None]
    shifted = synthetic.fourier_shift(image, 0.37, -1.2)
    expected = (np.cos(2 * np.pi * 3 * (x - 0.37) / n)[None, :]
                * np.sin(2 * np.pi * 5 * (x + 1.2) / n)[:, None])
    assert np.allclose(shifted, expected, atol=1e-12)


def test_render_translation_agrees_with_fourier_shift(speckle):
    pattern, image = speckle
    rendered = synthetic.render(pattern, image.shape, synthetic.translation(0.4, -0.3))
    shifted = synthetic.fourier_shift(image, 0.4, -0.3)
    # Two exact routes to the same image: differences well under a grey level.
    assert np.sqrt(np.mean((rendered - shifted) ** 2)) < 0.5


def test_grain_patterns_and_stripes():
    pattern = synthetic.GrainPattern((30, 30), grain=3, seed=1)
    image = synthetic.render(pattern, (30, 30), supersample=1)
    assert np.all(image[0:3, 0:3] == image[0, 0]) and image[0, 0] != image[0, 3]
    field = synthetic.stripes(width=300.0)
    u, _ = field(np.array([0.0, 150.0, 300.0, 450.0, 600.0, 900.0]), np.zeros(6))
    assert np.allclose(u, [0, 0.5, 1.0, 1.0, 1.0, 2.0])  # 300 px stripes stretched to 301
    assert np.allclose(synthetic.stripes_strain([10.0, 310.0]), [1 / 300, 0.0])


def test_noise_and_colour():
    image = np.full((50, 50), 100.0)
    noisy = synthetic.add_noise(image, 2.0, seed=3, bits=8)
    assert abs(noisy.std() - 2.0) < 0.3 and noisy.dtype == np.float64
    assert np.array_equal(noisy, synthetic.add_noise(image, 2.0, seed=3, bits=8))
    rgb = synthetic.colour_speckle(np.array([[0.0, 255.0]]))
    assert rgb.shape == (1, 2, 3) and np.allclose(rgb[0, 1], [255, 220, 30])
