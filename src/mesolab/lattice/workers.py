"""Many lattice runs at once in worker processes, stoppable: ``--jobs`` of ``mesolab
verify`` and ``mesolab sweep``.

Workers are spawned, not forked: a forked child of a process whose OpenMP threads have
run can hang. Each worker may use all the threads; its lattice's thread chooser
(:mod:`mesolab.lattice.threads`) falls back to one while the others hold the cores, so
results never depend on the number of jobs.
"""

from __future__ import annotations

import contextlib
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
    here, is raised after the running calls have ended.
    """
    import multiprocessing
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    context = multiprocessing.get_context("spawn")
    waiting = list(range(len(arguments)))
    with ProcessPoolExecutor(max_workers=jobs, mp_context=context) as pool:
        running = {}
        while waiting or running:
            while waiting and len(running) < jobs:
                index = waiting.pop(0)
                running[pool.submit(function, *arguments[index])] = index
                if started is not None:
                    started(index)
            finished, _ = wait(running, return_when=FIRST_COMPLETED)
            for future in finished:
                done(running.pop(future), future.result())


@contextlib.contextmanager
def stop_on_sigterm():
    """SIGTERM as an interruption (:class:`KeyboardInterrupt`) while the block runs,
    between runs too (a run's own handler takes over while it runs,
    :class:`mesolab.core.checkpoint.Guard`). Sent to this process alone (``kill PID``),
    it is passed on to the worker processes of :func:`run_in_workers`, which save their
    checkpoints; sent to the whole process group (``timeout``), the workers get it
    twice within a second, which they count once. A SIGTERM the process ignores stays
    ignored."""
    import multiprocessing

    def handler(signum, frame):
        for child in multiprocessing.active_children():
            with contextlib.suppress(OSError):
                os.kill(child.pid, signal.SIGTERM)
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
