"""Eq. 4.24 taken literally (the thesis's stress scale) beside the calibrated stress."""

import numpy as np
import pytest

from mesolab.analysis.stress import thesis_section_stress, thesis_stress_from_calibrated
from mesolab.errors import InputError


def _section(rng, n, dim=2):
    direction = rng.normal(size=(n, dim))
    direction /= np.linalg.norm(direction, axis=1)[:, None]
    strain = rng.uniform(-1e-4, 4e-4, n)
    k_l = rng.choice([0.1, 0.3, 0.07], n)          # Table 5.6 phases
    young = np.where(k_l == 0.1, 20e9, np.where(k_l == 0.3, 60e9, 14e9))
    return strain, direction, k_l, young


def test_parallel_beams_carry_k_l_E_eps_each():
    # n beams along the section normal, one strain: F/A = n k_l E eps (Eq. 4.24).
    n, eps = 7, 3e-4
    direction = np.tile([0.0, 1.0], (n, 1))
    args = (np.full(n, eps), direction, np.full(n, 0.1), np.full(n, 20e9), [0.0, 1.0])
    assert thesis_section_stress(*args) == pytest.approx(n * 0.1 * 20e9 * eps)
    assert thesis_section_stress(*args, per_beam=True) == pytest.approx(0.1 * 20e9 * eps)


def test_sum_grows_with_the_section_mean_does_not():
    # Fig. 4.34: twice the beams across the same section, twice the (non-normalised) load.
    rng = np.random.default_rng(3)
    strain, direction, k_l, young = _section(rng, 40)
    twice = [np.concatenate([a, a]) for a in (strain, direction, k_l, young)]
    one = thesis_section_stress(strain, direction, k_l, young, [0.0, 1.0])
    two = thesis_section_stress(*twice, [0.0, 1.0])
    assert two == pytest.approx(2 * one)
    assert thesis_section_stress(*twice, [0.0, 1.0], per_beam=True) == pytest.approx(
        thesis_section_stress(strain, direction, k_l, young, [0.0, 1.0], per_beam=True))


def test_direction_sign_and_removed_beams():
    rng = np.random.default_rng(4)
    strain, direction, k_l, young = _section(rng, 30, dim=3)
    normal = np.array([0.0, 0.0, 1.0])
    base = thesis_section_stress(strain, direction, k_l, young, normal)
    assert thesis_section_stress(strain, -direction, k_l, young, normal) == pytest.approx(base)
    alive = np.ones(30, bool)
    alive[:10] = False
    reduced = thesis_section_stress(strain, direction, k_l, young, normal, alive=alive)
    assert reduced == pytest.approx(
        thesis_section_stress(strain[10:], direction[10:], k_l[10:], young[10:], normal))
    # a removed beam still counts in the mean: it crossed the section initially
    per = thesis_section_stress(strain, direction, k_l, young, normal, alive=alive,
                                per_beam=True)
    assert per == pytest.approx(reduced / 30)


def test_conversion_from_calibrated_stress_is_exact():
    # sigma = raw / lambda, raw = sum k_l E eps |c| / sum k_l (stress.py): inverting it
    # must give the literal sum for any section and any lambda.
    rng = np.random.default_rng(5)
    strain, direction, k_l, young = _section(rng, 50)
    normal = np.array([0.0, 1.0])
    raw = np.sum(k_l * young * strain * np.abs(direction @ normal)) / k_l.sum()
    lam = 0.47
    literal = thesis_section_stress(strain, direction, k_l, young, normal)
    assert thesis_stress_from_calibrated(raw / lam, lam, k_l.sum()) == pytest.approx(literal)
    assert thesis_stress_from_calibrated(raw / lam, lam, k_l.sum(), 50) == pytest.approx(
        literal / 50)
    curve = np.array([0.0, raw / lam, 2 * raw / lam])
    np.testing.assert_allclose(thesis_stress_from_calibrated(curve, lam, k_l.sum()),
                               [0.0, literal, 2 * literal])


@pytest.mark.parametrize("kwargs", [
    {"normal": [0.0, 2.0]},
    {"k_l": np.full(3, 0.1)},
    {"direction": np.ones((5, 3))},
    {"alive": np.ones(4, bool)},
])
def test_bad_input(kwargs):
    args = {"strain": np.zeros(5), "direction": np.tile([0.0, 1.0], (5, 1)),
            "k_l": np.full(5, 0.1), "young": np.full(5, 2e10), "normal": [0.0, 1.0]}
    with pytest.raises(InputError):
        thesis_section_stress(**(args | kwargs))
    with pytest.raises(InputError, match="factor"):
        thesis_stress_from_calibrated(1e6, 0.0, 1.0)
    with pytest.raises(InputError, match="count"):
        thesis_stress_from_calibrated(1e6, 0.5, 1.0, 0)
