import numpy as np
import pytest

from mesolab.errors import InputError
from mesolab.specimen.grading import (
    PRESETS,
    aggregate_diameters,
    fuller_passing,
    make_grading,
    measure,
    sieve_fractions,
    walraven_cross_section,
)


def test_fuller_is_sqrt_law_and_passes_everything_at_d_max():
    d_max = 0.016
    sizes = np.array([0.001, 0.002, 0.004, 0.008, 0.016, 0.02])
    passing = fuller_passing(sizes, d_max)
    assert passing[4] == pytest.approx(100.0)
    assert passing[5] == pytest.approx(100.0)
    np.testing.assert_allclose(passing[:5], 100.0 * np.sqrt(sizes[:5] / d_max))
    # Quadrupling the sieve size doubles the passing percentage (Eq. 2.3).
    assert passing[3] == pytest.approx(2.0 * passing[1])


def test_walraven_polynomial_values():
    # P_c(D_max) = 1.065 - 0.053 - 0.012 - 0.0045 + 0.0025 = 0.998 (times P_k).
    assert walraven_cross_section(0.016, 0.016, 0.7) == pytest.approx(0.7 * 0.998)
    values = walraven_cross_section(np.linspace(0, 0.016, 50), 0.016)
    assert values[0] == 0.0 and np.all(np.diff(values) > 0)
    curve = make_grading("walraven", 0.016)
    assert curve(0.016) == pytest.approx(100.0)
    # The section distribution holds more small circles than the 3D Fuller curve says.
    assert curve(0.004) > fuller_passing(0.004, 0.016)


def test_presets_honour_the_text():
    assert make_grading("sand")(0.0005) == pytest.approx(50.0)     # d50 0.5 mm
    assert make_grading("gravel")(0.002) == pytest.approx(50.0)    # d50 2 mm
    assert make_grading("gravel").d_max == pytest.approx(0.016)
    assert make_grading("fig5.17")(0.0035) == pytest.approx(50.0)
    assert make_grading("fig5.18")(0.012) == pytest.approx(50.0)
    for name in PRESETS:
        assert make_grading(name)(1.0) == pytest.approx(100.0)


def test_table_truncation_rescales_to_100():
    curve = make_grading("gravel", d_max=0.008)
    assert curve.d_max == pytest.approx(0.008)
    assert curve(0.008) == pytest.approx(100.0)
    assert curve(0.002) == pytest.approx(50.0 / 81.0 * 100.0)


@pytest.mark.parametrize("bad", ["nonsense", [(0.001, 0.0)], [(0.002, 0.0), (0.001, 100.0)],
                                 [(0.001, 50.0), (0.002, 40.0), (0.004, 100.0)],
                                 [(0.001, 0.0), (0.002, 90.0)]])
def test_bad_gradings_raise(bad):
    with pytest.raises(InputError):
        make_grading(bad)


def test_fuller_requires_d_max():
    with pytest.raises(InputError, match="d_max"):
        make_grading("fuller")


@pytest.mark.parametrize("grading,d_max,size", [("fuller", 0.016, (0.2, 0.2)),
                                                 ("fig5.17", None, (0.2, 0.2)),
                                                 ("walraven", 0.016, (0.2, 0.2)),
                                                 ("fig5.18", None, (0.1, 0.1, 0.1))])
def test_diameters_reproduce_curve_and_fraction(grading, d_max, size):
    rng = np.random.default_rng(3)
    fraction = 0.45
    diameters = aggregate_diameters(grading, size, fraction, rng, d_max=d_max)
    dimension = len(size)
    assert np.all(np.diff(diameters) <= 0)
    assert diameters[-1] >= 0.002
    total = measure(diameters, dimension).sum() / np.prod(size)
    assert total == pytest.approx(fraction, rel=0.01)
    curve = make_grading(grading, d_max)
    edges = np.geomspace(0.002, curve.d_max, 6)
    expected = sieve_fractions(curve, edges)
    counts = np.histogram(diameters, bins=edges, weights=measure(diameters, dimension))[0]
    got = counts / counts.sum()
    # Coarse sieves hold few particles: allow one largest particle of slack per interval.
    slack = measure(edges[1:], dimension) / measure(diameters, dimension).sum()
    assert np.all(np.abs(got - expected) <= np.maximum(0.02, 1.5 * slack))


def test_same_seed_same_diameters():
    a = aggregate_diameters("fig5.17", (0.1, 0.1), 0.4, np.random.default_rng(7))
    b = aggregate_diameters("fig5.17", (0.1, 0.1), 0.4, np.random.default_rng(7))
    np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("kwargs", [{"fraction": 0.0}, {"fraction": 1.2}, {"d_min": -1.0},
                                    {"d_min": 0.02}, {"size": (0.2,)}, {"size": (0.005, 0.005)}])
def test_bad_diameter_inputs(kwargs):
    arguments = {"grading": "fig5.17", "size": (0.2, 0.2), "fraction": 0.4,
                 "rng": np.random.default_rng(0)} | kwargs
    with pytest.raises(InputError):
        aggregate_diameters(**arguments)


def test_d_min_at_the_curves_top_names_the_top_not_the_capped_d_max():
    """A d_max above fig5.17's 8 mm top is capped to it; d_min = 8 mm then leaves no
    aggregate, and the message must not report the user's 16 mm as 8 mm."""
    with pytest.raises(InputError) as error:
        aggregate_diameters("fig5.17", (0.1, 0.1), 0.4, np.random.default_rng(0),
                            d_min=0.008, d_max=0.016)
    assert str(error.value) == ("d_min must be < the grading's top size 0.008 m, which "
                                "caps d_max = 0.016 m (got 0.008)")


def test_truncation_where_nothing_passes_is_one_input_error():
    # before: ZeroDivisionError from rescaling a 0 % top to 100 %
    table = [(0.001, 0.0), (0.002, 0.0), (0.004, 100.0)]
    with pytest.raises(InputError, match=r"d_max must exceed 0\.002 m, the largest sieve "
                                         r"that passes 0 %"):
        make_grading(table, d_max=0.0015)
    curve = make_grading(table, d_max=0.003)
    assert curve(0.003) == pytest.approx(100.0)
    assert curve(0.002) == 0.0
