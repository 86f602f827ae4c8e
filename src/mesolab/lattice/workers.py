"""Many lattice runs at once in worker processes, stoppable: ``--jobs`` of ``mesolab
verify`` and ``mesolab sweep``.

Workers are spawned, not forked: a forked child of a process whose OpenMP threads have
run can hang. Each worker may use all the threads; its lattice's thread chooser
(:mod:`mesolab.lattice.threads`) falls back to one while the others hold the cores, so
results never depend on the number of jobs.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
from collections.abc import Callable, Sequence


def use_threads(threads: int | None) -> None:
    """A worker's Numba threads: ``threads`` (at most the cores Numba sees, at least
    one), or unchanged for None."""
    if threads is not None:
        import numba

        numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))


def run_in_workers(function: Callable, arguments: Sequence[tuple], jobs: int,
                   done: Callable[[int, object], None],
                   started: Callable[[int], None] | None = None) -> None:
    """``function(*arguments[i])`` for every i in ``jobs`` worker processes; ``done(i,
    result)`` in this process as each finishes (in the order they finish), and
    ``started(i)``, if given, as each is handed to a worker.

    At most one call per worker is handed over at a time. The executor queues submitted
    calls ahead of its workers, and a call queued so cannot be cancelled: after an
    interruption (Ctrl-C reaches the workers too; they save their checkpoints and stop)
    it would start in the freed worker and this process would wait for it to finish,
    which for a lattice run can be hours. An exception in a call, or an interruption
    here, is raised after the running calls have ended. An exception in ``done`` or
    ``started`` (a closed stdout, a full disk) first stops the running calls as SIGTERM
    does (a lattice run saves its checkpoint), instead of waiting for them to finish.

    In the workers, SIGINT and SIGTERM stop a call under way and are ignored between
    calls (:func:`_worker_signals`): a worker killed while it waits for work dies holding
    the call queue's lock, and the executor's shutdown then waits for ever on the others.
    """
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    context = multiprocessing.get_context("spawn")
    waiting = list(range(len(arguments)))
    with ProcessPoolExecutor(max_workers=jobs, mp_context=context,
                             initializer=_worker_signals) as pool:
        running = {}
        while waiting or running:
            while waiting and len(running) < jobs:
                index = waiting.pop(0)
                running[pool.submit(_call, function, *arguments[index])] = index
                if started is not None:
                    _stopping_workers_on_error(started, index)
            finished, _ = wait(running, return_when=FIRST_COMPLETED)
            for future in finished:
                index = running.pop(future)
                _stopping_workers_on_error(done, index, future.result())


#: Whether this worker process is running a call (only read in worker processes).
_BUSY = {"call": False}


def _worker_signals() -> None:
    """Initializer of each worker process: SIGINT and SIGTERM raise KeyboardInterrupt
    while a call runs (a lattice run puts its own handler in place while it steps, saves
    its checkpoint and stops) and do nothing between calls, unless the process that
    started the worker has gone (then they end it). A waiting worker has nothing to stop,
    the executor's shutdown ends it, and killed there (SIGTERM's default) it would leave
    the call queue's lock taken: the other workers, and this process's shutdown, would
    then wait for ever (a sweep stopped with ``kill`` while its last run ran alone hung
    so until 2026-12-24)."""
    for number in (signal.SIGINT, signal.SIGTERM):
        # a signal the process ignores stays ignored (a background job's SIGINT)
        if signal.getsignal(number) is not signal.SIG_IGN:
            signal.signal(number, _worker_signal)


def _worker_signal(signum, frame) -> None:
    if _BUSY["call"]:
        raise KeyboardInterrupt
    parent = multiprocessing.parent_process()
    if parent is not None and not parent.is_alive():
        # an orphan (its command was killed outright, e.g. kill -9): no queue left to
        # keep, nothing to save, and `kill` must still end it
        os._exit(128 + signum)


def _call(function: Callable, *arguments):
    """``function(*arguments)`` in a worker, marked as under way for its signals."""
    _BUSY["call"] = True
    try:
        return function(*arguments)
    finally:
        _BUSY["call"] = False


def _stopping_workers_on_error(callback: Callable, *values) -> None:
    """``callback(*values)``; if it raises, the worker processes are told to stop first.
    This process cannot go on then, and leaving the executor waits for the running
    calls, which for a lattice run can be hours."""
    try:
        callback(*values)
    except Exception:
        _stop_workers()
        raise


def _stop_workers() -> None:
    """SIGTERM to this process's worker processes: a lattice run in one saves its
    checkpoint and stops (its handler in :meth:`mesolab.lattice.runner.LatticeRun.run`)."""
    for child in multiprocessing.active_children():
        with contextlib.suppress(OSError):
            os.kill(child.pid, signal.SIGTERM)


@contextlib.contextmanager
def stop_on_sigterm():
    """SIGTERM as an interruption (:class:`KeyboardInterrupt`) while the block runs,
    between runs too (a run's own handler takes over while it runs: the lattice
    runner's, or :class:`mesolab.core.checkpoint.Guard`). Sent to this process alone
    (``kill PID``), it is passed on to the worker processes of :func:`run_in_workers`,
    which save their checkpoints; sent to the whole process group (``timeout``), the
    workers get it twice within a second, which they count once. A SIGTERM the process
    ignores stays ignored."""
    def handler(signum, frame):
        _stop_workers()
        raise KeyboardInterrupt

    try:
        previous = signal.getsignal(signal.SIGTERM)
        if previous is signal.SIG_IGN:
            previous = None
        else:
            signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread: leave the signals alone
        previous = None
    try:
        yield
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
