"""Uniaxial tension of a bonded sphere specimen (thesis Sect. 2.1, Figs. 2.3-2.4).

A consolidated packing (:mod:`mesolab.dem.triaxial`'s isotropic consolidation) is bonded
in the state it is in: every pair within the interaction range gets a Donzé-Hentz bond
whose equilibrium distance is its distance then, the tangential histories and the
velocities are zeroed, so the bonded specimen is stress-free and at rest. The walls are
removed; the spheres whose centres lie within a layer at the bottom and at the top are
*gripped* (fixed, moved at prescribed velocities: the bottom ones held, the top ones
pulled up at the strain rate times the specimen height), the rest are free (no lateral
walls). Bonds carry tension up to F_n^min (Fig. 2.4) and break for good beyond it,
giving the brittle fracture of the thesis's concrete.

Measures (tension positive): the grip force is the mean of the bottom grip's pull and
the top grip's, ``(sum_bottom F_z - sum_top F_z) / 2`` over the forces the free spheres
exert on the gripped ones (their difference is the specimen's inertia); the stress is it
over the specimen's cross-section at bonding (the consolidated box's footprint, a
nominal stress); the strain is the grips' separation change over the specimen height at
bonding. Bonds broken between two records are logged with the record's step and the
midpoint of their spheres (``broken.csv``), from which :func:`summarise` measures the
crack band.
"""

from __future__ import annotations

import numpy as np

from mesolab.dem import _kernels
from mesolab.dem.contacts import bond_pairs, rebuild_contacts
from mesolab.dem.state import SphereState
from mesolab.errors import InputError

CURVE_HEADER = ("step", "strain", "stress", "broken_bonds", "kinetic_energy")
BROKEN_HEADER = ("step", "sphere_i", "sphere_j", "x", "y", "z")
TOP, BOTTOM = 5, 4
#: half-width of the crack band in mean sphere diameters (a band 3 diameters wide)
BAND_HALF_WIDTH = 1.5


def _keys(pair: np.ndarray, count: int) -> np.ndarray:
    return pair[:, 0].astype(np.int64) * count + pair[:, 1]


class Grips:
    """The gripped layers and the bond ledger of a tension test (arrays only).

    Attributes
    ----------
    bottom, top : (b,), (t,) int64
        Indices of the gripped spheres: the held ones and the moved ones (in three-point
        bending, :mod:`mesolab.dem.bending`, the supports and the loading point).
    area : float, m^2
        Cross-section of the specimen at bonding (1 in bending: :meth:`stress` is then
        the force).
    length : float, m
        Specimen height at bonding (the strain's gauge length; the span in bending).
    separation : float, m
        Mean height of the top grip's centres minus the bottom grip's, at bonding.
    direction : float
        +1 when the top grip is pulled up (tension), -1 when pushed down (bending).
    bond_key : (k,) int64
        The bonds made, as sorted keys ``i * n + j``.
    intact : (k,) bool
        Which of them were intact at the last :meth:`newly_broken`.
    """

    def __init__(self, bottom=(), top=(), area: float = 1.0, length: float = 1.0,
                 separation: float = 0.0, bond_key=(), intact=(), direction: float = 1.0):
        self.bottom = np.asarray(bottom, np.int64)
        self.top = np.asarray(top, np.int64)
        self.area = float(area)
        self.length = float(length)
        self.separation = float(separation)
        self.bond_key = np.asarray(bond_key, np.int64)
        self.intact = np.asarray(intact, bool)
        self.direction = float(direction)

    @classmethod
    def grip(cls, state: SphereState, layer: float, lower: float, upper: float,
             area: float) -> Grips:
        """Grip the spheres with centres within ``layer`` [m] of ``lower`` / ``upper``.

        ``lower`` and ``upper`` are the specimen's bottom and top [m], ``area`` its
        cross-section [m^2]. The gripped spheres are fixed at rest; the bonds intact now
        are the ledger's. InputError (naming ``test.grip_layer``) when a layer is empty
        or the two layers meet.
        """
        length = upper - lower
        if not 0 < layer < 0.5 * length:
            raise InputError(f"test.grip_layer must be > 0 m and below half the specimen "
                             f"height {0.5 * length:.6g} m (got {layer})")
        height = state.position[:, 2]
        bottom = np.flatnonzero(height < lower + layer)
        top = np.flatnonzero(height > upper - layer)
        if bottom.size == 0 or top.size == 0:
            raise InputError(f"test.grip_layer {layer} m grips no sphere at the "
                             f"{'bottom' if bottom.size == 0 else 'top'}; make it thicker")
        return cls.hold(state, bottom, top, area, length)

    @classmethod
    def hold(cls, state: SphereState, bottom, top, area: float, length: float,
             direction: float = 1.0) -> Grips:
        """Fix the spheres ``bottom`` and ``top`` (index arrays) at rest; the bonds
        intact now are the ledger's."""
        bottom = np.asarray(bottom, np.int64)
        top = np.asarray(top, np.int64)
        for group in (bottom, top):
            state.fixed[group] = True
            state.velocity[group] = 0.0
            state.angular_velocity[group] = 0.0
        height = state.position[:, 2]
        bond_key = _keys(state.pair[state.bonded], state.count)
        separation = float(np.mean(height[top]) - np.mean(height[bottom]))
        return cls(bottom, top, area, length, separation, bond_key,
                   np.ones(bond_key.shape[0], bool), direction)

    def pull(self, state: SphereState, speed: float) -> None:
        """Move the top grip at ``speed`` [m/s] along ``direction`` (the bottom one stays
        held)."""
        state.velocity[self.top] = (0.0, 0.0, self.direction * float(speed))

    def force(self, state: SphereState) -> float:
        """Grip force [N] resisting the motion: the mean of the specimen's pull (tension)
        or push (bending) on the two grips."""
        return 0.5 * self.direction * float(np.sum(state.force[self.bottom, 2]) -
                                            np.sum(state.force[self.top, 2]))

    def stress(self, state: SphereState) -> float:
        """Nominal tensile stress [Pa]: :meth:`force` over the cross-section."""
        return self.force(state) / self.area

    def displacement(self, state: SphereState) -> float:
        """Travel of the top grip relative to the bottom one along ``direction`` [m]."""
        height = state.position[:, 2]
        separation = float(np.mean(height[self.top]) - np.mean(height[self.bottom]))
        return self.direction * (separation - self.separation)

    def strain(self, state: SphereState) -> float:
        """:meth:`displacement` over ``length`` (tension: > 0 is extension)."""
        return self.displacement(state) / self.length

    def newly_broken(self, state: SphereState, step: int) -> np.ndarray:
        """Rows ``step, i, j, x, y, z`` [m] of the bonds that broke since the last call.

        The position is the midpoint of the pair's centres now; the step is the record's
        (a bond broke at most one record interval earlier).
        """
        current = _keys(state.pair[state.bonded], state.count)
        intact = _kernels.match_keys(current, self.bond_key) >= 0
        broken = np.flatnonzero(self.intact & ~intact)
        self.intact = intact
        first = self.bond_key[broken] // state.count
        second = self.bond_key[broken] % state.count
        middle = 0.5 * (state.position[first] + state.position[second])
        return np.column_stack([np.full(broken.size, float(step)), first, second, middle])

    def arrays(self) -> dict[str, np.ndarray]:
        """Everything a checkpoint needs."""
        return {"bottom": self.bottom, "top": self.top, "area": np.asarray(self.area),
                "length": np.asarray(self.length),
                "separation": np.asarray(self.separation), "bond_key": self.bond_key,
                "intact": self.intact, "direction": np.asarray(self.direction)}

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray]) -> Grips:
        """The grips saved by :meth:`arrays`."""
        return cls(arrays["bottom"], arrays["top"], float(arrays["area"]),
                   float(arrays["length"]), float(arrays["separation"]),
                   arrays["bond_key"], arrays["intact"], float(arrays["direction"]))


def bond_specimen(state: SphereState, interaction_range: float, margin: float) -> int:
    """Bond the packing at rest and remove the walls; returns the bonds made.

    Velocities and tangential histories are zeroed first and every bond's equilibrium
    distance is its distance now (:func:`mesolab.dem.bond_pairs`), so no force acts:
    the specimen neither springs back when the walls go nor starts with shear forces.
    """
    state.velocity[:] = 0.0
    state.angular_velocity[:] = 0.0
    state.force[:] = 0.0               # what the first record sees: no force acts
    state.torque[:] = 0.0
    state.shear[:] = 0.0
    state.wall_active[:] = False
    state.wall_velocity[:] = 0.0
    rebuild_contacts(state, margin)          # drops the wall contacts
    return bond_pairs(state, interaction_range, margin)


def start(state: SphereState, law, controller, scenario, margin: float) -> tuple[Grips, int]:
    """End of consolidation: bond, release the walls, grip and start pulling.

    The contact friction returns to the material's, the servo lets go of every wall.
    Returns the grips and the number of bonds made.
    """
    law.friction_angle = scenario.material.friction_angle
    controller.release(range(6))
    lower, upper = float(state.wall_position[BOTTOM]), float(state.wall_position[TOP])
    area = float(np.prod(state.box_extent()[:2]))
    bonds = bond_specimen(state, scenario.material.interaction_range, margin)
    if bonds == 0:
        raise InputError("material.interaction_range bonds no pair of the consolidated "
                         "packing (got no bond); raise it or the consolidation_pressure")
    grips = Grips.grip(state, scenario.test.grip_layer, lower, upper, area)
    grips.pull(state, scenario.test.strain_rate * grips.length)
    return grips, bonds


def curve_row(simulation, grips: Grips, bonds: int) -> list[float]:
    """A row of the tension ``curve.csv`` (:data:`CURVE_HEADER`)."""
    state = simulation.state
    return [simulation.step, grips.strain(state), grips.stress(state),
            bonds - int(state.bonded.sum()), state.kinetic_energy()]


def _elastic_modulus(curve: np.ndarray) -> float | None:
    """Slope through the origin of stress against strain before the first broken bond."""
    elastic = curve[(curve[:, 3] == 0) & (curve[:, 1] > 0)]
    if len(elastic) < 2:
        return None
    return float(np.dot(elastic[:, 1], elastic[:, 2]) / np.dot(elastic[:, 1], elastic[:, 1]))


def summarise(curve: np.ndarray, broken: np.ndarray, diameter: float) -> dict:
    """Peak, elastic modulus, brittleness and the crack band of a tension curve.

    Parameters
    ----------
    curve : (rows, 5) float
        :data:`CURVE_HEADER` rows.
    broken : (k, 6) float
        :data:`BROKEN_HEADER` rows.
    diameter : float, m
        Mean sphere diameter: the crack band is ``2 BAND_HALF_WIDTH`` diameters wide.

    Returns
    -------
    dict
        ``peak_stress`` [Pa], ``strain_at_peak``, ``young_modulus`` [Pa] (fitted before
        the first broken bond), ``strain_at_first_break``, ``broken_before_peak``,
        ``stress_after_peak_fraction`` (final stress / peak),
        ``softening_strain_to_20_percent`` (strain past the peak until the stress is
        below 20 % of it; None if never), and from the bonds broken after the peak:
        ``crack_height`` (their median height [m]), ``crack_spread`` (interquartile
        range of their heights [m]) and ``crack_band_share`` (share within
        ``BAND_HALF_WIDTH`` diameters of the median).
    """
    if not len(curve):
        return {}
    peak = int(np.argmax(curve[:, 2]))
    peak_stress, peak_strain = float(curve[peak, 2]), float(curve[peak, 1])
    first = np.flatnonzero(curve[:, 3] > 0)
    after = np.flatnonzero((np.arange(len(curve)) > peak) & (curve[:, 2] < 0.2 * peak_stress))
    summary = {"peak_stress": peak_stress, "strain_at_peak": peak_strain,
               "young_modulus": _elastic_modulus(curve),
               "strain_at_first_break": float(curve[first[0], 1]) if first.size else None,
               "broken_before_peak": int(curve[peak, 3]),
               "final_stress": float(curve[-1, 2]), "final_strain": float(curve[-1, 1]),
               "stress_after_peak_fraction": float(curve[-1, 2]) / peak_stress
               if peak_stress > 0 else None,
               "softening_strain_to_20_percent": float(curve[after[0], 1]) - peak_strain
               if after.size else None}
    late = broken[broken[:, 0] > curve[peak, 0], 5] if len(broken) else np.zeros(0)
    if late.size:
        median = float(np.median(late))
        quartiles = np.percentile(late, [25.0, 75.0])
        summary.update({
            "crack_height": median, "crack_spread": float(quartiles[1] - quartiles[0]),
            "crack_band_share": float(np.mean(np.abs(late - median)
                                              <= BAND_HALF_WIDTH * diameter)),
            "crack_band_width": 2.0 * BAND_HALF_WIDTH * diameter})
    else:
        summary.update({"crack_height": None, "crack_spread": None,
                        "crack_band_share": None, "crack_band_width": None})
    return summary


def servo_speed(scenario, radius_min: float, time_step: float) -> float:
    """Largest consolidation servo speed [m/s]: ``test.servo_max_velocity`` or a wall
    moving at most a hundredth of the smallest radius per step (consolidation must not
    wait on the pull rate, which is slow for a brittle specimen)."""
    given = scenario.test.servo_max_velocity
    return float(given) if given is not None else 0.01 * radius_min / time_step


__all__ = ["BROKEN_HEADER", "CURVE_HEADER", "Grips", "bond_specimen", "curve_row",
           "servo_speed", "start", "summarise"]
