"""How many Numba threads advance a lattice: chosen by measuring, while the run goes on.

A step forks and joins the threads once a pass. When the machine is idle a second
thread nearly halves a large lattice's step (2D 10 x 10 cm, g = 1 mm: 1.9x); when other
work holds the cores, a descheduled thread holds up every join and two threads can be
slower than one. Measured on 2 cores with two other one-thread jobs running: a 5 x 5 cm
three-phase specimen (g = 2 mm, 2 262 beams, 25 000 steps) took 7.3 s on one thread and
18.5 s on two (13.8 s with OMP_WAIT_POLICY=PASSIVE); one quick verify on shared cores ran
that very scenario twice, in 2.3 s and 26.5 s. Neither count is right everywhere, so
:class:`ThreadChooser` times the chunks of steps it runs and keeps the faster count,
trying the other one now and then to follow a change of load. The kernels gather (each
element writes only its own slots), so results are bit-identical whatever it picks; only
the time changes.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass, field

import numba

#: Lattices with fewer elements (beams + flexural-torsional springs) always run on one
#: thread: a step lasts a few tens of microseconds, so chunk timings are noise. Above
#: it the chooser decides; on this project's 2 idle cores two threads were faster at
#: every size measured (2D, g = 1 mm, 1 vs 2 threads, us per step: 3 100 elements 57.8 vs
#: 38.5, 6 239: 77.7 vs 49.8, 12 254: 148.7 vs 84.1, 24 166: 320 vs 163, 47 932: 582 vs
#: 307), so no larger threshold is right on an idle machine.
SERIAL_BELOW_ELEMENTS = 1_000


@contextlib.contextmanager
def use_threads(threads: int):
    """Run the enclosed kernels on ``threads`` Numba threads, restoring the count after."""
    previous = numba.get_num_threads()
    if threads == previous:
        yield
        return
    numba.set_num_threads(threads)
    try:
        yield
    finally:
        numba.set_num_threads(previous)


@dataclass
class ThreadChooser:
    """Picks, call by call, the thread count that advances one lattice fastest.

    The candidates are one thread and all the threads Numba has at the time of the call
    (``--threads`` sets that). Below :data:`SERIAL_BELOW_ELEMENTS` elements it is one.
    Otherwise: the first call is not timed (it may compile the kernels); the next two
    try each candidate once; after that the candidate with the smaller running mean of
    seconds per step runs, and the other one runs once every ``probe_every`` calls
    times the ratio of the two means (so a try never costs more than about
    1/``probe_every`` of the run, however much slower the other count is); the new time
    updates that count's mean (weight ``smoothing``).

    Parameters
    ----------
    elements : int
        Beams + springs of the lattice.
    probe_every : int
        Calls between two tries of the slower candidate when the two are about as fast
        (more when the other is slower, in proportion).
    smoothing : float
        Weight of a new time in a candidate's running mean, in (0, 1].
    """

    elements: int
    probe_every: int = 32
    smoothing: float = 0.5
    calls: int = 0
    #: running mean of seconds per step, by thread count
    mean: dict[int, float] = field(default_factory=dict)
    #: calls since the slower count was last tried
    since_probe: int = 0
    #: a fixed count (at most Numba's), for benchmarks that measure a given count
    fixed: int | None = None

    def choose(self) -> int:
        available = numba.get_num_threads()
        if self.fixed is not None:
            return max(1, min(self.fixed, available))
        if available <= 1 or self.elements < SERIAL_BELOW_ELEMENTS:
            return 1
        candidates = (1, available)
        untried = [c for c in candidates if c not in self.mean]
        if self.calls == 0:
            return available
        if untried:
            return untried[0]
        best = min(candidates, key=lambda c: self.mean[c])
        other = candidates[1] if best == candidates[0] else candidates[0]
        self.since_probe += 1
        if self.since_probe >= self.probe_every * self.mean[other] / self.mean[best]:
            self.since_probe = 0
            return other
        return best

    def record(self, threads: int, seconds: float, steps: int) -> None:
        """The time one call took (``steps`` steps on ``threads`` threads)."""
        first = self.calls == 0
        self.calls += 1
        if first or steps <= 0 or self.elements < SERIAL_BELOW_ELEMENTS:
            return
        per_step = seconds / steps
        old = self.mean.get(threads)
        self.mean[threads] = (per_step if old is None
                              else (1.0 - self.smoothing) * old + self.smoothing * per_step)
