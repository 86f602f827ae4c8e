"""Compiled kernels against the plain references in reference.py, on small inputs."""

from __future__ import annotations

import numpy as np
import reference as ref

from mesolab.dic import _kernels_icgn as ki
from mesolab.dic import _kernels_strain as ks
from mesolab.dic import _kernels_thesis as kt
from mesolab.dic.icgn import bspline_coefficients, bspline_gradients


def test_criteria_match_textbook_forms(rng):
    a = rng.uniform(0, 255, (40, 40))
    b = 0.7 * a + rng.normal(0, 20, a.shape) + 30
    inverse, sweep = kt.onepass_tables(11 * 11)
    for x0, y0, xd, yd in ((10, 10, 10, 10), (20, 15, 22, 13), (25, 25, 14, 30)):
        expected = ref.pearson(ref.subset(a, x0, y0, 5), ref.subset(b, xd, yd, 5))
        got = kt.pearson_onepass(a, b, x0, y0, xd, yd, 5, inverse, sweep)
        assert abs(got - expected) < 1e-12
        expected = ref.r1(ref.subset(a, x0, y0, 5), ref.subset(b, xd, yd, 5))
        assert abs(kt.r1_value(a, b, x0, y0, xd, yd, 5) - expected) < 1e-12


def test_onepass_pearson_is_stable_for_large_offsets(rng):
    # Grey levels near 1e8 with unit contrast: the naive sums of Eq. 3.3 lose all
    # digits; the thesis's one-pass update keeps them.
    a = 1e8 + rng.normal(0, 1, (21, 21))
    b = a + rng.normal(0, 0.1, a.shape)
    inverse, sweep = kt.onepass_tables(21 * 21)
    expected = ref.pearson(a - 1e8, b - 1e8)
    assert abs(kt.pearson_onepass(a, b, 10, 10, 10, 10, 10, inverse, sweep) - expected) < 1e-8


def test_interpolation_weights():
    a = np.linspace(-9, 9, 721)
    assert np.allclose([kt.spline36(x) for x in a], ref.spline36(a), atol=1e-14)
    assert np.allclose([kt.sinc256(x) for x in a], ref.sinc256(a), atol=1e-14)
    # Both kernels interpolate: 1 at 0, 0 at the other integers.
    for w in (kt.spline36, kt.sinc256):
        assert w(0.0) == 1.0
        assert all(abs(w(float(k))) < 1e-12 for k in range(1, 9))


def test_subpixel_peak_matches_brute_force(rng):
    for kernel, name in ((kt.SPLINE36, "spline36"), (kt.SINC256, "sinc256")):
        p = kt.KERNEL_RADIUS[kernel] + 1
        lags = np.arange(-p, p + 1)
        true = rng.uniform(-0.45, 0.45, 2)
        # A smooth peak sampled at the integer lags.
        plane = np.exp(-((lags[None, :] - true[0]) ** 2 + (lags[:, None] - true[1]) ** 2) / 3.0)
        ox, oy, value = kt.subpixel_peak(plane, kernel)
        bx, by, best = ref.brute_peak(plane, name)
        assert abs(ox - bx) <= 0.0021 and abs(oy - by) <= 0.0021
        assert value >= best - 1e-6
        assert abs(ox - true[0]) < 0.02 and abs(oy - true[1]) < 0.02
        # Results lie on the 1/500 px lattice of the thesis.
        assert abs(ox * 500 - round(ox * 500)) < 1e-6


def test_integer_search_finds_shift(rng):
    image = rng.uniform(0, 255, (60, 60))
    shifted = np.roll(image, (3, -2), axis=(0, 1))
    for criterion in (kt.PEARSON, kt.R1):
        bx, by, value, edge = kt.integer_search_point(criterion, image, shifted, 30, 30, 30, 30,
                                                      7, 5)
        assert (bx - 30, by - 30) == (-2, 3)
        assert abs(value - 1.0) < 1e-12 and not edge


def test_bspline_matches_scipy(rng):
    image = rng.uniform(0, 255, (30, 40))
    c = bspline_coefficients(image)
    xs = rng.uniform(1, 37, 200)
    ys = rng.uniform(1, 27, 200)
    assert np.allclose(ki.bspline_sample(c, xs, ys), ref.bspline(image, xs, ys), atol=1e-9)
    # Out-of-stencil points are NaN, not clamped.
    assert np.isnan(ki.bspline_sample(c, np.array([0.5]), np.array([5.0]))[0])


def test_bspline_gradients_match_finite_differences(rng):
    image = rng.uniform(0, 255, (30, 30))
    gx, gy = bspline_gradients(bspline_coefficients(image))
    j, i = 12, 17
    h = 1e-5
    dx = (ref.bspline(image, [i + h], [j]) - ref.bspline(image, [i - h], [j])) / (2 * h)
    dy = (ref.bspline(image, [i], [j + h]) - ref.bspline(image, [i], [j - h])) / (2 * h)
    assert abs(gx[j, i] - dx[0]) < 1e-5 and abs(gy[j, i] - dy[0]) < 1e-5


def test_icgn_kernel_matches_reference(speckle):
    pattern, image = speckle
    from mesolab.dic import synthetic

    deformed = synthetic.render(pattern, image.shape,
                                synthetic.uniform_strain(0.01, -0.005, 0.002, (80, 80)))
    prepared_gx, prepared_gy = bspline_gradients(bspline_coefficients(image))
    coefficients = bspline_coefficients(deformed, 3)
    for x0, y0 in ((70, 75), (95, 60)):
        guess = np.array([0.3, 0, 0, -0.2, 0, 0], float)
        p = np.empty(6)
        flag, zncc, _ = ki.icgn_point(image, prepared_gx, prepared_gy, coefficients, 3, x0, y0, 10,
                                      guess, 100, 1e-8, 0.0, 10.0, p)
        expected, zncc_ref = ref.icgn_point(image, deformed, x0, y0, 10, guess)
        assert flag == ki.FLAG_OK
        assert np.allclose(p, expected, atol=1e-6)
        assert abs(zncc - zncc_ref) < 1e-8


def test_plane_fit_matches_lstsq(rng):
    u = rng.normal(size=(9, 11))
    v = rng.normal(size=(9, 11))
    u[3, 4] = np.nan
    v[6, 0] = np.nan
    out = np.empty((9, 11, 4))
    ks.plane_fit_gradients(u, v, 5.0, 2, 8, out)
    expected = ref.plane_fit(u, v, 5.0, 2, 8)
    assert np.array_equal(np.isnan(out), np.isnan(expected))
    assert np.allclose(out[np.isfinite(out)], expected[np.isfinite(expected)], atol=1e-10)
