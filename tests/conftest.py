"""Settings shared by every test."""

from __future__ import annotations

import signal

import pytest


@pytest.fixture(autouse=True)
def foreground_ctrl_c():
    """Each test runs with Python's own Ctrl-C handler, as in a terminal.

    A test suite started in the background by a script (a CI job, ``nohup``) inherits
    an ignored SIGINT, and mesolab's runs keep an ignored SIGINT ignored (a background
    run must not stop on its script's Ctrl-C); the tests that interrupt a run with SIGINT
    would then wait for a signal that never comes. Tests of the ignored case set it
    themselves.
    """
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)
