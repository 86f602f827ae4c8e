"""Engines of the explicit FEM loop (thesis App. B.2, the YADE FEM simulation loop):
element response (*FEMLaw*), gravity, boundary conditions, time integration.

The order in a :class:`mesolab.core.Simulation` is the thesis's: ``InternalForce``
(resets and fills the nodal forces), the loads ``Gravity`` and ``PulseLoad`` (a struck
face's sin^2 traction pulse), ``PrescribedMotion`` (the supports' reactions and
velocities), ``CentralDifference`` (accelerations and the leapfrog step).
"""

from __future__ import annotations

import math

import numpy as np

from mesolab.core import Engine
from mesolab.errors import InputError
from mesolab.fem import _kernels
from mesolab.fem.state import ElasticState


def characteristic_length(state: ElasticState) -> np.ndarray:
    """Characteristic length of each element, ``1 / sqrt(sum_a |grad N_a|^2)`` [m], (m,).

    ``|grad N_a| = 1 / h_a`` with h_a the altitude over corner a, so for a regular
    tetrahedron this is half its altitude. It is the length for which ``h / c_d`` is a proven
    stable time step of lumped-mass linear tetrahedra: with ``H = sum_a u_a (x) grad N_a``,
    ``eps : D : eps <= (lambda + 2 mu) |u|^2 sum_a |grad N_a|^2``, so an element's
    highest frequency obeys ``omega_e^2 <= 4 c_d^2 sum_a |grad N_a|^2`` (lumped mass
    rho V / 4 per corner), and the mesh's ``omega_max`` is at most the largest element's
    (the element eigenvalue theorem); hence ``2 / omega_max >= h / c_d``.
    """
    return 1.0 / np.sqrt(np.einsum("eai,eai->e", state.gradient, state.gradient))


class InternalForce(Engine):
    """Internal forces of the linear tetrahedra, -K u (*FEMLaw*, App. B.2).

    Overwrites ``state.force`` (so it also resets the force of the step): an element
    pass writes each element's 4 nodal forces into its own slots, a node pass gathers
    them through the node -> slot CSR (bit-identical for any thread count).
    """

    def __init__(self):
        self._element_force = np.empty((0, 4, 3))

    def apply(self, state: ElasticState, simulation) -> None:
        if self._element_force.shape[0] != state.elements:
            self._element_force = np.empty((state.elements, 4, 3))
        lame_lambda, lame_mu = state.lame
        _kernels.element_forces(state.displacement, state.tetrahedra, state.gradient,
                                state.volume, lame_lambda, lame_mu, self._element_force)
        _kernels.gather_nodes(self._element_force.reshape(-1, 3), state.node_start,
                              state.node_slot, state.force)

    def critical_time_step(self, state: ElasticState) -> float:
        """min_e h_e / c_d [s]: h_e the characteristic length of element e
        (:func:`characteristic_length`), c_d the dilatational wave speed
        sqrt(E (1 - nu) / (rho (1 + nu) (1 - 2 nu))).

        A proven bound below the exact limit 2 / omega_max of the mesh (the tests check
        it against the eigenvalues of M^-1 K); the smallest altitude over c_d, the usual
        choice, exceeded that limit by 9 % on a Kuhn-split cube mesh.
        """
        return float(characteristic_length(state).min() / state.dilatational_wave_speed)


class Gravity(Engine):
    """Adds ``m g`` to every node's force (acceleration ``g`` [m/s^2], shape (3,))."""

    def __init__(self, acceleration):
        acceleration = np.asarray(acceleration, dtype=np.float64)
        if acceleration.shape != (3,) or not np.all(np.isfinite(acceleration)):
            raise InputError(f"gravity must be 3 finite numbers in m/s^2 (got {acceleration!r})")
        self.acceleration = acceleration

    def apply(self, state: ElasticState, simulation) -> None:
        state.force += state.mass[:, None] * self.acceleration


class PulseLoad(Engine):
    """Nodal forces of a smooth load pulse: ``F(t) = force sin^2(pi t / T)`` for
    ``0 <= t < T``, zero afterwards (so a struck face is free once the pulse is over).

    Parameters
    ----------
    force : (n, 3) float
        Peak nodal forces [N] (a traction times each node's area share,
        :meth:`TetraMesh.face_area_shares`).
    duration : float
        T [s], > 0.

    The force is evaluated at the time of the step's forces, ``simulation.time``, and
    added to ``state.force``; apply it after :class:`InternalForce`. sin^2 has a
    continuous slope at both ends, so its spectrum falls as f^-3 past its main lobe
    (f < 2 / T) and the mesh's short, dispersive waves are barely excited.
    """

    def __init__(self, force, duration: float):
        force = np.asarray(force, dtype=np.float64)
        if force.ndim != 2 or force.shape[1] != 3 or not np.all(np.isfinite(force)):
            raise InputError(f"pulse force must be finite with shape (n, 3) (got {force.shape})")
        if not (math.isfinite(duration) and duration > 0):
            raise InputError(f"pulse duration must be > 0 s (got {duration!r})")
        self.force = force
        self.duration = float(duration)

    def factor(self, time: float) -> float:
        """sin^2(pi t / T) for 0 <= t < T, else 0."""
        return math.sin(math.pi * time / self.duration) ** 2 if 0 <= time < self.duration else 0.0

    def apply(self, state: ElasticState, simulation) -> None:
        factor = self.factor(simulation.time)
        if factor != 0.0:
            state.force += factor * self.force


class PrescribedMotion(Engine):
    """Supports: constrained components move at a prescribed velocity (0: held).

    Parameters
    ----------
    constrained : (n, 3) bool
        Components whose motion is prescribed.
    velocity : (n, 3) float
        Their final velocity [m/s]; 0 for a fixed component.
    ramp_time : float
        The velocity grows linearly from 0 over this time [s] (0: applied at once),
        so a quasi-static test starts without a shock wave.

    Each step it sets ``state.constrained`` and ``state.prescribed_velocity`` (of the
    coming half step) and records in ``state.reaction`` the force the support applies:
    what the component's mass needs for its prescribed acceleration minus the force of
    the body, ``m (v_new - v_old) / dt - F``. Apply it after every force engine.
    """

    def __init__(self, constrained, velocity, ramp_time: float = 0.0):
        constrained = np.asarray(constrained, dtype=bool)
        velocity = np.asarray(velocity, dtype=np.float64)
        if constrained.ndim != 2 or constrained.shape[1] != 3:
            raise InputError(f"constrained must have shape (n, 3) (got {constrained.shape})")
        if velocity.shape != constrained.shape or not np.all(np.isfinite(velocity)):
            raise InputError(f"velocity must be finite with shape {constrained.shape} "
                             f"(got {velocity.shape})")
        if not (math.isfinite(ramp_time) and ramp_time >= 0):
            raise InputError(f"ramp_time must be >= 0 s (got {ramp_time!r})")
        self.constrained = constrained
        self.velocity = velocity
        self.ramp_time = float(ramp_time)
        self._nodes, self._components = np.nonzero(constrained)

    def factor(self, time: float) -> float:
        """Fraction of the final velocity applied at ``time`` [s]."""
        return 1.0 if self.ramp_time == 0.0 else min(1.0, time / self.ramp_time)

    def apply(self, state: ElasticState, simulation) -> None:
        if self.constrained.shape != state.constrained.shape:
            raise InputError(f"constrained has shape {self.constrained.shape}, the state "
                             f"{state.constrained.shape}")
        dt = simulation.time_step
        nodes, components = self._nodes, self._components
        state.constrained[...] = self.constrained
        # the velocity of the coming half step, at its middle time t + dt / 2
        new = self.velocity[nodes, components] * self.factor(simulation.time + 0.5 * dt)
        old = state.velocity[nodes, components]
        state.reaction[...] = 0.0
        state.reaction[nodes, components] = (state.mass[nodes] * (new - old) / dt
                                             - state.force[nodes, components])
        state.prescribed_velocity[nodes, components] = new


class CentralDifference(Engine):
    """Explicit central-difference (leapfrog) integration with the lumped mass.

    ``v(t + dt/2) = v(t - dt/2) + dt F(t) / m``, ``u(t + dt) = u(t) + dt v(t + dt/2)``;
    stable for dt < 2 / omega_max. Optional damping for quasi-static runs:

    Parameters
    ----------
    mass_damping : float
        alpha [1/s] of the force ``-alpha m v`` (damps low modes most).
    local_damping : float
        Cundall's local non-viscous damping beta in [0, 1): the force is scaled by
        ``1 - beta sign(F v)`` (as YADE's NewtonIntegrator); it vanishes where nodes are
        in equilibrium, so steady loading is not resisted.
    """

    def __init__(self, mass_damping: float = 0.0, local_damping: float = 0.0):
        if not (math.isfinite(mass_damping) and mass_damping >= 0):
            raise InputError(f"mass_damping must be >= 0 1/s (got {mass_damping!r})")
        if not (math.isfinite(local_damping) and 0 <= local_damping < 1):
            raise InputError(f"local_damping must be in [0, 1) (got {local_damping!r})")
        self.mass_damping = float(mass_damping)
        self.local_damping = float(local_damping)

    def apply(self, state: ElasticState, simulation) -> None:
        _kernels.central_difference(state.displacement, state.velocity, state.force, state.mass,
                                    state.constrained, state.prescribed_velocity,
                                    simulation.time_step, self.mass_damping, self.local_damping)
