"""``mesolab silo``: outputs, validation before writing, exit statuses."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mesolab.cli import main

SCENARIO = """
[silo]
preset = "mass_flow"
cell = 0.002
{extra_silo}
[automaton]
model = "voids"
rule = "B"
probabilities = [0.3, 0.15, 0.1, 0.15, 0.3]
seed = 1
{extra_automaton}
[run]
until_empty = true
frames = 8
"""


def write(tmp_path, extra_silo="", extra_automaton="", name="scenario.toml"):
    path = tmp_path / name
    path.write_text(SCENARIO.format(extra_silo=extra_silo, extra_automaton=extra_automaton))
    return path


def test_run_writes_all_outputs(tmp_path):
    out = tmp_path / "out"
    assert main(["silo", str(write(tmp_path)), "--out", str(out), "--quiet"]) == 0
    for name in ("discharge.csv", "flow_counts.npy", "grid.json", "summary.json",
                 "flow_rate.png", "density.png", "discharge.gif", "discharge.png"):
        assert (out / name).is_file(), name
    summary = json.loads((out / "summary.json").read_text())
    assert summary["mass_balance_ok"] and summary["in_silo"] == 0
    assert summary["flow_type"] == "mass"
    table = np.loadtxt(out / "discharge.csv", delimiter=",", skiprows=1)
    assert (out / "discharge.csv").read_text().startswith("step,discharged,in_silo")
    np.testing.assert_array_equal(table[:, 1] + table[:, 2], summary["initial"])
    grid = json.loads((out / "grid.json").read_text())
    assert grid["shape"] == list(np.load(out / "flow_counts.npy").shape)
    assert grid["up_axis"] == 0 and grid["cell"] == 0.002
    assert len(list(out.glob("pattern_*.png"))) >= 4


@pytest.mark.parametrize("extra_silo, extra_automaton, message", [
    ("headroom = -0.01", "", "silo.headroom"),
    ("", "outflow_interval = 0", "automaton.outflow_interval"),
    ("", "probabilities = [0.5, 0.5]\n", "5 values"),
    ("colour = 'red'", "", "silo.colour"),
    ("", "p = 0.2", "does not apply"),
    ("outlet = 0.5", "", "silo.outlet"),
])
def test_bad_input_exits_2_without_touching_results(tmp_path, capsys, extra_silo,
                                                    extra_automaton, message):
    out = tmp_path / "out"
    out.mkdir()
    (out / "summary.json").write_text("precious")
    scenario = SCENARIO.format(extra_silo=extra_silo, extra_automaton=extra_automaton)
    if "probabilities = [0.5" in extra_automaton:
        scenario = scenario.replace("probabilities = [0.3, 0.15, 0.1, 0.15, 0.3]\n", "")
    path = tmp_path / "bad.toml"
    path.write_text(scenario)
    assert main(["silo", str(path), "--out", str(out), "--quiet"]) == 2
    error = capsys.readouterr().err.strip()
    assert message in error and "\n" not in error
    assert (out / "summary.json").read_text() == "precious"
    assert sorted(p.name for p in out.iterdir()) == ["summary.json"]


def test_missing_file_exits_2(tmp_path):
    assert main(["silo", str(tmp_path / "nope.toml"), "--quiet"]) == 2


def test_lattice_gas_scenario(tmp_path):
    path = tmp_path / "gas.toml"
    path.write_text("""
[silo]
preset = "mass_flow"
grid = "hexagonal"
cell = 0.004
[automaton]
model = "lattice_gas"
settle_steps = 50
[run]
steps = 300
frames = 5
""")
    out = tmp_path / "gas"
    assert main(["silo", str(path), "--out", str(out), "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["mass_balance_ok"] and summary["discharged"] > 0
    assert (out / "discharge.gif").is_file() and (out / "flow_counts.npy").is_file()


def test_help_explains_threads_and_resume(capsys):
    with pytest.raises(SystemExit):
        main(["silo", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "--threads N sets the threads of the silo kernels" in text
    assert "never depend on the thread count" in text
    assert "--resume" in text and "--overwrite" in text


# -- checkpoints and --resume -------------------------------------------------------------

GAS_SCENARIO = """
[silo]
preset = "mass_flow"
grid = "hexagonal"
cell = 0.004
[automaton]
model = "lattice_gas"
settle_steps = 120
seed = 4
[run]
steps = 400
frames = 5
"""

DETERMINISTIC = ("discharge.csv", "flow_counts.npy", "summary.json")


def interrupt_after(monkeypatch, cls, calls, action):
    """Make the ``calls``-th ``cls.advance`` end with ``action`` (a signal or an error)."""
    import os
    import signal

    original = cls.advance
    seen = {"n": 0}

    def advance(self, *args, **kwargs):
        result = original(self, *args, **kwargs)
        seen["n"] += 1
        if seen["n"] == calls:
            if action == "crash":
                raise RuntimeError("simulated crash")
            os.kill(os.getpid(), getattr(signal, action))
        return result

    monkeypatch.setattr(cls, "advance", advance)
    return original


def assert_same_results(a, b):
    for name in DETERMINISTIC:
        assert (a / name).read_bytes() == (b / name).read_bytes(), name


@pytest.mark.parametrize("model, calls, action", [
    ("voids", 9, "SIGINT"), ("voids", 17, "SIGTERM"),
    ("gas", 2, "SIGTERM"),       # while the fill settles (chunks of 50 steps)
    ("gas", 7, "SIGINT"),        # during the discharge
])
def test_interrupted_run_resumes_to_identical_results(tmp_path, monkeypatch, model, calls,
                                                      action):
    from mesolab.silo.lattice_gas import LatticeGas
    from mesolab.silo.voids import VoidAutomaton

    if model == "voids":
        path, cls = write(tmp_path), VoidAutomaton
    else:
        path, cls = tmp_path / "gas.toml", LatticeGas
        path.write_text(GAS_SCENARIO)
    whole, parts = tmp_path / "whole", tmp_path / "parts"
    assert main(["silo", str(path), "--out", str(whole), "--quiet"]) == 0
    assert not (whole / "checkpoint.npz").exists()          # dropped when finished
    original = interrupt_after(monkeypatch, cls, calls, action)
    assert main(["silo", str(path), "--out", str(parts), "--quiet"]) == 130
    monkeypatch.setattr(cls, "advance", original)
    assert (parts / "checkpoint.npz").exists() and not (parts / "summary.json").exists()
    with np.load(parts / "checkpoint.npz") as data:
        step = json.loads(str(data["meta"]))
    final = json.loads((whole / "summary.json").read_text())["steps"]
    assert 0 < (step["automaton"]["step"] if model == "voids" else step["gas"]["step"]) < \
        final + (0 if model == "voids" else 120)
    assert main(["silo", str(path), "--out", str(parts), "--quiet", "--resume"]) == 0
    assert_same_results(whole, parts)
    assert not (parts / "checkpoint.npz").exists()


def test_periodic_checkpoint_survives_a_crash(tmp_path, monkeypatch):
    """A crash (no signal, no last-moment save) loses at most the work since the last
    periodic checkpoint; resuming from it still gives the uninterrupted results."""
    from mesolab.silo.voids import VoidAutomaton

    path = write(tmp_path)
    path.write_text(path.read_text().replace("frames = 8", "frames = 8\ncheckpoint_seconds = 1e-9"))
    whole, parts = tmp_path / "whole", tmp_path / "parts"
    assert main(["silo", str(path), "--out", str(whole), "--quiet"]) == 0
    original = interrupt_after(monkeypatch, VoidAutomaton, 12, "crash")
    with pytest.raises(RuntimeError, match="simulated crash"):
        main(["silo", str(path), "--out", str(parts), "--quiet"])
    monkeypatch.setattr(VoidAutomaton, "advance", original)
    assert main(["silo", str(path), "--out", str(parts), "--quiet", "--resume"]) == 0
    assert_same_results(whole, parts)


def test_existing_results_need_resume_or_overwrite(tmp_path, capsys):
    path = write(tmp_path)
    out = tmp_path / "out"
    assert main(["silo", str(path), "--out", str(out), "--quiet"]) == 0
    before = (out / "summary.json").read_bytes()
    capsys.readouterr()
    assert main(["silo", str(path), "--out", str(out), "--quiet"]) == 2
    assert "already holds results" in capsys.readouterr().err
    assert main(["silo", str(path), "--out", str(out), "--quiet", "--resume"]) == 2
    assert "nothing to resume" in capsys.readouterr().err
    assert main(["silo", str(path), "--out", str(tmp_path / "none"), "--quiet",
                 "--resume"]) == 2
    assert "--resume needs" in capsys.readouterr().err
    assert main(["silo", str(path), "--out", str(out), "--quiet", "--overwrite"]) == 0
    assert (out / "summary.json").read_bytes() == before      # same seed, same results
    timing = json.loads((out / "timing.json").read_text())
    assert timing["wall_time_s"] > 0 and timing["cell_updates_per_s"] > 0


def test_resume_refuses_a_checkpoint_of_another_scenario(tmp_path, monkeypatch, capsys):
    from mesolab.silo.voids import VoidAutomaton

    path = write(tmp_path)
    out = tmp_path / "out"
    original = interrupt_after(monkeypatch, VoidAutomaton, 3, "SIGINT")
    assert main(["silo", str(path), "--out", str(out), "--quiet"]) == 130
    monkeypatch.setattr(VoidAutomaton, "advance", original)
    other = write(tmp_path, extra_automaton="", name="other.toml")
    other.write_text(other.read_text().replace("seed = 1", "seed = 2"))
    capsys.readouterr()
    assert main(["silo", str(other), "--out", str(out), "--quiet", "--resume"]) == 2
    assert "different scenario" in capsys.readouterr().err
    assert (out / "checkpoint.npz").exists()
