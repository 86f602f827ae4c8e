import numpy as np
import pytest
from scipy.spatial.distance import pdist

from mesolab.config import validate
from mesolab.errors import InputError
from mesolab.specimen.aggregates import AggregatesConfig, generate_aggregates, place_aggregates
from mesolab.specimen.grading import measure


def _brute_force_ok(result, spacing=1.1, margin=1.1):
    centres, diameters = result.centres, result.diameters
    size = np.asarray(result.size)
    half = margin * diameters[:, None] / 2
    inside = np.all((centres >= half) & (centres <= size - half))
    limits = pdist(diameters[:, None], lambda a, b: spacing * (a[0] + b[0]) / 2)
    return inside and np.all(pdist(centres) > limits)


@pytest.mark.parametrize("size,fraction", [((0.06, 0.05), 0.5), ((0.04, 0.04, 0.03), 0.35)])
def test_spacing_rule_and_inside_brute_force(size, fraction):
    result = generate_aggregates(size, grading="fuller", d_max=0.008, fraction=fraction,
                                 seed=11)
    assert result.centres.shape == (result.diameters.size, len(size))
    assert _brute_force_ok(result)
    reached = measure(result.diameters, len(size)).sum() / np.prod(size)
    assert result.fraction == pytest.approx(reached)
    assert result.fraction >= fraction - 0.01


def test_dense_packing_never_violates_spacing():
    # Many particles will not fit: the skipped ones must not break the rule.
    diameters = np.full(400, 0.004)
    result = place_aggregates(diameters, (0.05, 0.05), np.random.default_rng(2),
                              max_attempts=200)
    assert result.skipped > 0
    assert result.skipped + result.diameters.size == 400
    assert _brute_force_ok(result)


def test_custom_spacing_and_margin():
    result = place_aggregates(np.full(30, 0.004), (0.05, 0.05), np.random.default_rng(4),
                              spacing=1.5, margin=1.0)
    assert _brute_force_ok(result, spacing=1.5, margin=1.0)


def test_same_seed_same_result_and_other_seed_differs():
    a = generate_aggregates((0.1, 0.1), grading="fig5.17", fraction=0.4, seed=5)
    b = generate_aggregates((0.1, 0.1), grading="fig5.17", fraction=0.4, seed=5)
    c = generate_aggregates((0.1, 0.1), grading="fig5.17", fraction=0.4, seed=6)
    np.testing.assert_array_equal(a.centres, b.centres)
    np.testing.assert_array_equal(a.diameters, b.diameters)
    assert not np.array_equal(a.centres[:5], c.centres[:5])


def test_impossible_fraction_raises_with_numbers():
    with pytest.raises(InputError, match=r"aggregates\.fraction: target area fraction 0\.75"
                                         r".*reached 0\.\d+"):
        generate_aggregates((0.05, 0.05), grading="fig5.17", fraction=0.75, seed=1,
                            max_attempts=500)


def test_large_2d_specimen_is_fast_and_reaches_target():
    result = generate_aggregates((0.3, 0.3), grading="fig5.17", fraction=0.5, seed=0)
    assert result.diameters.size > 4000
    assert result.fraction == pytest.approx(0.5, abs=0.005)
    assert result.skipped == 0


def test_config_validation_messages():
    config = validate(AggregatesConfig, {"grading": "gravel", "fraction": 0.5}, "aggregates")
    assert config.d_min == 0.002
    result = generate_aggregates((0.1, 0.1), **config.model_dump())
    assert result.fraction >= 0.49
    for data, text in [({"fraction": 0.9}, "aggregates.fraction"),
                       ({"d_min": -1}, "aggregates.d_min"),
                       ({"grading": "fuller"}, "d_max is required"),
                       ({"grading": "gravel", "d_min": 0.004, "d_max": 0.003}, "d_max must be"),
                       ({"grading": "marble"}, "aggregates.grading"),
                       ({"colour": "red"}, "not a known key")]:
        with pytest.raises(InputError, match=text):
            validate(AggregatesConfig, data, "aggregates")
