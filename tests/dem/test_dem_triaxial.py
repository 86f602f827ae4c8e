"""Triaxial compression (App. B, Fig. B.3): isotropic consolidation by servo walls, then
shearing at a constant strain rate under constant confinement.

Small runs share one loose packing of 150 spheres (seed 4; the proportionality test
adds packings 5 and 6), consolidated with frictionless
contacts (the same dense specimen for every contact friction); they differ in the
contact friction angle or the confining pressure.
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
from mesolab.dem.runner import run_scenario
from mesolab.dem.scenario import load

PRESSURE = 5.0e3           # Pa; K_n / (p d) = 800
TOLERANCE = 0.01


def scenario(friction=0.5, pressure=PRESSURE, count=150, final_strain=0.05, seed=4, **test):
    """A triaxial scenario: contact friction ``friction`` [rad], confinement [Pa], packing
    ``seed``."""
    side = (count * 4 / 3 * math.pi * 0.00125**3 / 0.23) ** (1 / 3)     # loose: 0.23
    return load({
        "packing": {"box": [side] * 3, "count": count, "radius_min": 0.001,
                    "radius_max": 0.0015, "seed": seed},
        "material": {"density": 2600.0, "normal_stiffness": 1.0e4,
                     "tangential_stiffness": 5.0e3, "friction_angle": math.degrees(friction),
                     "damping_ratio": 0.1},
        "test": {"type": "triaxial", "gravity": 0.0, "settle_steps": 0,
                 "confining_pressure": pressure, "consolidation_friction_angle": 0.0,
                 "consolidation_tolerance": TOLERANCE, "strain_rate": 0.5,
                 "final_strain": final_strain, **test},
        "run": {"safety": 0.9, "local_damping": 0.3, "record_every": 100, "snapshots": 0},
    })


@functools.cache
def triaxial(friction=0.5, pressure=PRESSURE, seed=4):
    """Run once per session; (summary, curve rows, consolidation rows)."""
    with tempfile.TemporaryDirectory(prefix="dem-triaxial-") as folder:  # read, then removed
        out = Path(folder)
        summary = run_scenario(scenario(friction, pressure, seed=seed), out)
        curve = np.loadtxt(out / "curve.csv", delimiter=",", skiprows=1)
        consolidation = np.loadtxt(out / "consolidation.csv", delimiter=",", skiprows=1)
    return summary, curve, consolidation


def test_consolidation_brings_all_six_walls_to_the_confinement():
    summary, curve, consolidation = triaxial()
    result = summary["consolidation"]
    assert result["converged"] and result["steps"] < 100_000
    # the bottom wall is not servoed: it reaches p only once the packing is in
    # equilibrium between the five moving walls
    np.testing.assert_allclose(result["wall_stresses"], PRESSURE, rtol=TOLERANCE)
    assert consolidation[0, 1] == 0.0 and consolidation[-1, 3] <= TOLERANCE
    assert result["solid_fraction"] > 0.5               # from 0.23: compacted
    assert abs(curve[0, 2]) < 2 * TOLERANCE * PRESSURE  # isotropic: no deviator yet


@pytest.mark.parametrize("pressure", [PRESSURE, 4 * PRESSURE])
def test_lateral_stress_stays_at_the_confinement_while_shearing(pressure):
    """The servo walls hold the confinement while the packing shears: largest deviation
    over seeds 1-8, 1.9-3.2 % at 5 kPa and 0.4-0.7 % at 20 kPa (slips in the stiffer-
    relative packing at the lower pressure); a time step one rounding apart moved this
    seed's 2.8 % to 3.3 %, so 5 % is the bound."""
    summary, curve, _ = triaxial(0.5, pressure)
    assert curve[-1, 1] == pytest.approx(0.05, abs=1e-4)              # sheared
    assert summary["peak_deviator_stress"] > pressure                 # loaded
    np.testing.assert_allclose(curve[:, 4], pressure, rtol=0.05)


def test_peak_deviator_grows_with_the_contact_friction():
    low, _, _ = triaxial(0.1)
    high, _, _ = triaxial(0.5)
    assert high["peak_deviator_stress"] > 1.5 * low["peak_deviator_stress"]
    assert high["peak_friction_angle"] > low["peak_friction_angle"] + 5.0


def test_frictionless_spheres_mobilise_a_far_smaller_friction_angle():
    smooth, _, _ = triaxial(0.0)
    rough, _, _ = triaxial(0.5)
    assert smooth["peak_friction_angle"] < 0.5 * rough["peak_friction_angle"]
    assert smooth["peak_friction_angle"] < 15.0     # random frictionless packings: ~5-10


def test_cohesionless_strength_is_proportional_to_the_confinement():
    """No cohesion, so q_peak ~ p: over three packings the mean mobilised friction angle
    is the same at p and 4 p within 4 degrees, and the mean peak deviator 3-5 times
    larger (the linear contacts are 4 times softer relative to p at 4 p, K_n / (p d) =
    800 and 200, which changes density and dilatancy a little).

    One packing of 150 spheres does not decide it: its peak friction angle scatters by
    a few degrees from packing to packing. Measured on seeds 1-8 (AMD EPYC, AVX2,
    2026-12-22): 34.0-42.2 degrees at p, 33.5-41.1 at 4 p, a difference of -1.1 +- 2.5
    (mean +- std; seed 3 alone +4.4, with a ratio of 5.12) and q ratios 3.14-5.12 (mean
    3.74). The packing differs across machines, and a single-packing bound failed on one
    packing in eight; the mean of packings 4-6 (-2.0 degrees, ratio 3.52 here) has a
    third of one packing's variance."""
    seeds = (4, 5, 6)
    low = [triaxial(0.5, PRESSURE, seed)[0] for seed in seeds]
    high = [triaxial(0.5, 4 * PRESSURE, seed)[0] for seed in seeds]
    angle_low = np.mean([run["peak_friction_angle"] for run in low])
    angle_high = np.mean([run["peak_friction_angle"] for run in high])
    assert abs(angle_high - angle_low) < 4.0
    ratio = (np.mean([run["peak_deviator_stress"] for run in high])
             / np.mean([run["peak_deviator_stress"] for run in low]))
    assert 3.0 < ratio < 5.0


def test_bad_triaxial_input_names_its_key():
    from mesolab.errors import InputError

    data = scenario().model_dump(mode="json")
    data["test"]["confining_pressure"] = None
    data["test"] = {k: v for k, v in data["test"].items() if v is not None}
    with pytest.raises(InputError, match="^test"):
        load(data)
    data = scenario().model_dump(mode="json")
    data["test"]["type"] = "oedometric_compression"
    with pytest.raises(InputError, match="confining_pressure does not apply"):
        load({**data, "test": {k: v for k, v in data["test"].items() if v is not None}})


@pytest.mark.parametrize("phase", ["consolidating", "shearing"])
def test_interrupted_triaxial_resumes_to_the_same_curve(tmp_path, monkeypatch, phase):
    # the keys the scenario gave, not every default: a key the test does not read is
    # refused when written
    data = scenario(count=60, final_strain=0.01).model_dump(mode="json", exclude_unset=True)
    path = tmp_path / "tri.toml"
    path.write_text("".join(
        f"[{table}]\n" + "".join(f"{key} = {json.dumps(value)}\n"
                                  for key, value in fields.items() if value is not None)
        for table, fields in data.items()))
    whole, parts = tmp_path / "whole", tmp_path / "parts"
    assert mesolab_main(["dem", str(path), "--out", str(whole), "--quiet"]) == 0
    summary = json.loads((whole / "summary.json").read_text())
    end = summary["consolidation"]["end_step"]
    calls = 1500 if phase == "consolidating" else (end + summary["steps"]) // 2
    assert (calls < end) == (phase == "consolidating") and calls < summary["steps"]
    restore = interrupt_after(monkeypatch, calls)
    assert mesolab_main(["dem", str(path), "--out", str(parts), "--quiet"]) == 130
    restore()
    assert mesolab_main(["dem", str(path), "--out", str(parts), "--quiet", "--resume"]) == 0
    for name in ("curve.csv", "consolidation.csv"):
        assert (whole / name).read_bytes() == (parts / name).read_bytes(), name
    assert (whole / "curve.csv").read_text().splitlines()[0] == \
        "step,axial_strain,deviator_stress,volumetric_strain,lateral_stress," \
        "kinetic_energy,contacts"
    second = json.loads((parts / "summary.json").read_text())
    for key in ("steps", "consolidation", "peak_deviator_stress", "peak_friction_angle"):
        assert summary[key] == second[key]
