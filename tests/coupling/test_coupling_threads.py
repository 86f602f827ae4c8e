"""Thread-count independence of the coupled step (every sphere and node gathers its own
contacts through CSR lists, no atomics): 1 and 2 Numba threads give bit-identical
states. Run in a child interpreter whose NUMBA_NUM_THREADS is 2."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

SCRIPT = r"""
import hashlib, json
import numba
import numpy as np
from mesolab.core import Simulation
from mesolab.coupling import CoupledState, EnergyProbe, SurfaceContact, coupled_engines
from mesolab.dem import ContactLaw, SphereState, random_packing
from mesolab.fem import PrescribedMotion, box_mesh, elastic_state

def digest(threads):
    numba.set_num_threads(threads)
    solid = elastic_state(box_mesh(0.012, 0.012, 0.006, (4, 4, 2)), 1e6, 0.25, 1000.0)
    rng = np.random.default_rng(3)
    radius = rng.uniform(0.0008, 0.001, 40)
    position = random_packing([0, 0, 0.0065], [0.012, 0.012, 0.014], radius, seed=1)
    spheres = SphereState.from_spheres(position, radius, 2600.0,
                                       box=(np.zeros(3), [0.012, 0.012, 0.02]))
    spheres.wall_active[4:] = False
    spheres.velocity = rng.normal(0, 0.05, (40, 3)) + [0, 0, -1.0]
    state = CoupledState.build(spheres, solid)
    held = np.zeros((solid.nodes, 3), bool)
    held[solid.initial_position[:, 2] == 0] = True
    law = ContactLaw(1e3, 500.0, friction_angle=25, damping_ratio=0.2)
    contact = SurfaceContact(1e3, 500.0, friction_angle=25, damping_ratio=0.2, margin=1e-4)
    from mesolab.dem import WallMotion
    engines = coupled_engines(contact, law, dem_margin=1e-4, gravity=(0, 0, -9.81),
                              sphere_damping=0.1, supports=PrescribedMotion(held,
                              np.zeros((solid.nodes, 3))), walls=WallMotion(),
                              probe=(probe := EnergyProbe(contact, 100)))
    sim = Simulation(state, engines, safety=0.5)
    sim.run(3000)
    h = hashlib.sha256()
    for name, value in sorted(state.arrays().items()):
        h.update(name.encode())
        h.update(np.ascontiguousarray(value).tobytes())
    return [h.hexdigest(), int(probe.counters[0]), int(contact.rebuilds)]

print(json.dumps([numba.config.NUMBA_NUM_THREADS, digest(1), digest(2)]))
"""


@pytest.mark.skipif(os.cpu_count() is None or os.cpu_count() < 2,
                    reason="needs 2 CPU cores for 2 Numba threads")
def test_one_and_two_threads_give_identical_results():
    env = {**os.environ, "NUMBA_NUM_THREADS": "2", "OMP_WAIT_POLICY": "passive"}
    result = subprocess.run([sys.executable, "-c", SCRIPT], env=env, capture_output=True,
                            text=True, timeout=600, check=True)
    threads, one, two = json.loads(result.stdout.strip().splitlines()[-1])
    assert threads == 2
    assert one[1] > 1000 and one[2] > 10       # steps with surface contacts; rebuilds
    assert one == two
