"""The checkpoint guard of silo, DEM and FEM runs: deferred signals, ignored ones kept."""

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
