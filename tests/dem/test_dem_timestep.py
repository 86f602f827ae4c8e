"""The DEM's proven time-step bound (mesolab.dem.timestep) against exact limits.

The exact limit is ``2 / omega_max`` of the contact network linearised about the state:
each touching or bonded pair stretches its springs by ``u_i - u_j + (a_i theta_i + a_j
theta_j) x n`` (the kernel's contact-point velocity), ``K_c = K_n n n^T + K_s (I - n
n^T)``, masses ``m`` and ``I`` on the free spheres' six freedoms.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.linalg import eigh

from mesolab.core import Simulation
from mesolab.core.engines import Engine
from mesolab.dem import ContactLaw, SphereState, rebuild_contacts, standard_engines, timestep
from mesolab.dem.contacts import bond_pairs

DENSITY = 2600.0
K_N = 1.0e4


def _cross(n):
    return np.array([[0.0, -n[2], n[1]], [n[2], 0.0, -n[0]], [-n[1], n[0], 0.0]])


def exact_limit(state, law):
    """``2 / omega_max`` [s] of the linearised network (module docstring)."""
    law.apply(state, SimpleNamespace(time_step=1e-9))     # overlaps of pairs and walls
    count = state.count
    stiffness = np.zeros((6 * count, 6 * count))

    def add(dofs, rows, normal):
        local = (K_N * np.outer(normal, normal)
                 + law.tangential_stiffness * (np.eye(3) - np.outer(normal, normal)))
        stiffness[np.ix_(dofs, dofs)] += rows.T @ local @ rows

    for p, (i, j) in enumerate(state.pair):
        overlap = state.contact_overlap[p]
        if not (state.bonded[p] or overlap > 0.0):
            continue
        normal = state.position[j] - state.position[i]
        normal /= np.linalg.norm(normal)
        rows = np.zeros((3, 12))
        rows[:, 0:3] = np.eye(3)
        rows[:, 3:6] = -(state.radius[i] - 0.5 * overlap) * _cross(normal)
        rows[:, 6:9] = -np.eye(3)
        rows[:, 9:12] = -(state.radius[j] - 0.5 * overlap) * _cross(normal)
        add(np.r_[6 * i:6 * i + 6, 6 * j:6 * j + 6], rows, normal)
    for q, (i, wall) in enumerate(state.wall_contact):
        overlap = state.wall_overlap[q]
        if overlap <= 0.0:
            continue
        normal = np.zeros(3)
        normal[wall // 2] = -1.0 if wall % 2 == 0 else 1.0
        rows = np.zeros((3, 6))
        rows[:, 0:3] = np.eye(3)
        rows[:, 3:6] = -(state.radius[i] - 0.5 * overlap) * _cross(normal)
        add(np.r_[6 * i:6 * i + 6], rows, normal)
    mass = np.column_stack([np.repeat(state.mass[:, None], 3, 1),
                            np.repeat(state.inertia[:, None], 3, 1)]).ravel()
    free = np.repeat(~state.fixed, 6)
    largest = eigh(stiffness[np.ix_(free, free)], np.diag(mass[free]), eigvals_only=True)[-1]
    return 2.0 / math.sqrt(largest)


def fcc_block(cells=3, radius=0.001, overlap=0.02, box=False):
    """A face-centred cubic block, every touching pair overlapping by ``overlap`` r."""
    spacing = 2.0 * radius * (1.0 - 0.5 * overlap)       # centre distance
    side = spacing * math.sqrt(2.0)
    basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    grid = np.array([[x, y, z] for x in range(cells) for y in range(cells)
                     for z in range(cells)], float)
    position = ((grid[:, None, :] + basis[None]) * side).reshape(-1, 3) + radius
    corners = None
    if box:     # walls touching the outer spheres with the same overlap
        corners = (position.min(0) - radius * (1 - overlap),
                   position.max(0) + radius * (1 - overlap))
    state = SphereState.from_spheres(position, radius, DENSITY, box=corners)
    rebuild_contacts(state, margin=0.1 * radius)
    return state


def test_neighbour_bound_is_at_least_the_kissing_number_and_grows_with_size_and_reach():
    equal = timestep.neighbour_bound(1.0, 1.0, overlap=0.0)
    assert equal == 14          # 2 / (1 - cos 30 deg) = 14.9; the kissing number is 12
    assert timestep.neighbour_bound(1.0, 1.0) == 15        # 5 % overlaps
    sizes = timestep.neighbour_bound(np.array([1.0, 2.0, 5.0, 20.0]), 1.0)
    assert np.all(np.diff(sizes) > 0)
    # a large sphere touched by small ones: the cap count grows like (r / r_min)^2
    assert 4 * (20 + 1) ** 2 * 0.9 < sizes[-1] < 4 * (20 + 1) ** 2 * 1.2
    assert timestep.neighbour_bound(1.0, 1.0, reach=0.3) > 15


def test_the_fcc_central_sphere_has_twelve_contacts_within_the_bound():
    state = fcc_block()
    law = ContactLaw(K_N, 0.5 * K_N)
    law.apply(state, SimpleNamespace(time_step=1e-9))
    touching = state.contact_overlap > 0
    per_sphere = np.bincount(state.pair[touching].ravel(), minlength=state.count)
    assert per_sphere.max() == 12
    assert per_sphere.max() <= timestep.neighbour_bound(0.001, 0.001)


@pytest.mark.parametrize("shear_ratio, walls", [(0.5, False), (0.2, True), (1.0, True)])
def test_the_bound_is_below_the_exact_limit_of_a_dense_block(shear_ratio, walls):
    state = fcc_block(box=walls)
    law = ContactLaw(K_N, shear_ratio * K_N)
    bound, exact = law.critical_time_step(state), exact_limit(state, law)
    assert bound <= exact
    assert bound >= 0.35 * exact      # conservative, but not by an order of magnitude


def test_the_bound_holds_for_a_random_polydisperse_arrangement():
    rng = np.random.default_rng(4)
    position = rng.uniform(0.0, 0.008, (120, 3))
    radius = rng.uniform(0.0008, 0.0012, 120)
    state = SphereState.from_spheres(position, radius, DENSITY)
    rebuild_contacts(state, margin=1e-4)
    law = ContactLaw(K_N, 0.5 * K_N)
    # random centres overlap far more than 5 %: the bound still sits below this limit
    assert law.critical_time_step(state) <= exact_limit(state, law)


def test_bonds_across_gaps_and_damping_lower_the_bound():
    state = fcc_block(overlap=-0.05)                     # 5 % gaps between neighbours
    law = ContactLaw(K_N, 0.5 * K_N, tensile_strength=1.0, cohesion=1.0)
    plain = law.critical_time_step(state)
    assert bond_pairs(state, interaction_range=1.06) > 0
    bonded = law.critical_time_step(state)
    assert bonded < plain
    assert bonded <= exact_limit(state, law)
    law.damping_ratio = 0.3
    factor = math.sqrt(1 + 0.3**2) - 0.3
    assert law.critical_time_step(state) == pytest.approx(bonded * factor, rel=1e-12)
    # bonds still to be made count through bond_reach
    fresh = fcc_block(overlap=-0.05)
    law.damping_ratio = 0.0
    law.bond_reach = timestep.bond_reach(state, law.tensile_strength, K_N)
    assert law.critical_time_step(fresh) == pytest.approx(bonded, rel=1e-12)


def _velocity_growth(state, law, time_step, steps=3000):
    """Largest speed after ``steps`` undamped steps over the initial one."""
    rng = np.random.default_rng(1)
    state.velocity = rng.normal(0.0, 1e-4, state.velocity.shape)
    state.angular_velocity = rng.normal(0.0, 0.1, state.angular_velocity.shape)
    start = np.abs(state.velocity).max()
    simulation = Simulation(state, standard_engines(law, 1e-4, gravity=(0, 0, 0)),
                            time_step=time_step)
    # stop once it has clearly diverged (before the spheres fly apart)
    simulation.run(steps, stop=lambda sim: np.abs(state.velocity).max() > 1e4 * start,
                   check_every=10)
    return np.abs(state.velocity).max() / start


def test_a_bonded_block_is_stable_at_the_bound_and_unstable_above_the_exact_limit():
    # bonded at rest (no force), too strong to break under the small disturbance: a
    # fixed linear network (the strength's stretch F_n^min / K_n = 0.1 r enters the bound)
    law = ContactLaw(K_N, 0.5 * K_N, tensile_strength=1.0, cohesion=1.0)
    stable, unstable = fcc_block(cells=2), fcc_block(cells=2)
    for state in (stable, unstable):
        bond_pairs(state, interaction_range=1.0, margin=1e-4)
    exact = exact_limit(unstable, law)
    assert _velocity_growth(stable, law, law.critical_time_step(stable)) < 3.0
    assert _velocity_growth(unstable, law, 1.05 * exact) > 1e3


def test_observed_premises_of_a_dense_block_are_within_the_bounds_assumptions():
    # every inner sphere of the block has 12 neighbours of the 15 the bound counts, and
    # each pushes with K_n 0.02 r over a centre distance 1.98 r (no shear, at rest)
    state = fcc_block()
    law = ContactLaw(K_N, 0.5 * K_N)
    law.apply(state, SimpleNamespace(time_step=1e-9))
    ratio, geometric = law.premises(state)
    assert ratio == pytest.approx(12 / 15, rel=1e-12)
    assert geometric == pytest.approx(K_N * 0.02 / 1.98, rel=1e-9)
    bound = law.critical_time_step(state)
    law.observed = (ratio, geometric)                 # within: the same bound
    assert law.critical_time_step(state) == bound
    law.observed = (2.0, 0.0)                         # twice the contacts: omega^2 doubles
    assert law.critical_time_step(state) == pytest.approx(bound / math.sqrt(2.0), rel=1e-12)


class _Law(Engine):
    """A stand-in for a contact law: its limit falls with the contact ratio and the
    geometric stiffness it is told it saw (as ContactLaw's does)."""

    observed = None
    overlap = timestep.OVERLAP

    def critical_time_step(self, state):
        ratio, geometric = self.observed or (1.0, 0.0)
        return 2.0 / math.sqrt(max(ratio, 1.0) * (1.0 + max(geometric, 1.0)))

    def apply(self, state, simulation):
        pass


class _Surface(Engine):
    """A stand-in for the coupling's surface contact: its limit falls with its overlap."""

    overlap = 0.05

    def critical_time_step(self, state):
        return 2.0 / math.sqrt(1.0 + 10.0 * self.overlap)

    def apply(self, state, simulation):
        pass


@pytest.mark.parametrize("premises, overlap, expected", [
    ((1.5, 0.5), 0.0, ["contacts"]),           # more contacts; |F| / d below K_g
    ((0.9, 4.0), 0.0, ["geometric"]),
    ((2.0, 3.0), 0.2, ["contacts", "geometric", "overlap"]),
    ((1.0, 1.0), 0.2, ["overlap"]),            # at the assumptions exactly: not past them
])
def test_each_premise_is_named_only_when_it_alone_lowers_the_bound(premises, overlap,
                                                                    expected):
    simulation = Simulation(SimpleNamespace(), [_Law(), _Surface()], time_step=0.1)
    observations = {"premises": premises, "overlap": overlap}
    assert timestep.exceeded_premises(simulation, observations) == expected
    # judging them leaves the engines as they were
    law, surface = simulation.engines
    assert law.observed is None and surface.overlap == 0.05
    verified = timestep.verified_time_step(simulation, observations)
    assert verified < simulation.critical_time_step()
    warning = timestep.observed_warning(0.2, time_step=1.0, verified=verified, spheres=10,
                                        premises=premises, exceeded=tuple(expected))
    assert ("times the contacts" in warning) == ("contacts" in expected)
    assert ("geometric stiffness" in warning) == ("geometric" in expected)
    assert ("surface overlap" in warning) == ("overlap" in expected)
    assert "overlaps up to 20.0 %" in warning
