"""Throughput of the silo automata (a script, not a test): cell updates per second.

Thesis Sect. A.3: ~2 minutes for 50 000 cells in 2D and ~2.5 hours for 3.5 million cells
in 3D on a 2 GHz PC, each a full discharge. "Cell updates" counts every interior cell in
every step (cells x steps), the thesis's measure; the void kernel only visits active
voids, which is why the figure is large.

    python benchmarks/bench_silo.py            # 2D presets + 3D mass-flow silo + gas
    python benchmarks/bench_silo.py --quick    # smaller 3D case
    NUMBA_NUM_THREADS=1 python benchmarks/bench_silo.py --quick   # one thread

Threads: the lattice-gas phases run in parallel; in the void automaton only the
choice of sources does (claims and moves are serial), so it gains less.
"""

from __future__ import annotations

import argparse
import os
import time

import numba
import numpy as np

from mesolab.silo import PRESETS, build_silo
from mesolab.silo.lattice_gas import LatticeGas
from mesolab.silo.voids import VoidAutomaton


def discharge(silo, rule="B", chunk=500):
    automaton = VoidAutomaton(silo, rule, seed=1)
    automaton.advance(1)  # compile outside the timing
    started = time.perf_counter()
    while automaton.in_silo > 0 and automaton.step < 2_000_000:
        before = automaton.discharged
        automaton.advance(chunk)
        if automaton.discharged == before and automaton._count == 0:
            break
    wall = time.perf_counter() - started
    cells = int(np.count_nonzero(silo.interior))
    return cells, automaton.step, wall, automaton.discharged


def report(label, cells, steps, wall, discharged):
    print(f"{label:38s} cells {cells:>9,d}  steps {steps:>7,d}  discharged {discharged:>9,d}  "
          f"wall {wall:7.2f} s  cell updates/s {cells * steps / wall:10.3g}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    print(f"machine: {os.cpu_count()} CPU cores; Numba threads: {numba.get_num_threads()}")
    total = [0, 0.0]
    for preset in ("mass_flow", "funnel_flow"):
        silo = build_silo(**PRESETS[preset], cell=0.001)
        result = discharge(silo)
        total[0] += result[0]
        total[1] += result[2]
        report(f"2D {preset}, 1 mm, rule B", *result)
    print(f"2D both silos: {total[0]:,d} cells emptied in {total[1]:.2f} s (thesis: ~120 s)")
    cell = 0.002 if args.quick else 0.001
    total = [0, 0.0]
    for preset in ("mass_flow", "funnel_flow"):
        silo = build_silo(dimension=3, **PRESETS[preset], cell=cell)
        result = discharge(silo, chunk=2000)
        total[0] += result[0]
        total[1] += result[2]
        report(f"3D {preset}, {cell * 1000:g} mm, Fig. A.18 rule", *result)
    print(f"3D both silos: {total[0]:,d} cells emptied in {total[1]:.1f} s "
          "(thesis: 3.5 million cells, ~2.5 h)")
    silo = build_silo(grid="hexagonal", **PRESETS["mass_flow"], cell=0.0015)
    kind = np.where(silo.interior, 0, 1).astype(np.int8)
    kind[:2, silo.outlet % kind.shape[1]] = 2
    gas = LatticeGas(kind, seed=1)
    gas.fill(silo.fill, 1.0)
    gas.advance(1)  # compile outside the timing
    gas.open_outlet()
    started = time.perf_counter()
    gas.advance(2000)
    wall = time.perf_counter() - started
    sites = int(np.count_nonzero(kind == 0))
    print(f"{'2D lattice gas, mass flow, 1.5 mm':38s} sites {sites:>9,d}  steps   2,000  "
          f"wall {wall:7.2f} s  cell updates/s {sites * 2000 / wall:10.3g}")


if __name__ == "__main__":
    main()
