"""Plain progress lines of long runs (mesolab.lattice.progress), where no bar can draw."""

import io
import re

import numpy as np
import pytest
from test_runner_cli import write_scenario

from mesolab.cli import main
from mesolab.lattice import runner
from mesolab.lattice.progress import ProgressLines


class FakeClock:
    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def test_a_line_every_interval_with_rate_and_an_upper_bound_of_the_time_left():
    clock, stream = FakeClock(), io.StringIO()
    lines = ProgressLines("case/run", seconds=60.0, stream=stream, clock=clock)
    lines.start(step=1000, bound=101_000)
    clock.now += 30.0
    assert not lines.update(2000, lambda: "strain 1.00e-04, 2.5 MPa", 0)  # too soon: nothing printed
    clock.now += 70.0  # 100 s after the start, 10 000 steps done: 100 steps/s
    assert lines.update(11_000, lambda: "strain 2.20e-04, 5.25 MPa", 1234)
    text = stream.getvalue()
    assert text.count("\n") == 1
    assert text.startswith("mesolab: case/run step 11 000 / <= 101 000, strain 2.20e-04, "
                           "5.25 MPa, 1 234 broken, 100 s, 100 steps/s, ")
    # 90 000 steps left at 100 steps/s: at most 15 min
    assert text.rstrip().endswith("<= 15.0 min left")
    clock.now += 59.0
    # the interval counts from the last line
    assert not lines.update(12_000, lambda: "strain 2.30e-04, 5.3 MPa", 1300)
    with pytest.raises(ValueError, match="seconds"):
        ProgressLines("x", seconds=-1.0)


class ClosedPipe(io.StringIO):
    def write(self, text):
        raise BrokenPipeError(32, "Broken pipe")


def test_a_closed_stream_stops_the_lines_not_the_run():
    """The reader of the lines has gone (``| head``): no error reaches the run loop,
    and no further line is tried."""
    clock, stream = FakeClock(), ClosedPipe()
    lines = ProgressLines("case/run", seconds=60.0, stream=stream, clock=clock)
    lines.start(step=0, bound=1000)
    clock.now += 61.0
    assert not lines.update(10, lambda: "strain 1e-05", 0)
    clock.now += 1e6
    formatted = []
    assert not lines.update(20, lambda: formatted.append(1) or "strain 2e-05", 0)
    assert formatted == []                       # nothing was even formatted


def test_the_label_keeps_its_commas():
    clock, stream = FakeClock(), io.StringIO()
    lines = ProgressLines("fraction=0.3,seed=2", seconds=0.0, stream=stream, clock=clock)
    lines.start(step=0, bound=20_000)
    clock.now += 1.0
    assert lines.update(12_000, lambda: "strain 1.00e-04, 2.5 MPa", 0)
    assert stream.getvalue().startswith("mesolab: fraction=0.3,seed=2 step 12 000 / <= 20 000")


def test_a_resumed_run_rates_only_the_steps_of_this_invocation():
    clock, stream = FakeClock(), io.StringIO()
    lines = ProgressLines("r", seconds=0.0, stream=stream, clock=clock)
    lines.start(step=50_000, bound=60_000)  # continued from a checkpoint at 50 000
    clock.now += 10.0
    lines.update(51_000, lambda: "strain 0", 0)
    assert ", 100 steps/s, <= 90 s left" in stream.getvalue()


def test_a_run_without_a_terminal_prints_progress_lines(tmp_path, monkeypatch, capsys):
    """Redirected to a log (no tty: no bar), a run that is not quiet reports on stderr;
    --quiet keeps it silent but for warnings (this scenario's step is below Eq. 4.26's
    bound)."""
    monkeypatch.setattr(runner, "PROGRESS_SECONDS", 0.0)
    path = write_scenario(tmp_path)
    assert main(["run", str(path), "--out", str(tmp_path / "loud")]) == 0
    err = capsys.readouterr().err
    found = re.findall(r"^mesolab: \S*loud step ([\d ]+) / <= [\d ]+, strain", err, re.M)
    steps = [int(s.replace(" ", "")) for s in found]
    assert len(steps) > 3 and steps == sorted(steps)
    assert main(["run", str(path), "--out", str(tmp_path / "quiet"), "--quiet"]) == 0
    lines = capsys.readouterr().err.splitlines()
    assert [line for line in lines if not line.startswith("mesolab run: warning:")] == []


def test_past_its_bound_a_line_gives_no_time_left():
    clock, stream = FakeClock(), io.StringIO()
    lines = ProgressLines("r", seconds=0.0, stream=stream, clock=clock)
    lines.start(step=0, bound=1000)
    clock.now += 10.0
    lines.update(1500, lambda: "strain 0", 0)
    assert stream.getvalue().rstrip().endswith("150 steps/s")


def test_a_bending_run_is_bounded_by_its_deflection_and_reports_force(tmp_path):
    """The bound of a deflection-controlled beam is max_deflection (D/200) over the
    increment, not max_strain; its lines give the load point's deflection and force."""
    from mesolab.lattice import verify_bending
    from mesolab.lattice.runner import LatticeRun
    from mesolab.lattice.scenario import parse_scenario

    data = verify_bending.bending(0.04, 0.004)
    data["loading"]["max_steps"] = 600
    run = LatticeRun(parse_scenario(data), tmp_path, quiet=True)
    assert run.step_bound() == 600  # max_steps first
    data["loading"]["max_steps"] = 10**9
    run = LatticeRun(parse_scenario(data), tmp_path, quiet=True)
    limit = data["loading"]["max_deflection"]  # verify's beams stop at D/250
    assert run.step_bound() == int(np.ceil(limit / run.increment))
    del data["loading"]["max_deflection"]
    run = LatticeRun(parse_scenario(data), tmp_path, quiet=True)
    assert run.step_bound() == int(np.ceil(data["loading"]["depth"] / 200 / run.increment))
    stream = io.StringIO()
    data["loading"]["max_steps"] = 600
    run = LatticeRun(parse_scenario(data), tmp_path, quiet=True,
                     progress=ProgressLines("beam", 0.0, stream=stream))
    run.run()
    assert re.search(r"^mesolab: beam step 600 / <= 600, deflection [\d.e-]+ mm, force "
                     r"[\d.e-]+ kN, 0 broken", stream.getvalue(), re.M)
