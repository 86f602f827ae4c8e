"""Three-point bending and beam forces (Sect. 5.7, Fig. 3.13): fast checks."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
from lattice_helpers import make_lattice

from mesolab.analysis.forces import GroupForce, force_area
from mesolab.errors import InputError
from mesolab.lattice.runner import LatticeRun, prepare_output
from mesolab.lattice.scenario import parse_scenario
from mesolab.lattice.setup_from_scenario import materials_and_phases

BEAM = {
    "specimen": {"dimension": 2, "cell": 0.004, "seed": 2},
    "material": {"eps_min": 0.0005, "p": 0.6, "p_compression": 0.2},
    "loading": {"test": "three_point_bending", "depth": 0.04, "thickness": 0.04,
                "max_deflection": 6e-5, "stop_at_fraction_of_peak": 0.5},
    "output": {"every": 100, "vtk_every": 0},
}


def run(data, out):
    scenario = parse_scenario(data)
    prepare_output(out, resume=False, overwrite=True)
    specimen, materials, phase = materials_and_phases(scenario)
    runner = LatticeRun(scenario, out, quiet=True, materials=materials, phase=phase,
                        specimen=specimen)
    return runner, runner.run()


@pytest.fixture(scope="module")
def bent(tmp_path_factory):
    out = tmp_path_factory.mktemp("bending")
    runner, summary = run(BEAM, out)
    return runner, summary, out


def test_geometry_follows_the_loading_keys():
    scenario = parse_scenario(BEAM)
    assert scenario.specimen.size == pytest.approx([0.04 * 3.5, 0.04])
    (notch,) = scenario.specimen.notches
    assert notch.depth == pytest.approx(0.004) and notch.width == pytest.approx(0.003)
    assert notch.x == pytest.approx(0.07) and notch.y == 0.0


def test_3d_boxes_follow_the_loading_keys_without_a_size():
    """A 3D bending beam or Nooru-Mohamed prism needs no [specimen] size (it once failed
    on the 2D default box the user never gave)."""
    beam = json.loads(json.dumps(BEAM))
    beam["specimen"]["dimension"] = 3
    assert parse_scenario(beam).specimen.size == pytest.approx([0.14, 0.04, 0.04])
    prism = {"specimen": {"dimension": 3, "cell": 0.01},
             "loading": {"test": "nooru_mohamed", "path": "4c", "depth": 0.1,
                         "thickness": 0.025, "shear_force": 1000.0}}
    specimen = parse_scenario(prism).specimen
    assert specimen.size == pytest.approx([0.1, 0.1, 0.025])
    assert [notch.x for notch in specimen.notches] == [0.0, 0.1]
    # other tests default to a 10 cm cube in 3D, a 10 cm square in 2D
    assert parse_scenario({"specimen": {"dimension": 3, "cell": 0.01}}).specimen.size == [0.1] * 3
    assert parse_scenario({"specimen": {"cell": 0.01}}).specimen.size == [0.1] * 2


def test_inconsistent_size_and_misplaced_keys_are_refused():
    bad = json.loads(json.dumps(BEAM))
    bad["specimen"]["size"] = [0.1, 0.1]
    with pytest.raises(InputError, match="specimen.size must be"):
        parse_scenario(bad)
    bad = json.loads(json.dumps(BEAM))
    del bad["loading"]["depth"]
    with pytest.raises(InputError, match="loading.depth is required"):
        parse_scenario(bad)
    with pytest.raises(InputError, match="loading.span applies only"):
        parse_scenario({"loading": {"test": "tension", "span": 0.1}})


def test_curve_has_deflection_and_force_and_a_peak(bent):
    runner, summary, out = bent
    with open(out / "curve.csv") as handle:
        rows = list(csv.reader(handle))
    assert rows[0] == ["step", "deflection", "force", "cmod"]
    data = np.array(rows[1:], float)
    assert np.all(np.diff(data[:, 1]) > 0)  # deflection grows under displacement control
    assert summary["peak_force"] == pytest.approx(data[:, 2].max())
    assert summary["peak_force"] > 0
    peak = int(np.argmax(data[:, 2]))
    assert summary["broken_beams"] > 0 and peak < len(data) - 1
    # before any beam breaks the beam is linear: force proportional to deflection
    early = data[1:len(data) // 6]
    slope = early[:, 2] / early[:, 1]
    assert np.ptp(slope[len(slope) // 2:]) < 0.2 * slope[-1]


def test_summary_stress_is_the_nominal_strength_and_the_last_line_the_force(bent):
    """sigma_N = 1.5 F S / (b D^2) at the peak force (a bent section's mean stress,
    the tension tests' gauge, is near zero and gave a negative modulus)."""
    from mesolab.lattice.cli import peak_words

    runner, summary, out = bent
    loading = BEAM["loading"]
    depth, thickness = loading["depth"], loading["thickness"]
    span = 3 * depth  # the default span
    assert summary["peak_stress"] == pytest.approx(
        1.5 * summary["peak_force"] * span / (thickness * depth**2))
    assert np.isnan(summary["young_modulus"]) and np.isnan(summary["strain_at_peak"])
    assert peak_words(summary).startswith(f"peak force {summary['peak_force'] / 1e3:.4g} kN")
    # on disk the unmeasured values are null: NaN is not JSON (jq and JSON.parse refuse
    # the whole file), which the file was before 2026-12-22

    def refuse(constant):
        raise ValueError(f"summary.json holds {constant}")

    written = json.loads((out / "summary.json").read_text(), parse_constant=refuse)
    assert written["young_modulus"] is None and written["strain_at_peak"] is None
    assert written["peak_force"] == pytest.approx(summary["peak_force"])


def test_crack_starts_at_the_notch(bent):
    runner, summary, out = bent
    data = np.loadtxt(out / "broken.csv", delimiter=",", skiprows=1, ndmin=2)
    first = data[: max(3, len(data) // 5)]
    length, depth = runner.specimen.size
    assert np.all(np.abs(first[:, 2] - length / 2) < 3 * 0.004)
    assert np.all(first[:, 3] < depth / 2)


def tension_forces(p):
    """Forces on the pulled and the held face of an elastic square in tension, N, and
    the macroscopic strain."""
    from mesolab.analysis.stress import SpecimenGauge
    from mesolab.lattice.material import Material

    material = Material(eps_min=2e-3, p=p, p_compression=p)
    lattice, setup = make_lattice(size=[12.0, 12.0], fracture=False, material=material)
    s = lattice.state
    area = 12.0 * 1.0  # width x unit thickness
    factor = force_area(s, lattice.table, setup.section_point, setup.face_normal, area)
    pulled = GroupForce(s, lattice.table, setup.moving, setup.face_normal, factor)
    held = GroupForce(s, lattice.table, setup.held, -setup.face_normal, factor)
    gauge = SpecimenGauge(lattice, setup)
    lattice.advance(3000)
    return pulled.measure(), held.measure(), gauge.measure().strain


def test_group_forces_balance_in_tension():
    """The machine pulls the top face as hard as it holds the bottom one (the beam
    forces include the bending terms; their axial part alone is 20 % short)."""
    pulled, held, strain = tension_forces(0.6)
    assert pulled > 0 and strain > 0
    assert held == pytest.approx(pulled, rel=0.01)


def test_bending_springs_stiffen_the_lattice():
    """Larger p = k_b/k_l: lower Poisson's ratio and a stiffer lattice (Fig. 4.29); in
    force units the modulus is near E (within the 30 % the affine scale allows)."""
    young = {}
    for p in (0.2, 0.6):
        pulled, held, strain = tension_forces(p)
        young[p] = pulled / 12.0 / strain
    e = 20e9
    assert 0.8 * e < young[0.2] < young[0.6] < 1.3 * e
