"""The state of a sphere DEM model: arrays only (App. B.3, Sect. 2.1).

Spheres, their contact list (pairs with tangential displacement history, the
cohesive-bond flag and the bond's equilibrium distance, Fig. 2.4) and the six planes of an axis-aligned box are contiguous
arrays of :class:`SphereState`; engines (:mod:`mesolab.dem.engines`) act on them.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from mesolab.core import State
from mesolab.errors import InputError

#: wall numbers: ``2 * axis + side`` (side 0 the lower plane, 1 the upper plane)
WALL_NAMES = ("x_min", "x_max", "y_min", "y_max", "z_min", "z_max")


def _empty(*shape, dtype=np.float64):
    return np.zeros(shape, dtype)


@dataclasses.dataclass
class SphereState(State):
    """Spheres, contacts and box walls (SI units; n spheres, m pairs, k wall contacts).

    Attributes
    ----------
    position, velocity, angular_velocity : (n, 3) float64
        Centres [m]; velocities [m/s] and angular velocities [rad/s] at mid-step
        (leapfrog: t - dt/2 before a step's integration, t + dt/2 after it).
    force, torque : (n, 3) float64
        Resultant force [N] and torque [N m] of the current step.
    radius, mass, inertia : (n,) float64
        m, kg and kg m^2 (solid sphere, 2/5 m r^2).
    fixed : (n,) bool
        Spheres not integrated: they keep their prescribed velocity.
    reference_position : (n, 3) float64
        Positions at the last contact-list rebuild [m] (NaN: never built).
    pair : (m, 2) int32
        Candidate sphere pairs ``i < j``, sorted (within the Verlet margin).
    shear : (m, 3) float64
        Tangential displacement history of each pair [m] (Eq. 2.2's Delta u_s).
    bonded : (m,) bool
        Cohesive bond (Donzé-Hentz, Fig. 2.4); once broken, never restored.
    rest_distance : (m,) float64
        Equilibrium distance of each pair [m]: the centre distance at bonding for a
        bond (so a freshly bonded packing is at rest), ``r_i + r_j`` for a plain
        contact. Carried through rebuilds like the tangential history.
    contact_force, contact_moment : (m, 3) float64
        Force on the pair's first sphere [N]; ``n x F_s`` [N] (torque per unit arm).
    contact_overlap : (m,) float64
        ``r_i + r_j - distance`` [m] of the last force evaluation.
    body_offset : (n+1,) int64, body_entry : (2m,) int32
        Body -> pairs CSR list (gather of the forces).
    wall_contact : (k, 2) int32
        Candidate sphere-wall contacts ``(sphere, wall)``, sorted.
    wall_shear, wall_contact_force, wall_contact_moment : (k, 3) float64
        As for pairs; the force is the one on the sphere.
    wall_overlap : (k,) float64
        Overlap of sphere and wall plane [m].
    wall_offset : (n+1,) int64
        Sphere -> wall-contacts CSR offsets (the list is sorted by sphere).
    wall_position : (6,) float64
        Plane coordinate of each wall along its axis [m] (order :data:`WALL_NAMES`).
    wall_velocity : (6,) float64
        Velocity of each wall along its axis [m/s].
    wall_active : (6,) bool
        Walls that interact with the spheres.
    wall_force : (6,) float64
        Normal force of the spheres on each wall [N], > 0 pushing it outwards.
    reference_wall_position : (6,) float64
        Wall positions at the last rebuild [m].
    """

    position: np.ndarray
    velocity: np.ndarray
    angular_velocity: np.ndarray
    force: np.ndarray
    torque: np.ndarray
    radius: np.ndarray
    mass: np.ndarray
    inertia: np.ndarray
    fixed: np.ndarray
    reference_position: np.ndarray
    pair: np.ndarray = dataclasses.field(default_factory=lambda: _empty(0, 2, dtype=np.int32))
    shear: np.ndarray = dataclasses.field(default_factory=lambda: _empty(0, 3))
    bonded: np.ndarray = dataclasses.field(default_factory=lambda: _empty(0, dtype=bool))
    rest_distance: np.ndarray = dataclasses.field(default_factory=lambda: _empty(0))
    contact_force: np.ndarray = dataclasses.field(default_factory=lambda: _empty(0, 3))
    contact_moment: np.ndarray = dataclasses.field(default_factory=lambda: _empty(0, 3))
    contact_overlap: np.ndarray = dataclasses.field(default_factory=lambda: _empty(0))
    body_offset: np.ndarray = dataclasses.field(default_factory=lambda: _empty(1, dtype=np.int64))
    body_entry: np.ndarray = dataclasses.field(default_factory=lambda: _empty(0, dtype=np.int32))
    wall_contact: np.ndarray = dataclasses.field(
        default_factory=lambda: _empty(0, 2, dtype=np.int32))
    wall_shear: np.ndarray = dataclasses.field(default_factory=lambda: _empty(0, 3))
    wall_contact_force: np.ndarray = dataclasses.field(default_factory=lambda: _empty(0, 3))
    wall_contact_moment: np.ndarray = dataclasses.field(default_factory=lambda: _empty(0, 3))
    wall_overlap: np.ndarray = dataclasses.field(default_factory=lambda: _empty(0))
    wall_offset: np.ndarray = dataclasses.field(default_factory=lambda: _empty(1, dtype=np.int64))
    wall_position: np.ndarray = dataclasses.field(default_factory=lambda: _empty(6))
    wall_velocity: np.ndarray = dataclasses.field(default_factory=lambda: _empty(6))
    wall_active: np.ndarray = dataclasses.field(default_factory=lambda: _empty(6, dtype=bool))
    wall_force: np.ndarray = dataclasses.field(default_factory=lambda: _empty(6))
    reference_wall_position: np.ndarray = dataclasses.field(
        default_factory=lambda: np.full(6, np.nan))

    @classmethod
    def from_spheres(cls, position, radius, density: float, box=None, fixed=None,
                     velocity=None) -> SphereState:
        """Spheres of one material, at rest unless ``velocity`` is given.

        Parameters
        ----------
        position : (n, 3) array_like, m
        radius : (n,) array_like or float, m
        density : float, kg/m^3
            Mass ``4/3 pi r^3 density``, inertia ``2/5 m r^2`` (solid sphere).
        box : ((3,), (3,)) array_like, optional
            Lower and upper corners [m]: the six walls, all active. Without it no wall
            interacts.
        fixed : (n,) array_like of bool, optional
        velocity : (n, 3) array_like, optional, m/s
        """
        position = np.array(position, dtype=np.float64)
        if position.ndim != 2 or position.shape[1] != 3:
            raise InputError(f"position must have shape (n, 3) (got {position.shape})")
        count = position.shape[0]
        radius = np.broadcast_to(np.asarray(radius, dtype=np.float64), (count,)).copy()
        if not np.all(np.isfinite(position)):
            raise InputError("position must be finite")
        if count and not np.all(radius > 0):
            raise InputError(f"radius must be > 0 m (got {radius.min()})")
        if not density > 0 or not np.isfinite(density):
            raise InputError(f"density must be > 0 kg/m^3 (got {density})")
        mass = 4.0 / 3.0 * np.pi * radius**3 * density
        state = cls(position=position, velocity=np.zeros((count, 3)),
                    angular_velocity=np.zeros((count, 3)), force=np.zeros((count, 3)),
                    torque=np.zeros((count, 3)), radius=radius, mass=mass,
                    inertia=0.4 * mass * radius**2, fixed=np.zeros(count, bool),
                    reference_position=np.full((count, 3), np.nan))
        state.body_offset = np.zeros(count + 1, np.int64)
        state.wall_offset = np.zeros(count + 1, np.int64)
        if fixed is not None:
            state.fixed = np.broadcast_to(np.asarray(fixed, dtype=bool), (count,)).copy()
        if velocity is not None:
            state.velocity = np.broadcast_to(np.asarray(velocity, np.float64),
                                             (count, 3)).copy()
        if box is not None:
            lower, upper = (np.asarray(corner, np.float64).reshape(3) for corner in box)
            if not np.all(upper > lower):
                raise InputError(f"box upper corner must exceed the lower one (got {lower}, "
                                 f"{upper})")
            state.wall_position = np.ravel(np.column_stack([lower, upper])).copy()
            state.wall_active = np.ones(6, bool)
        return state

    @property
    def count(self) -> int:
        """Number of spheres."""
        return int(self.radius.shape[0])

    def box_extent(self) -> np.ndarray:
        """Distances between opposite walls along x, y, z [m], shape (3,)."""
        return self.wall_position[1::2] - self.wall_position[0::2]

    def wall_stress(self, wall: int) -> float:
        """Mean normal stress on ``wall`` [Pa]: its force over the box face it bounds."""
        return float(self.wall_force[wall]) / self.face_area(wall)

    def face_area(self, wall: int) -> float:
        """Area of the box face that ``wall`` bounds [m^2] (the other two extents)."""
        extent = self.box_extent()
        axis = wall // 2
        low, high = (0, 1) if axis == 2 else ((0, 2) if axis == 1 else (1, 2))
        return float(extent[low] * extent[high])

    def kinetic_energy(self) -> float:
        """Translational plus rotational kinetic energy [J] (mid-step velocities)."""
        from mesolab.dem._kernels import kinetic_energy

        return float(kinetic_energy(self.velocity, self.angular_velocity, self.mass,
                                    self.inertia))

    def active_contacts(self) -> int:
        """Pairs carrying force (touching or bonded) at the last force evaluation."""
        from mesolab.dem._kernels import count_active

        return int(count_active(self.contact_overlap, self.bonded))

    def top(self) -> float:
        """Height of the packing: the largest ``z + r`` [m]."""
        return float(np.max(self.position[:, 2] + self.radius)) if self.count else 0.0
