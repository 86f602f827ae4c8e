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


def _stoppable(folder, index, seconds, wait_for):
    """Like a lattice run in a worker: SIGTERM stops it (its Guard saves a checkpoint).
    Waits for the file ``wait_for`` first (None: not), then runs ``seconds``; writes
    how it ended."""
    def stop(signum, frame):
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, stop)   # and put back, as a lattice run does
    try:
        (folder / f"started_{index}").write_text(str(os.getpid()))
        while wait_for is not None and not (folder / wait_for).exists():
            time.sleep(0.01)
        try:
            for _ in range(int(seconds / 0.01)):
                time.sleep(0.01)
        except KeyboardInterrupt:
            (folder / f"ended_{index}").write_text("stopped")
            return "stopped"
        (folder / f"ended_{index}").write_text("completed")
        return "completed"
    finally:
        signal.signal(signal.SIGTERM, previous)


def test_a_failing_callback_stops_the_running_calls_instead_of_waiting_for_them(tmp_path):
    """``done`` raising (a closed stdout, a full disk) while another call runs: that call
    is stopped as SIGTERM stops a lattice run, not waited for (it would run 60 s here,
    hours for a lattice run)."""
    # the first call ends once the second is under way, with its SIGTERM handler set
    arguments = [(tmp_path, 0, 0.0, "started_1"), (tmp_path, 1, 60.0, None)]

    def done(index, result):
        raise BrokenPipeError(32, "Broken pipe")

    with pytest.raises(BrokenPipeError):
        run_in_workers(_stoppable, arguments, 2, done)
    assert (tmp_path / "ended_0").read_text() == "completed"
    assert (tmp_path / "ended_1").read_text() == "stopped"


_STOPPED_WHILE_ONE_WORKER_WAITS = """
import os, signal, sys
from pathlib import Path
from test_workers import _stoppable
from mesolab.lattice.workers import run_in_workers, stop_on_sigterm

folder = Path(sys.argv[1])
def done(index, result):
    # call 0's worker now waits for work (there is none), call 1's is under way
    os.kill(os.getpid(), signal.SIGTERM)          # `kill PID` of the command
try:
    with stop_on_sigterm():
        run_in_workers(_stoppable, [(folder, 0, 0.0, "started_1"), (folder, 1, 60.0, None)],
                       2, done)
except KeyboardInterrupt:
    print("interrupted")
"""


def test_sigterm_while_a_worker_waits_for_work_stops_the_others_and_ends(tmp_path):
    """The last run of a sweep under way alone, the other worker waiting, and SIGTERM
    (relayed to the workers): the waiting worker must not die holding the call queue's
    lock, or the running one, once stopped, and the shutdown wait for ever (until
    2026-12-24 they did: a sweep stopped so hung). In a child process, so that a hang
    fails the test instead of stopping the suite."""
    import subprocess
    import sys
    from pathlib import Path

    here = Path(__file__).resolve().parent
    environment = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(here), os.environ.get("PYTHONPATH", "")]))
    result = subprocess.run([sys.executable, "-c", _STOPPED_WHILE_ONE_WORKER_WAITS,
                             str(tmp_path)], capture_output=True, text=True, timeout=120,
                            env=environment, cwd=here)
    assert result.stdout.strip() == "interrupted", result.stderr
    assert (tmp_path / "ended_0").read_text() == "completed"
    assert (tmp_path / "ended_1").read_text() == "stopped"
    assert "Traceback" not in result.stderr


_ORPHANED = """
import os, sys, time
from pathlib import Path
from test_workers import _stoppable
from mesolab.lattice.workers import run_in_workers

folder = Path(sys.argv[1])
# call 0 holds its worker until call 1 has started, so each runs in its own worker; both
# end at once, and the command then waits (in done), its two workers waiting for work,
# until the test kills it outright
run_in_workers(_stoppable, [(folder, 0, 0.0, "started_1"), (folder, 1, 0.0, None)], 2,
               lambda index, result: time.sleep(120))
"""


def _ended(pid: int) -> bool:
    """Whether process ``pid`` is gone or a zombie (reparented orphans may stay unreaped)."""
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().rsplit(")", 1)[1].split()[0] in ("Z", "X")
    except FileNotFoundError:
        return True


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="reads /proc")
def test_workers_orphaned_by_kill_minus_9_still_end_on_sigterm(tmp_path):
    """Waiting workers ignore SIGTERM while their command lives (above); once it has
    been killed outright they must still end on `kill`, not linger until SIGKILL."""
    import subprocess
    import sys
    from pathlib import Path

    here = Path(__file__).resolve().parent
    environment = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(here), os.environ.get("PYTHONPATH", "")]))
    # stderr: the killed command's resource tracker warns of the semaphores it leaves
    command = subprocess.Popen([sys.executable, "-c", _ORPHANED, str(tmp_path)],
                               env=environment, cwd=here, stderr=subprocess.DEVNULL)
    workers = []
    try:
        for _ in range(3000):                     # both calls ran: two workers, waiting
            if all((tmp_path / f"started_{i}").exists() for i in (0, 1)):
                workers = [int((tmp_path / f"started_{i}").read_text()) for i in (0, 1)]
                break
            time.sleep(0.01)
        assert len(set(workers)) == 2
        time.sleep(0.5)                           # both back in the call queue
    finally:
        command.kill()
        command.wait(timeout=60)
    for pid in workers:
        os.kill(pid, signal.SIGTERM)
    for _ in range(3000):
        if all(_ended(pid) for pid in workers):
            break
        time.sleep(0.01)
    lingering = [pid for pid in workers if not _ended(pid)]
    for pid in lingering:
        os.kill(pid, signal.SIGKILL)
    assert not lingering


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
