"""The phases of a triaxial compression test (App. B, Fig. B.3) on a box of six walls.

Isotropic consolidation: the top wall is put on the settled packing and the four lateral
walls and the top wall are servo-controlled (:class:`mesolab.dem.StressController`) to
the confining pressure, the bottom wall held, until all six wall stresses (the bottom
one too: a packing in equilibrium) are within the tolerance. Shearing: the top wall
moves down at a constant strain rate while the lateral walls keep the confinement.

Stresses are compressive positive [Pa]: the axial stress ``s1`` is the mean of the top
and bottom walls' (their difference is the packing's inertia and weight), the lateral
stress ``s3`` the mean of the four lateral walls'. The deviator is ``s1 - s3``, the
mobilised friction angle ``asin((s1 - s3) / (s1 + s3))`` (Mohr-Coulomb, no cohesion),
the volumetric strain ``(V0 - V) / V0`` of the box (> 0: contraction).
"""

from __future__ import annotations

import math

import numpy as np

from mesolab.dem.state import SphereState

CURVE_HEADER = ("step", "axial_strain", "deviator_stress", "volumetric_strain",
                "lateral_stress", "kinetic_energy", "contacts")
CONSOLIDATION_HEADER = ("step", "lateral_stress", "axial_stress", "largest_error",
                        "kinetic_energy", "contacts")
LATERAL = (0, 1, 2, 3)
SERVO_CONSOLIDATION = (0, 1, 2, 3, 5)      # the bottom wall (4) is held
TOP, BOTTOM = 5, 4


def wall_stresses(state: SphereState) -> np.ndarray:
    """Mean normal stress on each wall [Pa], (6,), order :data:`mesolab.dem.WALL_NAMES`."""
    return np.array([state.wall_stress(wall) for wall in range(6)])


def principal_stresses(state: SphereState) -> tuple[float, float]:
    """Axial ``s1`` (top and bottom walls) and lateral ``s3`` (four walls) stress [Pa]."""
    stress = wall_stresses(state)
    return 0.5 * (stress[TOP] + stress[BOTTOM]), float(np.mean(stress[list(LATERAL)]))


def largest_error(state: SphereState, pressure: float) -> float:
    """Largest ``|sigma_wall - p| / p`` over the six walls."""
    return float(np.max(np.abs(wall_stresses(state) - pressure)) / pressure)


def consolidation_row(simulation, pressure: float) -> list[float]:
    """A row of ``consolidation.csv`` (:data:`CONSOLIDATION_HEADER`)."""
    state = simulation.state
    axial, lateral = principal_stresses(state)
    return [simulation.step, lateral, axial, largest_error(state, pressure),
            state.kinetic_energy(), state.active_contacts()]


def box_volume(state: SphereState) -> float:
    """Volume inside the six walls [m^3]."""
    return float(np.prod(state.box_extent()))


def curve_row(simulation, height0: float, volume0: float) -> list[float]:
    """A row of the triaxial ``curve.csv`` (:data:`CURVE_HEADER`)."""
    state = simulation.state
    height = float(state.wall_position[TOP] - state.wall_position[BOTTOM])
    axial, lateral = principal_stresses(state)
    return [simulation.step, (height0 - height) / height0, axial - lateral,
            (volume0 - box_volume(state)) / volume0, lateral, state.kinetic_energy(),
            state.active_contacts()]


def start_consolidation(state: SphereState, law, controller, scenario,
                        pressure: float | None = None) -> None:
    """Top wall on the packing, the consolidation's contact friction, servo on to
    ``pressure`` [Pa] (default: the scenario's confining pressure)."""
    state.wall_position[TOP] = state.top()
    state.wall_velocity[:] = 0.0
    law.friction_angle = friction_angles(scenario)[0]
    controller.hold(SERVO_CONSOLIDATION, scenario.test.confining_pressure
                    if pressure is None else pressure)


def friction_angles(scenario) -> tuple[float, float]:
    """Contact friction angles of consolidation and shearing [degrees]: a lower one
    while consolidating gives a denser packing (YADE's triaxial scripts do the same)."""
    test, shear = scenario.test, scenario.material.friction_angle
    return (shear if test.consolidation_friction_angle is None
            else test.consolidation_friction_angle), shear


def start_shear(state: SphereState, law, controller, scenario) -> tuple[float, float]:
    """Release the top wall and drive it down at the strain rate; the lateral walls
    stay servoed. Returns the initial height [m] and box volume [m^3]."""
    law.friction_angle = friction_angles(scenario)[1]
    controller.release([TOP])
    height0 = float(state.wall_position[TOP] - state.wall_position[BOTTOM])
    state.wall_velocity[TOP] = -scenario.test.strain_rate * height0
    return height0, box_volume(state)


def summarise(curve: np.ndarray) -> dict:
    """Peak deviator stress, the axial strain at it and the mobilised friction angle."""
    if not len(curve):
        return {}
    peak = int(np.argmax(curve[:, 2]))
    deviator, lateral = float(curve[peak, 2]), float(curve[peak, 4])
    axial = lateral + deviator
    sine = deviator / (axial + lateral) if axial + lateral > 0 else math.nan
    return {"peak_deviator_stress": deviator,
            "axial_strain_at_peak": float(curve[peak, 1]),
            "lateral_stress_at_peak": lateral,
            "peak_friction_angle": math.degrees(math.asin(sine)),
            "volumetric_strain_at_peak": float(curve[peak, 3]),
            "final_deviator_stress": float(curve[-1, 2]),
            "final_axial_strain": float(curve[-1, 1]),
            "final_volumetric_strain": float(curve[-1, 3]),
            "lateral_stress_range": [float(curve[1:, 4].min()), float(curve[1:, 4].max())]
            if len(curve) > 1 else None}
