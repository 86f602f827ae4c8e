"""The one-phase compression case of ``mesolab verify`` (Sect. 5.1, Figs. 5.3-5.5): its
scenarios, its measures, and its checks on synthetic runs (each must be able to pass and
fail)."""

from __future__ import annotations

import numpy as np
import pytest

import mesolab.lattice.verify_compression_one_phase as case
from mesolab.lattice.scenario import parse_scenario
from mesolab.record.files import write_csv
from mesolab.specimen.build import build_specimen

BROKEN_HEADER = ("step", "beam", "x", "y", "z", "phase", "strain")


def test_scenarios_are_table_5_1s_cases():
    data = case.compression_scenario(0.1, 0.002, 0.6, 2, "smooth", case.EPS_MAX, 0.004)
    scenario = parse_scenario(data)
    assert scenario.loading.test == "compression" and scenario.loading.edges == "smooth"
    assert scenario.material.p == 0.6 and scenario.material.eps_min == 0.0002
    assert scenario.material.eps_max == 0.002 == 10 * scenario.material.eps_min
    assert scenario.specimen.seed == 2 and scenario.specimen.mesh == "delaunay"
    assert scenario.specimen.irregularity == pytest.approx(0.6)
    # the run can reach its strain limit at the auto increment
    step = 0.002 * 0.0002 / 500
    assert scenario.loading.max_steps * step >= scenario.loading.max_strain * 0.1
    rough = parse_scenario(case.compression_scenario(0.05, 0.002, 0.001, 1, "rough", None,
                                                     0.003))
    assert rough.loading.edges == "rough" and rough.material.eps_max is None
    # Table 5.1 (g)-(l) are (a)-(f) with eps_max, Fig. 5.5 takes (a) and (f)
    assert set(case.EDGES_P) <= set(case.CRUSHING_P) and len(case.CRUSHING_P) == 6


def test_the_wedges_are_the_two_45_degree_triangles_on_the_loaded_faces():
    size = 0.1
    points = np.array([[0.05, 0.01], [0.05, 0.049], [0.05, 0.99 * size], [0.01, 0.02],
                       [0.02, 0.01], [0.05, 0.5 * size + 0.001], [0.001, 0.05]])
    assert case.in_wedges(points, size).tolist() == [True, True, True, False, True,
                                                     True, False]
    # half of the square's area
    rng = np.random.default_rng(1)
    uniform = rng.uniform(0.0, size, (200_000, 2))
    assert case.in_wedges(uniform, size).mean() == pytest.approx(0.5, abs=0.005)


def _broken_file(out, rows):
    out.mkdir(parents=True, exist_ok=True)
    write_csv(out / "broken.csv", BROKEN_HEADER, rows)
    return {"_out": str(out)}


def test_crack_axis_and_crushed_share(tmp_path):
    x = np.linspace(0.01, 0.09, 20)
    row = _broken_file(tmp_path / "band", [(1, k, v, 0.05 + 0.0005 * (k % 2), 0.0, 0, -0.0021)
                                           for k, v in enumerate(x)])
    assert case.crack_axis(row) == pytest.approx(0.0, abs=1.0)
    assert case.crushed_share(row) == 1.0
    column = _broken_file(tmp_path / "split", [(1, k, 0.05, v, 0.0, 0, 0.0003)
                                               for k, v in enumerate(x)])
    assert case.crack_axis(column) == pytest.approx(90.0, abs=1.0)
    assert case.crushed_share(column) == 0.0
    # a crushed band across a square whose tension failures are spread over all of it
    rng = np.random.default_rng(2)
    spread = [(1, k, x, y, 0.0, 0, 0.0003) for k, (x, y) in
              enumerate(rng.uniform(0.0, 0.1, (200, 2)))]
    band = [(2, 200 + k, v, 0.03 + 0.0005 * (k % 2), 0.0, 0, -0.0021)
            for k, v in enumerate(x)]
    mixed = _broken_file(tmp_path / "mixed", spread + band)
    assert case.crushed_axis(mixed) == pytest.approx(0.0, abs=2.0)
    assert case.crushed_share(mixed) == pytest.approx(20 / 220)
    assert np.isnan(case.crushed_axis(column))
    empty = _broken_file(tmp_path / "none", [])
    assert np.isnan(case.crack_axis(empty)) and np.isnan(case.crushed_share(empty))


def test_wedge_damage_ratio_on_a_real_specimen(tmp_path):
    data = case.compression_scenario(0.05, 0.002, 0.6, 1, "rough", None, 0.003)
    specimen = build_specimen(parse_scenario(data).specimen)
    beams = specimen.beams
    centres = 0.5 * (specimen.position[beams[:, 0]] + specimen.position[beams[:, 1]])
    inside = case.in_wedges(centres, 0.05)
    outside_beams = np.flatnonzero(~inside)[:40]
    inside_beams = np.flatnonzero(inside)[:10]
    rows = [(1, int(b), 0.0, 0.0, 0.0, 0, 0.0003)
            for b in np.concatenate([outside_beams, inside_beams])]
    run = _broken_file(tmp_path / "wedges", rows)
    expected = (10 / inside.sum()) / (40 / (~inside).sum())
    assert case.wedge_damage_ratio(data, run) == pytest.approx(expected)
    assert case.wedge_damage_ratio(data, run) < 1.0
    assert np.isnan(case.wedge_damage_ratio(data, _broken_file(tmp_path / "none", [])))


#: synthetic behaviour as the thesis reports it
THESIS = {"strength": {p: 10e6 + 100e6 * p for p in case.CRUSHING_P},
          "plain_strength_0.001": 10e6 + 100e6 * 0.001,
          "ductility": {0.001: 0.01, 0.01: 0.02, 0.025: 0.4, 0.06: 0.5, 0.3: 0.03,
                        0.6: 0.02},
          "horizontal": (0.3, 0.6),
          "angle": {0.001: 30.0, 0.01: 25.0, 0.025: 20.0, 0.06: 15.0, 0.3: 5.0, 0.6: 4.0},
          "edge_angle": {"rough": 35.0, "smooth": 10.0},
          "wedge": {"rough": 0.5, "smooth": 1.1}}


def _run_case(monkeypatch, tmp_path, behaviour):
    def fake_run(data, out):
        p, seed = data["material"]["p"], data["specimen"]["seed"]
        crushing = data["material"].get("eps_max") is not None
        x = np.linspace(0.005, 0.045, 20)
        horizontal = crushing and p in behaviour["horizontal"]
        rows = [(1, k, v, 0.025 + 0.0003 * (k % 3), 0.0, 0, -0.0021) if horizontal
                else (1, k, 0.025 + 0.0003 * (k % 3), v, 0.0, 0, 0.0003)
                for k, v in enumerate(x)]
        run = _broken_file(out, rows)
        peak = (behaviour["strength"][p] if crushing or p != 0.001
                else behaviour["plain_strength_0.001"]) * (1 + 0.001 * seed)
        run.update({"peak_stress": -peak, "strain_at_peak": -3e-4, "broken_beams": 20,
                    "stop_reason": "fraction_of_peak", "_curve": np.zeros((3, 3))})
        return run

    def ductility(summary):
        data = parse_scenario_of(summary)
        return behaviour["ductility"][data["material"]["p"]]

    def angle(data, summary):
        if data["material"].get("eps_max") is not None:
            return behaviour["angle"][data["material"]["p"]]
        return behaviour["edge_angle"][data["loading"]["edges"]]

    def wedge(data, summary):
        return behaviour["wedge"][data["loading"]["edges"]]

    scenarios = {}

    def parse_scenario_of(summary):
        return scenarios[summary["_out"]]

    def recording_run(data, out):
        run = fake_run(data, out)
        scenarios[run["_out"]] = data
        return run

    monkeypatch.setattr(case, "run_scenario", recording_run)
    monkeypatch.setattr(case, "energy_ductility", ductility)
    monkeypatch.setattr(case, "broken_inclination", angle)
    monkeypatch.setattr(case, "wedge_damage_ratio", wedge)
    return case.case_compression_one_phase(tmp_path, quick=True)


def test_checks_pass_on_runs_that_behave_as_the_thesis_says(monkeypatch, tmp_path):
    result = _run_case(monkeypatch, tmp_path, THESIS)
    assert [ok for _, ok in result["checks"]] == [True] * 7
    assert any("the 20 crushed ones' at 0 deg" in row for row in result["rows"])
    assert any("(0 crushed)" in row for row in result["rows"])
    # 6 eps_max settings and 4 edge settings, on lattice 1 in quick mode
    assert sum(row.startswith(("eps_max", "no eps_max")) for row in result["rows"]) == 10


def test_full_mode_runs_lattices_1_to_3_of_the_thesiss_10_cm_square():
    runs = case.planned_runs(0.1, 0.002, (1, 2, 3))
    assert len(runs) == 30 and len({folder for folder, _ in runs}) == 30
    assert {data["specimen"]["seed"] for _, data in runs} == {1, 2, 3}
    assert all(data["specimen"]["size"] == [0.1, 0.1] for _, data in runs)


def _reversed(key, value):
    behaviour = {k: (dict(v) if isinstance(v, dict) else v) for k, v in THESIS.items()}
    behaviour[key] = value
    return behaviour


@pytest.mark.parametrize("behaviour,failing", [
    # eps_max makes p = 0.001 20 % stronger
    (_reversed("plain_strength_0.001", (10e6 + 100e6 * 0.001) / 1.2), 0),
    # the strength falls from p = 0.3 to 0.6
    (_reversed("strength", {**THESIS["strength"], 0.6: 20e6}), 1),
    # p = 0.01 as ductile as p = 0.025
    (_reversed("ductility", {**THESIS["ductility"], 0.01: 0.45}), 2),
    # p = 0.6 never softens: not brittle either
    (_reversed("ductility", {**THESIS["ductility"], 0.6: float("nan")}), 2),
    # p = 0.3 splits vertically, no horizontal band
    (_reversed("horizontal", (0.6,)), 3),
    # p = 0.025 cracks as steep as p = 0.3
    (_reversed("angle", {**THESIS["angle"], 0.025: 5.0}), 4),
    # rough edges crack less inclined than smooth ones
    (_reversed("edge_angle", {"rough": 8.0, "smooth": 10.0}), 5),
    # the wedges crack more than the rest
    (_reversed("wedge", {"rough": 1.3, "smooth": 1.1}), 6),
])
def test_each_check_fails_when_its_statement_is_reversed(monkeypatch, tmp_path, behaviour,
                                                         failing):
    result = _run_case(monkeypatch, tmp_path, behaviour)
    oks = [ok for _, ok in result["checks"]]
    assert oks == [k != failing for k in range(7)]
