"""Measures of a recorded curve (mesolab.analysis.curves), on curves known by hand."""

from __future__ import annotations

import numpy as np
import pytest

from mesolab.analysis import curves


def _summary(strain, stress, young, broken):
    peak = int(np.argmax(np.abs(stress)))
    curve = np.column_stack((np.arange(len(strain)), strain, stress, np.zeros(len(strain)),
                             broken))
    return {"_curve": curve, "young_modulus": young, "peak_stress": float(stress[peak]),
            "strain_at_peak": float(strain[peak])}


def test_nonlinearity_is_zero_for_a_curve_linear_to_its_peak():
    strain = np.linspace(0.0, 4e-4, 41)
    stress = 30e9 * strain
    summary = _summary(strain, stress, 30e9, np.zeros(41))
    assert curves.nonlinearity(summary) == pytest.approx(0.0, abs=1e-12)


def test_nonlinearity_is_one_minus_secant_over_initial_tangent():
    # bilinear: E0 = 30 GPa to 1e-4, then 10 GPa to the peak at 4e-4:
    # sigma_peak = 3 + 3 = 6 MPa, secant 15 GPa, so 1 - 15/30 = 0.5
    strain = np.linspace(0.0, 4e-4, 401)
    stress = np.where(strain <= 1e-4, 30e9 * strain, 3e6 + 10e9 * (strain - 1e-4))
    broken = np.where(strain > 1e-4, np.round((strain - 1e-4) * 1e5), 0.0)
    summary = _summary(strain, stress, 30e9, broken)
    detail = curves.nonlinearity(summary, detail=True)
    assert detail["nonlinearity"] == pytest.approx(0.5, rel=1e-9)
    # beams broken up to the peak row: the pre-peak micro-cracking
    assert detail["broken_before"] == int(broken[-1])


def test_nonlinearity_is_undetermined_without_a_peak_strain():
    summary = _summary(np.zeros(3), np.zeros(3), 30e9, np.zeros(3))
    assert np.isnan(curves.nonlinearity(summary))


def test_work_of_fracture_is_the_length_times_the_area_under_the_curve():
    # a triangle: 0 to 3 MPa at 1e-4, back to 0 at 3e-4: area 3e6 * 3e-4 / 2 = 450 Pa;
    # times L = 0.1 m -> 45 N/m
    strain = np.array([0.0, 1e-4, 2e-4, 3e-4])
    stress = np.array([0.0, 3e6, 1.5e6, 0.0])
    summary = _summary(strain, stress, 30e9, np.zeros(4))
    assert curves.work_of_fracture(summary, 0.1) == pytest.approx(45.0, rel=1e-12)
    # compression: the same with both signs flipped
    summary = _summary(-strain, -stress, 30e9, np.zeros(4))
    assert curves.work_of_fracture(summary, 0.1) == pytest.approx(45.0, rel=1e-12)


def test_energy_ductility_is_post_over_pre_peak_energy():
    # Sect. 5.1's definition; pre-peak 3e6 * 1e-4 / 2 = 150 Pa, post-peak
    # (3 + 1.5)/2 e6 * 1e-4 + 1.5/2 e6 * 1e-4 = 300 Pa: ratio 2
    strain = np.array([0.0, 1e-4, 2e-4, 3e-4])
    stress = np.array([0.0, 3e6, 1.5e6, 0.0])
    summary = _summary(strain, stress, 30e9, np.zeros(4))
    assert curves.energy_ductility(summary) == pytest.approx(2.0, rel=1e-12)
    # a run that ends above half its peak has not shown its post-peak energy
    summary = _summary(strain[:3], np.array([0.0, 3e6, 2e6]), 30e9, np.zeros(3))
    assert np.isnan(curves.energy_ductility(summary))


def _curve(strain, stress):
    return {"_curve": np.column_stack((np.arange(len(strain)), strain, stress))}


def test_ductility_is_the_strain_ratio_of_the_post_peak_branch():
    """curves.ductility: strain where the stress falls for good below half its peak over
    the strain at peak; NaN when the run stopped before it fell that far."""
    strain = np.linspace(0.0, 5e-4, 501)
    # linear softening from 1e-4 (peak 1) to zero at 5e-4: half the peak at 3e-4
    stress = np.where(strain <= 1e-4, strain / 1e-4, (5e-4 - strain) / 4e-4)
    assert curves.ductility(_curve(strain, stress)) == pytest.approx(3.0, rel=1e-9)
    # perfectly brittle: zero one row after the peak (half-way at 1.005e-4)
    brittle = np.where(strain <= 1e-4, strain / 1e-4, 0.0)
    assert curves.ductility(_curve(strain, brittle)) == pytest.approx(1.005, rel=1e-9)
    # a dip below half that recovers (a lattice oscillation) does not end the branch
    dip = stress.copy()
    dip[150] = 0.4
    assert curves.ductility(_curve(strain, dip)) == pytest.approx(3.0, rel=1e-9)
    # cut short by max_strain at 0.7 of the peak: undetermined, not a number
    short = np.where(strain <= 1e-4, strain / 1e-4, 1.0 - 0.3 * (strain - 1e-4) / 4e-4)
    assert np.isnan(curves.ductility(_curve(strain, short)))
    # the sign of compression does not matter
    assert curves.ductility(_curve(-strain, -stress)) == pytest.approx(3.0, rel=1e-9)
