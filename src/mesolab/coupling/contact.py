"""Sphere-surface contact between DEM spheres and the boundary of an FEM solid.

:class:`SurfaceContact` is the coupling engine: a Verlet-listed broad phase
(:func:`rebuild_surface`, a ``scipy.spatial.cKDTree`` of triangle centres), the closest
point on each candidate triangle, the DEM contact law of thesis Sect. 2.1 (Eq. 2.2: linear
``K_n``, a normal dashpot given by its damping ratio, an incremental tangential spring with
Coulomb friction) and the reaction on the triangle's nodes with the closest point's
barycentric weights. :func:`coupled_engines` builds the step in its order and
:class:`EnergyProbe` measures momentum and energy at the step's own time.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree

from mesolab.core import Engine
from mesolab.coupling import _kernels, timestep
from mesolab.coupling.state import CoupledState, On
from mesolab.dem import engines as dem
from mesolab.errors import InputError
from mesolab.fem import engines as fem
from mesolab.fem.state import kinetic_energy as solid_kinetic_energy
from mesolab.fem.state import strain_energy

#: relative tolerance (of the sphere radius) of equal distances in the feature selection
TIE = 1e-9


def _positive(value, name, strict=True) -> float:
    value = float(value)
    if not (math.isfinite(value) and (value > 0 if strict else value >= 0)):
        raise InputError(f"{name} must be {'>' if strict else '>='} 0 (got {value!r})")
    return value


def rebuild_surface(state: CoupledState, margin: float) -> None:
    """Rebuild the candidate (sphere, face) list with a Verlet ``margin`` [m].

    A face is listed for a sphere when the triangle comes within ``r + margin`` of the
    centre (its closest point, :func:`mesolab.coupling._kernels.pair_geometry`): every
    face closer than ``margin`` to the sphere's surface, and no other. The candidates
    come from a KD-tree of the centroids queried with ``r + R + margin`` (``R`` the
    largest centroid-to-corner distance: every point of a triangle lies that close to
    its centroid), then each face's own distance filters them. Until no sphere and no
    surface node has moved more than ``margin / 2``, no gap can close by more than
    ``margin`` (triangle points move as convex combinations of their nodes), and no
    contact is missed. Surviving pairs keep their tangential history.
    """
    surface, spheres, solid = state.surface, state.spheres, state.solid
    margin = _positive(margin, "SurfaceContact.margin")
    nodes = solid.position
    corners = nodes[surface.face]                     # (k, 3, 3)
    centroid = corners.mean(axis=1)
    reach = np.sqrt(((corners - centroid[:, None]) ** 2).sum(axis=2)).max(axis=1)
    pair = np.zeros((0, 2), np.int32)
    if spheres.count and len(centroid):
        found = cKDTree(centroid).query_ball_point(spheres.position,
                                                    spheres.radius + reach.max() + margin)
        count = np.fromiter((len(faces) for faces in found), np.int64, len(found))
        sphere = np.repeat(np.arange(spheres.count), count)
        face = np.fromiter((f for faces in found for f in sorted(faces)), np.int64,
                           int(count.sum()))
        gap = np.linalg.norm(spheres.position[sphere] - centroid[face], axis=1)
        near = gap <= spheres.radius[sphere] + reach[face] + margin
        candidate = np.column_stack([sphere[near], face[near]]).astype(np.int32)
        m = len(candidate)
        distance = np.empty(m)
        _kernels.pair_geometry(spheres.position, nodes, surface.face, candidate,
                               np.empty((m, 3)), np.empty((m, 3)), distance,
                               np.empty(m, np.int32), np.empty(m, bool))
        pair = candidate[distance <= spheres.radius[candidate[:, 0]] + margin]
    faces = len(surface.face)
    old = surface.pair[:, 0].astype(np.int64) * faces + surface.pair[:, 1]
    new = pair[:, 0].astype(np.int64) * faces + pair[:, 1]
    where = np.searchsorted(old, new)
    found_old = (where < len(old)) & (old[np.minimum(where, max(len(old) - 1, 0))] == new) \
        if len(old) else np.zeros(len(new), bool)
    shear = np.zeros((len(pair), 3))
    shear[found_old] = surface.shear[where[found_old]]
    count = len(pair)
    surface.pair, surface.shear = pair, shear
    surface.weight = np.zeros((count, 3))
    surface.point = np.zeros((count, 3))
    surface.distance = np.zeros(count)
    surface.feature = np.zeros(count, np.int32)
    surface.in_front = np.zeros(count, bool)
    surface.active = np.zeros(count, bool)
    surface.contact_force = np.zeros((count, 3))
    surface.contact_moment = np.zeros((count, 3))
    surface.overlap = np.zeros(count)
    surface.sphere_offset = np.zeros(spheres.count + 1, np.int64)
    np.cumsum(np.bincount(pair[:, 0], minlength=spheres.count), out=surface.sphere_offset[1:])
    corner_node = surface.face[pair[:, 1]].reshape(-1)          # entry 3 p + k
    surface.node_entry = np.argsort(corner_node, kind="stable").astype(np.int32)
    surface.node_offset = np.zeros(solid.nodes + 1, np.int64)
    np.cumsum(np.bincount(corner_node, minlength=solid.nodes), out=surface.node_offset[1:])
    surface.reference_sphere = spheres.position.copy()
    surface.reference_node = nodes.copy()


def contact_geometry(state: CoupledState) -> None:
    """Closest points and the counted contacts of the listed pairs at the current
    positions (passes 1-2 of :mod:`mesolab.coupling._kernels`)."""
    surface, spheres = state.surface, state.spheres
    _kernels.pair_geometry(spheres.position, state.solid.position, surface.face, surface.pair,
                           surface.weight, surface.point, surface.distance, surface.feature,
                           surface.in_front)
    tolerance = TIE * float(spheres.radius.max()) if spheres.count else 0.0
    _kernels.select_contacts(spheres.radius, surface.face, surface.pair, surface.sphere_offset,
                             surface.distance, surface.feature, surface.in_front, tolerance,
                             surface.active)


class SurfaceContact(Engine):
    """Sphere-surface contacts: DEM spheres on the boundary triangles of an FEM solid.

    Apply after both force resets (DEM ``ForceReset`` and FEM ``InternalForce``) and
    before the supports and both integrators: it *adds* the contact forces and torques to
    the spheres and ``-w_k F`` to the triangle nodes.

    Parameters
    ----------
    normal_stiffness : float, N/m
        K_n of the linear normal spring (as the DEM law, Eq. 2.2).
    tangential_stiffness : float, N/m
        K_s of the incremental tangential spring (>= 0).
    friction_angle : float, degrees
        Coulomb friction ``|F_s| <= F_n tan(phi_c)``, 0 <= phi_c < 90.
    damping_ratio : float
        zeta in [0, 1) of the normal dashpot ``2 zeta sqrt(m_eff K_n)`` on the relative
        normal velocity; ``m_eff = 1 / (1 / m_s + sum_k w_k^2 / m_k)``.
    dashpot_pulls : bool
        False: the contact only pushes (normal force clipped at 0), as
        :class:`mesolab.dem.ContactLaw`'s option of the same name.
    margin : float, m
        Verlet margin of the broad phase (:func:`rebuild_surface`).
    overlap : float
        Largest sphere-sphere and sphere-surface overlap, as a fraction of the smallest
        radius, that the time-step bound assumes (:mod:`mesolab.coupling.timestep`).
    """

    def __init__(self, normal_stiffness: float, tangential_stiffness: float = 0.0,
                 friction_angle: float = 0.0, damping_ratio: float = 0.0,
                 dashpot_pulls: bool = True, margin: float = 1e-4,
                 overlap: float = timestep.OVERLAP):
        self.normal_stiffness = _positive(normal_stiffness, "contact.normal_stiffness")
        self.tangential_stiffness = _positive(tangential_stiffness,
                                              "contact.tangential_stiffness", strict=False)
        self.friction_angle = _positive(friction_angle, "contact.friction_angle", strict=False)
        if self.friction_angle >= 90:
            raise InputError(f"contact.friction_angle must be < 90 degrees (got {friction_angle})")
        self.damping_ratio = _positive(damping_ratio, "contact.damping_ratio", strict=False)
        if self.damping_ratio >= 1:
            raise InputError(f"contact.damping_ratio must be < 1 (got {damping_ratio})")
        self.dashpot_pulls = bool(dashpot_pulls)
        self.margin = _positive(margin, "contact.margin")
        self.overlap = _positive(overlap, "contact.overlap", strict=False)
        if self.overlap >= 0.5:
            raise InputError(f"contact.overlap must be < 0.5 (got {overlap})")
        self.rebuilds = 0
        self._bound_key = None
        self._bound = (1, 0.0)

    def needs_rebuild(self, state: CoupledState) -> bool:
        """True when a sphere or a node moved more than half the margin since the build."""
        surface = state.surface
        if surface.reference_sphere.shape != state.spheres.position.shape:
            return True
        moved = max(_kernels.largest_displacement(state.spheres.position,
                                                  surface.reference_sphere),
                    _kernels.largest_displacement(state.solid.position, surface.reference_node))
        return not moved <= 0.5 * self.margin

    def apply(self, state: CoupledState, simulation) -> None:
        if self.needs_rebuild(state):
            rebuild_surface(state, self.margin)
            self.rebuilds += 1
        contact_geometry(state)
        surface, spheres, solid = state.surface, state.spheres, state.solid
        _kernels.pair_forces(
            spheres.position, spheres.velocity, spheres.angular_velocity, spheres.radius,
            spheres.mass, solid.velocity, solid.mass, surface.face, surface.pair,
            surface.weight, surface.point, surface.distance, surface.active, surface.shear,
            self.normal_stiffness, self.tangential_stiffness,
            math.tan(math.radians(self.friction_angle)), self.damping_ratio,
            self.dashpot_pulls, simulation.time_step, surface.contact_force,
            surface.contact_moment, surface.overlap)
        _kernels.gather_spheres(spheres.position, surface.sphere_offset, surface.point,
                                surface.contact_force, spheres.force, spheres.torque)
        _kernels.gather_nodes(surface.node_offset, surface.node_entry, surface.weight,
                              surface.contact_force, solid.force)

    def critical_time_step(self, state: CoupledState) -> float:
        """``2 (sqrt(1 + zeta^2) - zeta) / omega`` [s], a proven bound below the contact
        springs' own limit (:mod:`mesolab.coupling.timestep`).

        ``omega^2 = max(K_n, 3.5 K_s) N / m_s + max(K_n, K_s) max_k W_k / m_k``: ``m_s``
        the lightest free sphere, ``N`` the surface contacts a sphere can have at once (1
        on a convex solid), ``W_k`` a bound on the sum of the barycentric weights of the
        contacts that can sit on node k's boundary patch at once (overlaps at most
        ``overlap`` of the smallest radius), ``m_k`` its lumped mass. The factor
        ``sqrt(1 + zeta^2) - zeta`` is the central difference's stability limit of a
        spring with the dashpot's damping ratio (velocity half a step behind). The FEM
        elements' limit is the FEM engine's and the sphere-sphere contacts' the DEM
        law's; ``omega^2 <= omega_fem^2 + omega_contact^2 + omega_dem^2``, which is how
        :meth:`mesolab.core.Simulation.critical_time_step` combines them. The bound
        depends on the initial surface and the radii only; it is computed once per
        radius range.
        """
        spheres, solid, surface = state.spheres, state.solid, state.surface
        free = spheres.mass[~spheres.fixed]
        if free.size == 0 or len(surface.face) == 0:
            return math.inf
        key = (float(spheres.radius.min()), float(spheres.radius.max()), len(surface.face),
               solid.nodes, self.overlap)
        if self._bound_key != key:
            smallest, largest = key[:2]
            weight = timestep.node_weight_bound(solid.initial_position, surface.face,
                                                smallest, largest, self.overlap)
            per_sphere = timestep.contacts_per_sphere(solid.initial_position, surface.face,
                                                      largest)
            self._bound = (per_sphere, float(np.max(weight / solid.mass)))
            self._bound_key = key
        per_sphere, node = self._bound
        omega_squared = (max(self.normal_stiffness, 3.5 * self.tangential_stiffness)
                         * per_sphere / float(free.min())
                         + max(self.normal_stiffness, self.tangential_stiffness) * node)
        damping = math.sqrt(1.0 + self.damping_ratio**2) - self.damping_ratio
        return 2.0 * damping / math.sqrt(omega_squared)

    def total_force(self, state: CoupledState) -> np.ndarray:
        """Sum of the contact forces on the spheres [N], shape (3,) (serial order)."""
        return np.asarray(state.surface.contact_force.sum(axis=0))

    def arrays(self) -> dict[str, np.ndarray]:
        return {"rebuilds": np.asarray(self.rebuilds)}

    def restore(self, arrays: dict[str, np.ndarray]) -> None:
        if "rebuilds" in arrays:
            self.rebuilds = int(arrays["rebuilds"])


class EnergyProbe(Engine):
    """Momentum and energies at the step's time ``t`` (apply after every force engine and
    before the integrators).

    The leapfrog keeps velocities at ``t - dt/2``; the probe uses the synchronised
    velocities ``v(t) = v(t - dt/2) + dt/2 F(t) / m`` (velocity Verlet's), for free
    spheres and free node components (prescribed ones take their prescribed velocity),
    so the energy is that of one instant. It measures every ``every`` steps (when the
    step about to end is a multiple of ``every``) and counts each step in which a surface
    contact carried force (``contact_steps``, ``first_contact``, ``last_contact``).

    With ``gravity`` the total energy includes the potential ``-m g . (x - x_0)`` of
    the spheres (``x_0``: ``reference_position``, default their positions when the probe
    first measures) and, with ``solid_gravity``, ``-m g . u`` of the solid's nodes, so an
    undamped run under gravity keeps its total: without it the energy error reported
    the work of gravity.
    """

    def __init__(self, contact: SurfaceContact, every: int = 1, gravity=(0.0, 0.0, 0.0),
                 solid_gravity: bool = False, reference_position=None):
        if int(every) != every or every < 1:
            raise InputError(f"EnergyProbe.every must be an integer >= 1 (got {every!r})")
        self.contact = contact
        self.every = int(every)
        self.gravity = np.asarray(gravity, np.float64).reshape(3)
        self.solid_gravity = bool(solid_gravity)
        self.reference_position = (None if reference_position is None else
                                   np.array(reference_position, np.float64).reshape(-1, 3))
        self.last: dict | None = None
        self.counters = np.array([0, -1, -1], np.int64)  # steps in contact, first, last

    def measure(self, state: CoupledState, simulation) -> dict:
        """The probe's values now (see the class docstring)."""
        spheres, solid, surface = state.spheres, state.solid, state.surface
        half = 0.5 * simulation.time_step
        free = ~spheres.fixed[:, None]
        velocity = spheres.velocity + half * np.where(free, spheres.force / spheres.mass[:, None],
                                                      0.0)
        spin = spheres.angular_velocity + half * np.where(
            free, spheres.torque / spheres.inertia[:, None], 0.0)
        nodes = np.where(solid.constrained, solid.prescribed_velocity,
                         solid.velocity + half * solid.force / solid.mass[:, None])
        sphere_kinetic = 0.5 * float(np.einsum("n,ni,ni->", spheres.mass, velocity, velocity)
                                     + np.einsum("n,ni,ni->", spheres.inertia, spin, spin))
        solid_kinetic = solid_kinetic_energy(solid, nodes)
        strain = strain_energy(solid)
        springs = float(_kernels.contact_energy(surface.overlap, self.contact.normal_stiffness))
        momentum = (np.einsum("n,ni->i", spheres.mass, velocity)
                    + np.einsum("n,ni->i", solid.mass, nodes))
        potential = self.potential_energy(state)
        return {"time": simulation.time, "sphere_velocity": velocity.mean(axis=0),
                "contact_force": self.contact.total_force(state), "momentum": momentum,
                "sphere_kinetic": sphere_kinetic, "solid_kinetic": solid_kinetic,
                "strain_energy": strain, "contact_energy": springs,
                "potential_energy": potential,
                "total_energy": sphere_kinetic + solid_kinetic + strain + springs + potential}

    def potential_energy(self, state: CoupledState) -> float:
        """Potential of gravity [J] relative to the reference positions (0 without
        gravity)."""
        if not np.any(self.gravity != 0):
            return 0.0
        spheres = state.spheres
        if self.reference_position is None:
            self.reference_position = spheres.position.copy()
        lift = (spheres.position - self.reference_position) @ self.gravity
        potential = -float(spheres.mass @ lift)
        if self.solid_gravity:
            potential -= float(state.solid.mass @ (state.solid.displacement @ self.gravity))
        return potential

    def apply(self, state: CoupledState, simulation) -> None:
        if np.any(state.surface.overlap > 0.0):
            self.counters[0] += 1
            if self.counters[1] < 0:
                self.counters[1] = simulation.step
            self.counters[2] = simulation.step
        if (simulation.step + 1) % self.every == 0:
            self.last = self.measure(state, simulation)

    def arrays(self) -> dict[str, np.ndarray]:
        arrays = {"counters": self.counters.copy()}
        if self.reference_position is not None:
            arrays["reference_position"] = self.reference_position.copy()
        return arrays

    def restore(self, arrays: dict[str, np.ndarray]) -> None:
        if "counters" in arrays:
            self.counters = np.array(arrays["counters"], np.int64)
        if "reference_position" in arrays:
            self.reference_position = np.array(arrays["reference_position"], np.float64)


def coupled_engines(contact: SurfaceContact, law: dem.ContactLaw | None = None,
                    dem_margin: float = 1e-4, gravity=(0.0, 0.0, 0.0),
                    sphere_damping: float = 0.0, solid_damping: float = 0.0,
                    supports: fem.PrescribedMotion | None = None, solid_gravity: bool = False,
                    walls: Engine | None = None, probe: EnergyProbe | None = None) -> list:
    """The coupled step in its order (why: :doc:`docs/coupling.md`).

    1. spheres: ``ForceReset``, ``ContactDetection``, ``ContactLaw`` (sphere-sphere and
       walls, when ``law`` is given), ``Gravity``, walls;
    2. solid: ``InternalForce`` (overwrites the nodal forces: the FEM reset),
       ``Gravity`` (``solid_gravity``);
    3. ``SurfaceContact``: adds to both, after both resets;
    4. solid ``PrescribedMotion`` (its reaction sees every force), ``EnergyProbe``
       (optional), ``CentralDifference``, spheres ``NewtonIntegrator``.

    Both integrators are leapfrogs with velocities at half steps and positions at whole
    steps, so the contact force of step t sees both parts at the same positions x(t) and
    velocities v(t - dt/2).
    """
    acceleration = np.asarray(gravity, np.float64).reshape(3)
    engines: list[Engine] = [On("spheres", dem.ForceReset())]
    if law is not None:
        engines += [On("spheres", dem.ContactDetection(dem_margin)), On("spheres", law)]
    if np.any(acceleration != 0):
        engines.append(On("spheres", dem.Gravity(acceleration)))
    if walls is not None:
        engines.append(On("spheres", walls))
    engines.append(On("solid", fem.InternalForce()))
    if solid_gravity and np.any(acceleration != 0):
        engines.append(On("solid", fem.Gravity(acceleration)))
    engines.append(contact)
    if supports is not None:
        engines.append(On("solid", supports))
    if probe is not None:
        engines.append(probe)
    engines += [On("solid", fem.CentralDifference(local_damping=solid_damping)),
                On("spheres", dem.NewtonIntegrator(sphere_damping))]
    return engines
