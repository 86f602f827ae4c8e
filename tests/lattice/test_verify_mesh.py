"""The Sect. 4.9.3-4.9.4 case of ``mesolab verify``: Table 4.7's scenarios, and the case's
checks on synthetic runs (each must be able to pass and to fail)."""

from __future__ import annotations

import numpy as np
import pytest

import mesolab.lattice.verify_mesh as case
from mesolab.analysis.curves import energy_ductility
from mesolab.lattice.scenario import parse_scenario
from mesolab.specimen.build import build_specimen


@pytest.mark.parametrize("name", sorted(case.SPECIMENS))
def test_scenarios_are_table_4_7s_specimens(name):
    mesh, cell, irregularity = case.SPECIMENS[name]
    scenario = parse_scenario(case.mesh_scenario(name, seed=4))
    specimen, material, loading = scenario.specimen, scenario.material, scenario.loading
    assert (specimen.mesh, specimen.cell, specimen.irregularity) == (mesh, cell, irregularity)
    assert specimen.size == [0.1, 0.1] and material.p == 0.6 and material.k_l == 1.0
    assert material.eps_min == 0.002 and loading.step == 2e-8 and loading.edges == "smooth"
    # a regular mesh is one lattice: no seed (the key would be refused as doing nothing)
    assert specimen.seed == (1 if irregularity == 0 else 4)
    (flaw,) = specimen.flaws
    assert flaw.centre == [0.05, 0.05]
    # the run is long enough to reach max_strain at this increment
    assert loading.max_steps * loading.step >= loading.max_strain * 0.1


def test_the_imperfection_cuts_beams_at_every_cell_size():
    for name in ("g", "e", "h"):
        data = case.mesh_scenario(name, seed=1)
        cut = build_specimen(parse_scenario(data).specimen)
        data["specimen"]["flaws"] = []
        whole = build_specimen(parse_scenario(data).specimen)
        assert len(cut.beams) < len(whole.beams), name


def test_increments_keep_the_record_spacing_in_strain():
    for step in case.INCREMENTS:
        data = case.mesh_scenario("g", seed=1, step=step)
        spacing = data["output"]["every"] * step / 0.1
        assert spacing == pytest.approx(case.ROW_STRAIN, rel=1e-9)


def test_specimen_e_runs_at_its_auto_step_so_the_equal_s_critical_row_reuses_it():
    from mesolab.lattice.scenario import step_size

    scenario = parse_scenario(case.mesh_scenario("e", seed=1, step="auto"))
    assert step_size(scenario, case.MATERIAL["eps_min"]) == pytest.approx(case.STEP,
                                                                          rel=1e-12)
    for name in ("g", "h"):  # the other two cell sizes do not: S_critical 200 and 1200
        scenario = parse_scenario(case.mesh_scenario(name, seed=1, step="auto"))
        assert step_size(scenario, case.MATERIAL["eps_min"]) != pytest.approx(case.STEP)


def _synthetic(ductility: float, peak: float = 1e6, strain_at_peak: float = 1e-4) -> dict:
    """A run whose curve has the given post- over pre-peak energy (linear to the peak,
    then a linear fall to 0.1 of it)."""
    rise = np.linspace(0.0, strain_at_peak, 11)
    # pre-peak area peak * e / 2; post-peak 0.55 peak * length
    length = ductility * 0.5 * strain_at_peak / 0.55
    fall = strain_at_peak + np.linspace(0.0, length, 21)[1:]
    strain = np.concatenate([rise, fall])
    stress = np.concatenate([peak * rise / strain_at_peak,
                             peak * np.linspace(1.0, 0.1, 21)[1:]])
    curve = np.column_stack([np.arange(len(strain)), strain, stress])
    return {"peak_stress": peak, "strain_at_peak": strain_at_peak, "beams": 1000,
            "stress_scale_lambda": 0.5, "step_size": 2e-8, "_curve": curve}


def _run_case(monkeypatch, tmp_path, ductility, strain=None, peaks=None):
    calls = []

    def fake_run(data, out, own_mesh=False):
        calls.append(own_mesh)
        spec = data["specimen"]
        name = next(n for n, (mesh, cell, s) in case.SPECIMENS.items()
                    if (mesh, cell, s) == (spec["mesh"], spec["cell"], spec["irregularity"]))
        step = data["loading"]["step"]
        peak = (peaks or {}).get(step, 1e6) if name == "g" else 1e6
        return _synthetic(ductility[name], peak, (strain or {}).get(name, 1e-4))

    monkeypatch.setattr(case, "run_scenario", fake_run)
    monkeypatch.setattr(case, "_literal_peak", lambda data, summary, out: (0.2, 40))
    result = case.case_mesh(tmp_path, quick=True)
    assert all(calls)  # every run keeps its own mesh under a suite-wide --mesh
    return result


THESIS_WAY = {"a": 0.01, "b": 0.05, "c": 0.2, "d": 0.08, "e": 0.1, "f": 0.15,
              "g": 0.03, "h": 0.5}


def test_synthetic_curves_have_the_ductility_asked_for():
    for value in (0.01, 0.3, 2.0):
        assert energy_ductility(_synthetic(value)) == pytest.approx(value, rel=1e-9)


def test_every_check_passes_on_runs_that_behave_as_the_thesis_says(monkeypatch, tmp_path):
    result = _run_case(monkeypatch, tmp_path, THESIS_WAY, strain={"b": 1e-4, "e": 1.2e-4},
                       peaks={2e-7: 1.3e6, 2e-8: 1.01e6, 2e-9: 1.0e6})
    assert [ok for _, ok in result["checks"]] == [True] * 6
    assert any("sign tests" in row for row in result["rows"])
    assert any("(a) Delaunay" in row and "one lattice" in row for row in result["rows"])


@pytest.mark.parametrize("changed,failing", [
    ({"a": 0.3}, 0),                 # the regular Delaunay mesh the least brittle
    ({"d": 0.001}, 1),               # the grid mesh's irregularity matters more
    ({"d": 0.0}, 1),                 # no post-peak energy at all: fails, does not crash
    ({"h": 0.05}, 2),                # the coarse mesh brittle
    ({"b": 0.2, "c": 0.3}, 3),       # Delaunay less brittle than the grid mesh
])
def test_each_ductility_check_fails_when_its_ranking_is_reversed(monkeypatch, tmp_path,
                                                                  changed, failing):
    result = _run_case(monkeypatch, tmp_path, {**THESIS_WAY, **changed},
                       strain={"b": 1e-4, "e": 1.2e-4},
                       peaks={2e-7: 1.3e6, 2e-8: 1.01e6, 2e-9: 1.0e6})
    oks = [ok for _, ok in result["checks"]]
    assert not oks[failing]
    assert oks[4] and oks[5]


def test_peak_strain_and_increment_checks_fail_when_reversed(monkeypatch, tmp_path):
    result = _run_case(monkeypatch, tmp_path, THESIS_WAY, strain={"b": 1.3e-4, "e": 1.2e-4},
                       peaks={2e-7: 1.001e6, 2e-8: 1.2e6, 2e-9: 1.0e6})
    oks = [ok for _, ok in result["checks"]]
    assert oks[:4] == [True] * 4 and oks[4:] == [False, False]
