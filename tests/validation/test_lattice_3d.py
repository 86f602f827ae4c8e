"""3D lattice validation runs (issue 3): extension to failure, Poisson, torsion."""

import sys
from pathlib import Path

import numpy as np
import pytest
from lattice_cases import broken_beams, run_case

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "lattice"))
from lattice_helpers import make_lattice  # noqa: E402

from mesolab.analysis.stress import SpecimenGauge  # noqa: E402
from mesolab.lattice.material import Material  # noqa: E402
from mesolab.lattice.model import FULL_VECTOR, Boundary  # noqa: E402

pytestmark = pytest.mark.validation


def test_cube_in_extension_breaks_across_the_load(tmp_path):
    size = 0.05
    summary, run = run_case(
        tmp_path, {"dimension": 3, "size": [size] * 3, "cell": 0.005, "seed": 1},
        {"k_l": 1.0, "p": 0.6, "p_compression": 0.2, "k_t": 0.6, "eps_min": 0.0002,
         "young": 20e9},
        {"test": "tension", "max_strain": 0.001, "stop_at_fraction_of_peak": 0.2})
    assert summary["stop_reason"] == "stress_below_fraction_of_peak"
    assert summary["strain_at_peak"] < 0.0002
    centre, direction, _ = broken_beams(run)
    assert np.ptp(centre[:, 0]) > 0.7 * size and np.ptp(centre[:, 1]) > 0.7 * size
    assert np.std(centre[:, 2]) < 0.2 * size  # a crack plane across the z load
    assert np.mean(np.abs(direction[:, 2])) > 0.5


def test_poisson_ratio_falls_with_p_in_3d():
    nus = []
    for p in (0.1, 1.0, 10.0):
        lattice, setup = make_lattice(dimension=3, size=[6.0, 6.0, 6.0], fracture=False,
                                      material=Material(p=p, eps_min=2e-4, k_t=0.0),
                                      increment=2e-4 / 500)
        gauge = SpecimenGauge(lattice, setup)
        rows = []
        for _ in range(20):
            lattice.advance(150)
            rows.append(gauge.measure())
        half = rows[len(rows) // 2:]
        nus.append(-np.polyfit([r.strain for r in half], [r.lateral_strain for r in half],
                               1)[0])
    assert nus[0] > nus[1] > nus[2]
    assert 0.1 < nus[0] < 0.35
    assert nus[2] < 0


def _released_twist(k_t: float):
    """Twist a bar, release its top, return the top's remaining twist after 100 steps."""
    lattice, setup = make_lattice(dimension=3, size=[3.0, 3.0, 8.0], test="torsion",
                                  edges="rough", increment=2e-5, fracture=False,
                                  material=Material(eps_min=1.0, p=0.6, k_t=k_t))
    s = lattice.state
    start = s.position.copy()
    centre = np.array([1.5, 1.5])

    def twist():
        r0 = start[setup.moving, :2] - centre
        r = s.position[setup.moving, :2] - centre
        return float(np.mean(np.arctan2(r0[:, 0] * r[:, 1] - r0[:, 1] * r[:, 0],
                                        (r0 * r).sum(axis=1))))

    lattice.advance(2000)
    loaded = twist()
    released = Boundary.empty(s.n_nodes, 3)
    released.add_group(setup.held, FULL_VECTOR, vector=np.zeros(3))
    lattice.boundary = released
    lattice.advance(100)
    early = twist()
    lattice.advance(3900)
    return loaded, early, twist()


def test_twisted_bar_returns_and_torsional_response_grows_with_k_t():
    results = {k_t: _released_twist(k_t) for k_t in (0.0, 0.6, 3.0)}
    for loaded, _, final in results.values():
        assert loaded == pytest.approx(0.04, rel=1e-6)  # 2000 steps of 2e-5 rad
        assert abs(final) < 0.2 * loaded  # back towards its shape
    remaining = [abs(results[k][1]) / results[k][0] for k in (0.0, 0.6, 3.0)]
    assert remaining[0] > remaining[1] > remaining[2]


def _torsion_against_tension(cells: int) -> float:
    """G of a 2 x 2 x 4 bar in torsion over E / (2 (1 + nu)) of the same bar in
    tension (E from the balanced end force, in the same units as the torque)."""
    from mesolab.analysis.forces import GroupForce, force_area

    size, cell = [2.0, 2.0, 4.0], 2.0 / cells
    material = Material(eps_min=1.0, p=0.6, k_t=0.6, young=1.0)
    steps = 400 * cells  # the deformation crosses the bar and settles (measured)
    lattice, setup = make_lattice(dimension=3, size=size, cell=cell, fracture=False,
                                  material=material, seed=1, increment=1e-5 * cell)
    s = lattice.state
    factor = force_area(s, lattice.table, setup.section_point, setup.face_normal, 4.0)
    meter = GroupForce(s, lattice.table, setup.moving, setup.face_normal, factor)
    gauge = SpecimenGauge(lattice, setup)
    lattice.advance(steps)
    row = gauge.measure()
    young, poisson = meter.measure() / 4.0 / row.strain, -row.lateral_strain / row.strain
    lattice, setup = make_lattice(dimension=3, size=size, cell=cell, test="torsion",
                                  edges="rough", increment=2e-5, fracture=False,
                                  material=material, seed=1)
    gauge = SpecimenGauge(lattice, setup)
    lattice.advance(steps)
    row = gauge.measure()
    return row.raw_stress / row.strain / (young / (2 * (1 + poisson)))


def test_torsion_stiffness_approaches_saint_venant_as_the_section_grows():
    """A bar's G in torsion against E / (2 (1 + nu)) of its own tension: stiffer at a
    few cells across (a boundary layer), less so with more (measured 1.32 at 6 cells,
    1.23 at 8; docs/lattice.md, "Torsion")."""
    coarse, fine = _torsion_against_tension(6), _torsion_against_tension(8)
    assert 1.0 < fine < coarse < 1.45
    assert fine < 1.0 + 0.85 * (coarse - 1.0)  # the excess falls about as g / a
