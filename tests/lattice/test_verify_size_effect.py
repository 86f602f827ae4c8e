"""The Sect. 5.4 case of ``mesolab verify``: the thesis's setting and its checks."""

from __future__ import annotations

import numpy as np
import pytest

from mesolab.lattice.scenario import parse_scenario
from mesolab.lattice.verify_cases import size_effect_scenarios


@pytest.mark.parametrize("quick, cell", [(True, 0.002), (False, 0.001)])
def test_scenarios_are_fig_5_21s_setting(quick, cell):
    """50 % of Fig. 5.17's 2-8 mm aggregate, Table 5.5's material, 10 and 20 cm (and 5 cm
    for the law's third size), the same seeds at every size."""
    runs = size_effect_scenarios(quick)
    assert sorted({d for d, _, _, _ in runs}) == [0.05, 0.1, 0.2]
    seeds = {d: sorted(seed for size, seed, _, _ in runs if size == d) for d, _, _, _ in runs}
    assert all(s == [1, 2, 3] for s in seeds.values())
    assert len({folder for _, _, _, folder in runs}) == len(runs)
    for d, seed, data, _ in runs:
        scenario = parse_scenario(data)
        assert list(scenario.specimen.size) == [d, d]
        assert scenario.specimen.cell == cell and scenario.specimen.seed == seed
        aggregates = scenario.aggregates
        assert (aggregates.grading, aggregates.fraction) == ("fig5.17", 0.5)
        assert (aggregates.d_min, aggregates.d_max) == (0.002, 0.008)
        phases = scenario.phases
        # Table 5.5: p = 0.6 in tension and compression in every phase
        for material in (phases.matrix, phases.aggregate, phases.bond):
            assert material.p == 0.6 and material.p_compression is None
        assert phases.bond.eps_min == 0.0005 and scenario.loading.test == "tension"


def _synthetic_case(tmp_path, monkeypatch, tail, d0=0.1):
    """Run the case on synthetic curves: linear to a peak that falls with size as Eq. 3.6
    (``d0`` in m; ``None``: the same peak at every size), then ``tail[size]`` rows
    falling to 5 % of it (more rows, more post-peak energy). Returns the checks (label:
    passed) and the report rows."""
    import mesolab.lattice.verify_cases as cases

    def fake_run(data, out):
        size = data["specimen"]["size"][0]
        seed = data["specimen"]["seed"]
        peak = 8e6 / (np.sqrt(1 + size / d0) if d0 else 1.0) * (1 + 0.01 * seed)
        strain = np.arange(11) * 3e-5  # peak at 3e-4
        stress = peak * strain / strain[-1]
        n = tail[size]
        strain = np.append(strain, strain[-1] + 3e-5 * np.arange(1, n + 1))
        stress = np.append(stress, np.linspace(0.9 * peak, 0.05 * peak, n))
        curve = np.column_stack([np.arange(len(strain)), strain, stress,
                                 np.zeros_like(strain), np.zeros_like(strain)])
        return {"peak_stress": float(stress.max()), "strain_at_peak": 3e-4, "_curve": curve,
                "_out": str(out)}

    monkeypatch.setattr(cases, "run_scenario", fake_run)
    tmp_path.mkdir(parents=True)
    result = cases.case_size_effect(tmp_path, quick=True)
    return dict(result["checks"]), result["rows"]


def _check(checks, start):
    (passed,) = [value for label, value in checks.items() if label.startswith(start)]
    return passed


def test_ductility_check_asks_for_a_fall_at_every_size_step(tmp_path, monkeypatch):
    falling, _ = _synthetic_case(tmp_path / "a", monkeypatch, {0.05: 12, 0.1: 8, 0.2: 2})
    assert _check(falling, "smaller specimens more ductile")
    assert _check(falling, "smaller specimens stronger")
    assert _check(falling, "size-effect law fitted")
    # the smallest is still the most ductile, but 100 mm is less ductile than 200 mm
    kinked, _ = _synthetic_case(tmp_path / "b", monkeypatch, {0.05: 12, 0.1: 2, 0.2: 8})
    assert not _check(kinked, "smaller specimens more ductile")
    assert _check(kinked, "smaller specimens stronger")


def test_work_of_fracture_check_reads_the_largest_against_the_smallest(tmp_path, monkeypatch):
    # the work of fracture is L times the area under the curve: with equal tails the
    # larger specimen's is the larger (L grows faster than the strength falls)
    equal, _ = _synthetic_case(tmp_path / "a", monkeypatch, {0.05: 5, 0.1: 5, 0.2: 5})
    assert _check(equal, "work of fracture grows with size")
    # a 50 mm specimen with a tail eight times as long outworks the 200 mm one
    long_small, _ = _synthetic_case(tmp_path / "b", monkeypatch, {0.05: 80, 0.1: 5, 0.2: 2})
    assert not _check(long_small, "work of fracture grows with size")


def test_a_strength_difference_inside_the_seed_scatter_is_said_so(tmp_path, monkeypatch):
    tail = {0.05: 12, 0.1: 8, 0.2: 2}
    unresolved = "inside twice its standard error"
    _, rows = _synthetic_case(tmp_path / "a", monkeypatch, tail)
    assert not any(unresolved in row for row in rows)  # 0.8 MPa against 0.02 of scatter
    # the same peak at every size but for the seeds' 1 % steps: the sign is the seeds'
    _, rows = _synthetic_case(tmp_path / "b", monkeypatch, tail, d0=None)
    assert any(unresolved in row for row in rows)
    # Eq. 3.6 then runs D0 off to where the data cannot place it, and the report says so
    assert any(row.startswith("D0 is not resolved") or row.startswith("Eq. 3.6 fit not")
               for row in rows)


def test_strengths_that_rise_with_size_are_reported_without_a_fit(tmp_path, monkeypatch):
    # d0 < 0 makes the synthetic peak rise with size: Eq. 3.6 cannot be fitted, and the
    # case must still report (the fit's failure once shadowed the strengths' errors)
    checks, rows = _synthetic_case(tmp_path / "a", monkeypatch, {0.05: 12, 0.1: 8, 0.2: 2},
                                   d0=-1.0)
    assert any(row.startswith("Eq. 3.6 fit not possible") for row in rows)
    assert not _check(checks, "size-effect law fitted")
    assert not _check(checks, "smaller specimens stronger")
    assert _check(checks, "smaller specimens more ductile")


def test_no_figure_is_named_when_the_fit_fails_and_a_stale_one_is_removed(tmp_path,
                                                                           monkeypatch):
    """Strengths that cannot be fitted draw no figure: the case names none, and one left
    by an earlier invocation in the folder (--resume, --overwrite) is removed rather
    than shown as this run's."""
    import mesolab.lattice.verify_cases as cases

    def fake_run(data, out):
        size = data["specimen"]["size"][0]
        curve = np.column_stack([np.arange(3), [0.0, 3e-4, 6e-4],
                                 [0.0, 8e6 * (1 + size), 1e6], np.zeros(3), np.zeros(3)])
        return {"peak_stress": 8e6 * (1 + size), "strain_at_peak": 3e-4, "_curve": curve,
                "_out": str(out)}

    monkeypatch.setattr(cases, "run_scenario", fake_run)
    (tmp_path / "size_effect.png").write_bytes(b"an earlier figure")
    result = cases.case_size_effect(tmp_path, quick=True)
    assert any(row.startswith("Eq. 3.6 fit not possible") for row in result["rows"])
    assert "image" not in result and not (tmp_path / "size_effect.png").exists()
