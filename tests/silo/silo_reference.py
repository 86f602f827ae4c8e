"""Plain-Python reference of the void automaton step (the readable statement of
``mesolab.silo._kernels.void_steps``), used to check the compiled kernel on small grids.

It scans every cell instead of keeping a list of active voids; the outcome must be the
same because every draw is a hash of (seed, step, cell) and claims are resolved by a
maximum.
"""

from __future__ import annotations

import numpy as np

MASK = (1 << 64) - 1


def splitmix64(value: int) -> int:
    z = (value + 0x9E3779B97F4A7C15) & MASK
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
    return z ^ (z >> 31)


def cell_hash(seed: int, step: int, cell: int, stream: int) -> int:
    h = splitmix64(seed ^ ((stream * 0xD1B54A32D192ED03) & MASK))
    h = splitmix64(h ^ step)
    return splitmix64(h ^ cell)


def cell_uniform(seed, step, cell, stream) -> float:
    return (cell_hash(seed, step, cell, stream) >> 11) * 2.0**-53


def reference_steps(automaton, steps: int) -> None:
    """Advance ``automaton`` (a VoidAutomaton) by ``steps`` with plain Python loops."""
    state = automaton.state.reshape(-1)
    travel = automaton.travel.reshape(-1)
    flow = automaton.flow.reshape(-1)
    mobility = automaton.mobility.reshape(-1)
    offsets, paths, row = automaton._offsets, automaton._paths, automaton._row_length
    weights = automaton.rule.weights
    seed = automaton.seed

    def passable(void, parity, k):
        for path in range(2):
            if all(off == 0 or state[void + off] >= 0 for off in paths[parity, k, path]):
                return True
        return False

    for _ in range(steps):
        step = automaton.step
        if step % automaton.outflow_interval == 0:
            for c in automaton.silo.outlet:
                if state[c] > 0:
                    state[c] = 0
                    travel[c] = 0
                    automaton.discharged += 1
        proposals = {}
        for void in np.flatnonzero(state == 0):
            void = int(void)
            parity = (void // row) & 1
            eligible = []
            for k, w in enumerate(weights):
                s = state[void + offsets[parity, k]]
                if w <= 0 or s < 0 or not passable(void, parity, k):
                    continue
                if s > 0 or automaton.disturbed:
                    eligible.append((k, w, s > 0))
            if not any(filled for _, _, filled in eligible):
                continue
            target = cell_uniform(seed, step, void, 0) * sum(w for _, w, _ in eligible)
            picked = eligible[-1][0]
            for k, w, _ in eligible:
                picked = k
                target -= w
                if target < 0:
                    break
            source = void + int(offsets[parity, picked])
            if state[source] <= 0:
                continue
            if mobility[source] < 1 and cell_uniform(seed, step, void, 1) >= mobility[source]:
                continue
            rank = (cell_hash(seed, step, void, 2) & 0xFFFFFFFF00000000) | (void & 0xFFFFFFFF)
            best = proposals.get(source)
            if best is None or rank > best[0]:
                proposals[source] = (rank, void)
        for source, (_, void) in proposals.items():
            state[void] = state[source]
            travel[void] = travel[source] + 1
            flow[void] += 1
            state[source] = 0
            travel[source] = 0
            if automaton.dilatancy and travel[void] >= automaton.dilatancy:
                travel[void] = 0
                state[source] = state[void]
                automaton.created += 1
        automaton.step += 1
