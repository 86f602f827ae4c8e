"""Interruptions as a user makes them: ``timeout`` (SIGTERM to the command and again to its
process group), a second Ctrl-C while the checkpoint is written, an interruption before
the first checkpoint; what is left on disk and what the message says about it."""

from __future__ import annotations

import json
import os
import signal

import numpy as np
import pytest

from mesolab.cli import main
from mesolab.core import checkpoint
from mesolab.core.checkpoint import Guard, Interrupted

SILO = """
[silo]
preset = "mass_flow"
cell = 0.002
[automaton]
model = "voids"
rule = "B"
probabilities = [0.3, 0.15, 0.1, 0.15, 0.3]
seed = 1
[run]
until_empty = true
frames = 8
"""


def test_a_repeated_sigterm_is_one_request_and_a_signal_while_saving_waits(tmp_path):
    """``timeout`` delivers SIGTERM twice within microseconds; a second Ctrl-C may come
    while the checkpoint is written. Neither may stop the run before its checkpoint."""
    with Guard(3600.0) as guard:
        os.kill(os.getpid(), signal.SIGTERM)
        try:
            os.kill(os.getpid(), signal.SIGTERM)      # the process group's copy
        except Interrupted:
            pytest.fail("the process group's copy of SIGTERM stopped the run unsaved")
        assert guard.requested == signal.SIGTERM

        def save():
            os.kill(os.getpid(), signal.SIGINT)       # impatient second Ctrl-C
            checkpoint.save(tmp_path, {"x": np.arange(3)}, {"loop": {}})

        with pytest.raises(Interrupted):
            checkpoint.save_if_due(guard, {"wall": 0.0}, 0.0, save)
    assert (tmp_path / checkpoint.CHECKPOINT).exists()
    assert [p.name for p in tmp_path.iterdir()] == [checkpoint.CHECKPOINT]


def test_a_stopped_checkpoint_write_leaves_no_temporary_file(tmp_path, monkeypatch):
    def stopped(file, **arrays):
        open(file, "wb").write(b"PK\x03\x04 half")
        raise KeyboardInterrupt

    monkeypatch.setattr(np, "savez", stopped)
    with pytest.raises(KeyboardInterrupt):
        checkpoint.save(tmp_path, {"x": np.arange(3)}, {})
    assert list(tmp_path.iterdir()) == []


def _sigterm_twice_after(monkeypatch, calls):
    from mesolab.silo.voids import VoidAutomaton

    original = VoidAutomaton.advance
    seen = {"n": 0}

    def advance(self, *args, **kwargs):
        result = original(self, *args, **kwargs)
        seen["n"] += 1
        if seen["n"] == calls:
            os.kill(os.getpid(), signal.SIGTERM)      # timeout: to the command ...
            os.kill(os.getpid(), signal.SIGTERM)      # ... and to its process group
        return result

    monkeypatch.setattr(VoidAutomaton, "advance", advance)
    return lambda: monkeypatch.setattr(VoidAutomaton, "advance", original)


def test_timeout_s_double_sigterm_leaves_a_checkpoint_that_resumes(tmp_path, monkeypatch,
                                                                   capsys):
    path = tmp_path / "silo.toml"
    path.write_text(SILO)
    whole, parts = tmp_path / "whole", tmp_path / "parts"
    assert main(["silo", str(path), "--out", str(whole), "--quiet"]) == 0
    restore = _sigterm_twice_after(monkeypatch, 9)
    capsys.readouterr()
    assert main(["silo", str(path), "--out", str(parts), "--quiet"]) == 130
    restore()
    assert (parts / "checkpoint.npz").exists()
    assert f"a checkpoint are kept in {parts}" in capsys.readouterr().err
    assert main(["silo", str(path), "--out", str(parts), "--quiet", "--resume"]) == 0
    for name in ("discharge.csv", "flow_counts.npy", "summary.json"):
        assert (whole / name).read_bytes() == (parts / name).read_bytes(), name


def test_the_interruption_message_says_whether_a_checkpoint_is_there(tmp_path, monkeypatch,
                                                                     capsys):
    """Ctrl-C before the first checkpoint (during set-up, or a second Ctrl-C) leaves no
    checkpoint; the message must not promise one."""
    import mesolab.silo.runner as runner

    path = tmp_path / "silo.toml"
    path.write_text(SILO)
    out = tmp_path / "out"

    def setup_interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(runner, "run_voids", setup_interrupted)
    assert main(["silo", str(path), "--out", str(out), "--quiet"]) == 130
    err = capsys.readouterr().err
    assert not (out / "checkpoint.npz").exists()
    assert "checkpoint are kept" not in err and "--resume to continue" not in err
    assert "no checkpoint was written" in err

    def interrupted_after_a_checkpoint(automaton, scenario, out, *args, **kwargs):
        checkpoint.save(out, {}, {})
        raise Interrupted

    monkeypatch.setattr(runner, "run_voids", interrupted_after_a_checkpoint)
    assert main(["silo", str(path), "--out", str(out), "--quiet"]) == 130
    assert f"a checkpoint are kept in {out} (use --resume" in capsys.readouterr().err
    assert json.loads(str(np.load(out / "checkpoint.npz")["meta"])) == {}
