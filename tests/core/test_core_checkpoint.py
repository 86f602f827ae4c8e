"""The checkpoints of silo, DEM, FEM and coupled runs (`mesolab.core.checkpoint`): deferred
signals, ignored ones kept, and a run's save and resume."""

from __future__ import annotations

import os
import signal

import pytest

from mesolab.core.checkpoint import Guard, Interrupted


def test_a_signal_is_deferred_to_the_loop_and_a_second_one_stops_at_once():
    with Guard(3600.0) as guard:
        os.kill(os.getpid(), signal.SIGINT)
        assert guard.requested == signal.SIGINT  # held, not raised
        with pytest.raises(Interrupted):
            os.kill(os.getpid(), signal.SIGTERM)


def test_an_ignored_sigint_stays_ignored_inside_the_guard():
    # a background job started by a script ignores SIGINT; the guard must not undo that
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with Guard(3600.0) as guard:
            assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
            assert signal.getsignal(signal.SIGTERM) is not signal.SIG_IGN
            os.kill(os.getpid(), signal.SIGINT)
            assert guard.requested is None
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, previous)


def test_the_handlers_before_the_guard_come_back_after_it():
    before = {number: signal.getsignal(number) for number in (signal.SIGINT, signal.SIGTERM)}
    with Guard(3600.0):
        pass
    assert {number: signal.getsignal(number) for number in before} == before


def test_a_run_checkpoint_resumes_its_own_model_only(tmp_path):
    """save_run / resume_run: the simulation, rows and loop come back; another model's
    checkpoint (a DEM run's folder given to an FEM scenario) is refused by name."""
    import dataclasses

    import numpy as np

    from mesolab.core import Engine, Simulation, State
    from mesolab.core.checkpoint import resume_run, save_run
    from mesolab.errors import InputError

    @dataclasses.dataclass
    class Point(State):
        x: np.ndarray

    class Drift(Engine):
        def apply(self, state, simulation):
            state.x += simulation.time_step

    class Echo:
        def model_dump(self, mode):
            return {"case": 1}

    simulation = Simulation(Point(np.zeros(2)), [Drift()], time_step=0.5)
    simulation.run(3)
    save_run(tmp_path, simulation, Echo(), "fem", {"wall": 1.5}, [(3, 1.0, 2.0)], 3)
    fresh = Simulation(Point(np.zeros(2)), [Drift()], time_step=0.5)
    rows, loop = resume_run(tmp_path, fresh, Echo(), "fem", "an FEM")
    assert fresh.step == 3 and np.array_equal(fresh.state.x, [1.5, 1.5])
    assert rows == [(3.0, 1.0, 2.0)] and loop == {"wall": 1.5}
    with pytest.raises(InputError, match="is not a coupled-run checkpoint"):
        resume_run(tmp_path, fresh, Echo(), "couple", "a coupled-run")
