"""The thread count of the lattice kernels, chosen by timing (mesolab.lattice.threads)."""

from __future__ import annotations

import numba
import pytest

from mesolab.lattice.threads import SERIAL_BELOW_ELEMENTS, ThreadChooser, use_threads

needs_two = pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2,
                               reason="numba has a single thread here")


@pytest.fixture
def two_threads():
    previous = numba.get_num_threads()
    numba.set_num_threads(2)
    yield
    numba.set_num_threads(previous)


def _drive(chooser, seconds_per_step, calls, steps=20):
    """Run ``calls`` calls with a fake clock; returns the thread counts chosen."""
    chosen = []
    for _ in range(calls):
        threads = chooser.choose()
        chosen.append(threads)
        chooser.record(threads, seconds_per_step(threads) * steps, steps)
    return chosen


@needs_two
def test_a_small_lattice_always_runs_on_one_thread(two_threads):
    chooser = ThreadChooser(SERIAL_BELOW_ELEMENTS - 1)
    # even if one thread were timed slower
    assert set(_drive(chooser, lambda t: 1.0 if t == 1 else 0.1, 50)) == {1}


@needs_two
def test_the_faster_count_is_kept_and_the_other_tried_now_and_then(two_threads):
    chooser = ThreadChooser(10 * SERIAL_BELOW_ELEMENTS, probe_every=10)
    # idle machine: two threads twice as fast
    chosen = _drive(chooser, lambda t: 1e-3 / t, 100)
    assert chosen[:3] == [2, 1, 2]  # untimed first call, then one try of each
    # only the probes, every 10 x (2 ms / 1 ms) = 20 calls
    assert chosen[3:].count(1) == pytest.approx(97 / 20, abs=1)
    # the machine gets busy: two threads become 2.5x slower than one
    chosen = _drive(chooser, lambda t: 1e-3 if t == 1 else 2.5e-3, 100)
    assert chosen[-50:].count(2) <= 3  # followed within a probe or two
    # a far slower other count is tried far less often: the tries cost ~1/probe_every
    chosen = _drive(chooser, lambda t: 1e-3 if t == 1 else 30e-3, 600)
    tries = chosen[-500:].count(2)
    assert 1 <= tries <= 3
    assert tries * 30e-3 / (500 * 1e-3) < 0.2


@needs_two
def test_the_first_call_is_not_timed(two_threads):
    chooser = ThreadChooser(10 * SERIAL_BELOW_ELEMENTS)
    chooser.record(chooser.choose(), 100.0, 10)  # a compile, say
    assert chooser.mean == {}


@needs_two
def test_use_threads_restores_the_count_even_after_an_error(two_threads):
    with use_threads(1):
        assert numba.get_num_threads() == 1
    assert numba.get_num_threads() == 2
    with pytest.raises(RuntimeError), use_threads(1):
        raise RuntimeError
    assert numba.get_num_threads() == 2


@needs_two
def test_a_fixed_count_is_used_as_given_up_to_numbas(two_threads):
    # for benchmarks: the count asked for, whatever the size and the timings
    chooser = ThreadChooser(10, fixed=2)
    assert set(_drive(chooser, lambda t: 1.0 if t == 2 else 0.1, 10)) == {2}
    assert ThreadChooser(10, fixed=5).choose() == 2
    assert ThreadChooser(10 * SERIAL_BELOW_ELEMENTS, fixed=1).choose() == 1
