"""Force control: a feedback loop on a boundary group's displacement increment.

The Lattice Geometrical Model is displacement-driven (one step, one increment), so a
force is imposed by adjusting, between chunks of steps, the increment per step of the
group that carries it (Sect. 5.1, Nooru-Mohamed paths "shear force raised ... and held").

* ramp: the increment is ``ramp_increment`` per step until the measured force reaches
  the target; the secant stiffness F/u at that moment is kept as the gain's scale;
* hold: the increment for the next chunk of ``n`` steps is
  ``gain * (target - F) / (stiffness * n)`` (gain 0.15: the lattice answers a
  boundary change only after its deformation wave has crossed, so a larger gain
  oscillates), clipped to +-``max_factor * ramp_increment``
  so a step never moves a boundary farther than the S_critical rule allows (Eq. 4.26).

The force therefore follows the target to within the change that one chunk of steps
produces; record often (small ``output.every``) for tight control.
"""

from __future__ import annotations

from dataclasses import dataclass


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
        increment = self.gain * (self.target - force) / (self.stiffness * max(steps, 1))
        limit = self.max_factor * self.ramp_increment
        return min(max(increment, -limit), limit)

    def failed(self, force: float, fraction: float = 0.8) -> bool:
        """While ramping: the force has fallen clearly below its maximum (the specimen
        failed before the target was reached; the runner asks only once beams have
        broken, since the elastic wave makes the early force oscillate)."""
        return self.phase == "ramp" and self.peak > 0 and force < fraction * self.peak

    def state(self) -> dict:
        return {"phase": self.phase, "stiffness": self.stiffness, "peak": self.peak}

    def restore(self, data: dict) -> None:
        self.phase = str(data["phase"])
        self.stiffness = float(data["stiffness"])
        self.peak = float(data["peak"])
