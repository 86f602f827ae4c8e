"""The simulation loop, written once for every engine-based model (App. B.3, Fig. B.16).

Each step applies the engines in their order (for DEM: reset forces, find contacts,
contact law, boundary conditions, integrate), then advances the step counter and the
time and calls the recorders that are due.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence

import numpy as np
from tqdm import tqdm

from mesolab.core.engines import Engine, State
from mesolab.core.triggers import Recorder
from mesolab.errors import InputError


class Simulation:
    """A state, an ordered list of engines and recorders.

    Parameters
    ----------
    state : State
        The data every engine acts on.
    engines : sequence of Engine
        Applied in this order once per step.
    time_step : float or "auto"
        Explicit time step [s]. ``"auto"`` takes ``safety`` times
        :meth:`critical_time_step`, which combines the engines' own limits.
    recorders : sequence of Recorder
        Called after the steps their triggers name.
    safety : float
        Fraction of the critical time step used by ``time_step="auto"`` (0 < safety <= 1).
    """

    def __init__(self, state: State, engines: Sequence[Engine], time_step: float | str = "auto",
                 recorders: Sequence[Recorder] = (), safety: float = 0.5):
        if not engines:
            raise InputError("engines must name at least one engine (got none)")
        for engine in engines:
            if not isinstance(engine, Engine):
                raise InputError(f"engines must be Engine instances (got {type(engine).__name__})")
        if not 0.0 < safety <= 1.0:
            raise InputError(f"safety must be in (0, 1] (got {safety})")
        self.state = state
        self.engines = list(engines)
        self.recorders = list(recorders)
        if time_step == "auto":
            critical = self.critical_time_step()
            if not math.isfinite(critical):
                raise InputError("time_step = 'auto' needs an engine that limits the time step "
                                 "(none does); give time_step in seconds")
            time_step = safety * critical
        if isinstance(time_step, str) or not time_step > 0.0 or not math.isfinite(time_step):
            raise InputError(f"time_step must be > 0 s or 'auto' (got {time_step!r})")
        self.time_step = float(time_step)
        self.step = 0
        self.time = 0.0
        self.wall_time = 0.0

    def critical_time_step(self) -> float:
        """The stable time step of all the engines' springs together [s] (``inf`` if no
        engine limits it).

        Each engine's limit ``dt_e = 2 / omega_e`` bounds the Rayleigh quotient of its
        own stiffness over the whole system's masses by ``omega_e^2``; the stiffnesses
        add, so ``omega^2 <= sum_e omega_e^2`` and the run is stable below ``1 /
        sqrt(sum_e dt_e^-2)``. With one limiting engine that is its own limit; two equal
        ones (spheres on a solid: contacts and elements) give ``1 / sqrt(2)`` of it.
        """
        limits = [engine.critical_time_step(self.state) for engine in self.engines]
        limits = [limit for limit in limits if math.isfinite(limit)]
        if not limits:
            return math.inf
        # scaled by the smallest limit: one limiting engine gives its own limit exactly
        smallest = min(limits)
        return smallest / math.sqrt(sum((smallest / limit) ** 2 for limit in limits))

    def advance(self) -> None:
        """One step: every engine in order, then the step count, the time, the recorders."""
        for engine in self.engines:
            engine.apply(self.state, self)
        self.step += 1
        self.time = self.step * self.time_step     # no drift from summing time steps
        for recorder in self.recorders:
            if recorder.trigger.due(self.step):
                recorder.record(self)

    def run(self, steps: int, stop: Callable[[Simulation], bool] | None = None,
            progress: bool = False, between: Callable[[Simulation], None] | None = None,
            check_every: int = 100) -> int:
        """Advance ``steps`` steps, or fewer when ``stop(simulation)`` becomes true.

        ``stop`` and ``between`` (a checkpoint hook, say) are called every
        ``check_every`` steps, where the state is consistent. Returns the steps taken.
        """
        if int(steps) != steps or steps < 0:
            raise InputError(f"steps must be an integer >= 0 (got {steps!r})")
        if check_every < 1:
            raise InputError(f"check_every must be >= 1 (got {check_every})")
        started = time.perf_counter()
        taken = 0
        bar = tqdm(total=int(steps), disable=not progress, unit="step", leave=False)
        try:
            while taken < steps:
                chunk = min(check_every, int(steps) - taken)
                for _ in range(chunk):
                    self.advance()
                taken += chunk
                bar.update(chunk)
                if between is not None:
                    between(self)
                if stop is not None and stop(self):
                    break
        finally:
            bar.close()
            self.wall_time += time.perf_counter() - started
        return taken

    def arrays(self) -> dict[str, np.ndarray]:
        """Everything a checkpoint needs: the state, each engine's own data, the clock."""
        data = {f"state.{name}": value for name, value in self.state.arrays().items()}
        for index, engine in enumerate(self.engines):
            for name, value in engine.arrays().items():
                data[f"engine{index}.{name}"] = np.asarray(value)
        data["clock.step"] = np.asarray(self.step)
        data["clock.time_step"] = np.asarray(self.time_step)
        data["clock.wall_time"] = np.asarray(self.wall_time)
        return data

    def restore(self, data: dict[str, np.ndarray]) -> None:
        """Continue from :meth:`arrays` of a simulation built from the same input."""
        if "clock.step" not in data:
            raise InputError("checkpoint lacks the simulation clock (not a Simulation checkpoint)")
        if float(data["clock.time_step"]) != self.time_step:
            raise InputError(f"checkpoint was written with time step {float(data['clock.time_step'])} s, "
                             f"this simulation has {self.time_step} s")
        self.state.restore({name[len("state."):]: value for name, value in data.items()
                            if name.startswith("state.")})
        for index, engine in enumerate(self.engines):
            prefix = f"engine{index}."
            engine.restore({name[len(prefix):]: value for name, value in data.items()
                            if name.startswith(prefix)})
        self.step = int(data["clock.step"])
        self.time = self.step * self.time_step
        self.wall_time = float(data["clock.wall_time"])
