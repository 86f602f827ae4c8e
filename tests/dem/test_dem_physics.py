"""Physics of the sphere DEM (Sect. 2.1, Eq. 2.1-2.2): analytic limits and invariants."""

from __future__ import annotations

import math

import numpy as np
import pytest
from dem_helpers import DENSITY, STIFFNESS, overlapping_cluster, simulation
from dem_reference import pushing_only_restitution

from mesolab.dem import ContactLaw, SphereState, WallMotion, bond_pairs

RADIUS = 0.001
MASS = 4.0 / 3.0 * math.pi * RADIUS**3 * DENSITY


def head_on(damping_ratio, dashpot_pulls=True, forces=None):
    """Spheres of 1 and 1.5 mm approaching along x; returns per-step records (and the
    pair's normal force, + compression, into the list ``forces`` if given)."""
    state = SphereState.from_spheres([[0, 0, 0], [0.0025 + 1e-5, 0, 0]], [RADIUS, 0.0015],
                                     DENSITY, velocity=[[0.1, 0, 0], [-0.05, 0, 0]])
    law = ContactLaw(STIFFNESS, 0.5 * STIFFNESS, damping_ratio=damping_ratio,
                     dashpot_pulls=dashpot_pulls)
    m1, m2 = state.mass
    effective = m1 * m2 / (m1 + m2)
    duration = math.pi * math.sqrt(effective / STIFFNESS) / math.sqrt(1 - damping_ratio**2)
    sim = simulation(state, law, time_step=duration / 400)
    momentum, touching, energy = [], [], []
    for _ in range(1000):
        sim.advance()
        momentum.append(state.mass @ state.velocity)
        touching.append(bool(len(state.pair)) and state.contact_overlap[0] > 0)
        energy.append(state.kinetic_energy())
        if forces is not None and len(state.pair):
            forces.append(-state.contact_force[0, 0])     # on sphere 0, pushed back: -x
    return sim, np.array(momentum), np.array(touching), np.array(energy), duration


def test_head_on_elastic_collision_conserves_momentum_and_energy():
    sim, momentum, touching, energy, duration = head_on(0.0)
    state = sim.state
    assert touching.any() and not touching[-1]                  # the contact happened, ended
    initial = np.array([MASS * 0.1 - state.mass[1] * 0.05, 0, 0])
    scale = MASS * 0.1
    assert np.abs(momentum - initial).max() < 1e-13 * scale     # Newton's third law
    assert abs(energy[-1] - energy[0]) < 2e-4 * energy[0]       # elastic: energy back
    steps = np.count_nonzero(touching)
    assert abs(steps * sim.time_step - duration) <= 2 * sim.time_step   # pi sqrt(m/K_n)
    assert state.velocity[0, 0] < 0 < state.velocity[1, 0]      # they bounced


@pytest.mark.parametrize("zeta", [0.1, 0.4])
def test_a_dashpot_that_cannot_pull_gives_the_pushing_only_restitution(zeta):
    forces = []
    sim, momentum, touching, _, _ = head_on(zeta, dashpot_pulls=False, forces=forces)
    assert not touching[-1]
    approach = 0.1 + 0.05
    separation = sim.state.velocity[1, 0] - sim.state.velocity[0, 0]
    pulling = math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))
    assert separation / approach > pulling + 0.01  # no pull at the end: less energy lost
    assert separation / approach == pytest.approx(pushing_only_restitution(zeta), rel=5e-3)
    assert min(forces) >= 0.0                     # it never pulled
    assert np.abs(momentum - momentum[0]).max() < 1e-13 * MASS * 0.1


def test_without_a_dashpot_the_pull_option_changes_nothing():
    pulls, cannot = head_on(0.0), head_on(0.0, dashpot_pulls=False)
    np.testing.assert_array_equal(pulls[0].state.velocity, cannot[0].state.velocity)
    np.testing.assert_array_equal(pulls[0].state.position, cannot[0].state.position)


@pytest.mark.parametrize("zeta", [0.1, 0.4])
def test_normal_damping_gives_the_analytic_restitution(zeta):
    sim, _, touching, _, _ = head_on(zeta)
    assert not touching[-1]
    approach = 0.1 + 0.05
    separation = sim.state.velocity[1, 0] - sim.state.velocity[0, 0]
    expected = math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))
    assert separation / approach == pytest.approx(expected, rel=5e-3)


@pytest.mark.parametrize("time_step", [2e-4, 1e-4])
def test_free_fall_follows_the_parabola(time_step):
    state = SphereState.from_spheres([[0, 0, 1.0]], RADIUS, DENSITY)
    sim = simulation(state, time_step=time_step, gravity=(0, 0, -9.81))
    sim.run(1000)
    t = sim.time
    # leapfrog from rest: z_n = z_0 - g dt^2 n (n + 1) / 2 exactly
    assert state.position[0, 2] == pytest.approx(1.0 - 9.81 * time_step**2 * 1000 * 1001 / 2,
                                                 abs=1e-12)
    error = (1.0 - 0.5 * 9.81 * t**2) - state.position[0, 2]
    assert 0 < error <= 0.5 * 9.81 * t * time_step * (1 + 1e-9)   # first order in dt, -> 0
    np.testing.assert_array_equal(state.position[0, :2], 0.0)


def test_sphere_on_wall_settles_to_m_g_over_k():
    state = SphereState.from_spheres([[0.005, 0.005, RADIUS]], RADIUS, DENSITY,
                                     box=([0, 0, 0], [0.01, 0.01, 0.01]))
    sim = simulation(state, gravity=(0, 0, -9.81), local_damping=0.3)
    sim.run(6000)
    expected = MASS * 9.81 / STIFFNESS
    assert state.wall_overlap.max() == pytest.approx(expected, rel=1e-6)
    assert state.wall_force[4] == pytest.approx(MASS * 9.81, rel=1e-6)
    assert np.abs(state.velocity).max() < 1e-9


def test_sliding_sphere_decelerates_at_mu_g_and_rolls_at_five_sevenths():
    friction_angle, speed = 35.0, 0.5
    mu = math.tan(math.radians(friction_angle))
    rest = MASS * 9.81 / STIFFNESS
    state = SphereState.from_spheres([[0.01, 0.05, RADIUS - rest]], RADIUS, DENSITY,
                                     box=([0, 0, 0], [10.0, 0.1, 0.1]),
                                     velocity=[[speed, 0, 0]])
    law = ContactLaw(STIFFNESS, 0.5 * STIFFNESS, friction_angle=friction_angle)
    sim = simulation(state, law, gravity=(0, 0, -9.81))
    sliding_time = 2 * speed / (7 * mu * 9.81)
    times, speeds, spins = [], [], []
    for _ in range(int(2 * sliding_time / sim.time_step) // 20):
        sim.run(20)
        times.append(sim.time)
        speeds.append(state.velocity[0, 0])
        spins.append(state.angular_velocity[0, 1])
    times, speeds, spins = map(np.array, (times, speeds, spins))
    sliding = (times > 0.1 * sliding_time) & (times < 0.9 * sliding_time)
    slope = np.polyfit(times[sliding], speeds[sliding], 1)[0]
    assert slope == pytest.approx(-mu * 9.81, rel=2e-3)          # Coulomb: a = mu g
    rolling = times > 1.2 * sliding_time
    assert np.mean(speeds[rolling]) == pytest.approx(5 / 7 * speed, rel=2e-3)
    assert np.mean(spins[rolling]) * RADIUS == pytest.approx(5 / 7 * speed, rel=2e-3)


def test_rigid_translation_changes_no_contact_force():
    """Spheres moved together (fixed, one prescribed velocity) keep every force, the
    tangential ones included, across several contact-list rebuilds."""
    state = overlapping_cluster(fixed=True)
    law = ContactLaw(STIFFNESS, 0.5 * STIFFNESS, friction_angle=60, damping_ratio=0.3)
    sim = simulation(state, law, time_step=1e-6, margin=1e-6)
    sim.advance()                                    # random motion: tangential history
    state.velocity[:] = [0.3, -0.2, 0.1]
    state.angular_velocity[:] = 0.0
    sim.advance()
    reference = state.force.copy()
    reference_torque = state.torque.copy()
    assert np.abs(state.torque).max() > 0
    for _ in range(30):
        sim.advance()
    assert np.abs(state.reference_position - state.position).max() < 2e-6   # rebuilt
    scale = np.abs(reference).max()
    np.testing.assert_allclose(state.force, reference, rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(state.torque, reference_torque, rtol=0,
                               atol=1e-9 * np.abs(reference_torque).max())


def test_closed_packing_force_and_moment_sum_to_zero_and_momentum_is_kept():
    state = overlapping_cluster()
    law = ContactLaw(STIFFNESS, 0.5 * STIFFNESS, friction_angle=20, damping_ratio=0.2)
    sim = simulation(state, law)
    momentum = state.mass @ state.velocity
    for _ in range(50):
        sim.advance()
        total = np.abs(state.force).sum()
        assert total > 0
        assert np.abs(state.force.sum(axis=0)).max() < 1e-13 * total
        where = state.position - sim.time_step * state.velocity     # at the force's time
        moment = np.cross(where, state.force).sum(axis=0) + state.torque.sum(axis=0)
        assert np.abs(moment).max() < 1e-12 * total * 0.006     # angular momentum kept
    np.testing.assert_allclose(state.mass @ state.velocity, momentum, rtol=0,
                               atol=1e-13 * np.abs(state.mass) @ np.abs(state.velocity).sum(1))


def _bonded_pair(tensile_strength=0.05, cohesion=0.0):
    state = SphereState.from_spheres([[0, 0, 0], [2 * RADIUS, 0, 0]], RADIUS, DENSITY,
                                     fixed=True)
    law = ContactLaw(STIFFNESS, 0.5 * STIFFNESS, friction_angle=30,
                     tensile_strength=tensile_strength, cohesion=cohesion)
    assert bond_pairs(state, interaction_range=1.05, margin=1e-6) == 1
    return state, simulation(state, law, time_step=1e-6, margin=1e-6)


def test_bond_holds_tension_below_strength_breaks_above_and_never_rebonds():
    strength = 0.05
    state, sim = _bonded_pair(strength)
    state.velocity[:] = [[-5e-4, 0, 0], [5e-4, 0, 0]]                # pull apart
    history = []
    while len(history) < 10_000:
        sim.advance()
        stretch = -state.contact_overlap[0]
        tension = state.contact_force[0, 0]            # on sphere 0, along +x: pulled back
        history.append((stretch, tension, state.bonded[0]))
        if not state.bonded[0]:
            break
    stretch, tension, bonded = map(np.array, zip(*history, strict=True))
    intact = bonded
    np.testing.assert_allclose(tension[intact], STIFFNESS * stretch[intact], rtol=1e-9)
    assert tension[intact].max() <= strength < STIFFNESS * stretch[-1]
    assert tension[intact].max() > strength - STIFFNESS * 1e-9 * 2   # held up to F_n^min
    assert tension[-1] == 0.0 and not bonded[-1]
    state.velocity[:] = [[5e-4, 0, 0], [-5e-4, 0, 0]]                # push together
    pressed = []
    for _ in range(2 * len(history)):
        sim.advance()
        pressed.append((state.contact_overlap[0] if len(state.pair) else -1.0,
                        state.contact_force[0, 0] if len(state.pair) else 0.0))
    overlap, force = map(np.array, zip(*pressed, strict=True))
    assert overlap.max() > 0
    np.testing.assert_allclose(force[overlap > 0], -STIFFNESS * overlap[overlap > 0],
                               rtol=1e-9)
    assert np.all(force[overlap <= 0] == 0.0)
    state.velocity *= -1.0                                              # apart again
    for _ in range(len(history) + 100):
        sim.advance()
        assert not state.bonded.any()
        if len(state.pair) and state.contact_overlap[0] < 0:
            assert state.contact_force[0, 0] == 0.0                     # no tension now


def test_packing_bonded_across_gaps_is_at_rest():
    """Donzé-Hentz: a bond's equilibrium distance is the distance at bonding, so a
    packing bonded with interaction range 1.2 (pairs across gaps and overlapping pairs)
    carries no force and stays put."""
    rng = np.random.default_rng(7)
    radius = rng.uniform(0.0008, 0.0012, 60)
    position = rng.uniform(0.0, 0.007, (60, 3))
    state = SphereState.from_spheres(position, radius, DENSITY)
    made = bond_pairs(state, interaction_range=1.2, margin=1e-5)
    distance = np.linalg.norm(state.position[state.pair[:, 1]] - state.position[state.pair[:, 0]],
                              axis=1)
    touching = distance < radius[state.pair[:, 0]] + radius[state.pair[:, 1]]
    assert made > 60 and (state.bonded & ~touching).sum() > 10 and touching.sum() > 10
    law = ContactLaw(STIFFNESS, 0.5 * STIFFNESS, tensile_strength=1.0, cohesion=1.0,
                     damping_ratio=0.1)
    sim = simulation(state, law, margin=1e-5)
    sim.run(500)
    assert not np.any(state.contact_force) and not np.any(state.force)
    np.testing.assert_array_equal(state.position, position)
    assert state.bonded.sum() == made and state.kinetic_energy() == 0.0


def test_bond_across_a_gap_holds_tension_from_its_rest_distance():
    """A pair bonded 0.1 r apart pulls back with K_n (distance - d0), d0 = 2.1 r, until
    F_n^min; broken, it is a plain contact: no force until the spheres overlap."""
    strength, d0 = 0.05, 2.1 * RADIUS
    state = SphereState.from_spheres([[0, 0, 0], [d0, 0, 0]], RADIUS, DENSITY, fixed=True)
    law = ContactLaw(STIFFNESS, 0.5 * STIFFNESS, tensile_strength=strength)
    assert bond_pairs(state, interaction_range=1.2, margin=1e-6) == 1
    assert state.rest_distance[0] == d0
    sim = simulation(state, law, time_step=1e-6, margin=1e-6)
    state.velocity[:] = [[-5e-4, 0, 0], [5e-4, 0, 0]]                # pull apart
    stretch, tension = [], []
    while state.bonded[0] and len(stretch) < 10_000:
        sim.advance()
        stretch.append(2 * RADIUS - state.contact_overlap[0] - d0)   # distance - d0
        tension.append(state.contact_force[0, 0])
    stretch, tension = np.array(stretch), np.array(tension)
    assert not state.bonded[0] and tension[-1] == 0.0
    np.testing.assert_allclose(tension[:-1], STIFFNESS * stretch[:-1], rtol=1e-9)
    assert strength - STIFFNESS * 1e-9 * 2 < tension[:-1].max() <= strength
    assert state.rest_distance[0] == 2 * RADIUS                      # plain contact now
    state.velocity[:] = [[5e-3, 0, 0], [-5e-3, 0, 0]]                # push together
    pressed = [(-1.0, 0.0)]
    while pressed[-1][0] < 2e-6 and len(pressed) < 20_000:
        sim.advance()
        listed = len(state.pair) > 0                  # far apart: not even a candidate
        pressed.append((state.contact_overlap[0] if listed else -1.0,
                        state.contact_force[0, 0] if listed else 0.0))
    overlap, force = np.array(pressed).T
    assert overlap.max() > 0 and np.all(force[overlap <= 0] == 0.0)  # the gap: no force
    np.testing.assert_allclose(force[overlap > 0], -STIFFNESS * overlap[overlap > 0],
                               rtol=1e-9)


def test_bond_breaks_in_shear_at_its_cohesion():
    cohesion = 0.02
    state, sim = _bonded_pair(tensile_strength=1.0, cohesion=cohesion)
    state.velocity[:] = [[0, -5e-4, 0], [0, 5e-4, 0]]                # shear along y
    shear = []
    while state.bonded[0] and len(shear) < 20_000:
        sim.advance()
        shear.append(abs(state.contact_force[0, 1]))
    shear = np.array(shear)
    assert not state.bonded[0]
    assert shear[:-1].max() <= cohesion + 1e-9 and shear[:-1].max() > 0.99 * cohesion
    assert shear[-1] <= 1e-3 * cohesion                  # broken, no normal force: free


def test_servo_wall_reaches_its_target_stress():
    box = ([0, 0, 0], [0.004, 0.004, 2 * RADIUS + 1e-6])
    state = SphereState.from_spheres([[0.002, 0.002, RADIUS]], RADIUS, DENSITY, box=box)
    target = 2000.0                                      # Pa on the 4 mm x 4 mm top wall
    area = 0.004**2
    law = ContactLaw(STIFFNESS, 0.5 * STIFFNESS)
    dt = 0.3 * law.critical_time_step(state)
    gain = 0.05 * area / (STIFFNESS * dt)                # m/s per Pa: a stable servo
    walls = WallMotion(servo_walls=[5], target_stress=target, gain=gain)
    sim = simulation(state, law, time_step=dt, gravity=(0, 0, -9.81), local_damping=0.5,
                     walls=walls)
    sim.run(4000)
    assert state.wall_stress(5) == pytest.approx(target, rel=1e-4)
    assert state.wall_force[4] == pytest.approx(target * area + MASS * 9.81, rel=1e-4)
    saved = walls.arrays()
    walls.velocity[:] = 0
    walls.restore(saved)
    np.testing.assert_array_equal(walls.velocity, saved["velocity"])
