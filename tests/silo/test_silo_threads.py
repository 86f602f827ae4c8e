"""Thread-count independence of the silo kernels (Numba ``prange``, gather formulation,
counter-based draws keyed on seed, step and cell): 1 and 2 threads give identical
states. Each count runs in its own interpreter because NUMBA_NUM_THREADS is read once."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

SCRIPT = r"""
import hashlib
import numba
import numpy as np
from mesolab.silo import build_silo
from mesolab.silo.lattice_gas import LatticeGas
from mesolab.silo.voids import VoidAutomaton

digest = hashlib.sha256()
kind = np.ones((40, 30), np.int8)
kind[2:-2, 2:-2] = 0
kind[1, 12:16] = 2
for wall_model in ("stop", "random"):
    gas = LatticeGas(kind, seed=7, p=0.3, q=0.3, b=0.4, k=0.3, g=0.5, h=0.3,
                     wall_model=wall_model)
    gas.fill(np.indices(kind.shape)[0] >= 10, 0.9)
    gas.moving[gas.kind == 0] = np.random.default_rng(2).integers(
        0, 4096, (gas.kind == 0).sum()) & 0x0F0F
    gas.open_outlet()
    out = gas.advance(40)
    digest.update(np.array([out, gas.total]).tobytes())
    for array in (gas.moving, gas.rest, gas.flow):
        digest.update(array.tobytes())
for dimension, width in ((2, 0.03), (3, 0.012)):
    silo = build_silo(dimension=dimension, cell=0.001, width=width, height=0.02,
                      hopper_angle=60, outlet=0.004)
    automaton = VoidAutomaton(silo, "B", seed=3)
    automaton.advance(150)
    digest.update(np.array([automaton.discharged, automaton._count]).tobytes())
    for array in (automaton.state, automaton.flow):
        digest.update(array.tobytes())
print(numba.get_num_threads(), digest.hexdigest())
"""


def _run(threads: int) -> tuple[int, str]:
    env = {**os.environ, "NUMBA_NUM_THREADS": str(threads)}
    result = subprocess.run([sys.executable, "-c", SCRIPT], env=env, capture_output=True,
                            text=True, timeout=600, check=True)
    used, digest = result.stdout.split()[-2:]
    return int(used), digest


@pytest.mark.skipif(os.cpu_count() is None or os.cpu_count() < 2,
                    reason="needs 2 CPU cores for 2 Numba threads")
def test_one_and_two_threads_give_identical_results():
    one, two = _run(1), _run(2)
    assert one[0] == 1 and two[0] == 2            # the threads really were used
    assert one[1] == two[1]
