"""Uniaxial tension of a bonded sphere specimen (Sect. 2.1, Figs. 2.3-2.4): brittle
fracture of Donzé-Hentz bonds that carry tension up to F_n^min.

Two runs share one packing of 300 spheres (consolidated with frictionless contacts to
10 kPa, bonded within 1.1 (r_i + r_j), gripped one diameter deep at both ends) and
differ only in the bond strength F_n^min (0.5 N and 1 N); the cohesion (1 N) is high
enough that no bond fails in shear (raising it to 1.5 N changed nothing in a trial
run). The brittleness, localisation and pre-peak checks judge the runs of packings 1-3
together (medians), since one packing's numbers differ from machine to machine.

Numbers measured on these runs (seed 1, one time step of 4.8e-6 s for both, 2026-12-17),
against which the tolerances were first set (the packing is not bit-identical across
machines, and on an AVX2 machine on 2026-12-21 seed 1 made 947 bonds, peaks 59.0 and
118.2 kPa at strains 0.0163 and 0.0289, after 8 and 0 broken bonds; Numba's code
generation is not the cause: with NUMBA_CPU_NAME=generic, no AVX or FMA, that machine
made the same packing bit for bit): 938 bonds; peak 57.4 and 115.1 kPa (ratio 2.01)
at strains 0.0148 and 0.0290, modulus 4.08 and 4.10 MPa; no bond broken at half the
peak stress, one at 90 %, three and two at the peak; below half the peak 0.07 and 0.04
peak strains past it, 7.2 and 4.3 % of it left at three peak strains; 60 and 90 % of
the post-peak broken bonds within 1.5 diameters of their median height (12.8 and 13.7
mm, mid-height of the 33 mm specimen: the weaker run opens a second crack),
interquartile spread 28 and 8 % of the height. Packings of 300 and 600 spheres (eight
at the old time step, sixteen at this one) set the brittleness and localisation bounds
(see those tests).
"""

from __future__ import annotations

import functools
import json
import math
import tempfile
from pathlib import Path

import numpy as np
import pytest
from dem_helpers import interrupt_after

from mesolab.cli import main as mesolab_main
from mesolab.dem import runner, tension, triaxial
from mesolab.dem.runner import run_scenario
from mesolab.dem.scenario import load
from mesolab.errors import InputError

STRENGTH = 0.5          # N, F_n^min of the base run


#: 0.9 of the proven critical time step at 2 STRENGTH (5.36e-6 s; 5.58e-6 s at STRENGTH)
TIME_STEP = 4.8e-6


def scenario_data(strength=STRENGTH, count=300, final_strain=0.045, seed=1, **test):
    """A tension scenario as a table: a loose packing twice as tall as wide."""
    side = (count * 4 / 3 * math.pi * 0.00125**3 / 0.23 / 2) ** (1 / 3)   # loose: 0.23
    return {
        "packing": {"box": [side, side, 2 * side], "count": count, "radius_min": 0.001,
                    "radius_max": 0.0015, "seed": seed},
        "material": {"density": 2600.0, "normal_stiffness": 1.0e4,
                     "tangential_stiffness": 5.0e3, "friction_angle": 30.0,
                     "damping_ratio": 0.1, "tensile_strength": strength, "cohesion": 1.0,
                     "interaction_range": 1.1},
        "test": {"type": "tension", "gravity": 0.0, "settle_steps": 0,
                 "consolidation_pressure": 1.0e4, "consolidation_friction_angle": 0.0,
                 "strain_rate": 0.5, "final_strain": final_strain, "grip_layer": 0.0025,
                 **test},
        # one time step for every strength: the automatic one depends on F_n^min (the
        # stretch that breaks a bond enters the bound), and with it the settled packing
        "run": {"time_step": TIME_STEP, "local_damping": 0.3, "record_every": 50,
                "snapshots": 0},
    }


#: packings whose runs the brittleness, localisation and pre-peak checks judge together
PACKINGS = (1, 2, 3)


def pulled(strength=STRENGTH, seed=1):
    """(summary, curve rows, broken-bond rows) of the run with F_n^min ``strength`` on
    packing ``seed``, pulled to about three times its strain at peak."""
    return _pulled(float(strength), int(seed))


def every_run():
    """The runs of both strengths on every packing of :data:`PACKINGS`."""
    return [pulled(strength, seed) for seed in PACKINGS for strength in (STRENGTH,
                                                                         2 * STRENGTH)]


@functools.cache
def _pulled(strength, seed):
    final_strain = {STRENGTH: 0.045, 2 * STRENGTH: 0.09}[strength]
    with tempfile.TemporaryDirectory(prefix="dem-tension-") as folder:  # read, then removed
        out = Path(folder)
        summary = run_scenario(load(scenario_data(strength, final_strain=final_strain,
                                                  seed=seed)), out)
        curve = np.loadtxt(out / "curve.csv", delimiter=",", skiprows=1)
        broken = np.loadtxt(out / "broken.csv", delimiter=",", skiprows=1, ndmin=2)
    return summary, curve, broken


def test_outputs_and_elastic_part_is_linear():
    """Before the first bond breaks the specimen is a network of linear springs: stress
    proportional to strain (within 3 % of the peak, the start-up wave included)."""
    summary, curve, broken = pulled()
    assert summary["bonds_made"] > 2 * summary["spheres"]          # >= 4 bonds a sphere
    assert summary["bonds_broken"] == len(broken) > 0
    assert curve[0, 1] == 0.0 and curve[0, 2] == 0.0 and curve[0, 3] == 0
    elastic = curve[(curve[:, 3] == 0) & (curve[:, 1] > 0)]
    assert len(elastic) > 20 and elastic[-1, 2] > 0.8 * summary["peak_stress"]
    modulus = summary["young_modulus"]
    assert modulus > 0
    np.testing.assert_allclose(elastic[:, 2], modulus * elastic[:, 1],
                               atol=0.03 * summary["peak_stress"])
    slope, intercept = np.polyfit(elastic[:, 1], elastic[:, 2], 1)
    assert abs(intercept) < 0.01 * summary["peak_stress"]
    assert slope == pytest.approx(modulus, rel=0.01)


def test_no_bond_breaks_before_the_peak_is_approached():
    """On every run no bond is broken at half the peak stress and < 1 % at 90 % of it;
    broken before the peak: < 1 % of the bonds in the median run (seeds 1-8 on an AVX2
    machine, 2026-12-22: 0-0.84 %)."""
    runs = every_run()
    for summary, curve, _ in runs:
        half = np.flatnonzero(curve[:, 2] >= 0.5 * summary["peak_stress"])[0]
        assert curve[half, 3] == 0
        near = np.flatnonzero(curve[:, 2] >= 0.9 * summary["peak_stress"])[0]
        assert curve[near, 3] < 0.01 * summary["bonds_made"]
    before = [summary["broken_before_peak"] / summary["bonds_made"] for summary, _, _ in runs]
    assert np.median(before) < 0.01


def test_failure_is_brittle():
    """A crack runs through the section at once: past the peak the stress falls below
    half of it within 0.3 peak strains and below 15 % of it at three peak strains in the
    median run of packings 1-3 and both strengths, and below half within one peak
    strain in every run.

    One packing does not decide it: a chain of bonded spheres that aligns with the pull
    or a second crack can hold the load a while. Measured on packings 1-8, both
    strengths (AMD EPYC, AVX2, 2026-12-22): below half 0.02-0.40 peak strains past the
    peak (0.40 on seed 4 at F_n^min, the only one above 0.3), 1-29 % left at three peak
    strains (29 % on seed 5 at F_n^min, which opens a second crack; the only one above
    15 %); on another CPU 8 packings of 300 and 600 spheres at the old time step had
    given 0.06-0.26 and 1-10 %. The packing differs across machines, so each bound on one
    packing failed on about one packing in eight."""
    runs = every_run()
    within, left = [], []
    for summary, curve, _ in runs:
        peak = int(np.argmax(curve[:, 2]))
        strain_at_peak, stress = curve[peak, 1], summary["peak_stress"]
        assert summary["strain_at_peak"] < 0.4 * curve[-1, 1]         # well past the peak
        after = curve[curve[:, 1] > strain_at_peak]
        within.append(after[after[:, 1] <= 1.3 * strain_at_peak, 2].min() / stress)
        assert after[after[:, 1] <= 2.0 * strain_at_peak, 2].min() < 0.5 * stress
        left.append(curve[-1, 2] / stress)
    assert np.median(within) < 0.5
    assert np.median(left) < 0.15


def test_peak_stress_is_proportional_to_the_bond_strength():
    """Same packing, F_n^min doubled: every bond force, hence the stress, scales with the
    strain until the first bond breaks, so the strain at the first break and the peak
    double in the quasi-static limit. The strain rate is the same, so the stronger run
    loads twice as long and its dashpot and inertia stresses are relatively half as
    large: 5 % and 10 % cover that. The strain at peak is not checked: past the first
    break the load redistributes, and how many bonds break before the peak is the
    packing's (seed 1 on an AVX2 machine: 8 and 0 bonds, strain-at-peak ratio 1.77;
    seeds 1-4 there: first-break ratio 1.990-2.008, peak 1.993-2.012). The modulus is
    the packing's and stays the same."""
    low, low_curve, _ = pulled(STRENGTH)
    high, high_curve, _ = pulled(2 * STRENGTH)
    assert low["bonds_made"] == high["bonds_made"]                 # the same packing

    def first_break(curve):
        return curve[np.flatnonzero(curve[:, 3] > 0)[0], 1]

    assert first_break(high_curve) / first_break(low_curve) == pytest.approx(2.0, rel=0.05)
    assert high["peak_stress"] / low["peak_stress"] == pytest.approx(2.0, rel=0.1)
    assert high["young_modulus"] == pytest.approx(low["young_modulus"], rel=0.02)


def test_broken_bonds_localise_in_a_band():
    """In the median run of packings 1-3 and both strengths at least half the post-peak
    broken bonds lie in a band three diameters wide and their interquartile spread is
    < 35 % of the height; spread uniformly over the free height (about 11 diameters) at
    most 28 % would lie in the band and the spread would be 42 % of the height. Every
    run breaks >= 10 bonds after its peak, its crack between the grips.

    Measured on packings 1-8, both strengths (AVX2 machine, 2026-12-22): 45-100 % in the
    band, spread 3-45 %; the one run outside both bounds (seed 5 at F_n^min, 45 % and
    45 %) opens a second crack far from the first. On another CPU 16 packings of 300
    and 600 spheres had given 60-99 % and 5-30 %."""
    runs = every_run()
    for summary, curve, broken in runs:
        late = broken[broken[:, 0] > curve[np.argmax(curve[:, 2]), 0]]
        assert len(late) >= 10
        grip = summary["scenario"]["test"]["grip_layer"]
        assert grip < summary["crack_height"] < summary["initial_height"] - grip
    assert np.median([summary["crack_band_share"] for summary, _, _ in runs]) >= 0.5
    assert np.median([summary["crack_spread"] / summary["initial_height"]
                      for summary, _, _ in runs]) < 0.35


def consolidated(count=150):
    """A consolidated, bonded, gripped specimen built through the runner's phases."""
    scenario = load(scenario_data(count=count))
    prepared = runner.prepare(scenario)
    simulation, pressure = prepared.simulation, scenario.test.consolidation_pressure
    triaxial.start_consolidation(simulation.state, prepared.law, prepared.controller,
                                 scenario, pressure)
    simulation.run(100_000, stop=lambda sim: triaxial.largest_error(sim.state, pressure)
                   < 0.01, check_every=100)
    grips, bonds = tension.start(simulation.state, prepared.law, prepared.controller,
                                 scenario, prepared.margin)
    return scenario, simulation, grips, bonds


def test_bonded_specimen_starts_at_rest_and_unloads_along_its_loading_line():
    """Bonded where it stands, the specimen carries no force; pulled to a third of its
    peak strain and pushed back, it retraces its loading line (the bonds are linear
    springs) and returns to zero stress. The grips reverse from +v to -v within one
    step, an impact: the first sample after it (25 steps) lies 3.1-3.7 % of the largest
    stress below the loading line, and the specimen rings at 1.2-1.7 % after that
    (packings 1-4 of 150 spheres, AVX2 machine, 2026-12-21), so the first sample is
    left out of the pointwise check (3 %). The mean gap over the branch, the hysteresis,
    is 0.03-0.11 % (checked: < 0.5 %); the end stress 5-7e-4 of the largest."""
    scenario, simulation, grips, bonds = consolidated()
    state = simulation.state
    speed = scenario.test.strain_rate * grips.length
    grips.pull(state, 0.0)
    simulation.run(1)
    assert np.abs(state.force).max() == 0.0 and state.kinetic_energy() == 0.0
    chunks = int(round(0.004 / (25 * scenario.test.strain_rate * simulation.time_step)))
    rows = []
    for direction in (1.0, -1.0):
        grips.pull(state, direction * speed)
        for _ in range(chunks):
            simulation.run(25)
            rows.append((grips.strain(state), grips.stress(state)))
    rows = np.array(rows)
    loading, unloading = rows[:chunks], rows[chunks:]
    assert int(state.bonded.sum()) == bonds                        # nothing broke
    largest = loading[:, 1].max()
    assert largest > 0 and loading[-1, 0] == pytest.approx(0.004, rel=0.02)
    back = np.interp(unloading[:, 0], loading[:, 0], loading[:, 1])
    inside = unloading[:, 0] > loading[0, 0]
    gap = unloading[inside, 1] - back[inside]
    assert np.abs(gap[1:]).max() < 0.03 * largest                  # after the impact
    assert abs(gap.mean()) < 0.005 * largest                       # no hysteresis loop
    assert abs(unloading[-1, 0]) < 1e-6 and abs(unloading[-1, 1]) < 0.005 * largest


def text(data) -> str:
    return "".join(f"[{table}]\n" + "".join(f"{key} = {json.dumps(value)}\n"
                                            for key, value in fields.items()
                                            if value is not None)
                   for table, fields in data.items())


@pytest.mark.parametrize("kind", ["tension", "three_point_bending"])
def test_interrupted_run_resumes_to_the_same_curve(tmp_path, monkeypatch, kind):
    if kind == "tension":
        data = scenario_data(count=60, final_strain=0.02)
    else:
        from test_dem_bending import beam

        data = beam(count=100, final_strain=0.08)
    path = tmp_path / "tension.toml"
    path.write_text(text(data))
    whole, parts = tmp_path / "whole", tmp_path / "parts"
    assert mesolab_main(["dem", str(path), "--out", str(whole), "--quiet"]) == 0
    summary = json.loads((whole / "summary.json").read_text())
    assert summary["bonds_broken"] > 0
    calls = summary["consolidation"]["end_step"] + 1200             # while pulling
    restore = interrupt_after(monkeypatch, calls)
    assert mesolab_main(["dem", str(path), "--out", str(parts), "--quiet"]) == 130
    restore()
    assert mesolab_main(["dem", str(path), "--out", str(parts), "--quiet", "--resume"]) == 0
    for name in ("curve.csv", "broken.csv", "consolidation.csv"):
        assert (whole / name).read_bytes() == (parts / name).read_bytes(), name
    measures = "strain,stress" if kind == "tension" else "deflection,force"
    assert (whole / "curve.csv").read_text().splitlines()[0] == \
        f"step,{measures},broken_bonds,kinetic_energy"
    assert (whole / "broken.csv").read_text().splitlines()[0] == \
        "step,sphere_i,sphere_j,x,y,z"
    second = json.loads((parts / "summary.json").read_text())
    peak = "peak_stress" if kind == "tension" else "peak_force"
    for key in ("steps", peak, "bonds_broken"):
        assert summary[key] == second[key]


@pytest.mark.parametrize("table, key, value, message", [
    ("test", "grip_layer", None, "^test: grip_layer is required"),
    ("test", "consolidation_pressure", -1.0, "^test.consolidation_pressure"),
    ("material", "tensile_strength", 0.0, "^material.tensile_strength must be > 0 N"),
    ("test", "confining_pressure", 1e4, "confining_pressure does not apply"),
])
def test_bad_tension_input_names_its_key(table, key, value, message):
    data = scenario_data()
    if value is None:
        del data[table][key]
    else:
        data[table][key] = value
    with pytest.raises(InputError, match=message):
        load(data)


def test_grip_layers_that_meet_are_refused(tmp_path):
    with pytest.raises(InputError, match="^test.grip_layer must be > 0 m and below half"):
        run_scenario(load(scenario_data(count=40, grip_layer=0.02)), tmp_path / "out")
    with pytest.raises(InputError, match="grip_layer does not apply"):
        data = scenario_data()
        data["test"].update(type="triaxial", confining_pressure=1e4)
        del data["test"]["consolidation_pressure"]
        load(data)
