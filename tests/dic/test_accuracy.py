"""Accuracy on synthetic speckle deformed exactly (Fourier shift, render-and-bin).

Figures printed with ``pytest -s`` are the ones quoted in docs/dic.md.
"""

from __future__ import annotations

import numba
import numpy as np
import pytest

from mesolab.dic import flags, synthetic
from mesolab.dic.correlate import correlate_thesis
from mesolab.dic.grid import make_grid
from mesolab.dic.icgn import correlate_icgn
from mesolab.dic.strain import compute_strain

SHIFTS = np.round(np.arange(0.0, 1.0, 0.125), 3)


def _errors(result, u, v):
    ok = result.valid()
    return result.u[ok] - u, result.v[ok] - v


def test_icgn_subpixel_translations_meet_accuracy_target(speckle):
    _, image = speckle
    grid = make_grid(image.shape, 31, 8)
    worst_bias = worst_noise = 0.0
    for shift in SHIFTS:
        deformed = synthetic.fourier_shift(image, shift, 0.5 * shift)
        result = correlate_icgn(image, deformed, grid)
        assert result.valid().all()
        eu, ev = _errors(result, shift, 0.5 * shift)
        worst_bias = max(worst_bias, abs(eu.mean()), abs(ev.mean()))
        worst_noise = max(worst_noise, eu.std(), ev.std())
    print(f"\nIC-GN subset 31, 4 px speckle: max |bias| {worst_bias:.5f} px, "
          f"max noise {worst_noise:.5f} px")
    assert worst_bias < 0.005
    assert worst_noise < 0.01


@pytest.mark.parametrize("interpolation", ["sinc256", "spline36"])
@pytest.mark.parametrize("criterion", ["pearson", "r1"])
def test_thesis_subpixel_translations(speckle, criterion, interpolation):
    _, image = speckle
    grid = make_grid(image.shape, 31, 16, roi=(10, 10, 150, 150))
    worst_bias = worst_noise = 0.0
    for shift in SHIFTS[::2]:
        deformed = synthetic.fourier_shift(image, shift, -shift)
        result = correlate_thesis(image, deformed, grid, criterion, interpolation)
        assert result.valid().mean() > 0.9
        eu, ev = _errors(result, shift, -shift)
        worst_bias = max(worst_bias, abs(eu.mean()), abs(ev.mean()))
        worst_noise = max(worst_noise, eu.std(), ev.std())
    print(f"\nthesis {criterion}/{interpolation}: max |bias| {worst_bias:.4f} px, "
          f"max noise {worst_noise:.4f} px")
    assert worst_bias < 0.03
    assert worst_noise < 0.03


def test_large_translation_found_by_fft_guess(speckle):
    _, image = speckle
    deformed = synthetic.fourier_shift(image, 23.4, -17.25)
    grid = make_grid(image.shape, 31, 10, roi=(30, 30, 130, 130))
    for result in (correlate_icgn(image, deformed, grid),
                   correlate_thesis(image, deformed, grid)):
        assert result.valid().all()
        assert np.allclose(result.u, 23.4, atol=0.02) and np.allclose(result.v, -17.25, atol=0.02)


@pytest.mark.parametrize("strain", [0.001, 0.0033])
def test_uniform_strain_recovered(speckle, strain):
    pattern, image = speckle
    deformed = synthetic.render(pattern, image.shape,
                                synthetic.uniform_strain(strain, -0.3 * strain, 0.0, (80, 80)))
    grid = make_grid(image.shape, 31, 6, roi=(10, 10, 150, 150))
    icgn = correlate_icgn(image, deformed, grid)
    s = compute_strain(icgn.u, icgn.v, 6, 31, window=5)
    assert abs(np.nanmean(s.exx) - strain) < 2e-5
    assert abs(np.nanmean(s.eyy) + 0.3 * strain) < 2e-5
    # IC-GN measures the gradient in the shape function too.
    assert abs(np.nanmean(icgn.parameters[..., 1]) - strain) < 2e-5
    thesis = correlate_thesis(image, deformed, grid)
    s = compute_strain(thesis.u, thesis.v, 6, 31, window=5)
    print(f"\nstrain {strain}: IC-GN {np.nanmean(compute_strain(icgn.u, icgn.v, 6, 31).exx):.6f}, "
          f"thesis {np.nanmean(s.exx):.6f} +- {np.nanstd(s.exx):.6f}")
    assert abs(np.nanmean(s.exx) - strain) < 2e-4


def test_noise_falls_with_subset_size(speckle):
    """Fig. 3.8: the standard deviation of a zero strain falls as the subset grows."""
    _, image = speckle
    noisy_ref = synthetic.add_noise(image, 3.0, seed=1)
    noisy_def = synthetic.add_noise(image, 3.0, seed=2)
    spreads = []
    for subset in (11, 21, 41):
        grid = make_grid(image.shape, subset, 5, roi=(10, 10, 150, 150))
        result = correlate_thesis(noisy_ref, noisy_def, grid)
        spreads.append(float(np.nanstd(compute_strain(result.u, result.v, 5, subset).exx)))
    print("\nstd(exx) for subsets 11, 21, 41:", [f"{s:.5f}" for s in spreads])
    assert spreads[0] > spreads[1] > spreads[2]


def test_too_large_subset_blurs_a_band():
    """Figs. 3.11-3.12: a large subset smears the edges of a strained band."""
    shape = (90, 400)
    pattern = synthetic.SpecklePattern(shape, size=4.0, seed=3)
    image = synthetic.render(pattern, shape)
    field = synthetic.stripes(width=80.0, strain=0.01, origin=120.0)
    deformed = synthetic.render(pattern, shape, field)
    errors, widths = [], []
    for subset in (15, 61):
        grid = make_grid(shape, subset, 4, roi=(0, 10, 400, 80))
        result = correlate_icgn(image, deformed, grid)
        s = compute_strain(result.u, result.v, 4, subset, window=3)
        band = (grid.xs > 60) & (grid.xs < 260)
        line = np.median(s.exx[1:-1][:, band], axis=0)
        exact = synthetic.stripes_strain(grid.xs[band], 80.0, 0.01, 120.0)
        errors.append(float(np.sqrt(np.mean((line - exact) ** 2))))
        from mesolab.dic.strain import localized_zone_width

        zone = localized_zone_width(grid.xs[band], line, background=0.0)
        widths.append(zone.width)
        if subset == 15:
            # Eq. 3.7: the elongation of the band is its width times its strain.
            assert abs(zone.elongation - 0.8) < 0.08
    print(f"\nband rms error subset 15: {errors[0]:.5f}, subset 61: {errors[1]:.5f}; "
          f"half-maximum widths {widths[0]:.1f}, {widths[1]:.1f} px (exact 80)")
    assert errors[1] > 1.5 * errors[0]
    assert abs(widths[0] - 80.0) < 8.0


def test_failed_points_are_flagged_never_silently_wrong(speckle, rng):
    _, image = speckle
    reference = image.copy()
    reference[:, :60] = 100.0  # flat: no texture on the left
    deformed = synthetic.fourier_shift(image, 0.3, 0.2)
    deformed[:, :60] = 100.0
    deformed[:, 110:] = rng.uniform(0, 255, (160, 50))  # unrelated on the right
    grid = make_grid(image.shape, 21, 10)
    for result in (correlate_icgn(reference, deformed, grid),
                   correlate_thesis(reference, deformed, grid)):
        bad = ~result.valid()
        assert np.all(np.isnan(result.u[bad])) and np.all(np.isfinite(result.u[~bad]))
        left = grid.xs + 10 < 60
        right = grid.xs - 10 >= 110
        assert np.all(bad[:, left]) and np.all(bad[:, right])
        assert np.all(result.flags[:, left] == flags.NO_TEXTURE)
        # Subsets wholly inside the shifted speckle are right; mixed ones near the fixed
        # flat edge legitimately see a mixture of 0 and 0.3 px.
        inside = (grid.xs - 10 >= 60) & (grid.xs + 10 < 110)
        # (the thesis method also needs a margin for its correlation plane: skip edge rows)
        assert np.all(result.valid()[1:-1, inside])
        assert np.allclose(result.u[1:-1, inside], 0.3, atol=0.01)


def test_results_do_not_depend_on_thread_count(speckle):
    pattern, image = speckle
    deformed = synthetic.render(pattern, image.shape, synthetic.sinusoid(0.8, 60.0))
    grid = make_grid(image.shape, 21, 7)
    results = []
    before = numba.get_num_threads()
    try:
        for threads in sorted({1, numba.config.NUMBA_NUM_THREADS}):
            numba.set_num_threads(threads)
            results.append((correlate_icgn(image, deformed, grid),
                            correlate_thesis(image, deformed, grid)))
    finally:
        numba.set_num_threads(before)
    for a, b in zip(results[0], results[-1], strict=True):
        assert np.array_equal(a.u, b.u, equal_nan=True)
        assert np.array_equal(a.flags, b.flags)


def test_roi_at_the_image_corner_keeps_its_points(speckle):
    """A small ROI in the image corner, translated up and to the right.

    Its one seed used to be the corner point, whose subset leaves the image when the
    specimen moves up by 1.7 px: no seed, so every point was ``no_initial_guess``.
    """
    _, image = speckle
    deformed = synthetic.fourier_shift(image, 2.3, -1.7)
    grid = make_grid(image.shape, 21, 5, roi=(0, 0, 41, 41))
    result = correlate_icgn(image, deformed, grid)
    ok = result.valid()
    # Only the top row's subsets (y from 0) really leave the image, by 1.7 px.
    assert ok[1:].all() and not ok[0].any()
    assert np.abs(result.u[ok] - 2.3).max() < 0.01
    assert np.abs(result.v[ok] + 1.7).max() < 0.01


def test_denser_seeds_are_tried_when_every_seed_fails():
    """A 3 % dilation of a 61x61 px image: every border subset leaves the image.

    The default seeds (the four corner points of the 9x9 grid) all fail; the interior
    7x7 points are measurable and must be found, with u = 0.03 (x - 30) exactly.
    """
    shape = (61, 61)
    pattern = synthetic.SpecklePattern(shape, size=4.0, seed=5)
    image = synthetic.render(pattern, shape)
    deformed = synthetic.render(pattern, shape, synthetic.uniform_strain(0.03, 0.03, 0.0, (30, 30)))
    grid = make_grid(shape, 21, 5)
    result = correlate_icgn(image, deformed, grid)
    ok = result.valid()
    assert ok[1:-1, 1:-1].all()
    assert np.abs(result.u[ok] - 0.03 * (result.x[ok] - 30)).max() < 0.005
    assert np.abs(result.v[ok] - 0.03 * (result.y[ok] - 30)).max() < 0.005
