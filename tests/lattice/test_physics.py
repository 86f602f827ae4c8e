"""Physics of the Lattice Geometrical Model: invariants and the thesis's Sect. 4.9 checks."""

import numba
import numpy as np
import pytest
from lattice_helpers import make_lattice
from scipy.spatial.transform import Rotation

from mesolab.analysis.stress import SpecimenGauge
from mesolab.lattice import threads as lattice_threads
from mesolab.lattice.material import Material
from mesolab.lattice.model import ROTATION, Boundary


def free(lattice):
    """Drop every boundary condition."""
    s = lattice.state
    lattice.boundary = Boundary.empty(s.n_nodes, s.dimension)
    return lattice


@pytest.mark.parametrize("dimension", [2, 3])
def test_unloaded_specimen_stays_put(dimension):
    lattice, _ = make_lattice(dimension=dimension)
    free(lattice)
    start = lattice.state.position.copy()
    lattice.advance(300)
    assert np.abs(lattice.state.position - start).max() < 1e-12
    assert lattice.state.alive.all()


@pytest.mark.parametrize("dimension", [2, 3])
def test_rigid_translation_keeps_moving_without_strain(dimension):
    # Fig. 4.23: a displacement given once is repeated in every later step (W term)
    lattice, _ = make_lattice(dimension=dimension)
    free(lattice)
    s = lattice.state
    velocity = np.linspace(0.3, -0.2, dimension) * 1e-3
    s.translation[:] = velocity
    start = s.position.copy()
    lattice.advance(400)
    np.testing.assert_allclose(s.position, start + 400 * velocity, rtol=0, atol=1e-12)
    assert np.abs(lattice.strain()).max() < 1e-12
    assert s.alive.all()


def _rigid_rotation_start(lattice, axis, rate):
    """Give every beam the W and R of a rigid rotation about the centroid (Fig. 4.24)."""
    s = lattice.state
    centre = s.position.mean(axis=0)
    if s.dimension == 2:
        c, si = np.cos(rate), np.sin(rate)
        matrix = np.array([[c, -si], [si, c]])
    else:
        matrix = Rotation.from_rotvec(np.asarray(axis) / np.linalg.norm(axis) * rate).as_matrix()
    mid = 0.5 * (s.position[s.node_a] + s.position[s.node_b]) - centre
    half = 0.5 * (s.position[s.node_b] - s.position[s.node_a])
    s.translation[:] = mid @ matrix.T - mid
    s.rotation[:] = half @ matrix.T - half
    return centre


@pytest.mark.parametrize("dimension", [2, 3])
def test_free_rigid_rotation_strain_is_second_order_in_the_step(dimension):
    """A spinning free specimen (W and R of a rigid rotation, Fig. 4.24) repeats last
    step's translation of each beam centre instead of turning it, so it departs from a
    rigid rotation by (rotation per step)^2: the strain it builds quarters when the rate
    halves, and is negligible at the rates of a fracture test."""
    material = Material(eps_min=2e-3, k_t=0.0)
    peaks = []
    for rate in (2e-4, 1e-4):
        lattice, _ = make_lattice(dimension=dimension, material=material)
        free(lattice)
        _rigid_rotation_start(lattice, [1.0, 2.0, 3.0], rate)
        lattice.advance(int(0.4 / rate))
        peaks.append(np.abs(lattice.strain()).max())
        assert lattice.state.alive.all()
    assert peaks[0] / peaks[1] == pytest.approx(4.0, rel=0.1)
    assert peaks[1] < 1e-6


def test_driven_rigid_rotation_2d_beyond_half_turn_is_strain_free():
    lattice, _ = make_lattice(dimension=2)
    s = lattice.state
    boundary = Boundary.empty(s.n_nodes, 2)
    boundary.add_group(np.arange(s.n_nodes), ROTATION, centre=s.position.mean(axis=0),
                       angle=1e-3)
    lattice.boundary = boundary
    start = s.position.copy()
    lattice.advance(3500)  # 200 degrees
    assert np.abs(lattice.strain()).max() < 1e-12
    assert s.alive.all()
    # the lattice's own response is rigid too: released, it keeps still
    free(lattice)
    s.translation[:] = 0.0
    s.rotation[:] = 0.0
    before = s.position.copy()
    lattice.advance(200)
    assert np.abs(s.position - before).max() < 1e-12
    assert not np.allclose(before, start)


def test_driven_rigid_rotation_3d_keeps_every_measure_at_rest():
    """All nodes turned about an oblique axis by 200 degrees: no strain, no bending
    correction, no broken beam; the torsion springs follow each beam's spin about its own
    axis with a lag proportional to the rotation per step (documented in _kernels3d)."""
    lattice, _ = make_lattice(dimension=3, size=[4.0, 4.0, 4.0])
    s = lattice.state
    boundary = Boundary.empty(s.n_nodes, 3)
    axis = np.array([1.0, -2.0, 0.5]) / np.linalg.norm([1.0, -2.0, 0.5])
    rate = 1e-3
    boundary.add_group(np.arange(s.n_nodes), ROTATION, axis=axis,
                       centre=s.position.mean(axis=0), angle=rate)
    lattice.boundary = boundary
    lattice.advance(3500)
    assert np.abs(lattice.strain()).max() < 1e-12
    assert s.alive.all()
    assert np.abs(s.extra["bend"][:, :, 1:]).max() < 1e-12
    # each beam spins about its axis by (a.u) rate per step; omega tracks it
    spin = np.abs((-s.direction) @ axis) * rate
    alive_with_springs = s.live_degree[s.node_a] + s.live_degree[s.node_b] > 2
    np.testing.assert_allclose(np.abs(s.extra["omega_total"][alive_with_springs]),
                               spin[alive_with_springs], atol=0.05 * rate)
    assert np.abs(s.extra["twist"][:, :, 1:]).max() < rate


def test_released_stretch_oscillates_back_towards_shape():
    # Fig. 4.25: stretched and released, the specimen oscillates back to its shape
    lattice, _ = make_lattice(dimension=2, size=[8.0, 8.0], fracture=False)
    free(lattice)
    s = lattice.state
    centre = s.position.mean(axis=0)
    s.position[:, 1] = centre[1] + (s.position[:, 1] - centre[1]) * 1.001
    length = np.linalg.norm(s.position[s.node_b] - s.position[s.node_a], axis=1)
    initial = np.mean((length - s.initial_length) / s.initial_length)
    lattice.advance(1)
    history = []
    for _ in range(300):
        lattice.advance(10)
        history.append(np.mean(lattice.strain()))
    history = np.array(history)
    assert np.any(np.diff(np.sign(history - history[-1])) != 0), "no oscillation"
    assert abs(history[-1]) < 0.2 * initial
    assert np.abs(history).max() <= 1.05 * initial  # the oscillation never grows


def _poisson(p, irregularity=0.6, seed=1, dimension=2):
    size = [20.0, 20.0] if dimension == 2 else [5.0, 5.0, 5.0]
    lattice, setup = make_lattice(dimension=dimension, size=size, fracture=False,
                                  irregularity=irregularity, seed=seed,
                                  material=Material(p=p, eps_min=2e-4, k_t=0.0),
                                  increment=2e-4 / 500)
    gauge = SpecimenGauge(lattice, setup)
    axial, lateral = [], []
    for _ in range(30):
        lattice.advance(200)
        row = gauge.measure()
        axial.append(row.strain)
        lateral.append(row.lateral_strain)
    half = len(axial) // 2
    return -np.polyfit(axial[half:], lateral[half:], 1)[0]


def test_poisson_ratio_falls_with_bending_stiffness():
    # Fig. 4.29: nu about 0.3 at p = 0.1, negative for p above about 1
    nus = {p: _poisson(p) for p in (0.1, 0.6, 3.0, 30.0)}
    assert 0.22 < nus[0.1] < 0.36
    assert nus[0.1] > nus[0.6] > nus[3.0] > nus[30.0]
    assert nus[3.0] < 0
    assert nus[30.0] < -0.5


def test_regular_lattice_of_rods_has_poisson_ratio_one_third():
    # Hrennikoff's truss: central springs on a regular triangular lattice, nu = 1/3
    assert _poisson(0.001, irregularity=0.0) == pytest.approx(1 / 3, abs=0.03)


@pytest.mark.parametrize("dimension", [2, 3])
def test_results_do_not_depend_on_thread_count(dimension, monkeypatch):
    # this lattice is small enough to be run on one thread whatever Numba is given
    monkeypatch.setattr(lattice_threads, "SERIAL_BELOW_ELEMENTS", 0)
    results = []
    for threads in (1, 2):
        numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
        lattice, _ = make_lattice(dimension=dimension, increment=1e-3)
        lattice.advance(40)
        results.append((lattice.state.position.copy(), lattice.state.broken_step.copy()))
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    np.testing.assert_array_equal(results[0][0], results[1][0])
    np.testing.assert_array_equal(results[0][1], results[1][1])
    assert (results[0][1] >= 0).any()


def test_tension_is_elastic_then_brittle():
    lattice, setup = make_lattice(dimension=2, size=[20.0, 20.0], increment=2e-3 / 500)
    gauge = SpecimenGauge(lattice, setup)
    rows = []
    for _ in range(120):
        lattice.advance(100)
        rows.append(gauge.measure())
        if rows[-1].broken_beams > 0.1 * lattice.state.n_beams:
            break
    raw = np.array([r.raw_stress for r in rows])
    strain = np.array([r.strain for r in rows])
    peak = int(np.argmax(raw))
    assert strain[peak] < 2e-3  # below eps_min of every beam
    assert raw[-1] < 0.3 * raw[peak]  # brittle drop
    early = slice(len(rows[:peak]) // 3, 2 * len(rows[:peak]) // 3)
    secant = raw[early] / strain[early]
    assert np.ptp(secant) / secant.mean() < 0.05  # linear before the peak


@pytest.mark.parametrize("dimension", [2, 3])
def test_float32_beams_and_springs_follow_float64(dimension):
    curves = {}
    for dtype in (np.float64, np.float32):
        lattice, setup = make_lattice(dimension=dimension, increment=2e-4 / 100)
        from mesolab.lattice.state import build_state

        s = lattice.state
        lattice.state = build_state(s.position, np.column_stack((s.node_a, s.node_b)),
                                    dtype=dtype)
        gauge = SpecimenGauge(lattice, setup)
        rows = []
        for _ in range(20):
            lattice.advance(20)
            rows.append(gauge.measure().raw_stress)
        curves[dtype] = np.array(rows)
        assert lattice.state.position.dtype == np.float64  # positions never float32
    scale = np.abs(curves[np.float64]).max()
    np.testing.assert_allclose(curves[np.float32], curves[np.float64], atol=2e-3 * scale)


def test_rotated_3d_specimen_and_loading_give_the_same_response():
    # specimen.rotation: the same lattice and test turned about an oblique axis
    from mesolab.loading.setups import rotate_setup, rotation_matrix

    responses = []
    for angle in (0.0, 130.0):
        lattice, setup = make_lattice(dimension=3, increment=1.5e-3)
        s = lattice.state
        if angle:
            from mesolab.lattice.state import build_state

            matrix = rotation_matrix(3, [1.0, 2.0, -0.5], angle)
            setup = rotate_setup(setup, matrix)
            lattice.state = build_state(s.position @ matrix.T,
                                        np.column_stack((s.node_a, s.node_b)))
            lattice.boundary = setup.boundary
        gauge = SpecimenGauge(lattice, setup)
        rows = []
        for _ in range(6):
            lattice.advance(5)
            rows.append(gauge.measure())
        responses.append(([r.raw_stress for r in rows], [r.broken_beams for r in rows],
                          lattice.strain()))
    (stress_a, broken_a, strain_a), (stress_b, broken_b, strain_b) = responses
    np.testing.assert_allclose(stress_b, stress_a, rtol=1e-7, atol=1e-9 * max(stress_a))
    assert broken_a == broken_b and broken_a[-1] > 0
    np.testing.assert_allclose(strain_b, strain_a, atol=1e-9)


@pytest.mark.parametrize("dimension", [2, 3])
def test_eps_min_only_scales_a_one_phase_response(dimension):
    # the model is linear up to a beam's removal and its increment is chosen from eps_min
    # (Eq. 4.26), so eps_min is only the scale of a one-phase test: strain and stress in
    # units of eps_min follow one curve, to the geometric terms (O(strain)), and the same
    # beams break. This is why scaling eps_min cannot change a one-phase crack pattern
    # when the loads are fractions of the specimen's own capacity (docs/verification.md,
    # Nooru-Mohamed)
    size = [12.0, 12.0] if dimension == 2 else [5.0, 5.0, 5.0]
    curves, broken = {}, {}
    for eps_min in (2e-3, 2e-4):
        material = Material(eps_min=eps_min, p=0.6, p_compression=0.2, k_t=0.6)
        lattice, setup = make_lattice(dimension=dimension, size=size, material=material,
                                      increment=eps_min / 500)
        gauge = SpecimenGauge(lattice, setup)
        rows = []
        for _ in range(100 if dimension == 2 else 50):
            lattice.advance(50)
            row = gauge.measure()
            rows.append((row.strain / eps_min, row.raw_stress / eps_min, row.broken_beams))
            broken.setdefault(eps_min, []).append(np.flatnonzero(~lattice.state.alive))
        curves[eps_min] = np.array(rows)
    large, small = curves[2e-3], curves[2e-4]
    first = int(np.argmax(large[:, 2] > 0))
    assert 0 < first < len(large) - 5  # the runs reach removal and go past it
    np.testing.assert_allclose(small[:, 0], large[:, 0], rtol=1e-7)  # boundary's rounding
    scale = np.abs(large[:first, 1]).max()
    assert np.abs(small[:first, 1] - large[:first, 1]).max() < 2e-3 * scale
    assert small[:, 1].max() == pytest.approx(large[:, 1].max(), rel=5e-3)
    assert small[first - 1, 2] == 0 and small[first, 2] > 0  # removal starts in the same row
    # the same beams go first (later, as a crack runs, a beam's removal may move by a step
    # where its strain crosses eps_min within the geometric terms)
    five = int(np.argmax(large[:, 2] >= 5))
    assert five > 0
    np.testing.assert_array_equal(broken[2e-4][five], broken[2e-3][five])
