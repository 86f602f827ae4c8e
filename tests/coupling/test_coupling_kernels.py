"""The compiled coupling kernels against plain-Python references; Newton's third law;
edges and corners shared by several boundary faces counted once."""

from __future__ import annotations

import math

import numpy as np
import pytest
from coupling_reference import block, closest_point, pair_force

from mesolab.core import Simulation
from mesolab.coupling import (
    CoupledState,
    On,
    SurfaceContact,
    _kernels,
    boundary_faces,
    contact_geometry,
    rebuild_surface,
)
from mesolab.dem import ForceReset, SphereState
from mesolab.errors import InputError
from mesolab.fem import box_mesh, elastic_state


def test_closest_point_matches_the_reference_in_every_voronoi_region():
    rng = np.random.default_rng(5)
    seen = set()
    for _ in range(3000):
        a, b, c = rng.normal(size=(3, 3))
        p = rng.normal(size=3) * 2.0
        wa, wb, wc, code = _kernels.closest_point(p, a, b, c)
        point, weights, expected_code = closest_point(p, a, b, c)
        assert code == expected_code
        assert np.allclose([wa, wb, wc], weights, atol=1e-9)
        assert np.allclose(wa * a + wb * b + wc * c, point, atol=1e-9)
        seen.add(code)
    assert seen == set(range(7))           # face, 3 vertices, 3 edges all exercised


def test_boundary_faces_are_outward_and_close_the_volume():
    mesh = box_mesh(0.03, 0.02, 0.01, (3, 2, 2))
    faces = boundary_faces(mesh.tetrahedra, mesh.nodes)
    x = mesh.nodes[faces]
    normal = np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0])       # 2 x area x unit normal
    assert len(faces) == len(mesh.boundary_faces())
    assert np.allclose(normal.sum(axis=0), 0.0, atol=1e-15)       # closed surface
    # divergence theorem: V = 1/3 sum_f (centroid . n) A_f, > 0 only if all face outward
    volume = np.einsum("fi,fi->", x.mean(axis=1), normal) / 6.0
    assert volume == pytest.approx(0.03 * 0.02 * 0.01, rel=1e-12)
    centre = np.array([0.015, 0.01, 0.005])
    assert np.all(np.einsum("fi,fi->f", x.mean(axis=1) - centre, normal) > 0)


def random_contacts(seed=1, count=30, friction=0.5):
    """Spheres overlapping the top of a block, random velocities and spins."""
    rng = np.random.default_rng(seed)
    solid = block()
    solid.velocity = rng.normal(0, 0.05, solid.velocity.shape)
    solid.displacement = rng.normal(0, 1e-5, solid.displacement.shape)
    position = np.column_stack([rng.uniform(-0.001, 0.021, count),
                                rng.uniform(-0.001, 0.021, count),
                                rng.uniform(0.0095, 0.0115, count)])
    spheres = SphereState.from_spheres(position, 0.0015, 2600.0,
                                       velocity=rng.normal(0, 0.1, (count, 3)))
    spheres.angular_velocity = rng.normal(0, 30.0, (count, 3))
    state = CoupledState.build(spheres, solid)
    contact = SurfaceContact(1e3, 400.0, friction_angle=math.degrees(math.atan(friction)),
                             damping_ratio=0.2, margin=1e-4)
    rebuild_surface(state, contact.margin)
    state.surface.shear = rng.normal(0, 1e-5, state.surface.shear.shape)
    return state, contact


def test_pair_forces_match_the_reference_and_the_gathers_their_scatter():
    state, contact = random_contacts()
    shear_before = state.surface.shear.copy()
    dt = 1e-5
    simulation = Simulation(state, [contact, On("spheres", ForceReset())], time_step=dt)
    contact.apply(state, simulation)
    surface, spheres, solid = state.surface, state.spheres, state.solid
    active = surface.active & (surface.overlap > 0)
    assert active.sum() >= 10
    sphere_force = np.zeros_like(spheres.force)
    sphere_torque = np.zeros_like(spheres.torque)
    node_force = np.zeros_like(solid.force)
    for p in np.flatnonzero(active):
        s, f = surface.pair[p]
        corners = surface.face[f]
        force, shear = pair_force(
            spheres.position[s], spheres.velocity[s], spheres.angular_velocity[s],
            spheres.radius[s], spheres.mass[s], solid.position[corners],
            solid.velocity[corners], solid.mass[corners], surface.weight[p],
            shear_before[p], 1e3, 400.0, 0.5, 0.2, dt)
        assert np.allclose(surface.contact_force[p], force, rtol=1e-10, atol=1e-14)
        assert np.allclose(surface.shear[p], shear, rtol=1e-10, atol=1e-16)
        sphere_force[s] += force
        sphere_torque[s] += np.cross(surface.point[p] - spheres.position[s], force)
        np.add.at(node_force, corners, -surface.weight[p][:, None] * force)
    assert np.any(np.linalg.norm(surface.contact_force[active], axis=1) > 0)
    assert np.all(surface.contact_force[~active] == 0)
    scale = np.abs(sphere_force).max()
    assert np.allclose(spheres.force, sphere_force, rtol=0, atol=1e-13 * scale)
    assert np.allclose(spheres.torque, sphere_torque, rtol=0, atol=1e-13 * scale * 0.01)
    assert np.allclose(solid.force, node_force, rtol=0, atol=1e-13 * scale)


def test_newtons_third_law_forces_and_moments_balance():
    state, contact = random_contacts(seed=4, count=40)
    simulation = Simulation(state, [contact], time_step=1e-5)
    contact.apply(state, simulation)
    spheres, solid = state.spheres, state.solid
    scale = np.abs(spheres.force).max()
    assert scale > 0
    assert np.allclose(spheres.force.sum(axis=0) + solid.force.sum(axis=0), 0.0,
                       atol=1e-13 * scale)
    for origin in (np.zeros(3), np.array([0.3, -0.2, 1.0])):
        moment = (np.cross(spheres.position - origin, spheres.force).sum(axis=0)
                  + spheres.torque.sum(axis=0)
                  + np.cross(solid.position - origin, solid.force).sum(axis=0))
        assert np.allclose(moment, 0.0, atol=1e-12 * scale * (1 + np.linalg.norm(origin)))


def cube_contact(centre, radius=0.2, divisions=(2, 2, 2), scheme="six"):
    """One sphere against a unit cube: (force on the sphere, active pairs)."""
    solid = elastic_state(box_mesh(1.0, 1.0, 1.0, divisions, scheme), 1e6, 0.25, 1000.0)
    spheres = SphereState.from_spheres([centre], radius, 1000.0)
    state = CoupledState.build(spheres, solid)
    contact = SurfaceContact(1e3, margin=0.01)
    contact.apply(state, Simulation(state, [contact], time_step=1e-4))
    return state.spheres.force[0].copy(), int((state.surface.overlap > 0).sum()), state


@pytest.mark.parametrize("scheme", ["six", "five"])
@pytest.mark.parametrize("centre, direction", [
    ((1.1, 0.5, 1.1), (1.0, 0.0, 1.0)),          # on the edge x = z = 1
    ((0.5, -0.1, -0.1), (0.0, -1.0, -1.0)),      # on the edge y = z = 0, at a mesh node
    ((0.3, -0.1, 1.1), (0.0, -1.0, 1.0)),        # on an edge, between mesh nodes
    ((1.1, 1.1, 1.1), (1.0, 1.0, 1.0)),          # at the corner (1, 1, 1)
    ((-0.1, 1.1, -0.1), (-1.0, 1.0, -1.0)),      # at the corner (0, 1, 0)
])
def test_edge_and_corner_contacts_count_once(scheme, centre, direction):
    force, touching, _ = cube_contact(np.array(centre), scheme=scheme)
    direction = np.array(direction) / np.linalg.norm(direction)
    distance = 0.1 * np.sqrt(np.count_nonzero(direction))
    assert touching == 1
    assert np.allclose(force, 1e3 * (0.2 - distance) * direction, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("centre", [(0.5, 0.5, 1.15), (0.25, 0.25, 1.15), (0.02, 0.6, 1.15),
                                    (0.4, 0.1, 1.15), (0.37, 0.5, 1.15)])
def test_a_sphere_on_a_face_is_pushed_once_along_the_normal(centre):
    # over the face interior, over interior edges and nodes of the face's triangles, and
    # near the cube's edge (where the side face's edge lies within the radius)
    force, touching, _ = cube_contact(np.array(centre))
    assert touching == 1
    assert np.allclose(force, [0.0, 0.0, 1e3 * 0.05], rtol=1e-12, atol=1e-12)


def test_on_delegates_and_refuses_bad_parts():
    state, contact = random_contacts(count=3)
    adapter = On("spheres", ForceReset())
    state.spheres.force[:] = 1.0
    adapter.apply(state, None)
    assert np.all(state.spheres.force == 0)
    assert math.isinf(adapter.critical_time_step(state))
    with pytest.raises(InputError, match="part"):
        On("fluid", ForceReset())


def test_coupled_arrays_are_prefixed_and_restore():
    state, contact = random_contacts(count=5)
    contact_geometry(state)
    arrays = state.arrays()
    assert "spheres.position" in arrays and "solid.displacement" in arrays
    assert "surface.pair" in arrays
    other, _ = random_contacts(seed=9, count=5)
    other.restore(arrays)
    for name, value in other.arrays().items():
        assert np.array_equal(value, arrays[name], equal_nan=True), name


def test_critical_time_step_is_below_the_sphere_and_node_spring_limits():
    state, contact = random_contacts(count=5)
    dt = contact.critical_time_step(state)
    assert dt <= math.sqrt(state.spheres.mass.min() / 1e3)
    surface_nodes = np.unique(state.surface.face)
    assert dt <= math.sqrt(state.solid.mass[surface_nodes].min() / 1e3)


def test_broad_phase_lists_exactly_the_faces_within_the_margin():
    # every (sphere, face) whose triangle comes within r + margin of the centre, and
    # no other (the Verlet guarantee needs the first, the cost the second)
    state, contact = random_contacts(seed=7, count=40)
    rebuild_surface(state, 5e-4)
    spheres, solid, surface = state.spheres, state.solid, state.surface
    expected = set()
    for s in range(spheres.count):
        for f, corners in enumerate(surface.face):
            point, _, _ = closest_point(spheres.position[s], *solid.position[corners])
            if np.linalg.norm(point - spheres.position[s]) <= spheres.radius[s] + 5e-4:
                expected.add((s, f))
    assert len(expected) > 40
    assert set(map(tuple, surface.pair.tolist())) == expected
    assert np.all(np.diff(surface.pair[:, 0].astype(np.int64) * len(surface.face)
                          + surface.pair[:, 1]) > 0)                       # sorted
