"""The tension_density case of ``mesolab verify`` (Sect. 5.3) on synthetic curves, and
the statistics it judges its trends by."""

import numpy as np


def _synthetic_density_case(tmp_path, monkeypatch, fall):
    """Run tension_density on synthetic curves: the peak falls by ``fall`` (Pa) from 25 to
    50 % and steps by 1 % of 8 MPa per seed. Returns the report rows."""
    import types

    import mesolab.lattice.runner as runner
    import mesolab.lattice.verify_cases as cases

    def fake_run(data, out):
        fraction = data["aggregates"]["fraction"]
        seed = data["specimen"]["seed"]
        peak = 8e6 - fall * (fraction - 0.25) / 0.25 + 0.08e6 * seed
        strain = np.arange(11) * 3e-5
        stress = np.append(peak * strain / strain[-1], 0.1 * peak)
        strain = np.append(strain, strain[-1] + 3e-5)
        curve = np.column_stack([np.arange(len(strain)), strain, stress,
                                 np.zeros_like(strain), np.zeros_like(strain)])
        return {"peak_stress": peak, "strain_at_peak": 3e-4, "young_modulus": peak / 3e-4,
                "stress_scale_lambda": 0.5, "broken_by_phase": {"bond": 9, "matrix": 1},
                "_curve": curve, "_out": str(out)}

    class FakeRun:  # the case rebuilds each run's section for Eq. 4.24
        def __init__(self, *args, **kwargs):
            self.gauge = types.SimpleNamespace(section=list(range(50)), k_sum=5.0)

    monkeypatch.setattr(cases, "run_scenario", fake_run)
    monkeypatch.setattr(runner, "LatticeRun", FakeRun)
    tmp_path.mkdir(parents=True)
    return cases.case_tension_density(tmp_path, quick=True)["rows"]


def test_a_density_strength_difference_inside_the_seed_scatter_is_said_so(tmp_path,
                                                                          monkeypatch):
    unresolved = "inside twice its standard error"
    # 2 MPa against seeds 0.08 MPa apart: resolved by three seeds
    rows = _synthetic_density_case(tmp_path / "a", monkeypatch, 2e6)
    assert not any(unresolved in row for row in rows)
    # 0.05 MPa: the sign of the seed means is the seeds' scatter, and the report says so
    rows = _synthetic_density_case(tmp_path / "b", monkeypatch, 0.05e6)
    assert any(unresolved in row for row in rows)


def test_resolved_asks_for_more_than_twice_the_standard_error():
    from mesolab.lattice.verify_statistics import resolved

    first = np.array([9.0, 11.0, 10.0, 12.0])
    error = np.hypot(*[np.std(first, ddof=1) / 2] * 2)   # of the difference of two such sets
    assert resolved(first, first - 2.1 * error)
    assert not resolved(first, first - 1.9 * error)
    assert resolved(first, [8.0, 8.0, 9.0, 7.0])          # 2.5 apart, 0.72 standard error
    assert not resolved([10.0], [8.0])                   # one run each: no error to judge by
