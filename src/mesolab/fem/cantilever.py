"""The cantilever test: a beam clamped at one end sags under its own weight, damped to rest.

The beam lies along x; every node of its face ``x = min`` is held (all components), the
rest is free. Gravity ``g`` (perpendicular to x) acts from the first step, and
mass-proportional damping brings the beam to rest; at rest the damping force vanishes,
so the final state is the static solution ``K u = f`` of the mesh.

**Reference.** The tip deflection of a cantilever under a uniform load ``q = rho g A``
per unit length, with Timoshenko's shear correction:

    w = q L^4 / (8 E I) + q L^2 / (2 kappa G A),

the first term Euler-Bernoulli's, ``G = E / (2 (1 + nu))``, ``kappa = 10 (1 + nu) /
(12 + 11 nu)`` (Cowper's value for a rectangle; other sections use it too, a change of a
few percent of the shear term, itself ~1 % at L / H = 10). I is the section's second
moment about the axis normal to the load, computed exactly from the tetrahedra, so a
load along y and z is the sum of the two bendings. The measured deflection is the mean
displacement of the free end's face along ``g``.

**Locking.** Linear tetrahedra represent bending by a strain constant per element and
carry a spurious shear energy: a coarse mesh is much too stiff (one cell through the
height: ~25 % of the deflection). The excess stiffness falls as h^2, so
``w_ref / w_h - 1`` drops about fourfold per halving of h; the tests check that
convergence and the extrapolated limit.

**Damping.** ``alpha = 2 omega_1`` by default, with omega_1 = 1.8751^2 sqrt(E I / (rho
A)) / L^2 the first bending frequency of the slenderer axis: that mode is critically
damped, and every underdamped mode decays as ``exp(-alpha t / 2) = exp(-omega_1 t)``.
The default run lasts 2 periods of that mode, which leaves ``exp(-4 pi) ~ 4e-6`` of the
initial transient; the summary's ``settling`` reports the change of the deflection
over the run's last tenth.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from mesolab.errors import InputError
from mesolab.fem.engines import CentralDifference, Gravity, InternalForce, PrescribedMotion
from mesolab.fem.mesh import TetraMesh
from mesolab.fem.setups import prism_faces, section_properties
from mesolab.fem.state import ElasticState, elastic_state, kinetic_energy

#: lambda_1 L of the first bending mode of a clamped-free beam (cos x cosh x = -1)
FIRST_MODE = 1.8751040687119611
#: default run time, in periods of the first bending mode
DEFAULT_PERIODS = 2.0


def shear_coefficient(poisson_ratio: float) -> float:
    """Timoshenko's kappa of a rectangular section, 10 (1 + nu) / (12 + 11 nu) (Cowper)."""
    return 10.0 * (1.0 + poisson_ratio) / (12.0 + 11.0 * poisson_ratio)


def tip_deflection(load_per_length: float, length: float, young_modulus: float,
                   poisson_ratio: float, second_moment: float, area: float,
                   shear: bool = True) -> float:
    """Tip deflection [m] of a cantilever under a uniform load q [N/m] along one axis:
    ``q L^4 / (8 E I)`` (Euler-Bernoulli) plus, with ``shear``, ``q L^2 / (2 kappa G A)``
    (Timoshenko)."""
    bending = load_per_length * length**4 / (8.0 * young_modulus * second_moment)
    if not shear:
        return bending
    shear_modulus = young_modulus / (2.0 * (1.0 + poisson_ratio))
    return bending + load_per_length * length**2 / (
        2.0 * shear_coefficient(poisson_ratio) * shear_modulus * area)


def first_bending_frequency(length: float, young_modulus: float, density: float,
                            second_moment: float, area: float) -> float:
    """omega_1 = 1.8751^2 sqrt(E I / (rho A)) / L^2 [rad/s] of a clamped-free beam."""
    return FIRST_MODE**2 * math.sqrt(young_modulus * second_moment / (density * area)) / length**2


@dataclasses.dataclass
class Cantilever:
    """A clamped beam under gravity: state, engines, tip nodes and the references.

    Attributes
    ----------
    state : ElasticState
    engines : list of Engine
        InternalForce, Gravity, PrescribedMotion (the clamp), CentralDifference.
    length, area : float
        L [m] and A [m^2].
    second_moments : (2,) float
        I_y = int z^2 dA and I_z = int y^2 dA [m^4].
    gravity : (3,) float
        g [m/s^2], with g_x = 0.
    tip : int array
        Nodes of the free end's face.
    duration : float
        Run time [s].
    mass_damping : float
        alpha [1/s] of the CentralDifference engine.
    omega : float
        omega_1 [rad/s] of the slenderer axis.
    """

    state: ElasticState
    engines: list
    length: float
    area: float
    second_moments: np.ndarray
    gravity: np.ndarray
    tip: np.ndarray
    duration: float
    mass_damping: float
    omega: float

    header = ("time", "tip_deflection", "kinetic_energy")
    #: default number of curve rows
    records = 200

    @property
    def direction(self) -> np.ndarray:
        """Unit vector of g."""
        return self.gravity / np.linalg.norm(self.gravity)

    def deflection(self, state: ElasticState | None = None) -> float:
        """Mean displacement of the free end's face along g [m]."""
        state = self.state if state is None else state
        return float(state.displacement[self.tip].mean(axis=0) @ self.direction)

    def reference(self, shear: bool = True) -> float:
        """Timoshenko's (``shear``) or Euler-Bernoulli's tip deflection along g [m]: the
        load's y and z parts bend about z and y, each with its own I."""
        state = self.state
        total = np.zeros(3)
        for axis, moment in ((1, self.second_moments[1]), (2, self.second_moments[0])):
            load = state.density * self.gravity[axis] * self.area
            total[axis] = tip_deflection(load, self.length, state.young_modulus,
                                         state.poisson_ratio, moment, self.area, shear)
        return float(total @ self.direction)

    def record(self, simulation) -> tuple[float, float, float]:
        """(time [s], tip deflection [m], kinetic energy [J]) now."""
        return simulation.time, self.deflection(), kinetic_energy(self.state)

    def results(self, curve: np.ndarray, time_step: float) -> dict:
        """Tip deflection against the beam theories, and how well the beam came to rest."""
        curve = np.asarray(curve, dtype=np.float64).reshape(-1, 4)
        deflection = float(curve[-1, 2])
        timoshenko, euler = self.reference(True), self.reference(False)
        # the change over the run's last tenth: a measure of the remaining transient
        late = curve[curve[:, 1] >= 0.9 * curve[-1, 1], 2]
        settling = float(abs(late[-1] - late[0]) / abs(late[-1])) if late[-1] != 0 else float("nan")
        return {
            "tip_deflection": deflection,
            "timoshenko_deflection": timoshenko,
            "euler_bernoulli_deflection": euler,
            "relative_error": deflection / timoshenko - 1.0,
            "relative_error_euler_bernoulli": deflection / euler - 1.0,
            "length": self.length,
            "area": self.area,
            "second_moments": self.second_moments.tolist(),
            "shear_coefficient": shear_coefficient(self.state.poisson_ratio),
            "first_bending_frequency": self.omega / (2.0 * math.pi),
            "mass_damping": self.mass_damping,
            "settling": settling,
            "final_kinetic_energy": float(curve[-1, 3]),
            "peak_kinetic_energy": float(curve[:, 3].max()),
        }

    def plot(self, path, curve: np.ndarray) -> None:
        """Tip deflection against time, with the Timoshenko value (``curve.png``)."""
        from mesolab.record.plots import plot_curves

        curve = np.asarray(curve, dtype=np.float64).reshape(-1, 4)
        plot_curves(path, curve[:, 1] * 1e3, {"tip, mean of the face": curve[:, 2]},
                    f"cantilever under gravity, {self.state.elements} tetrahedra",
                    "time [ms]", "tip deflection along g [mm]", scale=1e3,
                    reference=("Timoshenko", self.reference(True)), zero_line=False)

    @staticmethod
    def headline(summary: dict) -> str:
        """One line for the command line."""
        return (f"tip deflection {summary['tip_deflection']:.6g} m against Timoshenko's "
                f"{summary['timoshenko_deflection']:.6g} m ({summary['relative_error']:+.2%})")


def cantilever(mesh: TetraMesh, young_modulus: float, poisson_ratio: float, density: float,
               gravity=(0.0, 0.0, -9.81), periods: float = DEFAULT_PERIODS,
               mass_damping: float | None = None, local_damping: float = 0.0) -> Cantilever:
    """Set up the cantilever test (see the module docstring).

    Parameters
    ----------
    mesh : TetraMesh
        A prism along x; the face x = min is clamped.
    young_modulus, poisson_ratio, density : float
        E [Pa], nu [-], rho [kg/m^3].
    gravity : sequence of 3 float
        g [m/s^2], nonzero and perpendicular to the beam (g_x = 0).
    periods : float
        Run time in periods 2 pi / omega_1 of the first bending mode (> 0).
    mass_damping : float, optional
        alpha [1/s]; default 2 omega_1 (the first mode critically damped).
    local_damping : float
        Cundall's beta of :class:`CentralDifference` (0 by default).
    """
    gravity = np.asarray(gravity, dtype=np.float64)
    if gravity.shape != (3,) or not np.all(np.isfinite(gravity)):
        raise InputError(f"test.gravity must be 3 finite numbers in m/s^2 (got {gravity.tolist()})")
    if gravity[0] != 0 or not np.any(gravity[1:] != 0):
        raise InputError("test.gravity must be nonzero and perpendicular to the beam axis x "
                         f"(g_x = 0) for the cantilever (got {gravity.tolist()})")
    if not (math.isfinite(periods) and periods > 0):
        raise InputError(f"test.periods must be > 0 (got {periods!r})")
    state = elastic_state(mesh, young_modulus, poisson_ratio, density)
    low, high, tolerance, faces = prism_faces(state, "the cantilever")
    length = float(high[0] - low[0])
    area, second_y, second_z = section_properties(state, length)
    omega = first_bending_frequency(length, young_modulus, density, min(second_y, second_z), area)
    if mass_damping is None:
        mass_damping = 2.0 * omega
    constrained = np.zeros((state.nodes, 3), bool)
    constrained[faces[0][0]] = True
    engines = [InternalForce(), Gravity(gravity),
               PrescribedMotion(constrained, np.zeros((state.nodes, 3))),
               CentralDifference(mass_damping=mass_damping, local_damping=local_damping)]
    return Cantilever(
        state=state, engines=engines, length=length, area=area,
        second_moments=np.array([second_y, second_z]), gravity=gravity, tip=faces[0][1],
        duration=periods * 2.0 * math.pi / omega, mass_damping=float(mass_damping), omega=omega)
