"""The compiled DEM kernels against the plain-Python reference (dem_reference.py)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from dem_reference import forces, pairs_brute_force

from mesolab.dem import (
    ContactLaw,
    SphereState,
    find_pairs,
    random_packing,
    rebuild_contacts,
)
from mesolab.dem import _kernels as kernels

LAW = {"normal_stiffness": 2.0e4, "tangential_stiffness": 8.0e3, "friction_angle": 25.0,
       "damping_ratio": 0.2, "tensile_strength": 0.05, "cohesion": 0.02,
       "bond_friction_angle": 35.0}


def cluster(seed=3, count=50):
    """~50 overlapping spheres in a box with moving walls, random velocities and history."""
    rng = np.random.default_rng(seed)
    box = (np.zeros(3), np.full(3, 0.006))
    position = rng.uniform(0.0004, 0.0056, (count, 3))
    radius = rng.uniform(0.0004, 0.0007, count)
    state = SphereState.from_spheres(position, radius, 2500.0, box=box)
    state.velocity = rng.normal(0, 0.05, (count, 3))
    state.angular_velocity = rng.normal(0, 30.0, (count, 3))
    state.wall_velocity = rng.normal(0, 0.01, 6)
    rebuild_contacts(state, margin=0.0001)
    state.shear = rng.normal(0, 2e-6, state.shear.shape)
    state.bonded = rng.random(state.bonded.shape) < 0.3
    branch = state.position[state.pair[:, 1]] - state.position[state.pair[:, 0]]
    distance = np.linalg.norm(branch, axis=1)
    # bonds made at other distances: some now compressed, some stretched
    state.rest_distance[state.bonded] = distance[state.bonded] * rng.uniform(
        0.97, 1.03, int(state.bonded.sum()))
    state.wall_shear = rng.normal(0, 2e-6, state.wall_shear.shape)
    return state


@pytest.mark.parametrize("gap, factor", [(0.0, 1.0), (0.0002, 1.0), (0.0, 1.3)])
def test_cell_list_finds_the_brute_force_pairs(gap, factor):
    state = cluster()
    found = find_pairs(state.position, state.radius, gap=gap, factor=factor)
    expected = pairs_brute_force(state.position, state.radius, gap, factor)
    assert len(expected) > 20
    np.testing.assert_array_equal(found, expected)        # same pairs, same order


def test_cell_list_handles_a_spread_out_cloud():
    """Far-flung spheres make the cell grid coarser, never miss a pair."""
    rng = np.random.default_rng(5)
    position = np.concatenate([rng.uniform(0, 0.01, (40, 3)), [[5.0, -3.0, 7.0]]])
    radius = rng.uniform(0.0005, 0.001, 41)
    np.testing.assert_array_equal(find_pairs(position, radius, gap=0.001),
                                  pairs_brute_force(position, radius, 0.001))


@pytest.mark.parametrize("dashpot_pulls", [True, False])
def test_contact_law_matches_reference(dashpot_pulls):
    state = cluster()
    reference_force, reference_torque, reference_shear, reference_bonded, reference_rest = \
        forces(state, {**LAW, "dashpot_pulls": dashpot_pulls}, 1e-6)
    law = ContactLaw(**LAW, dashpot_pulls=dashpot_pulls)
    law.apply(state, SimpleNamespace(time_step=1e-6))
    assert np.abs(reference_force).max() > 0.1 and (~reference_bonded).sum() > 0
    assert state.wall_force.max() > 0
    scale = np.abs(reference_force).max()
    np.testing.assert_allclose(state.force, reference_force, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(state.torque, reference_torque, rtol=0,
                               atol=1e-12 * np.abs(reference_torque).max())
    np.testing.assert_allclose(state.shear, reference_shear, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(state.bonded, reference_bonded)
    assert (state.bonded != cluster().bonded).any()            # some bonds broke
    np.testing.assert_array_equal(state.rest_distance, reference_rest)


def test_a_dashpot_that_cannot_pull_changes_only_the_separating_plain_contacts():
    pulling, pushing = cluster(), cluster()
    for state in (pulling, pushing):      # fast enough for the dashpot to beat the spring
        state.velocity *= 1000.0
    ContactLaw(**LAW).apply(pulling, SimpleNamespace(time_step=1e-6))
    ContactLaw(**LAW, dashpot_pulls=False).apply(pushing, SimpleNamespace(time_step=1e-6))
    branch = pulling.position[pulling.pair[:, 1]] - pulling.position[pulling.pair[:, 0]]
    normal = branch / np.linalg.norm(branch, axis=1)[:, None]
    compression = -np.einsum("ij,ij->i", pulling.contact_force, normal)
    changed = np.any(pulling.contact_force != pushing.contact_force, axis=1)
    # exactly the plain, touching pairs whose spring-dashpot force would pull
    pulls = ~pulling.bonded & (pulling.contact_overlap > 0) & (compression < 0)
    assert pulls.sum() > 0
    np.testing.assert_array_equal(changed, pulls)
    np.testing.assert_array_equal(pushing.contact_force[pulls], 0.0)


def test_body_csr_lists_each_body_its_pairs_in_order():
    state = cluster()
    for body in range(state.count):
        entries = state.body_entry[state.body_offset[body]:state.body_offset[body + 1]]
        expected = np.flatnonzero((state.pair == body).any(axis=1))
        np.testing.assert_array_equal(entries, expected)


def test_rebuild_carries_tangential_history_of_surviving_pairs():
    state = cluster()
    state.rest_distance = state.rest_distance + np.arange(len(state.pair)) * 1e-9
    before = {tuple(p): (s.copy(), b, d) for p, s, b, d in zip(
        state.pair, state.shear, state.bonded, state.rest_distance, strict=True)}
    state.position[:5] += 0.0003                 # some pairs vanish, some appear
    rebuild_contacts(state, margin=0.0001)
    carried = 0
    for p, s, b, d in zip(state.pair, state.shear, state.bonded, state.rest_distance,
                          strict=True):
        if tuple(p) in before:
            np.testing.assert_array_equal(s, before[tuple(p)][0])
            assert b == before[tuple(p)][1] and d == before[tuple(p)][2]
            carried += 1
        else:
            assert not s.any() and not b
            assert d == state.radius[p[0]] + state.radius[p[1]]     # a plain contact
    assert carried > 10
    bonded_before = {p for p, (_, b, _) in before.items() if b}
    assert bonded_before <= {tuple(p) for p in state.pair}      # intact bonds stay listed


def test_match_keys_merges_sorted_lists():
    old = np.array([1, 4, 9, 12], np.int64)
    new = np.array([0, 4, 5, 12, 13], np.int64)
    np.testing.assert_array_equal(kernels.match_keys(old, new), [-1, 1, -1, 3, -1])


def test_random_packing_is_inside_the_box_without_overlaps_and_seeded():
    rng = np.random.default_rng(0)
    radius = rng.uniform(0.001, 0.002, 150)
    upper = np.array([0.03, 0.02, 0.04])
    position = random_packing(np.zeros(3), upper, radius, seed=4)
    assert np.all(position - radius[:, None] >= 0)
    assert np.all(position + radius[:, None] <= upper)
    assert len(pairs_brute_force(position, radius)) == 0
    np.testing.assert_array_equal(position, random_packing(np.zeros(3), upper, radius, seed=4))
    assert not np.array_equal(position, random_packing(np.zeros(3), upper, radius, seed=5))


def test_pair_distances_and_wall_touching_match_numpy():
    state = cluster()
    distance = kernels.pair_distances(state.position, state.pair)
    branch = state.position[state.pair[:, 1]] - state.position[state.pair[:, 0]]
    np.testing.assert_allclose(distance, np.linalg.norm(branch, axis=1), rtol=1e-15)
    ContactLaw(**LAW).apply(state, SimpleNamespace(time_step=1e-6))
    count = np.zeros(6, np.int64)
    kernels.wall_touching(state.wall_contact, state.wall_overlap, count)
    touching = state.wall_overlap > 0
    expected = np.bincount(state.wall_contact[touching, 1], minlength=6)
    assert expected.sum() > 3 and (~touching).any()
    np.testing.assert_array_equal(count, expected)
