"""Small DEM systems for the physics tests."""

from __future__ import annotations

import os
import signal

import numpy as np

from mesolab.core import Simulation
from mesolab.dem import ContactLaw, SphereState, WallMotion, rebuild_contacts, standard_engines
from mesolab.dem.engines import NewtonIntegrator

DENSITY = 2600.0
STIFFNESS = 1.0e4


def simulation(state, law=None, time_step=None, gravity=(0.0, 0.0, 0.0), local_damping=0.0,
               margin=1e-5, walls=None):
    """A simulation of the standard engine list; ``time_step`` defaults to 0.3 of the
    critical one (a proven bound, about half the exact limit of a dense packing)."""
    law = law or ContactLaw(STIFFNESS, 0.5 * STIFFNESS)
    engines = standard_engines(law, margin, gravity=gravity, local_damping=local_damping,
                               walls=walls or WallMotion())
    if time_step is None:
        time_step = 0.3 * law.critical_time_step(state)
    return Simulation(state, engines, time_step=time_step)


def overlapping_cluster(count=40, seed=2, fixed=False):
    """Spheres packed tighter than touching, no walls, random velocities."""
    rng = np.random.default_rng(seed)
    position = rng.uniform(0.0, 0.006, (count, 3))
    radius = rng.uniform(0.0006, 0.0009, count)
    state = SphereState.from_spheres(position, radius, DENSITY, fixed=fixed)
    state.velocity = rng.normal(0, 0.02, (count, 3))
    state.angular_velocity = rng.normal(0, 20.0, (count, 3))
    rebuild_contacts(state, margin=1e-5)
    return state


def interrupt_after(monkeypatch, calls: int):
    """Send this process SIGINT (Ctrl-C) right after the ``calls``-th integration step,
    as a user would mid-run; returns a function that restores the integrator."""
    original = NewtonIntegrator.apply
    seen = {"n": 0}

    def apply(self, state, simulation):
        original(self, state, simulation)
        seen["n"] += 1
        if seen["n"] == calls:
            os.kill(os.getpid(), signal.SIGINT)

    monkeypatch.setattr(NewtonIntegrator, "apply", apply)
    return lambda: monkeypatch.setattr(NewtonIntegrator, "apply", original)
