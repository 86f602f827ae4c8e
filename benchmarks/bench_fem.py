"""Throughput of the explicit FEM (a script, not a test): element updates per second.

A beam of about 100 000 linear tetrahedra (6 per cell of a 40 x 20 x 21 grid). One
"element update" is one element's internal-force evaluation in one step; the figures
are for the force pass alone (element pass + node gather) and for a whole step of the
uniaxial-extension loop (forces, supports, leapfrog integration, Python engine calls).
Bytes per element counts the state's arrays (nodes shared among elements) plus the
element-force scratch of the gather, divided by the number of elements.

    python benchmarks/bench_fem.py              # 1 thread, then all threads
    python benchmarks/bench_fem.py --steps 50   # shorter

``mesolab fem`` runs on 1 thread unless ``--threads`` is given: on this project's 2
shared cores the whole step took 7.3 ms on 1 thread and 24.7 ms on 2 while another
process held the second core, and 3.4-4.4 against 2.2-2.9 ms when it was idle
(``NUMBA_NUM_THREADS=2``; busy: 100 steps, idle: 200 steps, three runs each; see
``mesolab.fem.cli.NOTE``).
"""

from __future__ import annotations

import argparse
import os
import time

import numba
import numpy as np

from mesolab.core import Simulation
from mesolab.fem import box_mesh
from mesolab.fem._kernels import element_forces, gather_nodes
from mesolab.fem.setups import uniaxial_extension


def measure(setup, simulation, steps):
    state = setup.state
    scratch = np.empty((state.elements, 4, 3))
    lame_lambda, lame_mu = state.lame
    arguments = (state.displacement, state.tetrahedra, state.gradient, state.volume,
                 lame_lambda, lame_mu, scratch)
    element_forces(*arguments)                       # compile / warm up
    gather_nodes(scratch.reshape(-1, 3), state.node_start, state.node_slot, state.force)
    started = time.perf_counter()
    for _ in range(steps):
        element_forces(*arguments)
        gather_nodes(scratch.reshape(-1, 3), state.node_start, state.node_slot, state.force)
    force_pass = time.perf_counter() - started
    simulation.run(2)
    started = time.perf_counter()
    simulation.run(steps)
    whole = time.perf_counter() - started
    return state.elements * steps / force_pass, state.elements * steps / whole


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=200)
    args = parser.parse_args()
    mesh = box_mesh(2.0, 1.0, 1.05, (40, 20, 21), scheme="six")
    setup = uniaxial_extension(mesh, 30e9, 0.2, 2400.0, strain=1e-3)
    simulation = Simulation(setup.state, setup.engines, safety=0.8)
    state = setup.state
    stored = sum(value.nbytes for value in state.arrays().values())
    scratch = state.elements * 4 * 3 * 8
    print(f"machine: {os.cpu_count()} CPU cores; Numba threads available: "
          f"{numba.config.NUMBA_NUM_THREADS}")
    print(f"beam: {state.nodes:,d} nodes, {state.elements:,d} tetrahedra; "
          f"bytes per element: {stored / state.elements:.0f} state + "
          f"{scratch / state.elements:.0f} scratch = {(stored + scratch) / state.elements:.0f}")
    counts = sorted({1, numba.config.NUMBA_NUM_THREADS})
    for threads in counts:
        numba.set_num_threads(threads)
        force_rate, step_rate = measure(setup, simulation, args.steps)
        print(f"threads {threads:2d}: force pass {force_rate:10.4g} element updates/s; "
              f"whole step {step_rate:10.4g} element updates/s "
              f"({state.elements / step_rate * 1e3:.2f} ms per step)")


if __name__ == "__main__":
    main()
