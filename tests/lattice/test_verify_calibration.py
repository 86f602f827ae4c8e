"""The Sect. 5.1 case of ``mesolab verify``: its scenarios and its crack measure."""

from __future__ import annotations

import numpy as np
import pytest

from mesolab.lattice.scenario import parse_scenario
from mesolab.lattice.verify_calibration import (
    COMPRESSION_P,
    TENSION_P,
    _rising,
    broken_inclination,
    one_phase,
)
from mesolab.record.files import write_csv
from mesolab.specimen.build import build_specimen


def test_scenarios_are_table_5_1s_one_phase_lattice():
    tension = parse_scenario(one_phase("tension", 0.1, 0.001, 0.025, 0.001, notch=True))
    assert tension.material.k_l == 1.0 and tension.material.eps_min == 0.0002
    assert tension.material.p == 0.025 and tension.material.p_compression is None
    (notch,) = tension.specimen.notches
    assert (notch.x, notch.y) == (0.0, 0.05)  # mid-height of the left side
    compression = parse_scenario(one_phase("compression", 0.1, 0.002, 0.6, 0.003))
    assert compression.loading.test == "compression" and compression.loading.edges == "smooth"
    assert not compression.specimen.notches
    assert set(TENSION_P) <= set(COMPRESSION_P)  # Fig. 5.6's cases are among Table 5.1's


def test_broken_inclination_is_the_removed_beams_mean_angle_from_the_horizontal(tmp_path):
    data = one_phase("compression", 0.02, 0.002, 0.3, 0.003)
    specimen = build_specimen(parse_scenario(data).specimen)
    vector = specimen.position[specimen.beams[:, 1]] - specimen.position[specimen.beams[:, 0]]
    angle = np.degrees(np.arctan2(np.abs(vector[:, 1]), np.abs(vector[:, 0])))
    flat, steep = int(np.argmin(angle)), int(np.argmax(angle))
    assert angle[flat] < 15 and angle[steep] > 75

    def measured(beams):
        write_csv(tmp_path / "broken.csv", ("step", "beam", "x", "y", "z", "phase", "strain"),
                  [(1, b, 0.0, 0.0, 0.0, 0, 0.0) for b in beams])
        return broken_inclination(data, {"_out": str(tmp_path)})

    assert measured([flat]) == pytest.approx(angle[flat])
    assert measured([flat, steep]) == pytest.approx(0.5 * (angle[flat] + angle[steep]))
    assert np.isnan(measured([]))


def test_rising_means_strictly_increasing():
    assert _rising([1.0, 2.0, 3.5])
    assert not _rising([1.0, 1.0, 2.0])
    assert not _rising([3.0, 2.0, 4.0])


def test_each_tension_row_reports_its_own_runs_ductility(tmp_path, monkeypatch):
    """The case on synthetic runs: a row must show its own p's post/pre-peak energy.

    (Until 2026-12-17 every tension row printed the last run's, so the report read one
    ductility for all three p while its check compared three different ones.)
    """
    import mesolab.lattice.verify_calibration as case

    tail = {0.001: 2, 0.025: 7, 0.3: 3}  # post-peak rows of each synthetic tension run

    def fake_run(data, out):
        out.mkdir(parents=True)
        write_csv(out / "broken.csv", ("step", "beam", "x", "y", "z", "phase", "strain"),
                  [(1, 0, 0.003, 0.025, 0.0, 0, 0.0)])
        p, test = data["material"]["p"], data["loading"]["test"]
        strain = np.arange(11) * 1e-5
        stress = 1e6 * np.minimum(strain / 1e-4, 1.0)  # linear to a peak at 1e-4
        n = tail[p] if test == "tension" else 1
        strain = np.append(strain, 1e-4 + 1e-5 * np.arange(1, n + 1))
        stress = np.append(stress, np.linspace(0.9e6, 0.05e6, n))
        curve = np.column_stack([np.arange(len(strain)), strain, stress,
                                 np.zeros_like(strain), np.zeros_like(strain)])
        return {"peak_stress": 1e6, "strain_at_peak": 1e-4, "young_modulus": 1e10,
                "_curve": curve, "_out": str(out), "stop_reason": "test", "broken_beams": 1}

    monkeypatch.setattr(case, "run_scenario", fake_run)
    result = case.case_calibration(tmp_path, quick=True)
    expected = {p: case.energy_ductility(fake_run(one_phase("tension", 0.05, 0.001, p, 0.001),
                                                  tmp_path / f"again{p}"))
                for p in TENSION_P}
    values = np.array(list(expected.values()))
    assert np.isfinite(values).all() and len(set(np.round(values, 3))) == 3  # three numbers
    for p in TENSION_P:
        (row,) = [r for r in result["rows"] if r.startswith(f"tension, p = {p}:")]
        assert f"ductility (post/pre-peak energy) {expected[p]:.3f}" in row


def test_the_compression_ductility_check_shows_what_it_ranked(tmp_path, monkeypatch):
    """The check reads only the runs that soften to half their peak: its label says how
    many did and their values, so a FAIL for want of two runs is told from a falling
    ductility (the quick case: 1 of 6 soften, the others stop at max_strain)."""
    import mesolab.lattice.verify_calibration as case

    def fake_run(data, out):
        out.mkdir(parents=True)
        write_csv(out / "broken.csv", ("step", "beam", "x", "y", "z", "phase", "strain"),
                  [(1, 0, 0.003, 0.025, 0.0, 0, 0.0)])
        soft = data["loading"]["test"] == "tension" or data["material"]["p"] == 0.001
        strain = np.append(np.arange(11) * 1e-5, [1.1e-4, 1.2e-4])
        stress = 1e6 * np.minimum(strain / 1e-4, 1.0)
        if soft:
            stress[-2:] = [0.5e6, 0.05e6]
        curve = np.column_stack([np.arange(len(strain)), strain, stress,
                                 np.zeros_like(strain), np.zeros_like(strain)])
        return {"peak_stress": 1e6, "strain_at_peak": 1e-4, "young_modulus": 1e10,
                "_curve": curve, "_out": str(out), "stop_reason": "test", "broken_beams": 1}

    monkeypatch.setattr(case, "run_scenario", fake_run)
    checks = dict(case.case_calibration(tmp_path, quick=True)["checks"])
    (label,) = [k for k in checks if k.startswith("compression: ductility")]
    assert not checks[label]
    assert "1 of 6 do: " in label and "fewer than two to rank" in label
