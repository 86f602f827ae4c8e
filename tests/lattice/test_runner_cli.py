"""The lattice command line: outputs, reproducibility, resume, and bad input."""

import csv
import json
from pathlib import Path

import meshio
import numpy as np
import pytest

from mesolab.cli import main
from mesolab.lattice.model import Lattice

SCENARIO = """
[specimen]
dimension = 2
size = [0.02, 0.02]
cell = 0.001
irregularity = 0.6
mesh = "delaunay"
notches = [ {{ x = 0.0, y = 0.01, width = 0.001, depth = 0.003 }} ]
seed = 4
{rotation}

[material]
k_l = 1.0
p = 0.6
p_compression = 0.2
eps_min = 0.0002
young = 20e9

[loading]
test = "tension"
edges = "smooth"
step = 2e-9
max_strain = 0.001
stop_at_fraction_of_peak = 0.3

[output]
every = 50
vtk_every = 2000
"""


def write_scenario(folder: Path, text: str = None, name="scenario.toml", rotation="") -> Path:
    path = folder / name
    path.write_text(text if text is not None else SCENARIO.format(rotation=rotation))
    return path


def read_rows(path: Path):
    with path.open() as handle:
        return list(csv.reader(handle))


def run(args):
    return main(args + ["--quiet"])


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    folder = tmp_path_factory.mktemp("run")
    scenario = write_scenario(folder)
    assert run(["run", str(scenario), "--out", str(folder / "out")]) == 0
    return folder, scenario, folder / "out"


def test_run_writes_the_contract_files(finished):
    _, _, out = finished
    summary = json.loads((out / "summary.json").read_text())
    for key in ("peak_stress", "strain_at_peak", "young_modulus", "poisson_ratio", "nodes",
                "beams", "springs", "broken_beams", "steps", "wall_time_s", "scenario"):
        assert key in summary
    assert summary["young_modulus"] == pytest.approx(20e9, rel=1e-3)  # by definition
    assert 0 < summary["strain_at_peak"] < 0.0002
    assert summary["broken_beams"] > 0
    curve = read_rows(out / "curve.csv")
    assert curve[0] == ["step", "strain", "stress", "lateral_strain", "broken_beams"]
    assert len(curve) > 10
    broken = read_rows(out / "broken.csv")
    assert broken[0] == ["step", "beam", "x", "y", "z", "phase", "strain"]
    assert len(broken) - 1 == summary["broken_beams"]
    assert all(float(row[6]) > 0.0002 for row in broken[1:])  # removed above eps_min
    for picture in ("curve.png", "cracks.png"):
        assert (out / picture).stat().st_size > 10_000
    snapshots = sorted(out.glob("lattice_*.vtu"))
    assert len(snapshots) >= 2
    mesh = meshio.read(snapshots[-1])
    assert mesh.cells[0].type == "line"
    assert len(mesh.cells[0].data) == summary["beams"]
    assert int(np.sum(mesh.cell_data["broken"][0])) == summary["broken_beams"]
    assert {"strain", "phase", "broken"} <= set(mesh.cell_data)
    assert (out / "checkpoint.npz").exists()


def test_same_seed_same_results(finished, tmp_path):
    _, scenario, out = finished
    assert run(["run", str(scenario), "--out", str(tmp_path / "again")]) == 0
    first = json.loads((out / "summary.json").read_text())
    second = json.loads((tmp_path / "again" / "summary.json").read_text())
    for key in ("peak_stress", "strain_at_peak", "poisson_ratio", "broken_beams", "steps"):
        assert first[key] == second[key]
    assert (out / "broken.csv").read_text() == (tmp_path / "again" / "broken.csv").read_text()


def test_resume_after_interruption_gives_the_same_result(finished, tmp_path, monkeypatch):
    _, scenario, out = finished
    original = Lattice.advance
    calls = {"n": 0}

    def interrupted(self, n_steps):
        calls["n"] += 1
        if calls["n"] == 25:
            raise KeyboardInterrupt
        return original(self, n_steps)

    monkeypatch.setattr(Lattice, "advance", interrupted)
    target = tmp_path / "resumed"
    assert run(["run", str(scenario), "--out", str(target)]) == 130
    assert (target / "checkpoint.npz").exists()
    assert not (target / "summary.json").exists()
    monkeypatch.setattr(Lattice, "advance", original)
    assert run(["run", str(scenario), "--out", str(target), "--resume"]) == 0
    for name in ("curve.csv", "broken.csv"):
        assert (target / name).read_text() == (out / name).read_text()
    a = json.loads((out / "summary.json").read_text())
    b = json.loads((target / "summary.json").read_text())
    assert a["peak_stress"] == b["peak_stress"] and a["steps"] == b["steps"]


def test_a_nonlocal_run_interrupted_after_its_first_removals_resumes_to_the_same_result(
        tmp_path, monkeypatch):
    """The non-local criterion's memo (its block bounds and each beam's last exact mean)
    is not in the checkpoint: a resumed run builds it afresh. Its removals are those of
    the full sum bit for bit, so the resumed run must break the same beams at the same
    steps as one that was never stopped, even when stopped once beams have broken."""
    text = SCENARIO.format(rotation="") + "\n[nonlocal]\nlength = 0.002\n"
    scenario = write_scenario(tmp_path, text)
    assert run(["run", str(scenario), "--out", str(tmp_path / "whole")]) == 0
    original = Lattice.advance
    seen = {"stopped": False, "step": None}

    def interrupted(self, n_steps):
        if not seen["stopped"] and not self.state.alive.all():
            seen["stopped"] = True
            seen["step"] = self.state.step
            raise KeyboardInterrupt
        return original(self, n_steps)

    monkeypatch.setattr(Lattice, "advance", interrupted)
    target = tmp_path / "resumed"
    assert run(["run", str(scenario), "--out", str(target)]) == 130
    assert seen["stopped"]
    monkeypatch.setattr(Lattice, "advance", original)
    assert run(["run", str(scenario), "--out", str(target), "--resume"]) == 0
    # the resumed part must itself decide removals, with the rebuilt memo
    after = [row for row in read_rows(target / "broken.csv")[1:] if int(row[0]) > seen["step"]]
    assert len(after) > 10
    for name in ("curve.csv", "broken.csv"):
        assert (target / name).read_text() == (tmp_path / "whole" / name).read_text()


def _interrupt_after_a_kernel(monkeypatch, call):
    """Ctrl-C arriving while the ``call``-th chunk's kernel runs: Python raises it right
    after the kernel returns, mid-pass."""
    import os
    import signal

    original = Lattice.advance
    calls = {"n": 0}

    def advance(self, n_steps):
        original(self, n_steps)
        calls["n"] += 1
        if calls["n"] == call:
            os.kill(os.getpid(), signal.SIGINT)

    monkeypatch.setattr(Lattice, "advance", advance)
    return original


@pytest.mark.parametrize("deferred", [True, False])
def test_an_interrupt_mid_pass_is_held_to_the_end_of_the_pass(finished, tmp_path,
                                                              monkeypatch, deferred):
    import contextlib
    import signal

    from mesolab.lattice import runner

    _, scenario, out = finished
    if not deferred:  # the control: what an undeferred interrupt does to a resume
        monkeypatch.setattr(runner, "deferred_interrupts", contextlib.nullcontext)
    # Ctrl-C as in a terminal, even where this test process was started in the
    # background by a script and so ignores SIGINT
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        original = _interrupt_after_a_kernel(monkeypatch, 25)
        target = tmp_path / "resumed"
        assert run(["run", str(scenario), "--out", str(target)]) == 130
        monkeypatch.setattr(Lattice, "advance", original)
        assert run(["run", str(scenario), "--out", str(target), "--resume"]) == 0
    finally:
        signal.signal(signal.SIGINT, previous)
    same = (target / "curve.csv").read_text() == (out / "curve.csv").read_text()
    assert same == deferred


def test_an_ignored_sigint_stays_ignored_while_a_pass_runs():
    # a background job started by a script ignores SIGINT; holding it must not undo that
    import signal

    from mesolab.lattice.runner import deferred_interrupts

    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with deferred_interrupts():
            assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
            assert signal.getsignal(signal.SIGTERM) is not signal.SIG_IGN
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, previous)


def test_rotated_specimen_gives_the_same_curve(finished, tmp_path):
    _, _, out = finished
    scenario = write_scenario(tmp_path, rotation="rotation = { angle = 30 }")
    assert run(["run", str(scenario), "--out", str(tmp_path / "rotated")]) == 0
    a = np.array([[float(v) for v in row] for row in read_rows(out / "curve.csv")[1:]])
    b = np.array([[float(v) for v in row] for row in read_rows(tmp_path / "rotated"
                                                               / "curve.csv")[1:]])
    n = min(len(a), len(b))
    peak = np.abs(a[:, 2]).max()
    np.testing.assert_allclose(a[:n, 2], b[:n, 2], atol=1e-6 * peak)
    sa = json.loads((out / "summary.json").read_text())
    sb = json.loads((tmp_path / "rotated" / "summary.json").read_text())
    assert sa["broken_beams"] == sb["broken_beams"]


BAD = [
    # a check across keys names the value it rejects, not the whole table
    ("[specimen]\nsize = [0.02, -0.02]\n",
     "specimen: size must be > 0 m in every direction (got [0.02, -0.02])"),
    ("[specimen]\nsize = [0.02, 0.02]\ncell = 0.015\n",
     "specimen: cell must be at most half the smallest side, 0.02 m (got 0.015)"),
    ("[specimen]\ncell = -0.001\n", "specimen.cell"),
    # a value of a union (a number or 'auto') gets one line for the whole union
    ("[loading]\nstep = 'fast'\n",
     "loading.step: input should be a valid number or 'auto' (got 'fast')"),
    ("[loading]\nstep = -1e-8\n",
     "loading.step: input should be greater than 0 or 'auto' (got -1e-08)"),
    # refused before anything is built, not after minutes of allocating (the memory
    # figure in the message is the machine's)
    ("[specimen]\ncell = 1e-9\n", "specimen: cell gives about 1e+16 nodes, which need"),
    ("[specimen]\ncolour = 1\n", "specimen.colour is not a known key"),
    ("[specimen]\nirregularity = 'high'\n", "specimen.irregularity"),
    ("[loading]\nstop_at_fraction_of_peak = 1.5\n", "loading.stop_at_fraction_of_peak"),
    ("[loading]\ntest = 'bend'\n", "loading.test"),
    ("[loading]\nstep = 'fast'\n", "loading.step"),
    ("[material]\neps_min = 0\n", "material.eps_min"),
    ("[specimen]\nsize=[0.02,0.02]\nnotches = [ { x = 0.05, y = 0.01, width = 0.001, "
     "depth = 0.003 } ]\n", "specimen.notches[0]"),
    ("[specimen]\nsize=[0.02,0.02]\nnotches = [ { x = 0.0, y = 0.01, width = 0.001, "
     "depth = 0.03 } ]\n", "specimen.notches[0].depth"),
    ("[tables]\n", "tables is not a known table"),
    ("this is = = not toml", "not valid TOML"),
]


@pytest.mark.parametrize("text, message", BAD)
def test_bad_scenarios_exit_2_with_one_line(tmp_path, capsys, text, message):
    scenario = write_scenario(tmp_path, text)
    out = tmp_path / "out"
    assert run(["run", str(scenario), "--out", str(out)]) == 2
    error = capsys.readouterr().err.strip()
    assert message in error
    assert "\n" not in error and "Traceback" not in error
    assert not out.exists() or not any(out.iterdir())


def test_missing_file_and_existing_results(finished, tmp_path, capsys):
    _, scenario, out = finished
    assert run(["run", str(tmp_path / "missing.toml")]) == 2
    assert "does not exist" in capsys.readouterr().err
    before = (out / "summary.json").read_text()
    assert run(["run", str(scenario), "--out", str(out)]) == 2
    assert "already holds results" in capsys.readouterr().err
    bad = write_scenario(tmp_path, "[specimen]\ncell = 0\n", name="bad.toml")
    assert run(["run", str(bad), "--out", str(out), "--overwrite"]) == 2
    assert (out / "summary.json").read_text() == before
    assert run(["run", str(scenario), "--out", str(tmp_path / "nothing"), "--resume"]) == 2
    assert "--resume needs" in capsys.readouterr().err


def test_help_is_available(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["--help"])
    assert exit_info.value.code == 0
    text = capsys.readouterr().out
    for word in ("demo", "run", "dic", "silo", "dem", "fem", "bench"):
        assert word in text


def test_overwrite_removes_a_stale_checkpoint_and_excludes_resume(finished, tmp_path, capsys):
    """An interrupted run's checkpoint must not outlive ``--overwrite``: a fresh run that
    is stopped before its first save would otherwise ``--resume`` the replaced run into
    the new run's files."""
    from mesolab.lattice.runner import prepare_output

    _, scenario, out = finished
    target = tmp_path / "stale"
    target.mkdir()
    (target / "checkpoint.npz").write_bytes(b"an older run's checkpoint")
    prepare_output(target, resume=False, overwrite=True)
    assert not (target / "checkpoint.npz").exists()
    assert run(["run", str(scenario), "--out", str(out), "--resume", "--overwrite"]) == 2
    assert "exclude each other" in capsys.readouterr().err


def test_a_specimen_that_cannot_be_built_leaves_the_output_folder_as_it_was(tmp_path,
                                                                            capsys):
    """The folder used to be made (and, under --overwrite, its stale checkpoint removed)
    before the specimen was built, so aggregates that do not fit left an empty folder, or
    a folder without the checkpoint it held."""
    text = SCENARIO.format(rotation="").replace("[material]\nk_l = 1.0\np = 0.6\n"
                                                "p_compression = 0.2\neps_min = 0.0002\n"
                                                "young = 20e9\n",
                                                '[phases]\npreset = "three-phase"\n\n'
                                                "[aggregates]\nfraction = 0.7\n")
    scenario = write_scenario(tmp_path, text)
    fresh = tmp_path / "fresh"
    assert run(["run", str(scenario), "--out", str(fresh)]) == 2
    assert "aggregate" in capsys.readouterr().err
    assert not fresh.exists()
    stale = tmp_path / "stale"
    stale.mkdir()
    (stale / "checkpoint.npz").write_bytes(b"an older run's checkpoint")
    assert run(["run", str(scenario), "--out", str(stale), "--overwrite"]) == 2
    assert (stale / "checkpoint.npz").read_bytes() == b"an older run's checkpoint"


def test_the_python_api_makes_its_output_folder(finished, tmp_path):
    """README's Python example: ``LatticeRun(scenario, "runs/tension").run()`` ended in a
    FileNotFoundError on a fresh machine, since only the command line made the folder."""
    from mesolab.lattice.runner import LatticeRun
    from mesolab.lattice.scenario import load_scenario

    _, scenario, out = finished
    target = tmp_path / "runs" / "tension"
    summary = LatticeRun(load_scenario(scenario), target, quiet=True).run()
    assert (target / "summary.json").is_file()
    assert read_rows(target / "curve.csv") == read_rows(out / "curve.csv")
    assert summary["peak_stress"] == json.loads((out / "summary.json").read_text())["peak_stress"]
