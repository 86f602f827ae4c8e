"""Torsion of a 3D lattice bar: twist, torque and Saint-Venant's gamma_max and tau_max
(mesolab.analysis.torsion), measured by the specimen gauge and reported by a run."""

from __future__ import annotations

import csv

import numpy as np
import pytest
from lattice_helpers import make_lattice

from mesolab.analysis.forces import force_area
from mesolab.analysis.stress import SpecimenGauge
from mesolab.analysis.torsion import GroupTorque, saint_venant
from mesolab.lattice.runner import LatticeRun, prepare_output
from mesolab.lattice.scenario import parse_scenario

SIZE = [2.0, 2.0, 4.0]
TWIST_PER_STEP = 2e-5  # rad


@pytest.fixture(scope="module")
def twisted():
    lattice, setup = make_lattice(dimension=3, size=SIZE, cell=0.4, test="torsion",
                                  edges="rough", increment=TWIST_PER_STEP, fracture=False)
    gauge = SpecimenGauge(lattice, setup)
    s = lattice.state
    factor = force_area(s, lattice.table, setup.section_point, setup.face_normal, 4.0)
    held = GroupTorque(s, lattice.table, setup.held, setup.section_point,
                       setup.face_normal, factor)
    rows = []
    for _ in range(6):
        lattice.advance(300)
        row = gauge.measure()
        rows.append((s.step, row.strain, row.raw_stress, gauge.torque.measure(),
                     held.measure()))
    return setup, gauge, np.array(rows)


def test_strain_is_saint_venants_gamma_max_of_the_imposed_twist(twisted):
    setup, gauge, rows = twisted
    beta, k1 = saint_venant(2.0, 2.0)
    twist = rows[:, 0] * TWIST_PER_STEP  # the top face is turned rigidly
    assert rows[:, 1] == pytest.approx(k1 * 2.0 * twist / SIZE[2], rel=1e-9)
    assert rows[:, 2] == pytest.approx(rows[:, 3] * k1 / (beta * 2.0 * 2.0**2), rel=1e-12)


def test_the_torques_on_the_two_ends_balance_and_grow_with_the_twist(twisted):
    """Equilibrium of the bar: the machine's torques on its ends are equal and opposite
    once the deformation has crossed it, to what the model allows: its beam forces are
    equal and opposite at a beam's ends but, with bending and torsion springs, not along
    the beam, so a beam carries a couple that no nodal force balances. Measured: the
    held end's torque exceeds the moving end's by 2.5 % at 5 cells across (this bar), 0.4
    % at 8 (a 2 x 2 x 4 bar at cell 0.25). An elastic bar's torque is proportional to
    its twist."""
    _, _, rows = twisted
    late = rows[2:]
    assert np.all(late[:, 3] > 0)
    assert late[:, 4] == pytest.approx(-late[:, 3], rel=0.03)
    stiffness = late[:, 2] / late[:, 1]
    assert np.ptp(stiffness) < 0.03 * stiffness.mean()


def test_a_torsion_run_reports_the_shear_modulus_torque_and_twist(tmp_path):
    data = {"specimen": {"dimension": 3, "size": [0.02, 0.02, 0.04], "cell": 0.004,
                         "seed": 1},
            "material": {"eps_min": 0.002, "p": 0.6, "k_t": 0.6, "young": 20e9},
            "loading": {"test": "torsion", "max_strain": 4e-4, "fracture": False},
            "output": {"every": 20, "vtk_every": 0}}
    scenario = parse_scenario(data)
    prepare_output(tmp_path, resume=False)
    run = LatticeRun(scenario, tmp_path, quiet=True)
    summary = run.run()
    assert np.isnan(summary["young_modulus"]) and np.isnan(summary["poisson_ratio"])
    # the lattice's G in torsion: about E / (2 (1 + nu)) of this lattice (E in force
    # units 1.1-1.3 E, nu about 0.08 at p = 0.6), stiffer by 10-30 % at a few cells
    # across (docs/lattice.md, "Torsion")
    assert 0.3 * 20e9 < summary["shear_modulus"] < 0.9 * 20e9
    assert summary["peak_torque"] == pytest.approx(
        summary["peak_stress"] / run.gauge.stress_per_torque)
    assert summary["twist_at_peak"] == pytest.approx(
        summary["strain_at_peak"] / run.gauge.strain_per_twist)
    from mesolab.lattice.cli import peak_words

    assert peak_words(summary).startswith(f"peak torque {summary['peak_torque']:.4g} N m")
    with open(tmp_path / "curve.csv") as handle:
        rows = np.array([[float(v) for v in r] for r in list(csv.reader(handle))[1:]])
    nominal = rows[:, 0] * run.increment * run.gauge.strain_per_twist
    assert rows[:, 1] == pytest.approx(nominal, rel=1e-6, abs=1e-12)


def test_edges_given_to_a_test_that_sets_its_own_boundary_are_refused():
    from mesolab.errors import InputError

    specimen = {"dimension": 3, "size": [0.02, 0.02, 0.04], "cell": 0.004}
    with pytest.raises(InputError, match="loading.edges applies only to tension, "
                                         "compression or shear \\(got test 'torsion'\\)"):
        parse_scenario({"specimen": specimen,
                        "loading": {"test": "torsion", "edges": "smooth"}})
    parse_scenario({"specimen": specimen, "loading": {"test": "shear", "edges": "rough"}})
