"""The bar-wave test: a stress pulse runs along a prismatic bar and reflects at its end.

The bar lies along x, its lateral faces are free. Its struck end ``x = min`` carries a
uniform traction pulse whose axial stress is ``S sin^2(pi t / T)`` for ``0 <= t < T``
(``S < 0``: a blow, compression) and is free afterwards. The far end ``x = max`` is

* ``"free"``: the pulse reflects with the opposite sign (a compressive pulse comes back
  as tension, the end's stress stays zero);
* ``"fixed"``: ``u_x = 0`` on the face (a smooth rigid wall, laterally free): the pulse
  reflects with the same sign (the end's velocity stays zero).

**Why a smooth pulse, not a step.** The lumped-mass mesh is dispersive: waves of
wavelength near the element size travel slower than ``c_0``. A step in traction excites
them all and its front spreads into an Airy-shaped ramp; the sin^2 pulse has its energy
at frequencies below 2 / T (its spectrum falls as f^-3 past that), so its shape holds
and its arrival can be timed against ``x / c_0`` within a tolerance computed from the
dispersion relation (:func:`arrival_tolerance`).

**Speed.** Long waves in a bar with free lateral faces travel at the bar speed
``c_0 = sqrt(E / rho)`` (exactly the 1D speed for nu = 0, where the mesh is an exact 1D
chain), not at the dilatational speed of the tetrahedra's critical time step. For
nu > 0 the lateral inertia slows shorter waves (Rayleigh-Love): ``omega^2 (1 + nu^2 r^2
k^2) = c_0^2 k^2``, r the polar radius of gyration of the section.

**Measurement.** A station at ``x_s`` records the volume-weighted mean sigma_xx of the
elements that the plane ``x = x_s`` cuts. Its arrival time is the first time |sigma|
reaches half of |S|, interpolated linearly between records; the load reaches half its
peak at T / 4, so the expected arrival is ``x_s / c_0 + T / 4`` (x_s from the struck
end). The front speed is the least-squares slope of station position against arrival.
The reflected peak is the largest |sigma| after the incident pulse has passed and
before the reflection's own echo from the struck end can arrive (``(2 L + x_s) / c_0``).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from mesolab.errors import InputError
from mesolab.fem.engines import CentralDifference, InternalForce, PrescribedMotion, PulseLoad
from mesolab.fem.mesh import TetraMesh
from mesolab.fem.setups import prism_faces, section_properties
from mesolab.fem.state import ElasticState, elastic_state, element_groups, mean_axial_stress

#: default pulse duration, as the fraction of the bar that the pulse spans (c_0 T / L)
DEFAULT_PULSE_FRACTION = 0.2


def bar_speed(young_modulus: float, density: float) -> float:
    """c_0 = sqrt(E / rho) [m/s], the speed of long axial waves in a bar ."""
    return math.sqrt(young_modulus / density)


def chain_group_velocity(wavenumber: float, element_length: float, courant: float) -> float:
    """Group velocity / c_0 of the lumped-mass chain under central differences.

    The discrete dispersion relation ``sin(omega dt / 2) = C sin(k h / 2)`` (Courant number
    ``C = c_0 dt / h`` < 1) gives ``v_g / c_0 = cos(k h / 2) / sqrt(1 - C^2 sin^2(k h / 2))``,
    below 1 for every k: the mesh never outruns c_0.
    """
    half = 0.5 * wavenumber * element_length
    return math.cos(half) / math.sqrt(1.0 - (courant * math.sin(half)) ** 2)


def rayleigh_love_group_velocity(wavenumber: float, poisson_ratio: float,
                                 gyration_radius: float) -> float:
    """Group velocity / c_0 of Rayleigh-Love's bar, ``(1 + nu^2 r^2 k^2)^(-3/2)``."""
    return (1.0 + (poisson_ratio * gyration_radius * wavenumber) ** 2) ** -1.5


def arrival_tolerance(distance, pulse_duration: float, element_length: float, courant: float,
                      poisson_ratio: float, gyration_radius: float, c0: float) -> np.ndarray:
    """Largest expected delay [s] of the pulse's half-amplitude front after ``x / c_0``.

    The sin^2 pulse is ``(1 - cos(2 pi t / T)) / 2`` windowed to one period: its
    oscillating part has frequency 1 / T, so its shape moves at the group velocity of
    the wavenumber ``k = 2 pi / (c_0 T)``. The delay over a distance x is
    ``x / c_0 (1 / v - 1)`` with ``v`` the product of the mesh's and Rayleigh-Love's
    group velocities / c_0 at that k (both slow the pulse, neither speeds it up).
    The mesh's part is exact for nu = 0 (the bar is then a lumped 1D chain) and an
    estimate for nu > 0, where the section's nodes also move laterally.

    Parameters
    ----------
    distance : array_like
        Distances x from the struck end [m].
    pulse_duration, element_length, courant : float
        T [s], h [m] and C = c_0 dt / h.
    poisson_ratio, gyration_radius, c0 : float
        nu, r [m] and c_0 [m/s].
    """
    k = 2.0 * math.pi / (c0 * pulse_duration)
    v = (chain_group_velocity(k, element_length, courant)
         * rayleigh_love_group_velocity(k, poisson_ratio, gyration_radius))
    return np.asarray(distance, dtype=np.float64) / c0 * (1.0 / v - 1.0)


def first_crossing(times, values, level: float) -> float:
    """First time [s] at which ``values`` reach ``level`` (> 0), linearly interpolated
    between samples; NaN if they never do."""
    times = np.asarray(times, dtype=np.float64)
    values = np.asarray(values, dtype=np.float64)
    above = np.flatnonzero(values >= level)
    if above.size == 0:
        return float("nan")
    i = int(above[0])
    if i == 0:
        return float(times[0])
    fraction = (level - values[i - 1]) / (values[i] - values[i - 1])
    return float(times[i - 1] + fraction * (times[i] - times[i - 1]))


@dataclasses.dataclass
class BarWave:
    """A bar ready to be struck: state, engines, stations and the analytic references.

    Attributes
    ----------
    state : ElasticState
    engines : list of Engine
        InternalForce, PulseLoad, [PrescribedMotion for a fixed far end],
        CentralDifference (undamped).
    length : float
        Bar length L [m]; stations are measured from the struck end.
    stations : (k,) float
        Station positions x_s - x_min [m].
    group_start, group_element : int arrays
        CSR of each station's elements (those the plane x = x_s cuts).
    pulse_stress, pulse_duration : float
        S [Pa] and T [s].
    far_end : str
        "free" or "fixed".
    duration : float
        Run time [s], default 2 L / c_0 + T (every station has seen both passes).
    element_length : float
        Median x-extent h of the elements [m] (the cell length of a box mesh).
    gyration_radius : float
        Polar radius of gyration r of the section, sqrt((I_y + I_z) / A) [m].
    """

    state: ElasticState
    engines: list
    length: float
    stations: np.ndarray
    group_start: np.ndarray
    group_element: np.ndarray
    pulse_stress: float
    pulse_duration: float
    far_end: str
    duration: float
    element_length: float
    gyration_radius: float

    #: default number of curve rows: fine enough to time the arrivals
    records = 2000

    @property
    def header(self) -> tuple[str, ...]:
        """curve.csv columns after ``step``: time and one stress per station."""
        return ("time", *(f"stress_{i + 1}" for i in range(len(self.stations))))

    @property
    def bar_speed(self) -> float:
        return bar_speed(self.state.young_modulus, self.state.density)

    def record(self, simulation) -> tuple:
        """(time [s], sigma_xx at each station [Pa]) now."""
        stress = mean_axial_stress(self.state, self.group_start, self.group_element)
        return (simulation.time, *(float(value) for value in stress))

    def results(self, curve: np.ndarray, time_step: float) -> dict:
        """Arrival times, front speed and reflections of a recorded ``curve``
        (rows ``step, time, stress_1..k``), for ``summary.json``."""
        curve = np.asarray(curve, dtype=np.float64).reshape(-1, 2 + len(self.stations))
        times, stress = curve[:, 1], curve[:, 2:]
        c0, amplitude, period = self.bar_speed, abs(self.pulse_stress), self.pulse_duration
        sign = math.copysign(1.0, self.pulse_stress)
        arrival = np.array([first_crossing(times, sign * stress[:, i], 0.5 * amplitude)
                            for i in range(len(self.stations))])
        expected = self.stations / c0 + 0.25 * period
        record_interval = float(np.max(np.diff(times))) if len(times) > 1 else time_step
        courant = c0 * time_step / self.element_length
        tolerance = arrival_tolerance(self.stations, period, self.element_length, courant,
                                      self.state.poisson_ratio, self.gyration_radius, c0)
        # timing slack: the leapfrog and the load sampled at step times are centred
        # (second order, no lag of a whole step) and the crossing is interpolated within
        # a record interval; half a step plus half an interval covers both
        slack = 0.5 * (time_step + record_interval)
        known = np.isfinite(arrival)
        if np.count_nonzero(known) >= 2:
            speed = float(np.polyfit(arrival[known], self.stations[known], 1)[0])
        elif np.count_nonzero(known) == 1:
            i = int(np.flatnonzero(known)[0])
            speed = float(self.stations[i] / (arrival[i] - 0.25 * period))
        else:
            speed = float("nan")
        incident, reflected = [], []
        for i, x in enumerate(self.stations):
            split = 0.5 * ((x / c0 + period) + (2.0 * self.length - x) / c0)
            echo = (2.0 * self.length + x) / c0
            before, after = times <= split, (times > split) & (times < echo)
            incident.append(_signed_peak(stress[before, i]))
            reflected.append(_signed_peak(stress[after, i]))
        incident, reflected = np.array(incident), np.array(reflected)
        delay = arrival - expected
        return {
            "far_end": self.far_end,
            "bar_speed": c0,
            "dilatational_wave_speed": self.state.dilatational_wave_speed,
            "pulse_stress": self.pulse_stress,
            "pulse_duration": period,
            "pulse_length": c0 * period,
            "element_length": self.element_length,
            "courant_number": courant,
            "stations": self.stations.tolist(),
            "arrival_times": arrival.tolist(),
            "expected_arrival_times": expected.tolist(),
            "arrival_delay": delay.tolist(),
            "arrival_tolerance": (tolerance + slack).tolist(),
            "arrivals_within_tolerance": bool(np.all(np.abs(delay) <= tolerance + slack)),
            "front_speed": speed,
            "front_speed_relative_error": speed / c0 - 1.0,
            "incident_peak_stress": incident.tolist(),
            "reflected_peak_stress": reflected.tolist(),
            "reflection_ratio": (reflected / incident).tolist(),
        }

    def plot(self, path, curve: np.ndarray) -> None:
        """Stress histories of the stations (``curve.png``)."""
        from mesolab.record.plots import plot_curves

        curve = np.asarray(curve, dtype=np.float64).reshape(-1, 2 + len(self.stations))
        plot_curves(path, curve[:, 1] * 1e3,
                    {f"x = {x:.3g} m": curve[:, 2 + i] for i, x in enumerate(self.stations)},
                    f"bar wave, {self.far_end} far end, {self.state.elements} tetrahedra",
                    "time [ms]", "axial stress [MPa]", scale=1e-6)

    @staticmethod
    def headline(summary: dict) -> str:
        """One line for the command line."""
        return (f"front speed {summary['front_speed']:.6g} m/s against c_0 = "
                f"{summary['bar_speed']:.6g} m/s ({summary['front_speed_relative_error']:+.2%}), "
                f"reflection ratio {summary['reflection_ratio'][-1]:+.3f} at the last station")


def _signed_peak(values: np.ndarray) -> float:
    """The value of largest magnitude (NaN for no values)."""
    if values.size == 0:
        return float("nan")
    return float(values[np.argmax(np.abs(values))])


def bar_wave(mesh: TetraMesh, young_modulus: float, poisson_ratio: float, density: float,
             pulse_stress: float = -1e6, pulse_duration: float | None = None,
             far_end: str = "free", stations=(0.25, 0.5, 0.75),
             duration: float | None = None, mass_damping: float = 0.0,
             local_damping: float = 0.0) -> BarWave:
    """Set up the bar-wave test (see the module docstring).

    Parameters
    ----------
    mesh : TetraMesh
        A prism along x (end faces in the planes x = min and x = max).
    young_modulus, poisson_ratio, density : float
        E [Pa], nu [-], rho [kg/m^3].
    pulse_stress : float
        Peak axial stress S of the pulse at the struck end [Pa], nonzero (< 0: a blow).
    pulse_duration : float, optional
        T [s]; default: the pulse spans :data:`DEFAULT_PULSE_FRACTION` of the bar. Keep
        ``c_0 T`` at 10 elements or more, or dispersion delays the front (the summary's
        ``arrival_tolerance`` grows as ``(h / (c_0 T))^2``).
    far_end : {"free", "fixed"}
    stations : sequence of float
        Station positions as fractions of L from the struck end, each in (0, 1).
    duration : float, optional
        Run time [s]; default ``2 L / c_0 + T``.
    mass_damping, local_damping : float
        Damping of :class:`CentralDifference`; 0 (undamped) for the test itself.
    """
    if not (math.isfinite(pulse_stress) and pulse_stress != 0):
        raise InputError(f"test.pulse_stress must be a nonzero stress in Pa (got {pulse_stress!r})")
    if far_end not in ("free", "fixed"):
        raise InputError(f"test.far_end must be 'free' or 'fixed' (got {far_end!r})")
    fractions = np.asarray(stations, dtype=np.float64).ravel()
    if fractions.size < 1 or not np.all((fractions > 0) & (fractions < 1)):
        raise InputError(f"test.stations must be fractions of the length in (0, 1) "
                         f"(got {list(stations)!r})")
    state = elastic_state(mesh, young_modulus, poisson_ratio, density)
    x = state.initial_position
    low, high, tolerance, faces = prism_faces(state, "the bar wave")
    length = float(high[0] - low[0])
    c0 = bar_speed(young_modulus, density)
    if pulse_duration is None:
        pulse_duration = DEFAULT_PULSE_FRACTION * length / c0
    if not (math.isfinite(pulse_duration) and pulse_duration > 0):
        raise InputError(f"test.pulse_duration must be > 0 s (got {pulse_duration!r})")
    positions = np.sort(fractions) * length
    longest = 2.0 * (length - positions[-1]) / c0
    if pulse_duration >= longest:
        raise InputError(f"test.pulse_duration must be < 2 (L - x_last) / c_0 = {longest:.4g} s, "
                         "so the pulse has passed the last station before its reflection "
                         f"returns (got {pulse_duration!r})")
    if duration is None:
        duration = 2.0 * length / c0 + pulse_duration
    if not (math.isfinite(duration) and duration > 0):
        raise InputError(f"test.duration must be > 0 s (got {duration!r})")
    share = mesh.face_area_shares(0, low[0], tolerance)
    if np.count_nonzero(share) < 3:
        raise InputError("mesh has no face in the plane x = min; the bar wave needs a prism "
                         "along x")
    force = np.zeros((state.nodes, 3))
    force[:, 0] = -pulse_stress * share          # traction sigma n with n = -x on the face
    corner_x = x[state.tetrahedra, 0]
    element_low, element_high = corner_x.min(axis=1), corner_x.max(axis=1)
    groups = [np.flatnonzero((element_low <= low[0] + s + tolerance)
                             & (element_high >= low[0] + s - tolerance)) for s in positions]
    group_start, group_element = element_groups(groups, state.elements)
    engines = [InternalForce(), PulseLoad(force, pulse_duration)]
    if far_end == "fixed":
        constrained = np.zeros((state.nodes, 3), bool)
        constrained[faces[0][1], 0] = True
        engines.append(PrescribedMotion(constrained, np.zeros((state.nodes, 3))))
    engines.append(CentralDifference(mass_damping=mass_damping, local_damping=local_damping))
    area, second_y, second_z = section_properties(state, length)
    return BarWave(
        state=state, engines=engines, length=length, stations=positions,
        group_start=group_start, group_element=group_element,
        pulse_stress=float(pulse_stress), pulse_duration=float(pulse_duration),
        far_end=far_end, duration=float(duration),
        element_length=float(np.median(element_high - element_low)),
        gyration_radius=math.sqrt((second_y + second_z) / area))
