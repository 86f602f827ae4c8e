"""The contact springs' time-step bound against the exact stability limit of the
linearised coupled system (FEM stiffness plus contact springs, as tests/fem checks the
FEM's), and runs at and above it."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

from mesolab.core import Simulation
from mesolab.coupling import (
    CoupledState,
    EnergyProbe,
    SurfaceContact,
    contact_geometry,
    coupled_engines,
    rebuild_surface,
    timestep,
)
from mesolab.dem import SphereState
from mesolab.fem import InternalForce, PrescribedMotion, box_mesh, elastic_state, internal_force

SIZE = (0.006, 0.006, 0.012)          # the granular-load test's column
RADIUS = 0.0008


def column():
    solid = elastic_state(box_mesh(*SIZE, (2, 2, 3)), 2e5, 0.2, 1000.0)
    held = np.zeros((solid.nodes, 3), bool)
    held[solid.initial_position[:, 2] == 0.0] = True
    return solid, held


def dense_layer(shift=(0.0, 0.0), overlap=1e-6, sides=True):
    """Touching spheres in hexagonal rows on the top (and the four side faces), each
    resting on the surface at ``overlap`` [m]."""
    length, width, height = SIZE
    spacing = 2.0 * RADIUS
    rest = RADIUS - overlap

    def rows(u_end, v_start, v_end):
        out, row, v = [], 0, v_start + shift[1]
        while v <= v_end + 1e-12:
            u = shift[0] + (RADIUS if row % 2 else 0.0)
            while u <= u_end + 1e-12:
                out.append((u, v))
                u += spacing
            v += spacing * math.sqrt(3.0) / 2.0
            row += 1
        return out

    points = [(u, v, height + rest) for u, v in rows(length, 0.0, width)]
    if sides:
        for u, v in rows(length, RADIUS, height):
            points += [(u, -rest, v), (u, width + rest, v)]
        for u, v in rows(width - RADIUS, RADIUS, height):
            points += [(-rest, u, v), (length + rest, u, v)]
    return np.array(points)


def exact_limits(state, contact, held):
    """2 / omega_max of the linearised coupled system and of its contact springs alone:
    DOFs: nodes (3 each), spheres (3 translations, 3 rotations)."""
    solid, spheres, surface = state.solid, state.spheres, state.surface
    rebuild_surface(state, contact.margin)
    contact_geometry(state)
    nodes, count = solid.nodes, spheres.count
    size = 3 * nodes + 6 * count
    fem = np.empty((3 * nodes, 3 * nodes))
    for column_index in range(3 * nodes):
        solid.displacement[:] = 0.0
        solid.displacement.reshape(-1)[column_index] = 1.0
        fem[:, column_index] = -internal_force(solid).reshape(-1)
    solid.displacement[:] = 0.0
    springs = np.zeros((size, size))
    for p in np.flatnonzero(surface.active):
        s, f = surface.pair[p]
        n = surface.point[p] - spheres.position[s]
        d = np.linalg.norm(n)
        n /= d
        # delta = u_s + d (theta x n) - sum_k w_k u_k
        b = np.zeros((3, size))
        first = 3 * nodes + 6 * s
        b[:, first:first + 3] = np.eye(3)
        b[:, first + 3:first + 6] = -d * np.array([[0, -n[2], n[1]], [n[2], 0, -n[0]],
                                                   [-n[1], n[0], 0]])
        for k in range(3):
            node = surface.face[f, k]
            b[:, 3 * node:3 * node + 3] -= surface.weight[p, k] * np.eye(3)
        spring = (contact.normal_stiffness * np.outer(n, n)
                  + contact.tangential_stiffness * (np.eye(3) - np.outer(n, n)))
        springs += b.T @ spring @ b
    whole = springs.copy()
    whole[:3 * nodes, :3 * nodes] += fem
    mass = np.concatenate([np.repeat(solid.mass, 3)]
                          + [[m] * 3 + [i] * 3 for m, i in zip(spheres.mass, spheres.inertia, strict=True)])
    free = np.ones(size, bool)
    free[:3 * nodes] = ~held.reshape(-1)
    scale = np.sqrt(mass[free])
    limits = []
    for matrix in (whole, springs):
        reduced = matrix[np.ix_(free, free)] / scale[:, None] / scale[None, :]
        limits.append(2.0 / math.sqrt(scipy.linalg.eigvalsh(0.5 * (reduced + reduced.T))[-1]))
    return limits, int(surface.active.sum())


@pytest.mark.parametrize("shift", [(0.0, 0.0), (0.00043, 0.0011)])
def test_contact_bound_is_below_the_exact_limit_of_a_dense_layer(shift):
    solid, held = column()
    spheres = SphereState.from_spheres(dense_layer(shift), RADIUS, 2600.0)
    state = CoupledState.build(spheres, solid)
    contact = SurfaceContact(1e3, 500.0, margin=1e-4)
    bound = contact.critical_time_step(state)
    (coupled, springs), active = exact_limits(state, contact, held)
    # every sphere touches (one contact each on the convex column)
    assert active == spheres.count
    assert np.bincount(state.surface.pair[state.surface.active, 0],
                       minlength=spheres.count).max() == 1
    # measured: bound 2.52e-5 s, springs alone 5.96e-5 / 7.7e-5 s, coupled 5.78e-5 s
    assert bound <= springs
    fem = InternalForce().critical_time_step(solid)
    # the simulation's combined limit (the springs' omega^2 add) is below the exact one
    assert 1.0 / math.sqrt(fem**-2 + bound**-2) <= coupled
    assert bound >= 0.3 * springs                             # and not far below it


def test_node_weight_bound_exceeds_packed_layers():
    # the bound holds the weights of every dense layer tried (shifted lattices)
    solid, _ = column()
    face = CoupledState.build(SphereState.from_spheres([[0.0, 0.0, 1.0]], RADIUS, 1.0),
                              solid).surface.face
    bound = timestep.node_weight_bound(solid.initial_position, face, RADIUS, RADIUS)
    rng = np.random.default_rng(4)
    largest = np.zeros(solid.nodes)
    for trial in range(6):
        shift = (0.0, 0.0) if trial == 0 else tuple(rng.uniform(0, 2 * RADIUS, 2))
        state = CoupledState.build(SphereState.from_spheres(dense_layer(shift), RADIUS, 1.0),
                                   solid)
        rebuild_surface(state, 1e-4)
        contact_geometry(state)
        active = state.surface.active
        weight = np.zeros(solid.nodes)
        np.add.at(weight, state.surface.face[state.surface.pair[active, 1]].ravel(),
                  state.surface.weight[active].ravel())
        largest = np.maximum(largest, weight)
    on_surface = np.unique(face)
    assert np.all(largest[on_surface] <= bound[on_surface])
    assert np.all(bound[np.setdiff1d(np.arange(solid.nodes), on_surface)] == 0)
    assert timestep.is_convex(solid.initial_position, face)


def resting_run(factor, steps=600):
    """The dense top layer resting (no damping) on the column under a strong gravity
    (static overlap 10 um) with a small kick; the time step is the automatic one at
    safety 0.7 (``factor`` None) or ``factor`` times the exact coupled limit. Returns
    (time step, exact limit, largest motion energy, largest change of the total energy
    with the spheres' potential energy) [s, s, J, J]."""
    solid, held = column()
    spheres = SphereState.from_spheres(dense_layer(sides=False), RADIUS, 2600.0)
    gravity = 1e-5 * 1e3 / float(spheres.mass[0])
    spheres.position[:, 2] -= 1e-5 - 1e-6
    spheres.velocity = np.random.default_rng(2).normal(0.0, 1e-4, spheres.velocity.shape)
    state = CoupledState.build(spheres, solid)
    contact = SurfaceContact(1e3, 500.0, margin=2e-5)
    (coupled, _), _ = exact_limits(state, contact, held)
    probe = EnergyProbe(contact, 1)
    engines = coupled_engines(contact, gravity=(0.0, 0.0, -gravity),
                              supports=PrescribedMotion(held, np.zeros((solid.nodes, 3))),
                              probe=probe)
    simulation = (Simulation(state, engines, safety=0.7) if factor is None
                  else Simulation(state, engines, time_step=factor * coupled))
    total, motion = [], []
    for _ in range(steps):
        simulation.advance()
        last = probe.last
        total.append(last["total_energy"]
                     + gravity * float(state.spheres.mass @ state.spheres.position[:, 2]))
        motion.append(last["sphere_kinetic"] + last["solid_kinetic"] + last["strain_energy"])
    total = np.array(total)
    return simulation.time_step, coupled, max(motion), float(np.abs(total - total[0]).max())


def test_a_run_at_the_bound_is_stable_and_one_above_the_exact_limit_diverges():
    # measured: dt 1.77e-5 s (exact limit 7.06e-5 s): motion energy 1.9e-3 J (the column
    # rings under the suddenly applied load), total energy kept to 0.6 % of it; at 1.3
    # times the exact limit the motion energy grows 160-fold in 600 steps
    time_step, coupled, motion, drift = resting_run(None)
    assert time_step < coupled
    assert drift < 0.02 * motion
    _, _, unstable, _ = resting_run(1.3)
    assert unstable > 30.0 * motion
