"""Progress of a long run as plain lines, for logs and batch jobs where a bar cannot draw.

A ``mesolab run`` in a terminal shows a tqdm bar. Redirected to a file, under ``nohup``
or in CI, the bar is off and a run of hours would say nothing until it ends; inside
``mesolab verify`` every run is quiet. :class:`ProgressLines` prints one line every
``seconds`` of wall time instead::

    mesolab: tension_3d/cube_10cm step 24 300 / <= 121 200, strain 1.60e-03, 11.9 MPa,
    6 240 broken, 11.0 min, 36.8 steps/s, <= 44 min left

The step bound is the run's max_strain (a bending beam's max_deflection) or max_steps,
whichever comes first (``LatticeRun.step_bound``); the stop rule (the stress falling
below a fraction of its peak) usually ends a run before it, so the time left is an upper
bound, from the steps per second of this invocation.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import TextIO


def _duration(seconds: float) -> str:
    """Seconds as ``42 s``, ``11.0 min`` or ``2.3 h``."""
    if seconds < 120.0:
        return f"{seconds:.0f} s"
    if seconds < 7200.0:
        return f"{seconds / 60.0:.1f} min"
    return f"{seconds / 3600.0:.1f} h"


class ProgressLines:
    """Print a status line at most every ``seconds`` of wall time.

    Parameters
    ----------
    label : str
        Names the run in every line (its output folder, or case/run in ``verify``).
    seconds : float
        Wall time between lines, s (0: a line at every update).
    stream : text stream, optional
        Where the lines go (default: ``sys.stderr``, where a bar would be).
    prefix : str
        Start of every line.
    clock : callable, optional
        Wall clock in s (tests pass a fake one).
    """

    def __init__(self, label: str, seconds: float = 60.0, stream: TextIO | None = None,
                 prefix: str = "mesolab", clock: Callable[[], float] = time.perf_counter):
        if not seconds >= 0.0:
            raise ValueError(f"seconds must be >= 0 (got {seconds!r})")
        self.label = label
        self.seconds = float(seconds)
        self.stream = stream
        self.prefix = prefix
        self.clock = clock
        self.first_step = 0
        self.bound = 0
        self.started = 0.0
        self.last = 0.0

    def start(self, step: int, bound: int) -> None:
        """The run (re)starts at ``step``; it ends at ``bound`` steps at the latest."""
        self.first_step = int(step)
        self.bound = int(bound)
        self.started = self.last = self.clock()

    def update(self, step: int, measures: Callable[[], str], broken: int) -> bool:
        """A line if ``seconds`` have passed since the last one; True when one was printed.

        ``measures`` returns the test's own state in words (``"strain 1.60e-03, 11.9
        MPa"``, ``"deflection 0.142 mm, force 11.2 kN"``); it is called only for a line,
        so the run loop formats nothing between lines.
        """
        now = self.clock()
        if now - self.last < self.seconds:
            return False
        self.last = now
        elapsed = now - self.started
        done = step - self.first_step
        rate = done / elapsed if elapsed > 0 else 0.0
        # the thousands' commas become spaces, not the label's own (a sweep's run folder
        # is named "fraction=0.3,seed=2")
        counts = f"step {step:,} / <= {self.bound:,}".replace(",", " ")
        parts = [f"{self.prefix}: {self.label} {counts}",
                 measures(), f"{broken:,} broken".replace(",", " "), _duration(elapsed)]
        if rate > 0:
            parts.append(f"{rate:.3g} steps/s")
            if step < self.bound:
                parts.append(f"<= {_duration((self.bound - step) / rate)} left")
        try:
            print(", ".join(parts), file=self.stream or sys.stderr, flush=True)
        except BrokenPipeError:
            # the reader has gone (`... | head`): a status line must not stop a run of
            # hours, nor lose the work since its last checkpoint; the lines stop, the run
            # goes on (a sweep's own result lines end the sweep, with its checkpoints)
            self.seconds = float("inf")
            return False
        return True
