"""Thread-count independence: the gather formulation gives bit-identical forces and
trajectories with 1 and 2 threads (``numba.set_num_threads`` in one interpreter started
with NUMBA_NUM_THREADS=2, since that variable is read once)."""

from __future__ import annotations

import os
import subprocess
import sys

SCRIPT = r"""
import hashlib
import numba
import numpy as np
from mesolab.core import Simulation
from mesolab.fem import bar_wave, box_mesh, internal_force, mean_axial_stress, strain_stress
from mesolab.fem.setups import uniaxial_extension

def digest():
    h = hashlib.sha256()
    mesh = box_mesh(0.4, 0.1, 0.1, (12, 3, 3), scheme="five", distortion=0.2, seed=5)
    setup = uniaxial_extension(mesh, 30e9, 0.2, 2400.0, strain=1e-3, local_damping=0.3,
                               mass_damping=100.0)
    state = setup.state
    state.displacement[:] = np.random.default_rng(4).normal(0, 1e-6, state.displacement.shape)
    h.update(internal_force(state).tobytes())
    simulation = Simulation(state, setup.engines, safety=0.8)
    simulation.run(200)
    for array in (state.displacement, state.velocity, state.force, state.reaction,
                  *strain_stress(state)):
        h.update(array.tobytes())
    wave = bar_wave(mesh, 30e9, 0.2, 2400.0, far_end="fixed")
    simulation = Simulation(wave.state, wave.engines, safety=0.8)
    for _ in range(20):
        simulation.run(5)
        h.update(mean_axial_stress(wave.state, wave.group_start, wave.group_element).tobytes())
    h.update(wave.state.displacement.tobytes())
    return h.hexdigest()

results = []
for threads in (1, 2):
    numba.set_num_threads(threads)
    results.append((numba.get_num_threads(), digest()))
print(results)
assert results[0][0] == 1 and results[1][0] == 2
print("SAME" if results[0][1] == results[1][1] else "DIFFERENT")
"""


def test_one_and_two_threads_give_identical_results():
    env = {**os.environ, "NUMBA_NUM_THREADS": "2"}
    result = subprocess.run([sys.executable, "-c", SCRIPT], env=env, capture_output=True,
                            text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-2000:]
    assert result.stdout.strip().endswith("SAME"), result.stdout


DEFAULT_SCRIPT = r"""
import sys
import numba
import mesolab.fem.runner as runner
from mesolab import cli

seen = []
def fake(scenario, out, **options):
    seen.append(numba.get_num_threads())
    return {}
runner.run_scenario = fake
path = sys.argv[1]
assert cli.main(["fem", path, "--out", sys.argv[2], "--quiet"]) == 0
assert cli.main(["fem", path, "--out", sys.argv[2], "--quiet", "--threads", "2"]) == 0
print(seen, numba.get_num_threads())
"""


def test_fem_runs_default_to_one_thread(tmp_path):
    """Without --threads a run uses 1 thread (see mesolab.fem.cli.NOTE), with --threads 2
    it uses 2; the pool's setting is restored afterwards."""
    from pathlib import Path

    scenario = Path(__file__).resolve().parents[2] / "examples" / "fem" / "wave_free_end.toml"
    env = {**os.environ, "NUMBA_NUM_THREADS": "2"}
    result = subprocess.run([sys.executable, "-c", DEFAULT_SCRIPT, str(scenario),
                             str(tmp_path / "out")], env=env, capture_output=True, text=True,
                            timeout=600)
    assert result.returncode == 0, result.stderr[-2000:]
    assert result.stdout.split("\n")[-2] == "[1, 2] 2"
