"""Test setups of the FEM package: the beam in uniaxial extension of Fig. B.5, and the
helpers the other setups share (:mod:`.wave`: a stress pulse along a bar;
:mod:`.cantilever`: a beam bending under its own weight).

Every setup object offers what :mod:`.runner` needs: ``state``, ``engines``,
``duration`` [s], ``header`` (the curve.csv columns after ``step``), ``records`` (the
default number of curve rows), ``record(simulation)``
(one curve row), ``results(curve, time_step)`` (its summary.json entries),
``plot(path, curve)`` and ``headline(summary)`` (the command line's one-line report).

The beam lies along x. Its end face ``x = min`` is held axially only (u_x = 0), one of
its nodes is pinned (all components) and a second node of the face, on the same z,
is held in z: that removes the six rigid motions and nothing else, so the beam
contracts laterally without restraint. The face ``x = max`` is pulled along x at a
velocity ramped up from zero and then constant, slow against the beam's wave
transit, with damping to keep the response quasi-static. The stress field of
this test is uniform, which constant-strain tetrahedra reproduce exactly, so the
measured E and nu equal the input up to inertia.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from mesolab.errors import InputError
from mesolab.fem.engines import CentralDifference, Gravity, InternalForce, PrescribedMotion
from mesolab.fem.mesh import TetraMesh
from mesolab.fem.state import ElasticState, elastic_state

#: the default loading lasts this many periods 4 L / c_0 of the beam's first axial mode
DEFAULT_PERIODS = 20.0


@dataclasses.dataclass
class UniaxialExtension:
    """A beam ready to be pulled: its state, engines and the measured nodes.

    Attributes
    ----------
    state : ElasticState
    engines : list of Engine
        InternalForce, [Gravity], PrescribedMotion, CentralDifference.
    length, area : float
        Beam length along x [m] and cross-section (volume / length) [m^2].
    widths : (2,) float
        Extent along y and z [m].
    pulled, y_faces, z_faces : int arrays
        Nodes of the pulled face; of the faces y = min, max (2 arrays); z = min, max.
    velocity : float
        Final velocity of the pulled face [m/s].
    loading_time, ramp_time : float
        Time to reach the target strain, and of the velocity ramp [s].
    """

    state: ElasticState
    engines: list
    length: float
    area: float
    widths: np.ndarray
    pulled: np.ndarray
    y_faces: tuple
    z_faces: tuple
    velocity: float
    loading_time: float
    ramp_time: float
    strain: float
    fit_from_strain: float

    header = ("strain", "stress", "lateral_strain")
    #: default number of curve rows
    records = 200

    @property
    def duration(self) -> float:
        """Run time [s]: the loading time."""
        return self.loading_time

    def record(self, simulation) -> tuple[float, float, float]:
        """One curve row after ``step``: :meth:`measure` of the state now."""
        return self.measure()

    def results(self, curve: np.ndarray, time_step: float) -> dict:
        """Final point and fitted E, nu of a recorded ``step,strain,stress,lateral`` curve."""
        curve = np.asarray(curve, dtype=np.float64).reshape(-1, 4)
        young, poisson = fit_elastic(curve, self.fit_from_strain)
        state = self.state
        return {
            "loading_time": self.loading_time,
            "strain_rate": abs(self.strain) / self.loading_time,
            "final_strain": float(curve[-1, 1]),
            "final_stress": float(curve[-1, 2]),
            "young_modulus": young,
            "poisson_ratio": poisson,
            "young_modulus_relative_error": young / state.young_modulus - 1.0,
            "poisson_ratio_error": poisson - state.poisson_ratio,
            "fitted_from_strain": self.fit_from_strain,
        }

    def plot(self, path, curve: np.ndarray) -> None:
        """The stress-strain curve (``curve.png``)."""
        from mesolab.record.plots import plot_curve

        curve = np.asarray(curve, dtype=np.float64).reshape(-1, 4)
        plot_curve(path, curve[:, 1], curve[:, 2],
                   title=f"uniaxial extension, {self.state.elements} tetrahedra")

    @staticmethod
    def headline(summary: dict) -> str:
        """One line for the command line."""
        return (f"E = {summary['young_modulus']:.6g} Pa, "
                f"nu = {summary['poisson_ratio']:.4f}")

    def measure(self, state: ElasticState | None = None) -> tuple[float, float, float]:
        """(axial strain, axial stress [Pa], lateral strain) of the beam now.

        Strain: mean u_x of the pulled face / L (the held face has u_x = 0); stress:
        the supports' x force on the pulled face / area; lateral strain: the mean of
        the changes of width along y and z, each from the mean displacement of the two
        opposite faces.
        """
        state = self.state if state is None else state
        u = state.displacement
        strain = float(u[self.pulled, 0].mean()) / self.length
        stress = float(state.reaction[self.pulled, 0].sum()) / self.area
        lateral_y = (u[self.y_faces[1], 1].mean() - u[self.y_faces[0], 1].mean()) / self.widths[0]
        lateral_z = (u[self.z_faces[1], 2].mean() - u[self.z_faces[0], 2].mean()) / self.widths[1]
        return strain, stress, float(0.5 * (lateral_y + lateral_z))


def first_axial_period(length: float, young_modulus: float, density: float) -> float:
    """Period 4 L / c_0 of the first axial mode of a held-free bar [s], c_0 = sqrt(E/rho)."""
    return 4.0 * length / math.sqrt(young_modulus / density)


def uniaxial_extension(mesh: TetraMesh, young_modulus: float, poisson_ratio: float,
                       density: float, strain: float = 1e-3, strain_rate: float | None = None,
                       ramp_fraction: float = 0.1, mass_damping: float = 0.0,
                       local_damping: float = 0.3, gravity=None) -> UniaxialExtension:
    """Set up the uniaxial extension (or, with ``strain < 0``, compression) of Fig. B.5.

    Parameters
    ----------
    mesh : TetraMesh
        A prism along x (its end faces are the planes x = min and x = max).
    young_modulus, poisson_ratio, density : float
        E [Pa], nu [-], rho [kg/m^3].
    strain : float
        Target axial strain (0 < |strain| <= 0.05, small strain).
    strain_rate : float, optional
        |d strain / dt| after the ramp [1/s]; default: loading over
        :data:`DEFAULT_PERIODS` periods of the first axial mode.
    ramp_fraction : float
        Fraction of the loading time over which the velocity grows from 0 (0 <= f < 1).
    mass_damping, local_damping : float
        Damping of :class:`CentralDifference`.
    gravity : sequence of 3 float, optional
        Acceleration [m/s^2] of a :class:`Gravity` engine.
    """
    if not (math.isfinite(strain) and 0 < abs(strain) <= 0.05):
        raise InputError(f"test.strain must be nonzero with |strain| <= 0.05 (got {strain!r})")
    if strain_rate is not None and not (math.isfinite(strain_rate) and strain_rate > 0):
        raise InputError(f"test.strain_rate must be > 0 1/s (got {strain_rate!r})")
    if not 0 <= ramp_fraction < 1:
        raise InputError(f"test.ramp_fraction must be in [0, 1) (got {ramp_fraction!r})")
    state = elastic_state(mesh, young_modulus, poisson_ratio, density)
    x = state.initial_position
    low, high, tolerance, faces = prism_faces(state, "uniaxial_extension")
    length = float(high[0] - low[0])
    held, pulled = faces[0]
    # pin the face's node of smallest y + z (a corner of a box); hold in z the node of
    # the same z farthest along y, which blocks the rotation about x but not the
    # contraction (it moves along y only)
    pin = held[np.argmin(x[held, 1] + x[held, 2])]
    same_z = held[np.abs(x[held, 2] - x[pin, 2]) <= tolerance]
    partner = same_z[np.argmax(x[same_z, 1])]
    if partner == pin:
        raise InputError("mesh has no second node on the face x = min at the height of its "
                         "corner node; uniaxial_extension cannot block the rotation about x")
    constrained = np.zeros((state.nodes, 3), bool)
    constrained[held, 0] = True
    constrained[pin] = True
    constrained[partner, 2] = True
    constrained[pulled, 0] = True
    period = first_axial_period(length, young_modulus, density)
    if strain_rate is None:
        loading_time = DEFAULT_PERIODS * period
    else:
        loading_time = abs(strain) / strain_rate
    # a linear ramp over a fraction f of the time covers half the distance it would
    # at full speed, so the final velocity is raised to arrive at the target in time
    velocity = strain * length / (loading_time * (1.0 - 0.5 * ramp_fraction))
    target = np.zeros((state.nodes, 3))
    target[pulled, 0] = velocity
    ramp_time = ramp_fraction * loading_time
    # the ramp covers the strain fraction f / (2 - f); fit past it, and past 1/4
    ramp_strain = ramp_fraction / (2.0 - ramp_fraction)
    fit_from = strain * min(0.9, max(0.25, 2.0 * ramp_strain))
    engines = [InternalForce()]
    if gravity is not None and np.any(np.asarray(gravity, dtype=float) != 0):
        engines.append(Gravity(gravity))
    engines += [PrescribedMotion(constrained, target, ramp_time),
                CentralDifference(mass_damping=mass_damping, local_damping=local_damping)]
    return UniaxialExtension(
        state=state, engines=engines, length=length, area=float(state.volume.sum()) / length,
        widths=(high - low)[1:], pulled=pulled, y_faces=faces[1], z_faces=faces[2],
        velocity=velocity, loading_time=loading_time, ramp_time=ramp_time, strain=float(strain),
        fit_from_strain=float(fit_from))


def prism_faces(state: ElasticState, setup: str):
    """Bounding box (low, high (3,) [m]), a position tolerance [m] and the nodes on the
    six faces ``[(x = min, x = max), (y...), (z...)]`` of a prism; InputError naming
    ``setup`` if a face holds fewer than 3 nodes."""
    x = state.initial_position
    low, high = x.min(axis=0), x.max(axis=0)
    tolerance = 1e-9 * float(np.max(high - low))
    faces = [(np.flatnonzero(np.abs(x[:, axis] - low[axis]) <= tolerance),
              np.flatnonzero(np.abs(x[:, axis] - high[axis]) <= tolerance)) for axis in range(3)]
    for axis, pair in enumerate(faces):
        for side, nodes in zip(("min", "max"), pair, strict=True):
            if nodes.size < 3:
                raise InputError(f"mesh has only {nodes.size} nodes on its face "
                                 f"{'xyz'[axis]} = {side}; {setup} needs a prism")
    return low, high, tolerance, faces


def section_properties(state: ElasticState, length: float) -> tuple[float, float, float]:
    """Area A [m^2] and second moments I_y = int z^2 dA, I_z = int y^2 dA [m^4] of a prism
    along x, about its centroid, from the exact volume integrals of the tetrahedra
    (``int_tet z^2 dV = V / 20 (sum z_a^2 + (sum z_a)^2)``) divided by the length."""
    corners = state.initial_position[state.tetrahedra]          # (m, 4, 3)
    volume = state.volume
    total = float(volume.sum())
    centroid = np.einsum("e,ei->i", volume, corners.mean(axis=1)) / total
    relative = corners - centroid
    second = volume[:, None] / 20.0 * ((relative**2).sum(axis=1) + relative.sum(axis=1) ** 2)
    moments = second.sum(axis=0) / length                       # int x_i^2 dA per axis
    return total / length, float(moments[2]), float(moments[1])



def fit_elastic(curve: np.ndarray, after_strain: float) -> tuple[float, float]:
    """Young's modulus and Poisson's ratio fitted on a ``step,strain,stress,lateral``
    curve (rows, shape (k, 4)): least-squares slopes of stress and of -lateral strain
    against strain, over the rows with |strain| >= |after_strain| (past the ramp's
    transient). NaN when fewer than 3 rows qualify."""
    curve = np.asarray(curve, dtype=np.float64).reshape(-1, 4)
    use = np.abs(curve[:, 1]) >= abs(after_strain)
    if np.count_nonzero(use) < 3 or np.ptp(curve[use, 1]) == 0:
        return float("nan"), float("nan")
    strain, stress, lateral = curve[use, 1], curve[use, 2], curve[use, 3]
    young = float(np.polyfit(strain, stress, 1)[0])
    poisson = float(-np.polyfit(strain, lateral, 1)[0])
    return young, poisson
