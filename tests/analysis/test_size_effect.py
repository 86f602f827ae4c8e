import numpy as np
import pytest

from mesolab.analysis.size_effect import fit_size_effect, plot_size_effect, size_effect_law
from mesolab.errors import InputError


def test_recovers_parameters_from_noisy_data():
    rng = np.random.default_rng(0)
    sizes = np.repeat([0.05, 0.1, 0.2, 0.4, 0.8], 4)
    b_ft, d0 = 2.4e6, 0.15
    strength = size_effect_law(sizes, b_ft, d0) * (1 + 0.01 * rng.normal(size=sizes.size))
    fit = fit_size_effect(sizes, strength, tensile_strength=3e6)
    assert fit.b_ft == pytest.approx(b_ft, rel=0.03)
    assert fit.d0 == pytest.approx(d0, rel=0.1)
    assert abs(fit.b_ft - b_ft) < 4 * fit.b_ft_error
    assert abs(fit.d0 - d0) < 4 * fit.d0_error
    assert fit.b == pytest.approx(0.8, rel=0.03)
    assert fit.residual_rms < 0.02 * strength.mean()


def test_exact_data_exact_fit_thesis_values():
    # Fig. 3.19 a: D0 = 0.0063 (m), B = 81.89 (f_t = 1 in the plot's units).
    sizes = np.array([0.08, 0.16, 0.32])
    strength = size_effect_law(sizes, 81.89, 0.0063)
    fit = fit_size_effect(sizes, strength)
    assert fit.b_ft == pytest.approx(81.89, rel=1e-6)
    assert fit.d0 == pytest.approx(0.0063, rel=1e-6)
    np.testing.assert_allclose(fit.predict(sizes), strength, rtol=1e-8)


@pytest.mark.parametrize("sizes,strength,text", [
    ([0.1, 0.2], [2.0, 1.5], "at least 3"),
    ([0.1, 0.1, 0.2, 0.2], [2, 2, 1, 1], "at least 3"),
    ([0.1, -0.2, 0.4], [2.0, 1.5, 1.0], "size"),
    ([0.1, 0.2, 0.4], [2.0, 0.0, 1.0], "strength"),
    ([0.1, 0.2, 0.4], [1.0, 1.5, 2.0], "decrease"),
])
def test_bad_inputs(sizes, strength, text):
    with pytest.raises(InputError, match=text):
        fit_size_effect(sizes, strength)


def test_plot_writes_png(tmp_path):
    sizes = np.array([0.05, 0.1, 0.2])
    strength = size_effect_law(sizes, 2e6, 0.1)
    path = plot_size_effect(sizes, strength, fit_size_effect(sizes, strength),
                            tmp_path / "size.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_transitional_size_through_two_points_recovers_eq_3_6():
    from mesolab.analysis.size_effect import transitional_size

    d0 = 0.137
    sizes = (0.08, 0.16)
    strengths = tuple(float(v) for v in size_effect_law(np.array(sizes), 5e6, d0))
    assert transitional_size(sizes, strengths) == pytest.approx(d0, rel=1e-12)
    # no size effect: the strength limit (D0 infinite, every D / D0 = 0)
    assert transitional_size(sizes, (5e6, 5e6)) == float("inf")
    # LEFM's slope (sigma_N ~ D^-1/2) or steeper: D0 = 0
    assert transitional_size(sizes, (5e6, 5e6 / np.sqrt(2.0))) == pytest.approx(0.0, abs=1e-15)
    assert transitional_size(sizes, (5e6, 2e6)) == 0.0
    with pytest.raises(InputError, match="sizes must increase"):
        transitional_size((0.16, 0.08), strengths)


@pytest.mark.parametrize("exponent", [-0.5, -0.6, -1.0])
def test_lefm_rate_or_steeper_is_refused_not_fitted_to_absurd_values(exponent):
    """sigma_N ~ D^exponent with exponent <= -1/2 has no finite D0 > 0 in Eq. 3.6.

    Before the check the fit returned B f_t = 5.5e8 Pa with D0 = 1e-7 m for D^-1 data,
    or a bare "maxfev" message for D^-1/2.
    """
    sizes = np.array([0.05, 0.1, 0.2, 0.4, 0.8])
    strength = 1e6 * (sizes / 0.05) ** exponent
    with pytest.raises(InputError, match=r"LEFM's asymptote .*B f_t sqrt\(D0\)"):
        fit_size_effect(sizes, strength)


def test_small_but_resolved_d0_is_still_fitted():
    # D / D0 = 500 to 8000: near LEFM, yet exact data still fix D0 (above LEFM_LIMIT)
    sizes = np.array([0.05, 0.1, 0.2, 0.4, 0.8])
    strength = size_effect_law(sizes, 3e6, 1e-4)
    fit = fit_size_effect(sizes, strength)
    assert fit.d0 == pytest.approx(1e-4, rel=1e-6)
    assert fit.b_ft == pytest.approx(3e6, rel=1e-6)
