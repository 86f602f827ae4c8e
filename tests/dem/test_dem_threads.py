"""Thread-count independence of the DEM kernels (gather through the body->pairs CSR, no
atomics): 1 and 2 Numba threads give bit-identical states. Run in a child interpreter
whose NUMBA_NUM_THREADS is 2, switching with ``numba.set_num_threads``."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

SCRIPT = r"""
import hashlib
import json
import numba
import numpy as np
from mesolab.core import Simulation
from mesolab.dem import ContactLaw, SphereState, bond_pairs, random_packing, standard_engines

def digest(threads):
    numba.set_num_threads(threads)
    rng = np.random.default_rng(3)
    radius = rng.uniform(0.001, 0.0015, 120)
    box = np.array([0.012, 0.012, 0.03])
    state = SphereState.from_spheres(random_packing(np.zeros(3), box, radius, seed=1), radius,
                                     2600.0, box=(np.zeros(3), box))
    law = ContactLaw(1e4, 5e3, friction_angle=30, damping_ratio=0.1, tensile_strength=0.05,
                     cohesion=0.05)
    sim = Simulation(state, standard_engines(law, 1e-4, local_damping=0.2), safety=0.9)
    sim.run(1500)
    made = bond_pairs(state, 1.05, 1e-4)
    state.wall_position[5] = state.top()
    state.wall_velocity[5] = -0.5
    sim.run(300)
    h = hashlib.sha256()
    for name, value in sorted(state.arrays().items()):
        h.update(name.encode())
        h.update(np.ascontiguousarray(value).tobytes())
    return [h.hexdigest(), len(state.pair), made, int(state.bonded.sum())]

print(json.dumps([numba.config.NUMBA_NUM_THREADS, digest(1), digest(2)]))
"""


@pytest.mark.skipif(os.cpu_count() is None or os.cpu_count() < 2,
                    reason="needs 2 CPU cores for 2 Numba threads")
def test_one_and_two_threads_give_identical_results():
    # passive OpenMP waits: spinning threads crawl on cores shared with other work
    env = {**os.environ, "NUMBA_NUM_THREADS": "2", "OMP_WAIT_POLICY": "passive"}
    result = subprocess.run([sys.executable, "-c", SCRIPT], env=env, capture_output=True,
                            text=True, timeout=600, check=True)
    threads, one, two = json.loads(result.stdout.strip().splitlines()[-1])
    assert threads == 2
    assert one[1] > 50 and one[2] > one[3] > 0       # contacts; bonds made, some broke
    assert one == two
