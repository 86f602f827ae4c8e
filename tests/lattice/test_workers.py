"""Runs in worker processes (``--jobs``): no run starts after an interruption, SIGTERM
is an interruption, results come back with their index."""

import os
import signal
import time

import pytest

from mesolab.lattice.workers import run_in_workers, stop_on_sigterm


def _task(folder, index, seconds):
    # module level: the spawned workers import it by name
    (folder / f"started_{index}").write_text(str(os.getpid()))
    time.sleep(seconds)
    return index * 10


def test_every_call_comes_back_with_its_index(tmp_path):
    results = {}
    run_in_workers(_task, [(tmp_path, i, 0.0) for i in range(5)], 2,
                   lambda i, r: results.__setitem__(i, r))
    assert results == {i: i * 10 for i in range(5)}


def test_each_call_is_said_started_before_it_ends_and_at_most_jobs_run_at_once(tmp_path):
    events = []
    run_in_workers(_task, [(tmp_path, i, 0.2) for i in range(5)], 2,
                   lambda i, r: events.append(("done", i)),
                   started=lambda i: events.append(("started", i)))
    assert sorted(events) == sorted([("started", i) for i in range(5)] +
                                    [("done", i) for i in range(5)])
    under_way = set()
    for event, index in events:
        if event == "started":
            under_way.add(index)
            assert len(under_way) <= 2
        else:
            assert index in under_way                 # said started before it ended
            under_way.remove(index)


def test_no_call_starts_after_an_interruption(tmp_path):
    # the first call ends at once, the second later; the interruption comes with the
    # first result. A call queued ahead in the executor (as all were, once) would start
    # in the worker the first one freed.
    arguments = [(tmp_path, 0, 0.0), (tmp_path, 1, 3.0), (tmp_path, 2, 0.0), (tmp_path, 3, 0.0)]

    def interrupted(index, result):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_in_workers(_task, arguments, 2, interrupted)
    started = sorted(p.name for p in tmp_path.iterdir())
    assert started == ["started_0", "started_1"]


def test_sigterm_is_an_interruption_and_the_handler_is_put_back():
    previous = signal.getsignal(signal.SIGTERM)
    with pytest.raises(KeyboardInterrupt), stop_on_sigterm():
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5.0)   # the handler raises at once
    assert signal.getsignal(signal.SIGTERM) == previous
    # a SIGTERM the process ignores stays ignored
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    try:
        with stop_on_sigterm():
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(0.2)
        assert signal.getsignal(signal.SIGTERM) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGTERM, previous)
