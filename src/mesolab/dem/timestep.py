"""A proven time-step bound of the sphere DEM's contact springs.

Linearised about the current configuration, every contact c of spheres i and j (or of
sphere i and a wall) stretches its springs by the relative displacement of its two
contact points ``delta_c = u_i - u_j + (a_i theta_i + a_j theta_j) x n`` (arms ``a =
r - overlap / 2``, as in :func:`mesolab.dem._kernels.pair_forces`) and stores ``1/2
delta.K_c delta`` with ``K_c = K_n n n^T + K_s (I - n n^T)``. The central difference
(leapfrog) is stable for ``dt < 2 / omega_max``, ``omega_max^2`` the largest eigenvalue
of ``M^-1 K``. With mass-scaled unknowns ``y`` (``u = y / sqrt(m)``, ``theta = y' /
sqrt(I)``) one sphere's end of a contact has the energy norm

    |delta_i|_K^2 <= S_i |y_i|^2 / m_i,   S_i = max(K_n, K_s (1 + m_i a_i^2 / I_i)) + K_g

(the normal direction sees ``K_n``; a tangential direction sees translation and
rotation together, whose 2 x 2 block has the eigenvalue ``K_s (1 + m a^2 / I)``: 3.5
``K_s`` for a solid sphere; ``K_g`` bounds the geometric stiffness ``|F| / d`` of a
loaded contact turning with the spheres). Cauchy-Schwarz with weights ``1 / z`` (``z_i``
the most contacts sphere i can have at once):

    |delta_i + delta_j|_K^2 <= (z_i S_i / m_i + z_j S_j / m_j) (|y_i|^2 / z_i + |y_j|^2 / z_j)

and summing over the contacts, each sphere's ``|y|^2`` appears at most ``z`` times:
``omega_max^2 <= q_1 + q_2``, the two largest ``q = z S / m`` over the free spheres (a
wall or a fixed sphere moves with the prescribed motion and adds nothing).

``z_i`` is bounded for *any* arrangement of spheres, under these assumptions: radii at
least ``r_min``; every two spheres overlap by at most ``overlap`` (default 5 %) of
``r_min``; a bonded pair's centres are at most ``r_i + r_j + reach`` apart (``reach``:
the largest gap a bond spans plus its breaking stretch ``F_n^min / K_n``). Shrink each
neighbour j of sphere i by ``overlap r_min / 2``: the shrunk neighbours are disjoint.
Inside each, take the ball of radius ``rho = r_min (1 - overlap / 2)`` that touches it
from within at its point nearest to i's centre: these balls are disjoint too, and
their centres lie on the rays from i's centre to the neighbours', at distances in
``[R_lo, R_hi] = [r - overlap r_min / 2 + rho, r + reach + overlap r_min / 2 + rho]``.
Two centres at distances ``R_1, R_2`` and at least ``2 rho`` apart subtend an angle
whose cosine is at most ``(R_1^2 + R_2^2 - 4 rho^2) / (2 R_1 R_2)``; that function has
no stationary point inside the square ``[R_lo, R_hi]^2`` and a minimum on each edge, so
its largest value is at a corner, giving the smallest angle ``theta_min``. Caps of
angular radius ``theta_min / 2`` about the neighbours' directions are disjoint on the
unit sphere: ``z_sphere <= 2 / (1 - cos(theta_min / 2))`` (14 for equal spheres without
overlap, where the kissing number is 12; 15 at a 5 % overlap). Box walls add one
contact per axis, two where the two walls of an axis are closer than ``2 r_max``; no
sphere has more sphere neighbours than there are other spheres.

A dashpot of damping ratio ``zeta`` lowers the central difference's limit of a single
spring to ``2 (sqrt(1 + zeta^2) - zeta) / omega``; that factor is applied (exact for
one damped spring, not proven for the network's non-proportional damping).
"""

from __future__ import annotations

import math
import sys

import numpy as np

#: default largest overlap of two spheres, as a fraction of the smallest radius
OVERLAP = 0.05


def neighbour_bound(radius, smallest_radius: float, overlap: float = OVERLAP,
                    reach: float = 0.0) -> np.ndarray:
    """Most spheres of radius >= ``smallest_radius`` that can touch a sphere at once.

    Parameters
    ----------
    radius : array_like, m
        Radii of the spheres whose neighbours are counted.
    smallest_radius : float, m
        ``r_min``, the smallest radius of any neighbour.
    overlap : float
        Largest overlap of any two spheres, as a fraction of ``r_min`` (0 <= overlap < 1).
    reach : float, m
        Largest distance beyond ``r_i + r_j`` at which two centres still interact (a
        bond's gap and stretch; 0 for plain contacts).

    Returns
    -------
    ndarray of float
        The bound ``floor(2 / (1 - cos(theta_min / 2)))`` of the module docstring.
    """
    if not 0.0 <= overlap < 1.0:
        raise ValueError(f"overlap must be in [0, 1) (got {overlap})")
    r = np.asarray(radius, dtype=np.float64)
    a = float(smallest_radius)
    rho = a * (1.0 - 0.5 * overlap)
    low = r - 0.5 * overlap * a + rho
    high = r + max(float(reach), 0.0) + 0.5 * overlap * a + rho

    def cosine(first, second):
        return (first * first + second * second - 4.0 * rho * rho) / (2.0 * first * second)

    largest = np.maximum(np.maximum(cosine(low, low), cosine(low, high)), cosine(high, high))
    half_angle = 0.5 * np.arccos(np.clip(largest, -1.0, 1.0))
    # + 1e-9: a bound that is an integer up to rounding must not lose that integer;
    # a reach so long that the angle vanishes bounds nothing (inf)
    with np.errstate(divide="ignore"):
        return np.floor(2.0 / (1.0 - np.cos(half_angle)) + 1e-9)


def walls_per_sphere(wall_active, wall_position, largest_radius: float) -> int:
    """Most box walls one sphere can touch at once: per axis, one active wall, or two
    where the axis's two active walls are less than ``2 r_max`` apart."""
    active = np.asarray(wall_active, bool).reshape(3, 2)
    position = np.asarray(wall_position, np.float64).reshape(3, 2)
    count = 0
    for axis in range(3):
        on_axis = int(active[axis].sum())
        if on_axis == 2 and abs(position[axis, 1] - position[axis, 0]) >= 2.0 * largest_radius:
            on_axis = 1
        count += on_axis
    return count


def bond_reach(state, tensile_strength: float, normal_stiffness: float) -> float:
    """Largest gap beyond ``r_i + r_j`` at which a bonded pair still interacts [m]: the
    widest gap a bond spans at rest plus the stretch ``F_n^min / K_n`` that breaks it
    (0 without bonds)."""
    if not state.bonded.any():
        return 0.0
    pair = state.pair[state.bonded]
    gap = state.rest_distance[state.bonded] - state.radius[pair[:, 0]] - state.radius[pair[:, 1]]
    return max(float(gap.max()), 0.0) + tensile_strength / normal_stiffness


def _parts(state, normal_stiffness, friction, bond_friction, tensile_strength, cohesion,
           reach, overlap):
    """The bound's pieces: the free spheres, the most contacts each can have at once
    ``z``, and the geometric stiffness ``K_g`` [N/m] it assumes."""
    free = ~state.fixed
    radius = state.radius
    smallest, largest = float(radius.min()), float(radius.max())
    reach = max(float(reach), bond_reach(state, tensile_strength, normal_stiffness))
    # no sphere has more sphere neighbours than there are other spheres
    neighbours = np.minimum(neighbour_bound(radius[free], smallest, overlap, reach),
                            radius.size - 1)
    contacts = neighbours + walls_per_sphere(state.wall_active, state.wall_position, largest)
    # geometric stiffness |F| / d: the largest normal force (a bond's pull or the
    # compression of the largest overlap) plus the largest shear force, over the
    # shortest centre distance
    compression = normal_stiffness * overlap * smallest
    shear = max(cohesion + compression * bond_friction, compression * friction)
    geometric = (max(tensile_strength, compression) + shear) / ((2.0 - overlap) * smallest)
    return free, contacts, geometric, reach


def critical_time_step(state, normal_stiffness: float, tangential_stiffness: float,
                       friction: float = 0.0, bond_friction: float = 0.0,
                       damping_ratio: float = 0.0, tensile_strength: float = 0.0,
                       cohesion: float = 0.0, reach: float = 0.0,
                       overlap: float = OVERLAP, observed: tuple[float, float] | None = None
                       ) -> float:
    """A proven bound below the leapfrog's stability limit of the contact network [s].

    ``2 (sqrt(1 + zeta^2) - zeta) / sqrt(q_1 + q_2)`` with ``q = z S / m`` over the free
    spheres (module docstring). It holds for every arrangement the spheres can take
    under the stated assumptions, not only the current one, so one value serves a run.

    Parameters
    ----------
    state : SphereState
    normal_stiffness, tangential_stiffness : float, N/m
        K_n and K_s of every contact (sphere-sphere and sphere-wall).
    friction, bond_friction : float
        ``tan(phi_c)`` and ``tan(phi_b)`` (they bound the shear force in ``K_g``).
    damping_ratio : float
        The normal dashpot's zeta.
    tensile_strength, cohesion : float, N
        The bond's F_n^min and c.
    reach : float, m
        Least bond reach to assume (bonds still to be made); the state's own bonds
        (:func:`bond_reach`) count too.
    overlap : float
        Assumed largest overlap, fraction of the smallest radius.
    observed : (float, float), optional
        What a run saw instead of assuming it (:func:`observed_premises`): the largest
        ratio of a sphere's contacts to its ``z``, and the largest ``|F| / d`` [N/m]. The
        bound then takes ``z`` times that ratio where it exceeds 1, and that ``K_g``
        where it exceeds the assumed one.
    """
    free, contacts, geometric, reach = _parts(state, normal_stiffness, friction,
                                              bond_friction, tensile_strength, cohesion,
                                              reach, overlap)
    if not free.any():
        return math.inf
    if observed is not None:
        contacts = contacts * max(float(observed[0]), 1.0)
        geometric = max(geometric, float(observed[1]))
    arm = state.radius[free] + 0.5 * reach
    mass, inertia = state.mass[free], state.inertia[free]
    stiffness = np.maximum(normal_stiffness,
                           tangential_stiffness * (1.0 + mass * arm**2 / inertia)) + geometric
    share = np.sort(contacts * stiffness / mass)[::-1]
    omega_squared = float(share[0] + (share[1] if share.size > 1 else 0.0))
    damping = math.sqrt(1.0 + damping_ratio**2) - damping_ratio
    return 2.0 * damping / math.sqrt(omega_squared)


def observed_premises(state, normal_stiffness: float, friction: float = 0.0,
                      bond_friction: float = 0.0, tensile_strength: float = 0.0,
                      cohesion: float = 0.0, reach: float = 0.0,
                      overlap: float = OVERLAP) -> tuple[float, float]:
    """The bound's two premises measured on the state after a force evaluation: the
    largest ratio of a free sphere's contacts now (touching or bonded pairs, touching
    walls) to its ``z``, and the largest ``|F| / d`` of a pair now [N/m] (the geometric
    stiffness the bound assumed as ``K_g``). Both at most 1 and ``K_g``: the proof holds."""
    free, contacts, _, _ = _parts(state, normal_stiffness, friction, bond_friction,
                                  tensile_strength, cohesion, reach, overlap)
    interacting = (state.contact_overlap > 0.0) | state.bonded
    count = np.bincount(state.pair[interacting].ravel(), minlength=state.count)
    touching = state.wall_overlap > 0.0
    count += np.bincount(state.wall_contact[touching, 0], minlength=state.count)
    ratio = float((count[free] / contacts).max()) if free.any() else 0.0
    geometric = 0.0
    if interacting.any():
        pair = state.pair[interacting]
        distance = (state.radius[pair[:, 0]] + state.radius[pair[:, 1]]
                    - state.contact_overlap[interacting])
        force = np.linalg.norm(state.contact_force[interacting], axis=1)
        geometric = float((force / distance).max())
    return ratio, geometric


def largest_overlap(state) -> float:
    """The largest overlap of any touching pair or sphere and wall now, as a fraction
    of the smallest radius (the bound's assumption is that it stays <= ``OVERLAP``)."""
    largest = 0.0
    for overlap in (state.contact_overlap, state.wall_overlap):
        if overlap.size:
            largest = max(largest, float(overlap.max()))
    return largest / float(state.radius.min()) if state.count else 0.0


def track_observed(loop: dict, state, law) -> None:
    """Fold what ``state`` shows now into a run's ``loop`` record, worst over the run:
    ``"largest_overlap"`` (:func:`largest_overlap`) and, for a ``ContactLaw`` ``law``
    (None: no sphere-sphere law), ``"premises"`` (its :meth:`premises`)."""
    loop["largest_overlap"] = max(loop.get("largest_overlap", 0.0), largest_overlap(state))
    if law is not None:
        seen = loop.get("premises") or [0.0, 0.0]
        loop["premises"] = [max(a, b) for a, b in zip(seen, law.premises(state), strict=True)]


def verified_time_step(simulation, observations: dict) -> float:
    """The simulation's combined critical time step [s] with what a run observed in
    place of what the bounds assumed: ``observations`` maps ``"premises"`` to the DEM
    law's (:func:`observed_premises`, worst over the run) and ``"overlap"`` to the
    largest overlap (fraction of r_min) for engines that assume one by an ``overlap``
    attribute (the coupling's ``SurfaceContact``). Engines are reached through adapters
    that wrap an ``engine``."""
    changed = []
    for engine in simulation.engines:
        target = getattr(engine, "engine", engine)
        if hasattr(target, "observed") and observations.get("premises") is not None:
            changed.append((target, "observed", target.observed))
            target.observed = tuple(observations["premises"])
        elif hasattr(target, "overlap") and target.overlap < observations.get("overlap", 0.0):
            changed.append((target, "overlap", target.overlap))
            target.overlap = min(float(observations["overlap"]), 0.45)
    try:
        return simulation.critical_time_step()
    finally:
        for target, name, value in changed:
            setattr(target, name, value)


def exceeded_premises(simulation, observations: dict) -> list[str]:
    """Which of the bounds' premises a run went past, each judged alone: those whose
    observed value, put in place of the assumption with the others left as assumed,
    lowers the simulation's combined critical time step (:func:`verified_time_step`).
    Names: ``"contacts"`` (a sphere had more contacts than its ``z``), ``"geometric"``
    (``|F| / d`` above the assumed ``K_g``), ``"overlap"`` (an overlap past what an
    engine with an ``overlap`` attribute assumes: the coupling's surface contact)."""
    assumed = simulation.critical_time_step()
    premises = observations.get("premises")
    alone = {"overlap": {"overlap": observations.get("overlap", 0.0)}}
    if premises is not None:
        # (0, 0) leaves a law that takes the premises as assumed (and keeps it from
        # taking the overlap instead, as verified_time_step does without premises)
        alone["overlap"]["premises"] = (0.0, 0.0)
        alone["contacts"] = {"premises": (premises[0], 0.0)}
        alone["geometric"] = {"premises": (0.0, premises[1])}
    return [name for name in ("contacts", "geometric", "overlap")
            if name in alone and verified_time_step(simulation, alone[name]) < assumed]


def observed_warning(largest: float, time_step: float, verified: float,
                     spheres: int, premises: tuple[float, float] | None = None,
                     exceeded: tuple[str, ...] = ()) -> str | None:
    """The warning for a run of ``spheres`` spheres whose observed contacts call for a
    bound ``verified`` [s] below its ``time_step``, naming the premises it went past
    (``exceeded``, :func:`exceeded_premises`, with the run's worst ``premises``: contact
    ratio and ``|F| / d`` in N/m) and its largest overlap ``largest`` (fraction of
    r_min); None when the time step is within the bound, or for a single sphere, whose
    contacts the bounds count without the overlap (one on a convex solid, one per wall
    axis)."""
    if time_step <= verified or spheres <= 1:
        return None
    said = []
    if "contacts" in exceeded:
        said.append(f"a sphere had {premises[0]:.2f} times the contacts the bound counts "
                    f"for it")
    if "geometric" in exceeded:
        said.append(f"the contact forces' geometric stiffness |F| / d reached "
                    f"{premises[1]:.3g} N/m, above the bound's")
    if "overlap" in exceeded:
        said.append("a surface overlap went past the one the surface contact assumes")
    return ("the contacts went past the time-step bound's assumptions ("
            + "".join(f"{cause}; " for cause in said)
            + f"overlaps up to {100 * largest:.1f} % of the smallest radius); for what the "
            f"run saw, the proven critical time step is {verified:.4g} s, below the run's "
            f"{time_step:.4g} s (a smaller run.safety or stiffer contacts keep a run "
            f"within it)")


def report_observed(summary: dict, simulation, observations: dict, spheres: int,
                    command: str) -> None:
    """Add ``critical_time_step_observed`` (:func:`verified_time_step`) to a run's
    ``summary``, which holds its ``largest_overlap``, and where the run's step is not
    within it (:func:`observed_warning`) a ``warnings`` entry, also printed to stderr as
    ``mesolab COMMAND: warning: ...``, and ``time_step_premises_exceeded``
    (:func:`exceeded_premises`)."""
    verified = verified_time_step(simulation, observations)
    summary["critical_time_step_observed"] = verified
    exceeded = ()
    if simulation.time_step > verified and spheres > 1:
        exceeded = tuple(exceeded_premises(simulation, observations))
    warning = observed_warning(summary["largest_overlap"], simulation.time_step, verified,
                               spheres, premises=observations.get("premises"),
                               exceeded=exceeded)
    if warning:
        summary["warnings"] = [warning]
        summary["time_step_premises_exceeded"] = list(exceeded)
        print(f"mesolab {command}: warning: {warning}", file=sys.stderr)
