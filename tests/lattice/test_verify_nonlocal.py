"""The nonlocal case of ``mesolab verify`` (Sect. 5.5) on synthetic runs: its scenarios,
``--seeds N`` and the verdicts it judges over several lattices."""

import pytest

from mesolab.lattice import verify_nonlocal, verify_runs


def _fake_runs(monkeypatch, values):
    """Replace the runs by ``values(seed, factor) -> (peak Pa, strain, ductility)``;
    returns the list of (folder, seed, l_c) the case asked for."""
    ran = []

    def fake_run(data, out):
        seed = data["specimen"]["seed"]
        length = data.get("nonlocal", {}).get("length", 0.0)
        factor = round(length / data["specimen"]["cell"])
        ran.append((out.name, seed, length))
        peak, strain, duct = values(seed, factor)
        return {"peak_stress": peak, "strain_at_peak": strain, "work": duct,
                "stop_reason": "stress_below_fraction_of_peak"}

    monkeypatch.setattr(verify_nonlocal, "run_scenario", fake_run)
    monkeypatch.setattr(verify_nonlocal, "energy_ductility", lambda r: r["work"])
    monkeypatch.setattr(verify_nonlocal, "ductility", lambda r: 1.0)
    return ran


def test_the_scenario_is_one_phase_tension_and_local_without_a_length():
    local = verify_nonlocal.nonlocal_scenario((0.1, 0.1), 0.002, 0.0, seed=3)
    assert "nonlocal" not in local
    assert local["specimen"]["seed"] == 3
    assert local["material"] == {"k_l": 1.0, "p": 0.6, "eps_min": 0.0002, "young": 20e9}
    averaged = verify_nonlocal.nonlocal_scenario((0.1, 0.1), 0.002, 0.004)
    assert averaged["nonlocal"] == {"length": 0.004}
    assert {k: v for k, v in averaged.items() if k != "nonlocal"} == \
        verify_nonlocal.nonlocal_scenario((0.1, 0.1), 0.002, 0.0)


def test_one_lattice_keeps_its_folders_and_judges_its_own_runs(tmp_path, monkeypatch):
    # the thesis's trends on the one lattice: every measure grows with l_c
    ran = _fake_runs(monkeypatch, lambda seed, f: (3e6 * (1 + f), 1.5e-4 * (1 + 0.5 * f),
                                                   0.01 * 10 ** f))
    result = verify_nonlocal.case_nonlocal(tmp_path, quick=True)
    assert ran == [("lc_0.0mm", 1, 0.0), ("lc_2.0mm", 1, 0.002), ("lc_4.0mm", 1, 0.004)]
    assert [label for label, _ in result["checks"]] == [
        "strength grows with l_c (Sect. 5.5)", "peak strain grows with l_c (Sect. 5.5)",
        "ductility grows with l_c (Sect. 5.5)"]
    assert all(ok for _, ok in result["checks"])
    assert not any(row.startswith("medians over") for row in result["rows"])
    assert [label for label, _ in result["plot"]] == ["l_c 0.0 mm", "l_c 2.0 mm", "l_c 4.0 mm"]


def test_seeds_run_tagged_lattices_and_judge_the_medians(tmp_path, monkeypatch):
    """Lattice 3 of 3 goes against the trend: the medians still grow, the labels say on
    how many lattices, and the summary's sign test (3 lattices cannot give p < 0.05)
    says that the lattices do not resolve the trend."""
    def values(seed, f):
        against = seed == 3
        return (3e6 * (1 - 0.1 * f if against else 1 + 0.5 * f), 1.5e-4 * (1 + f),
                0.01 * (1 + f))

    ran = _fake_runs(monkeypatch, values)
    monkeypatch.setitem(verify_runs._SEEDS, "count", 3)
    result = verify_nonlocal.case_nonlocal(tmp_path, quick=True)
    assert [name for name, _, _ in ran] == [
        "lc_0.0mm", "lc_2.0mm", "lc_4.0mm", "lc_0.0mm_seed2", "lc_2.0mm_seed2",
        "lc_4.0mm_seed2", "lc_0.0mm_seed3", "lc_2.0mm_seed3", "lc_4.0mm_seed3"]
    assert [seed for _, seed, _ in ran] == [1, 1, 1, 2, 2, 2, 3, 3, 3]
    labels = [label for label, _ in result["checks"]]
    assert labels[0] == "strength grows with l_c (Sect. 5.5; medians over 3 lattices, 2 of 3 " \
                        "lattices)"
    assert "3 of 3 lattices" in labels[1] and "3 of 3 lattices" in labels[2]
    assert all(ok for _, ok in result["checks"])
    summary = result["rows"][-1]
    assert summary.startswith("medians over 3 lattices, l_c = 0 g / 1 g / 2 g")
    assert "strength grows on 2 of 3 lattices (one-sided sign test p = 0.50)" in summary
    assert "do not resolve" in summary
    assert "l_c = 2 g = 4.0 mm, lattice 3:" in result["rows"][-2]


def test_the_verdict_fails_when_the_median_lattice_goes_against_the_trend():
    factors = (0, 1, 2)
    rising = {0: [1.0, 1.0, 1.0], 1: [2.0, 2.0, 2.0], 2: [3.0, 3.0, 3.0]}
    falling = {0: [3.0, 3.0, 1.0], 1: [2.0, 2.0, 2.0], 2: [1.0, 1.0, 3.0]}
    verdict = verify_nonlocal.nonlocal_verdicts(factors, rising, rising, falling)
    assert [ok for _, ok in verdict["checks"]] == [True, True, False]
    assert "ductility grows on 1 of 3 lattices (one-sided sign test p = 0.88)" in \
        verdict["summary"]
    # all three lattices: the best three can do, 1/8
    assert "strength grows on 3 of 3 lattices (one-sided sign test p = 0.12)" in \
        verdict["summary"]


@pytest.mark.parametrize("wins, p_says", [(5, "p = 0.03"), (4, "p = 0.19")])
def test_five_lattices_can_resolve_a_trend(wins, p_says):
    factors = (0, 2)
    grows = {0: [1.0] * 5, 2: [2.0] * wins + [0.5] * (5 - wins)}
    verdict = verify_nonlocal.nonlocal_verdicts(factors, grows, grows, grows)
    assert f"strength grows on {wins} of 5 lattices (one-sided sign test {p_says})" in \
        verdict["summary"]
    assert ("do not resolve" in verdict["summary"]) == (wins < 5)
