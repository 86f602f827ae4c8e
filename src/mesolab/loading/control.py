"""Force control: a feedback loop on a boundary group's displacement increment.

The Lattice Geometrical Model is displacement-driven (one step, one increment), so a
force is imposed by adjusting, between chunks of steps, the increment per step of the
group that carries it (Sect. 5.1, Nooru-Mohamed paths: "first the shear force F_s is
increased up to a certain value, while tensile force F_T is kept zero. Afterwards, the
shear force is kept constant while tensile force is applied under displacement
control"). The same controller serves both forces of that path: the shear group's
(ramp to the target, then hold it) and, during the shear phase, the normal group's
(hold F_T = 0 from the first step, :meth:`ForceControl.holding`).

* ramp: the increment is ``ramp_increment`` per step until the measured force reaches
  the target; the secant stiffness F/u at that moment is kept as the gain's scale;
* hold: the increment for the next chunk of ``n`` steps is
  ``gain * (target - F) / (stiffness * n)`` (gain 0.15: the lattice answers a
  boundary change only after its deformation wave has crossed, so a larger gain
  oscillates), clipped to +-``max_factor * ramp_increment``
  so a step never moves a boundary farther than the S_critical rule allows (Eq. 4.26);
  with ``per_step`` the increment is ``gain * (target - F) / stiffness`` per step (the
  correction of a chunk grows with its length, see :meth:`ForceControl.holding`).

The force therefore follows the target to within the change that one chunk of steps
produces; record often (small ``output.every``) for tight control.

:class:`OpeningControl` is the bending test's CMOD control (``loading.control =
"cmod"``): the load point's increment is set so that the crack-mouth opening grows at a
constant rate, as a laboratory's servo-loop on a clip gauge does to follow a softening
branch that snaps back under load-point control (the load point may move back up).

:func:`fallen_below` is the stop rule of a force-measured run: the explicit update
makes the force swing when beams break (the released strain travels through the
specimen as a wave), so a force that dips below a fraction of its peak for a row or
two has not failed; one that stays below it over a window of rows has.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mesolab.errors import InputError


@dataclass
class ForceControl:
    """Feedback controller of one group's displacement increment (m per step)."""

    target: float  # N
    ramp_increment: float  # m per step
    gain: float = 0.15
    max_factor: float = 2.0
    phase: str = "ramp"
    stiffness: float = 0.0  # N/m
    peak: float = 0.0  # largest force seen while ramping, N
    per_step: bool = False  # gain per step (True) or per chunk of steps (False)

    @classmethod
    def holding(cls, target: float, ramp_increment: float, stiffness: float,
                gain: float = 0.0025, **options) -> ForceControl:
        """A controller that holds ``target`` (N) from the first step, with a given
        static stiffness estimate (N/m) in place of the ramp's secant; e.g. F_T = 0
        while the Nooru-Mohamed shear is raised. ``ramp_increment`` (m per step) sets
        only the clip of the increment.

        The gain is per step (``per_step``): a chunk of n steps moves the group by
        ``n * gain * (target - F) / stiffness``. A short chunk reaches only the cells
        near the group, whose stiffness is larger than the static one, the more so the
        shorter the chunk (measured on a 100 mm prism, g = 2.5 mm, p = 0.6: at 20-step
        chunks about 8 E A / L, and a per-chunk gain of 0.15 against E A / L cycled at
        +-3 kN). Per step, the loop's gain against that local stiffness does not
        depend on the chunk: 0.0025 held F_T within 0.2 % of the rising shear at 5, 10
        and 20 steps per chunk alike.
        """
        if not stiffness > 0:
            raise InputError(f"force control stiffness must be > 0 N/m (got {stiffness})")
        return cls(target, ramp_increment, gain=gain, phase="hold",
                   stiffness=float(stiffness), per_step=True, **options)

    def next_increment(self, force: float, displacement: float, steps: int) -> float:
        """Increment per step for the next ``steps`` steps, from the measured force."""
        if self.phase == "ramp":
            self.peak = max(self.peak, force)
            if force < self.target:
                return self.ramp_increment
            self.phase = "hold"
            self.stiffness = force / displacement if displacement > 0 else 0.0
        if self.stiffness <= 0:
            return 0.0
        per = 1 if self.per_step else max(steps, 1)
        increment = self.gain * (self.target - force) / (self.stiffness * per)
        limit = self.max_factor * self.ramp_increment
        return min(max(increment, -limit), limit)

    def failed(self, recent, fraction: float = 0.8) -> bool:
        """While ramping: the force has fallen clearly below its maximum (the specimen
        failed before the target was reached). ``recent`` is the force over the last
        window of rows (N; one number is a window of one): every one of them must lie
        below ``fraction`` of the ramp's peak, so a swing after a beam breaks is not
        taken for failure (see :func:`fallen_below`)."""
        recent = np.atleast_1d(np.asarray(recent, float))
        return (self.phase == "ramp" and self.peak > 0 and len(recent) > 0
                and float(recent.max()) < fraction * self.peak)

    def state(self) -> dict:
        return {"phase": self.phase, "stiffness": self.stiffness, "peak": self.peak}

    def restore(self, data: dict) -> None:
        self.phase = str(data["phase"])
        self.stiffness = float(data["stiffness"])
        self.peak = float(data["peak"])


def fallen_below(force, fraction: float, window: int) -> bool:
    """Whether a force history has fallen for good below ``fraction`` of its peak.

    The peak is the largest running mean over ``window`` rows (a single-row spike of
    the explicit scheme does not set it); the force has fallen when every one of the
    last ``window`` rows lies below ``fraction`` times that peak and the peak came
    before them. A swing that dips below and comes back within the window does not
    stop a run; a drop that stays down does.

    Parameters
    ----------
    force : array_like
        Force per recorded row, N (positive in the loaded sense).
    fraction : float
        Fraction of the peak, in (0, 1) (``loading.stop_at_fraction_of_peak``).
    window : int
        Rows of the running mean and of the recent window, >= 1.

    Returns
    -------
    bool
    """
    force = np.asarray(force, float)
    window = max(int(window), 1)
    if len(force) < 2 * window:
        return False
    smooth = np.convolve(force, np.ones(window) / window, mode="valid")
    peak_end = int(np.argmax(smooth)) + window  # the row after the peak's window
    peak = float(smooth.max())
    if not peak > 0 or peak_end > len(force) - window:
        return False
    return bool(np.all(force[-window:] < fraction * peak))


@dataclass
class OpeningControl:
    """CMOD control of a bending beam: the load point's increment (m per step) that
    makes the crack-mouth opening follow ``rate * step``.

    Calibration (``phase = "calibrate"``): the first ``calibration_steps`` steps move
    the load point by the ordinary ``increment`` per step; at their end the secant
    ``ratio`` = CMOD / deflection is taken as the elastic ratio and the opening rate is
    ``rate = ratio * increment`` (m per step), so that in the elastic range the load
    point moves at the ordinary increment and S_critical (Eq. 4.26) holds as under
    displacement control. The target continues the calibration's line:
    target(step) = rate * step.

    Control (``phase = "control"``): before each chunk of steps the increment is

        increment + gain * (rate * (step - filter_steps) - CMOD_f) / ratio,

    where CMOD_f is the opening low-passed over ``filter_steps`` (an exponential mean;
    0: unfiltered; on a ramp it lags by ``filter_steps`` steps, hence the target's
    shift), clipped to +-``max_factor * increment`` (the boundary never moves faster than
    ``max_factor`` times the S_critical increment, in either direction; a negative
    increment lifts the load point, which traces a snap-back). The first term is the
    elastic feed-forward, the second a proportional correction whose gain is per step:
    ``(target - CMOD) / ratio`` is the opening error in load-point metres, and a
    per-step gain g closes it with a time constant of 1/g steps, independent of the
    chunk length. The LGM is explicit and kinematic: a load-point change reaches the
    notch mouth only after the deformation wave has crossed the beam (the CMOD answers
    within about 100 steps on an 80 mm beam at g = 4 mm, and the beam swings with a
    period of about 550 steps), so the time constant must be long against that delay;
    see ``BENDING_CMOD_TIME_STEPS_PER_CELL`` in :mod:`mesolab.lattice.runner` for the measured values.
    With the clip the steady opening error stays below
    ``(1 + max_factor) * rate / gain``. The filter keeps the cracked beam's ringing
    out of the loop: unfiltered, a swing of the opening larger than
    ``max_factor * increment * ratio / gain`` drives the increment from clip to clip
    in step with the swing (a relay at the beam's own period), which pumps the
    ringing up instead of letting it decay.
    """

    increment: float  # m per step, the ordinary (S_critical) load-point increment
    calibration_steps: int  # steps at the ordinary increment before the ratio is taken
    gain: float = 1e-3  # per step
    max_factor: float = 2.0
    phase: str = "calibrate"
    ratio: float = 0.0  # elastic CMOD / deflection (secant at calibration end), -
    rate: float = 0.0  # target opening per step, m
    filter_steps: float = 0.0  # time constant of the opening's low-pass, steps
    smoothed: float = 0.0  # the low-passed opening, m
    last_step: int = 0  # step of the last update of ``smoothed``

    def __post_init__(self):
        if not self.increment > 0:
            raise InputError(f"CMOD control needs a load-point increment > 0 m per step "
                             f"(got {self.increment})")
        if not self.gain > 0:
            raise InputError(f"CMOD control gain must be > 0 per step (got {self.gain})")

    def target(self, step: int) -> float:
        """Target opening at ``step``, m (0 while calibrating)."""
        return self.rate * step

    def next_increment(self, cmod: float, deflection: float, step: int) -> float:
        """Load-point increment per step for the next chunk, m (positive: downwards).

        Parameters
        ----------
        cmod : float
            Measured crack-mouth opening, m.
        deflection : float
            Measured load-point deflection, m (downwards positive).
        step : int
            Steps run so far.
        """
        if self.phase == "calibrate":
            if step < self.calibration_steps:
                return self.increment
            if not (deflection > 0 and cmod > 0):
                raise InputError(f"CMOD control: the notch mouth did not open while the "
                                 f"beam was loaded (CMOD {cmod:.3g} m at deflection "
                                 f"{deflection:.3g} m after {step} steps); check the "
                                 "notch and the specimen.cell")
            self.ratio = cmod / deflection
            self.rate = self.ratio * self.increment
            self.phase = "control"
            # as if the filter had followed the calibration's ramp all along
            self.smoothed, self.last_step = cmod - self.rate * self.filter_steps, step
        if self.filter_steps > 0:
            weight = 1.0 - np.exp(-(step - self.last_step) / self.filter_steps)
            self.smoothed += weight * (cmod - self.smoothed)
        else:
            self.smoothed = cmod
        self.last_step = step
        # the exponential mean of a ramp is the ramp delayed by filter_steps
        error = self.target(step) - self.rate * self.filter_steps - self.smoothed
        increment = self.increment + self.gain * error / self.ratio
        limit = self.max_factor * self.increment
        return min(max(increment, -limit), limit)

    def state(self) -> dict:
        return {"phase": self.phase, "ratio": self.ratio, "rate": self.rate,
                "smoothed": self.smoothed, "last_step": self.last_step}

    def restore(self, data: dict) -> None:
        self.phase = str(data["phase"])
        self.ratio = float(data["ratio"])
        self.rate = float(data["rate"])
        self.smoothed = float(data["smoothed"])
        self.last_step = int(data["last_step"])
