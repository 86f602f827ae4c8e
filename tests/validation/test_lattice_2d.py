"""2D lattice validation runs (Sect. 5.1): tension, compression and shear patterns."""

import numpy as np
import pytest
from lattice_cases import broken_beams, principal_angle, run_case

pytestmark = pytest.mark.validation

MATERIAL = {"k_l": 1.0, "p": 0.6, "p_compression": 0.2, "eps_min": 0.0002, "young": 20e9}


def test_notched_tension_cracks_from_the_notch_across_the_load(tmp_path):
    size = 0.06
    summary, run = run_case(
        tmp_path, {"size": [size, size], "cell": 0.001, "seed": 2,
                   "notches": [{"x": 0.0, "y": size / 2, "width": 0.002, "depth": 0.005}]},
        MATERIAL, {"test": "tension", "max_strain": 0.001, "stop_at_fraction_of_peak": 0.05})
    assert summary["stop_reason"] == "stress_below_fraction_of_peak"
    assert summary["strain_at_peak"] < 0.6 * MATERIAL["eps_min"]  # thesis: 0.7-0.9e-4
    assert summary["young_modulus"] == pytest.approx(20e9, rel=1e-3)
    centre, direction, step = broken_beams(run)
    first = centre[np.argsort(step, kind="stable")[:5]]
    tip = np.array([0.005, size / 2])
    assert np.linalg.norm(first - tip, axis=1).max() < 0.1 * size  # starts at the notch
    assert np.ptp(centre[:, 0]) > 0.8 * size  # crosses the specimen
    assert np.std(centre[:, 1]) < 0.1 * size  # a narrow band ...
    angle = principal_angle(centre)
    assert min(angle, 180 - angle) < 20  # ... perpendicular to the load (along x)
    assert np.mean(np.abs(direction[:, 1])) > 0.6  # beams broken along the load


def test_compression_breaks_beams_across_the_load(tmp_path):
    # Fig. 5.2a: p > 0.2 gives cracks parallel to the load: beams across it break
    summary, run = run_case(
        tmp_path, {"size": [0.05, 0.05], "cell": 0.002, "seed": 3},
        {**MATERIAL, "p": 0.3, "p_compression": None},
        {"test": "compression", "step": 4e-9, "max_strain": 0.0025,
         "stop_at_fraction_of_peak": 0.5})
    assert summary["peak_stress"] < 0
    assert summary["broken_beams"] > 50
    _, direction, _ = broken_beams(run)
    across = np.abs(direction[:, 0]) > np.abs(direction[:, 1])
    assert across.mean() > 0.8
    assert abs(summary["strain_at_peak"]) > MATERIAL["eps_min"]  # compression is stronger


def test_shear_gives_an_inclined_crack(tmp_path):
    size = 0.05
    summary, run = run_case(
        tmp_path, {"size": [size, size], "cell": 0.002, "seed": 1}, MATERIAL,
        {"test": "shear", "edges": "rough", "step": 4e-9, "max_strain": 0.003,
         "stop_at_fraction_of_peak": 0.3})
    # the elastic slope tau / gamma is a shear modulus: below E, and no Young modulus
    assert np.isnan(summary["young_modulus"]) and np.isnan(summary["poisson_ratio"])
    assert 0.2 * MATERIAL["young"] < summary["shear_modulus"] < 0.8 * MATERIAL["young"]
    centre, _, _ = broken_beams(run)
    inner = centre[(centre[:, 1] > 0.15 * size) & (centre[:, 1] < 0.85 * size)]
    assert len(inner) > 20
    angle = principal_angle(inner)
    assert 25 < min(angle, 180 - angle) < 80  # inclined, neither along nor across
