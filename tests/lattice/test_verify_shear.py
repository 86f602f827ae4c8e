"""The simple-shear case of ``mesolab verify`` (Sect. 5.1, Fig. 5.7): its scenarios, its
crack measure, and its checks on synthetic runs (each must be able to pass and fail)."""

from __future__ import annotations

import numpy as np
import pytest

import mesolab.lattice.verify_shear as case
from mesolab.analysis.cracks import main_axis_angle
from mesolab.lattice.scenario import parse_scenario
from mesolab.record.files import write_csv

BROKEN_HEADER = ("step", "beam", "x", "y", "z", "phase", "strain")


def test_scenarios_are_table_5_1s_material_in_simple_shear():
    for name, (p, edges) in case.SHEAR_CASES.items():
        scenario = parse_scenario(case.shear_scenario(0.1, 0.001, p, edges, seed=2))
        assert scenario.loading.test == "shear" and scenario.loading.edges == edges
        assert scenario.material.p == p and scenario.material.eps_min == 0.0002
        assert scenario.material.k_l == 1.0 and scenario.specimen.seed == 2
        assert scenario.loading.step == "auto", name
        # the run can reach its strain limit: max_steps of the auto step cover it
        step = 0.001 * 0.0002 / 500
        assert scenario.loading.max_steps * step >= scenario.loading.max_strain * 0.1
        assert scenario.loading.max_strain == 2 * scenario.material.eps_min
    # Fig. 5.7 (b) and (c) differ by p alone, (a) and (b) by the edges alone
    assert case.SHEAR_CASES["b"][1] == case.SHEAR_CASES["c"][1] == "rough"
    assert case.SHEAR_CASES["a"][0] == case.SHEAR_CASES["b"][0]


@pytest.mark.parametrize("degrees", [0.0, 30.0, 60.0, 90.0, 120.0, 170.0])
def test_main_axis_angle_of_points_on_a_line(degrees):
    rng = np.random.default_rng(3)
    along = np.linspace(-1.0, 1.0, 41)
    direction = np.array([np.cos(np.radians(degrees)), np.sin(np.radians(degrees))])
    points = along[:, None] * direction + 0.01 * rng.standard_normal((41, 2))
    angle = main_axis_angle(points + [5.0, -2.0])
    assert min(abs(angle - degrees), 180.0 - abs(angle - degrees)) < 1.0
    assert np.isnan(main_axis_angle(points[:1]))


def _broken_run(tmp_path, points) -> dict:
    write_csv(tmp_path / "broken.csv", BROKEN_HEADER,
              [(1, k, x, y, 0.0, 0, 0.0) for k, (x, y) in enumerate(points)])
    return {"_out": str(tmp_path)}


def test_crack_inclination_folds_to_0_90_and_leaves_the_faces_out(tmp_path):
    size = 0.1
    t = np.linspace(0.02, 0.08, 30)
    # a crack at 120 deg from the x axis, i.e. 60 deg from the horizontal, and a row of
    # removed beams along the top face that must not count
    crack = np.column_stack([0.05 - (t - 0.05) / np.tan(np.radians(60.0)), t])
    face = np.column_stack([np.linspace(0.0, 0.1, 40), np.full(40, 0.099)])
    run = _broken_run(tmp_path, np.vstack([crack, face]))
    assert case.crack_inclination(run, size) == pytest.approx(60.0, abs=0.5)
    few = _broken_run(tmp_path, crack[10:13])
    assert np.isnan(case.crack_inclination(few, size))


def _run_case(monkeypatch, tmp_path, angles):
    """The case on synthetic runs whose cracks lie at ``angles[name]`` degrees."""

    def fake_run(data, out):
        out.mkdir(parents=True)
        p, edges = data["material"]["p"], data["loading"]["edges"]
        name = next(n for n, v in case.SHEAR_CASES.items() if v == (p, edges))
        seed = data["specimen"]["seed"]
        slope = np.radians(angles[name] + seed)  # a degree between lattices
        t = np.linspace(0.01, 0.04, 20)
        points = np.column_stack([0.025 + (t - 0.025) / np.tan(slope), t])
        write_csv(out / "broken.csv", BROKEN_HEADER,
                  [(1, 0, x, y, 0.0, 0, 0.0) for x, y in points])
        strain = np.linspace(0.0, 2e-4, 11)
        curve = np.column_stack([np.arange(11), strain, 1e10 * np.minimum(strain, 1e-4)
                                 * np.where(strain > 1e-4, 0.0, 1.0)])
        return {"peak_stress": 1e6, "strain_at_peak": 1e-4, "broken_beams": 20,
                "_curve": curve, "_out": str(out)}

    monkeypatch.setattr(case, "run_scenario", fake_run)
    monkeypatch.setattr(case, "broken_inclination", lambda data, r: 40.0)
    return case.case_shear(tmp_path, quick=True)


def test_checks_pass_on_runs_that_behave_as_the_thesis_says(monkeypatch, tmp_path):
    result = _run_case(monkeypatch, tmp_path, {"a": 30.0, "b": 50.0, "c": 35.0})
    assert [ok for _, ok in result["checks"]] == [True, True]
    assert "3 of 3 lattices" in result["checks"][0][0]


@pytest.mark.parametrize("angles,oks", [
    ({"a": 30.0, "b": 50.0, "c": 60.0}, [False, True]),   # p = 0.01 the steeper
    ({"a": 55.0, "b": 50.0, "c": 35.0}, [True, False]),   # smooth edges the steeper
])
def test_each_check_fails_when_its_ranking_is_reversed(monkeypatch, tmp_path, angles, oks):
    result = _run_case(monkeypatch, tmp_path, angles)
    assert [ok for _, ok in result["checks"]] == oks


def test_a_specimen_broken_along_its_faces_is_said_so_and_fails(monkeypatch, tmp_path):
    """All removed beams along the bottom face (as mesolab's squares break at 2 eps_min):
    no inclination can be read, the report says why and both checks fail."""

    def fake_run(data, out):
        out.mkdir(parents=True)
        write_csv(out / "broken.csv", BROKEN_HEADER,
                  [(1, k, 0.001 * k, 0.002, 0.0, 0, 0.0) for k in range(40)])
        strain = np.linspace(0.0, 2e-4, 11)
        curve = np.column_stack([np.arange(11), strain, 1e10 * strain])
        return {"peak_stress": 2e6, "strain_at_peak": 2e-4, "broken_beams": 40,
                "_curve": curve, "_out": str(out)}

    monkeypatch.setattr(case, "run_scenario", fake_run)
    monkeypatch.setattr(case, "broken_inclination", lambda data, r: 60.0)
    assert case.face_share({"_out": str(_broken_run(tmp_path, [(0.01, 0.002),
                                                               (0.02, 0.03)])["_out"])},
                           0.05) == pytest.approx(0.5)
    result = case.case_shear(tmp_path / "case", quick=True)
    assert [ok for _, ok in result["checks"]] == [False, False]
    assert any("no crack in the body" in row and "3 of 3 lattices of (a)" in row
               for row in result["rows"])
    assert any("100% of them within 0.15" in row for row in result["rows"])
