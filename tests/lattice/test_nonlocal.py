import numba
import numpy as np
import pytest

from mesolab.errors import InputError
from mesolab.lattice.nonlocal_ import build_neighbours, gauss_weight, nonlocal_strain


def _beams(count, dimension, seed=0):
    rng = np.random.default_rng(seed)
    centres = rng.random((count, dimension)) * 0.02
    direction = rng.normal(size=(count, dimension))
    direction /= np.linalg.norm(direction, axis=1)[:, None]
    length = rng.uniform(0.0005, 0.0015, count)
    return rng, centres, direction, length


def _reference(strain, direction, alive, centres, length, length_scale, radius):
    """O(M^2) Eq. 4.20 straight from the text."""
    result = strain.copy()
    for k in range(strain.size):
        if not alive[k]:
            continue
        numerator = denominator = 0.0
        for i in range(strain.size):
            r = np.linalg.norm(centres[k] - centres[i])
            if r > radius or not alive[i]:
                continue
            w = np.exp(-(r / length_scale) ** 2) / (length_scale * np.sqrt(np.pi))
            c = abs(direction[k] @ direction[i])
            numerator += w * strain[i] * length[i] * c
            denominator += w * length[i] * c
        if denominator > 0:
            result[k] = numerator / denominator
    return result


def test_gauss_weight_eq_4_21():
    assert gauss_weight(0.0, 0.002) == pytest.approx(1.0 / (0.002 * np.sqrt(np.pi)))
    # At 3 l_c the weight is ~0.1 % of its peak (Sect. 4.6, Fig. 4.22).
    assert gauss_weight(0.006, 0.002) / gauss_weight(0.0, 0.002) == pytest.approx(np.exp(-9))


@pytest.mark.parametrize("dimension", [2, 3])
def test_matches_brute_force(dimension):
    rng, centres, direction, length = _beams(300, dimension)
    strain = rng.normal(0.001, 0.0005, 300)
    alive = rng.random(300) > 0.2
    neighbours = build_neighbours(centres, length, 0.002)
    got = nonlocal_strain(strain, direction, alive, neighbours)
    expected = _reference(strain, direction, alive, centres, length, 0.002, 0.006)
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-18)
    # CSR lists hold each beam itself, sorted, symmetric.
    for k in range(300):
        row = neighbours.indices[neighbours.indptr[k]:neighbours.indptr[k + 1]]
        assert k in row and np.all(np.diff(row) > 0)


def test_uniform_field_stays_uniform():
    rng, centres, direction, length = _beams(500, 2, seed=3)
    alive = rng.random(500) > 0.3
    neighbours = build_neighbours(centres, length, 0.001)
    got = nonlocal_strain(np.full(500, 0.0017), direction, alive, neighbours)
    np.testing.assert_allclose(got, 0.0017, rtol=1e-13)


def test_small_length_scale_is_local_and_dead_beams_keep_strain():
    rng, centres, direction, length = _beams(200, 2, seed=4)
    strain = rng.random(200)
    alive = np.ones(200, bool)
    alive[:10] = False
    neighbours = build_neighbours(centres, length, 1e-7)
    got = nonlocal_strain(strain, direction, alive, neighbours)
    np.testing.assert_array_equal(got[:10], strain[:10])
    np.testing.assert_allclose(got, strain, rtol=1e-14)


def test_directions_update_the_cosine():
    centres = np.array([[0.0, 0.0], [0.001, 0.0]])
    length = np.array([0.001, 0.001])
    neighbours = build_neighbours(centres, length, 0.001)
    strain = np.array([1.0, 0.0])
    alive = np.ones(2, bool)
    parallel = nonlocal_strain(strain, np.array([[1.0, 0.0], [1.0, 0.0]]), alive, neighbours)
    perpendicular = nonlocal_strain(strain, np.array([[1.0, 0.0], [0.0, 1.0]]), alive,
                                    neighbours)
    w = np.exp(-1.0)
    assert parallel[0] == pytest.approx(1.0 / (1.0 + w))
    assert perpendicular.tolist() == [1.0, 0.0]


def test_identical_for_one_and_two_threads():
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("numba has a single thread here")
    rng, centres, direction, length = _beams(4000, 2, seed=5)
    strain = rng.normal(0.001, 0.001, 4000)
    alive = rng.random(4000) > 0.1
    neighbours = build_neighbours(centres, length, 0.0005)
    previous = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = nonlocal_strain(strain, direction, alive, neighbours)
        numba.set_num_threads(2)
        two = nonlocal_strain(strain, direction, alive, neighbours)
    finally:
        numba.set_num_threads(previous)
    np.testing.assert_array_equal(one, two)


def test_bad_inputs():
    _, centres, direction, length = _beams(10, 2)
    with pytest.raises(InputError, match="length_scale"):
        build_neighbours(centres, length, 0.0)
    with pytest.raises(InputError, match="length"):
        build_neighbours(centres, length[:5], 0.001)
    neighbours = build_neighbours(centres, length, 0.001)
    with pytest.raises(InputError, match="strain"):
        nonlocal_strain(np.zeros(9), direction, np.ones(10, bool), neighbours)
    with pytest.raises(InputError, match="direction"):
        nonlocal_strain(np.zeros(10), direction[:, :1], np.ones(10, bool), neighbours)



def test_skipping_beams_that_cannot_break_keeps_every_removal_decision():
    """removal_criterion: Eq. 4.20 exactly where the block bounds let a beam reach a
    limit, 0.0 (removes nothing) elsewhere, and only where the exact value indeed stays
    inside the limits; with a strain hot spot most beams are skipped, the hot ones not."""
    from mesolab.lattice import _kernels_nonlocal
    from mesolab.lattice.nonlocal_ import build_blocks, build_memo

    rng, centres, direction, length = _beams(6000, 2, seed=7)
    centres *= 5.0  # a 10 x 10 cm field, l_c 1 mm: blocks of 3 mm
    alive = rng.random(6000) > 0.05
    # a smooth field below the limit with a hot spot above it at (2, 2) cm
    hot = np.exp(-np.sum((centres - 0.02) ** 2, axis=1) / 0.004**2)
    strain = 1e-4 + 3e-4 * hot + rng.normal(0.0, 2e-5, 6000)
    phase = (rng.random(6000) < 0.3).astype(np.int64)
    eps_min = np.array([2e-4, 3e-4])
    eps_max = np.array([np.inf, 1e-3])
    neighbours = build_neighbours(centres, length, 0.001)
    blocks = build_blocks(centres, neighbours)
    exact = nonlocal_strain(strain, direction, alive, neighbours)
    got = np.empty(6000)
    memo = build_memo(alive, 2, blocks)
    _kernels_nonlocal.removal_criterion(strain, direction, alive, length, neighbours.indptr,
                                        neighbours.indices, neighbours.weight, phase,
                                        eps_min, eps_max, *blocks.kernel_args(),
                                        *memo.kernel_args(), got)
    summed = got != 0.0
    np.testing.assert_array_equal(got[summed], exact[summed])
    skipped = ~summed
    assert np.all(exact[skipped] <= eps_min[phase[skipped]])
    assert np.all(exact[skipped] >= -eps_max[phase[skipped]])
    removed = alive & (exact > eps_min[phase])
    assert removed.any() and np.all(summed[removed])  # every removal is decided exactly
    assert skipped.mean() > 0.8  # measured: most of the field is skipped
    # every neighbour of every beam lies in one of its block's adjacent blocks
    for beam in rng.choice(6000, 200, replace=False):
        block = blocks.block_of[beam]
        adjacent = blocks.adj[blocks.adj_indptr[block]:blocks.adj_indptr[block + 1]]
        row = neighbours.indices[neighbours.indptr[beam]:neighbours.indptr[beam + 1]]
        assert np.isin(blocks.block_of[row], adjacent).all()


@pytest.mark.parametrize("dimension, dtype", [(2, np.float64), (3, np.float64),
                                              (2, np.float32)])
def test_the_memo_bound_keeps_every_decision_as_strains_move_beams_turn_and_break(
        dimension, dtype):
    """removal_criterion's second bound, over 300 calls of an evolving field: strains
    rising everywhere and faster in a hot spot, every direction turning a little, beams
    removed where the exact mean passes eps_min (as the beam pass does) plus a few at
    random. Every call: each summed beam gets exactly Eq. 4.20, each skipped one's exact
    value lies inside its limits; the removals are those of summing every beam; and the
    memo skips most beams where the block bounds alone skip almost none."""
    from mesolab.lattice import _kernels_nonlocal
    from mesolab.lattice.nonlocal_ import build_blocks, build_memo

    count = 3000
    rng, centres, direction, length = _beams(count, dimension, seed=11)
    side = 0.05 if dimension == 2 else 0.02  # l_c 2 mm: ~900 / 2 000 beams a block ring
    centres *= side / 0.02
    direction = direction.astype(dtype)
    hot = np.exp(-np.sum((centres - side / 2) ** 2, axis=1) / 0.005**2)
    strain = 1e-4 + rng.normal(0.0, 2e-5, count)
    phase = (rng.random(count) < 0.3).astype(np.int64)
    eps_min = np.array([1.5e-4, 1.6e-4])
    eps_max = np.array([np.inf, 1e-3])
    neighbours = build_neighbours(centres, length, 0.002)
    blocks = build_blocks(centres, neighbours)
    alive = np.ones(count, bool)
    memo = build_memo(alive, dimension, blocks, dtype)
    got = np.empty(count)
    removed_by_limit, summed, blocks_summed = 0, [], []
    exact = np.empty(count)
    for call in range(300):
        # the kernel itself, which a run calls with the state's float type
        _kernels_nonlocal.nonlocal_strain(strain, direction, alive, neighbours.indptr,
                                          neighbours.indices, neighbours.weight, exact)
        _kernels_nonlocal.removal_criterion(
            strain, direction, alive, length, neighbours.indptr, neighbours.indices,
            neighbours.weight, phase, eps_min, eps_max, *blocks.kernel_args(),
            *memo.kernel_args(), got)
        kept = got != 0.0
        np.testing.assert_array_equal(got[kept], exact[kept])
        assert np.all(exact[~kept & alive] <= eps_min[phase[~kept & alive]])
        summed.append(memo.summed_last)
        blocks_summed.append(int(np.sum(blocks.high[blocks.block_of, 1]
                                        >= eps_min[phase] * (1 - 1e-9))))
        breaking = alive & (exact > eps_min[phase])
        assert np.all(got[breaking] == exact[breaking])  # decided by the exact sum
        removed_by_limit += int(breaking.sum())
        alive &= ~breaking
        if call % 10 == 5:
            alive[rng.choice(count, 3, replace=False)] = False
        strain = strain + 3e-8 + 4e-7 * hot + rng.normal(0.0, 1e-9, count)
        turn = rng.normal(0.0, 3e-6, direction.shape)
        direction = direction + turn.astype(dtype)
        direction /= np.linalg.norm(direction, axis=1)[:, None].astype(dtype)
    assert removed_by_limit > 20  # the hot spot passed the limit during the run
    late = slice(100, None)
    assert np.mean(blocks_summed[late]) > 0.9 * count  # the blocks bound almost nothing
    assert np.mean(summed[late]) < 0.25 * count  # the memo bounds most of the rest


def test_a_run_with_skipping_is_bit_identical_to_one_without():
    """The whole run: tension through the first macro-crack with l_c = g, skipping on
    (default) and off; same removals at the same steps, same positions. The skipping is
    exercised before the first removal and again after the crack, where the unloading
    bulk is skipped (measured: 1 376 of about 1 970 live beams at step 1 200)."""
    from lattice_helpers import make_lattice

    from mesolab.lattice.material import Material
    from mesolab.lattice.model import Lattice
    from mesolab.lattice.scenario import NonlocalConfig

    material = Material(eps_min=2e-4, p=0.6)
    runs, skipped_after_crack = [], []
    for skip in (True, False):
        lattice, _ = make_lattice(size=[24.0, 24.0], increment=1.2e-5, material=material)
        lattice = Lattice(lattice.state, lattice.materials, lattice.boundary,
                          nonlocal_=NonlocalConfig(length=1.0))
        lattice.skip_nonlocal(skip)
        lattice.advance(1200)
        criterion = lattice.nonlocal_args[-1]
        skipped_after_crack.append(int(np.sum(criterion[lattice.state.alive] == 0.0)))
        runs.append(lattice.state)
    assert (~runs[0].alive).sum() > 100
    assert skipped_after_crack[0] > 500 and skipped_after_crack[1] == 0
    np.testing.assert_array_equal(runs[0].broken_step, runs[1].broken_step)
    np.testing.assert_array_equal(runs[0].position, runs[1].position)


def test_a_3d_run_with_skipping_is_bit_identical_and_the_mean_delays_fracture():
    """The 3D kernel's non-local path: skipping on and off give the same run, and the
    non-local criterion (a mean of live strains) cannot remove a beam before the local
    one does."""
    from lattice_helpers import make_lattice

    from mesolab.lattice.material import Material
    from mesolab.lattice.model import Lattice
    from mesolab.lattice.scenario import NonlocalConfig

    material = Material(eps_min=2e-4, p=0.6, k_t=0.6)
    states, first = [], {}
    for name, length, skip in (("local", None, True), ("skip", 1.0, True),
                               ("exact", 1.0, False)):
        lattice, _ = make_lattice(dimension=3, size=[5.0, 5.0, 5.0], increment=2.5e-6,
                                  material=material)
        if length is not None:
            lattice = Lattice(lattice.state, lattice.materials, lattice.boundary,
                              nonlocal_=NonlocalConfig(length=length))
            lattice.skip_nonlocal(skip)
        first[name] = _first_removal(lattice, 2500)
        lattice.advance(300)
        states.append(lattice.state)
    assert first["local"] is not None and first["skip"] is not None
    assert first["skip"] == first["exact"] >= first["local"]
    np.testing.assert_array_equal(states[1].broken_step, states[2].broken_step)
    np.testing.assert_array_equal(states[1].position, states[2].position)

def _first_removal(lattice, limit=3000):
    """Step at which the first beam of a lattice is removed (None: not within limit)."""
    for step in range(1, limit + 1):
        lattice.advance(1)
        if not lattice.state.alive.all():
            return step
    return None


def test_nonlocal_strain_delays_the_first_fracture():
    """Eq. 4.20 is a weighted mean of live beams' strains, so no beam's non-local strain
    exceeds the largest local one: until the first removal both runs are identical and
    the non-local one cannot break first; averaging the strain peaks away (l_c = 2 g)
    delays it (Sect. 5.5: strength grows with l_c)."""
    from lattice_helpers import make_lattice

    from mesolab.lattice.material import Material
    from mesolab.lattice.model import Lattice
    from mesolab.lattice.scenario import NonlocalConfig

    material = Material(eps_min=2e-4, p=0.6)
    steps = {}
    for factor in (0.0, 1.0, 2.0):
        # 5e-7 nominal strain per step: slow enough for the lattice to follow (the first
        # removal comes at a nominal strain near eps_min, not in the loaded face's layer)
        lattice, _ = make_lattice(size=[8.0, 8.0], increment=4e-6, material=material)
        if factor:
            lattice = Lattice(lattice.state, lattice.materials, lattice.boundary,
                              nonlocal_=NonlocalConfig(length=factor))
        steps[factor] = _first_removal(lattice, 5000)
    assert steps[0.0] is not None and steps[2.0] is not None
    assert steps[0.0] <= steps[1.0] <= steps[2.0]
    assert steps[0.0] * 5e-7 > 0.5 * material.eps_min
    assert steps[2.0] > 1.5 * steps[0.0]  # measured 244, 447, 533 steps


@pytest.mark.validation
def test_one_phase_tension_strength_peak_strain_and_ductility_grow_with_lc(tmp_path):
    """Sect. 5.5, Figs. 5.24-5.25 at reduced size (5 cm, g = 2 mm, p = 0.6, local
    eps_min = 0.0002): l_c = 0 vs 2 g. Ductility here is the post-peak strain, from the
    peak to where the stress falls for good below half of it. Measured: 2.87 -> 5.77 MPa,
    1.5e-4 -> 2.9e-4, post-peak strain 8e-7 -> 5e-5 (about 60 s)."""
    from mesolab.lattice import verify_runs

    results = {}
    for factor in (0, 2):
        data = {"specimen": {"dimension": 2, "size": [0.05, 0.05], "cell": 0.002, "seed": 1},
                "material": {"k_l": 1.0, "p": 0.6, "eps_min": 0.0002, "young": 20e9},
                "loading": {"test": "tension", "max_strain": 0.003,
                            "stop_at_fraction_of_peak": 0.2},
                "output": {"every": 10, "vtk_every": 0}}
        if factor:
            data["nonlocal"] = {"length": factor * 0.002}
        summary = verify_runs.run_scenario(data, tmp_path / f"lc{factor}")
        strain, stress = summary["_curve"][:, 1], summary["_curve"][:, 2]
        peak = int(np.argmax(stress))
        assert stress[-1] < 0.5 * stress[peak]  # the softening branch was recorded
        last = np.flatnonzero(stress >= 0.5 * stress[peak])[-1]
        results[factor] = (stress[peak], strain[peak], strain[last] - strain[peak])
    for quantity in range(3):
        assert results[2][quantity] > results[0][quantity]
    assert results[2][2] > 5 * results[0][2]
