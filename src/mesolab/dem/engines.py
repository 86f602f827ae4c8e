"""Engines of the sphere DEM loop (App. B.2's simulation loop, Sect. 2.1).

One step applies, in this order: :class:`ForceReset`, :class:`ContactDetection`,
:class:`ContactLaw` (Eq. 2.2, Coulomb friction, Fig. 2.4 bonds), :class:`Gravity`,
:class:`WallMotion`, :class:`NewtonIntegrator` (Eq. 2.1, leapfrog, Cundall's local
damping). :func:`standard_engines` builds that list.
"""

from __future__ import annotations

import math

import numpy as np

from mesolab.core import Engine
from mesolab.dem import _kernels, timestep
from mesolab.dem.contacts import rebuild_contacts
from mesolab.dem.state import SphereState
from mesolab.errors import InputError


def _finite(value, name: str, low: float = 0.0, strict: bool = False) -> float:
    value = float(value)
    ok = value > low if strict else value >= low
    if not (ok and math.isfinite(value)):
        raise InputError(f"{name} must be {'>' if strict else '>='} {low} (got {value})")
    return value


class ForceReset(Engine):
    """Zero every sphere's force and torque before the step's contributions."""

    def apply(self, state: SphereState, simulation) -> None:
        state.force.fill(0.0)
        state.torque.fill(0.0)


class ContactDetection(Engine):
    """Rebuild the candidate contact lists when something moved more than ``margin``.

    Parameters
    ----------
    margin : float, m
        Verlet margin. The lists hold every pair (and sphere-wall pair) whose gap is
        below ``2 margin``; until no sphere and no wall has moved more than ``margin``
        since the last rebuild, no gap can have closed by more than ``2 margin``, so no
        contact is missed. Larger margins rebuild less often but list more pairs; a
        tenth of the smallest radius is a common choice.
    """

    def __init__(self, margin: float):
        self.margin = _finite(margin, "ContactDetection.margin", strict=True)

    def needs_rebuild(self, state: SphereState) -> bool:
        """True when a sphere or a wall moved more than the margin since the last build."""
        moved = _kernels.largest_displacement(state.position, state.reference_position)
        walls = np.abs(state.wall_position - state.reference_wall_position)
        return not (moved <= self.margin and np.all(walls <= self.margin))

    def apply(self, state: SphereState, simulation) -> None:
        if self.needs_rebuild(state):
            rebuild_contacts(state, self.margin)


class ContactLaw(Engine):
    """Linear elastic contacts with Coulomb friction, normal damping and bonds.

    Eq. 2.2: ``F_n = K_n overlap`` (+ the dashpot ``2 zeta sqrt(m_eff K_n) v_n``),
    ``F_s = -K_s u_s`` with the incremental tangential displacement ``u_s`` kept per
    contact, limited to ``|F_s| <= F_n tan(phi_c)``. A bonded pair (Donzé-Hentz, Fig.
    2.4) has ``F_n = K_n (d0 - distance)`` with its equilibrium distance d0 (the distance
    at bonding, ``state.rest_distance``), holds tension down to ``F_n = -F_n^min`` and
    shear up to ``max(c + F_n tan(phi_b), 0)``; beyond that envelope the bond breaks for
    good and the pair is an ordinary frictional contact (force only while
    ``r_i + r_j - distance > 0``). Walls act like spheres of infinite mass (no bonds).

    Parameters
    ----------
    normal_stiffness, tangential_stiffness : float, N/m
        K_n > 0 and K_s >= 0.
    friction_angle : float, degrees
        Contact friction angle phi_c (0 <= phi_c < 90).
    damping_ratio : float
        Normal viscous damping ratio zeta in [0, 1); a head-on collision then has the
        restitution coefficient ``exp(-zeta pi / sqrt(1 - zeta^2))``.
    tensile_strength, cohesion : float, N
        F_n^min and c of the bond criterion (used by bonded pairs only).
    bond_friction_angle : float, degrees, optional
        phi_b of the bond envelope (default: ``friction_angle``).
    dashpot_pulls : bool
        True (default): the linear spring-dashpot as it stands, whose dashpot pulls the
        spheres together near the end of a damped contact (the model of the restitution
        ``exp(-zeta pi / sqrt(1 - zeta^2))``). False: a contact that is not bonded only
        pushes, ``F_n = max(K_n overlap + dashpot, 0)``, and ends when that force does
        (Schwager and Pöschel 2007); bonds are not affected.
    """

    def __init__(self, normal_stiffness: float, tangential_stiffness: float,
                 friction_angle: float = 30.0, damping_ratio: float = 0.0,
                 tensile_strength: float = 0.0, cohesion: float = 0.0,
                 bond_friction_angle: float | None = None, dashpot_pulls: bool = True):
        self.normal_stiffness = _finite(normal_stiffness, "normal_stiffness", strict=True)
        self.tangential_stiffness = _finite(tangential_stiffness, "tangential_stiffness")
        self.friction_angle = _finite(friction_angle, "friction_angle")
        if self.friction_angle >= 90:
            raise InputError(f"friction_angle must be < 90 degrees (got {friction_angle})")
        self.damping_ratio = _finite(damping_ratio, "damping_ratio")
        if self.damping_ratio >= 1:
            raise InputError(f"damping_ratio must be < 1 (got {damping_ratio})")
        self.tensile_strength = _finite(tensile_strength, "tensile_strength")
        self.cohesion = _finite(cohesion, "cohesion")
        bond = friction_angle if bond_friction_angle is None else bond_friction_angle
        self.bond_friction_angle = _finite(bond, "bond_friction_angle")
        if self.bond_friction_angle >= 90:
            raise InputError(f"bond_friction_angle must be < 90 degrees (got {bond})")
        self.dashpot_pulls = bool(dashpot_pulls)
        #: largest overlap the time-step bound assumes, fraction of the smallest radius
        self.overlap = timestep.OVERLAP
        #: what a run saw of the bound's premises (:meth:`premises`), used in its place
        #: by :meth:`critical_time_step` when set
        self.observed = None
        #: reach [m] of bonds still to be made (gap beyond r_i + r_j plus the breaking
        #: stretch), counted by :meth:`critical_time_step` with the state's own bonds
        self.bond_reach = 0.0

    def critical_time_step(self, state: SphereState) -> float:
        """A proven bound below the leapfrog's stability limit of the contacts [s].

        :func:`mesolab.dem.timestep.critical_time_step`: ``2 (sqrt(1 + zeta^2) - zeta) /
        sqrt(q_1 + q_2)``, ``q = z max(K_n, 3.5 K_s) / m`` over the free spheres with ``z``
        the most contacts a sphere can have at once (spheres overlapping by at most 5 %
        of the smallest radius), plus a small geometric term. It holds for any
        arrangement of the spheres, so one value serves a whole run. Bonds that reach
        across gaps raise ``z``: a run that bonds its packing after choosing the time
        step sets :attr:`bond_reach` first.
        """
        return timestep.critical_time_step(
            state, self.normal_stiffness, self.tangential_stiffness,
            friction=math.tan(math.radians(self.friction_angle)),
            bond_friction=math.tan(math.radians(self.bond_friction_angle)),
            damping_ratio=self.damping_ratio, tensile_strength=self.tensile_strength,
            cohesion=self.cohesion, reach=self.bond_reach, overlap=self.overlap,
            observed=self.observed)

    def premises(self, state: SphereState) -> tuple[float, float]:
        """The time-step bound's premises as the state shows them after a force
        evaluation (:func:`mesolab.dem.timestep.observed_premises`): the largest ratio of
        a sphere's contacts to the most the bound counts, and the largest ``|F| / d``."""
        return timestep.observed_premises(
            state, self.normal_stiffness, friction=math.tan(math.radians(self.friction_angle)),
            bond_friction=math.tan(math.radians(self.bond_friction_angle)),
            tensile_strength=self.tensile_strength, cohesion=self.cohesion,
            reach=self.bond_reach, overlap=self.overlap)

    def apply(self, state: SphereState, simulation) -> None:
        friction = math.tan(math.radians(self.friction_angle))
        dt = simulation.time_step
        _kernels.pair_forces(
            state.position, state.velocity, state.angular_velocity, state.radius,
            state.mass, state.pair, state.shear, state.bonded, state.rest_distance,
            self.normal_stiffness,
            self.tangential_stiffness, friction, math.tan(math.radians(self.bond_friction_angle)),
            self.damping_ratio, self.dashpot_pulls, self.tensile_strength, self.cohesion, dt,
            state.contact_force, state.contact_moment, state.contact_overlap)
        _kernels.wall_forces(
            state.position, state.velocity, state.angular_velocity, state.radius,
            state.mass, state.wall_contact, state.wall_position, state.wall_velocity,
            state.wall_shear, self.normal_stiffness, self.tangential_stiffness, friction,
            self.damping_ratio, self.dashpot_pulls, dt, state.wall_contact_force,
            state.wall_contact_moment, state.wall_overlap)
        _kernels.gather_forces(
            state.radius, state.pair, state.contact_force, state.contact_moment,
            state.contact_overlap, state.body_offset, state.body_entry, state.wall_offset,
            state.wall_contact_force, state.wall_contact_moment, state.wall_overlap,
            state.force, state.torque)
        _kernels.wall_totals(state.wall_contact, state.wall_contact_force, state.wall_force)


class Gravity(Engine):
    """Adds ``m g`` to every free sphere's force; ``acceleration`` (3,) in m/s^2."""

    def __init__(self, acceleration=(0.0, 0.0, -9.81)):
        self.acceleration = np.asarray(acceleration, np.float64).reshape(3)
        if not np.all(np.isfinite(self.acceleration)):
            raise InputError(f"gravity must be finite (got {self.acceleration})")

    def apply(self, state: SphereState, simulation) -> None:
        free = ~state.fixed
        state.force[free] += state.mass[free, None] * self.acceleration


class WallMotion(Engine):
    """Moves the walls with their velocities; an optional servo on some walls.

    The walls' velocities are ``state.wall_velocity`` (prescribed, m/s along each
    wall's axis). A servo wall instead moves so that its stress approaches
    ``target_stress`` [Pa]: its outward velocity is ``gain (stress - target)``, limited
    to ``max_velocity`` [m/s] (a proportional controller as in Fig. B.3's triaxial
    test). The servo's velocities are kept in :meth:`arrays` for checkpoints.
    """

    def __init__(self, servo_walls=(), target_stress: float = 0.0, gain: float = 0.0,
                 max_velocity: float = math.inf):
        self.servo_walls = tuple(int(w) for w in servo_walls)
        for wall in self.servo_walls:
            if not 0 <= wall < 6:
                raise InputError(f"servo wall must be 0..5 (got {wall})")
        self.target_stress = float(target_stress)
        self.gain = _finite(gain, "servo gain")
        self.max_velocity = float(max_velocity)
        if not self.max_velocity > 0:
            raise InputError(f"servo max_velocity must be > 0 m/s (got {max_velocity})")
        self.velocity = np.zeros(6)

    def apply(self, state: SphereState, simulation) -> None:
        for wall in self.servo_walls:
            outward = -1.0 if wall % 2 == 0 else 1.0
            speed = self.gain * (state.wall_stress(wall) - self.target_stress)
            speed = min(max(speed, -self.max_velocity), self.max_velocity)
            self.velocity[wall] = outward * speed
            state.wall_velocity[wall] = self.velocity[wall]
        state.wall_position += simulation.time_step * state.wall_velocity

    def arrays(self) -> dict[str, np.ndarray]:
        return {"velocity": self.velocity.copy()}

    def restore(self, arrays: dict[str, np.ndarray]) -> None:
        if "velocity" in arrays:
            self.velocity = np.array(arrays["velocity"], np.float64)


class StressController(Engine):
    """Walls that hold a target stress, YADE's triaxial stress controller (Fig. B.3).

    Each servo wall moves, per step, by ``fraction (F - sigma A) / k`` outwards, where
    ``F`` is the spheres' force on it [N], ``sigma A`` the target stress times the face
    it bounds, and ``k = K_n * (touching contacts, at least 1)`` the stiffness the wall
    feels: the error would shrink by ``fraction`` per step on a rigid packing (a
    fraction well below 1 leaves the spheres time to follow). The speed is limited to
    ``max_velocity``. The other walls move with their prescribed ``state.wall_velocity``.
    Which walls are servoed and their targets can change between phases (``servo``,
    ``target``, kept in checkpoints with the last velocities).

    Parameters
    ----------
    normal_stiffness : float, N/m
        K_n of the contact law.
    fraction : float
        Share of the stress error removed per step, in (0, 1].
    max_velocity : float, m/s
        Largest servo speed (> 0).
    """

    def __init__(self, normal_stiffness: float, fraction: float = 0.05,
                 max_velocity: float = math.inf):
        self.normal_stiffness = _finite(normal_stiffness, "normal_stiffness", strict=True)
        self.fraction = _finite(fraction, "servo fraction", strict=True)
        if self.fraction > 1:
            raise InputError(f"servo fraction must be <= 1 (got {fraction})")
        self.max_velocity = float(max_velocity)
        if not self.max_velocity > 0:
            raise InputError(f"servo max_velocity must be > 0 m/s (got {max_velocity})")
        self.servo = np.zeros(6, bool)
        self.target = np.zeros(6)
        self._touching = np.zeros(6, np.int64)

    def hold(self, walls, stress: float) -> None:
        """Servo ``walls`` (numbers 0..5) to ``stress`` [Pa] from now on."""
        for wall in walls:
            if not 0 <= int(wall) < 6:
                raise InputError(f"servo wall must be 0..5 (got {wall})")
            self.servo[int(wall)] = True
            self.target[int(wall)] = float(stress)

    def release(self, walls) -> None:
        """Stop servoing ``walls``; they keep moving with ``state.wall_velocity``."""
        for wall in walls:
            self.servo[int(wall)] = False

    def errors(self, state: SphereState) -> np.ndarray:
        """Relative stress error ``|sigma - target| / target`` of each servo wall, (6,)
        (0 for the others)."""
        error = np.zeros(6)
        for wall in np.flatnonzero(self.servo):
            error[wall] = abs(state.wall_stress(wall) - self.target[wall]) / \
                max(abs(self.target[wall]), 1e-300)
        return error

    def apply(self, state: SphereState, simulation) -> None:
        dt = simulation.time_step
        _kernels.wall_touching(state.wall_contact, state.wall_overlap, self._touching)
        for wall in np.flatnonzero(self.servo):
            area = state.face_area(wall)
            stiffness = self.normal_stiffness * max(int(self._touching[wall]), 1)
            error = float(state.wall_force[wall]) - self.target[wall] * area
            speed = self.fraction * error / (stiffness * dt)
            speed = min(max(speed, -self.max_velocity), self.max_velocity)
            state.wall_velocity[wall] = (-1.0 if wall % 2 == 0 else 1.0) * speed
        state.wall_position += dt * state.wall_velocity

    def arrays(self) -> dict[str, np.ndarray]:
        return {"servo": self.servo.copy(), "target": self.target.copy()}

    def restore(self, arrays: dict[str, np.ndarray]) -> None:
        if "servo" in arrays:
            self.servo = np.array(arrays["servo"], bool)
            self.target = np.array(arrays["target"], np.float64)


class NewtonIntegrator(Engine):
    """Eq. 2.1 by leapfrog for translation and rotation, Cundall's local damping.

    Parameters
    ----------
    local_damping : float
        Cundall's non-viscous damping coefficient alpha in [0, 1) (0: none): each force
        and torque component is reduced by ``alpha |F| sign(v)``.
    """

    def __init__(self, local_damping: float = 0.0):
        self.local_damping = _finite(local_damping, "local_damping")
        if self.local_damping >= 1:
            raise InputError(f"local_damping must be < 1 (got {local_damping})")

    def apply(self, state: SphereState, simulation) -> None:
        _kernels.leapfrog(state.position, state.velocity, state.angular_velocity,
                          state.force, state.torque, state.mass, state.inertia, state.fixed,
                          self.local_damping, simulation.time_step)


def standard_engines(law: ContactLaw, margin: float, gravity=(0.0, 0.0, -9.81),
                     local_damping: float = 0.0, walls: WallMotion | None = None) -> list:
    """The DEM loop of App. B.2 in order: reset, detect, contact law, gravity, walls,
    integrate."""
    engines = [ForceReset(), ContactDetection(margin), law]
    if gravity is not None and np.any(np.asarray(gravity) != 0):
        engines.append(Gravity(gravity))
    engines.append(walls if walls is not None else WallMotion())
    engines.append(NewtonIntegrator(local_damping))
    return engines
