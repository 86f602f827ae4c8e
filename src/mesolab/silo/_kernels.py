"""Compiled kernels of the simplified (void-migration) automaton, thesis Sect. A.2-A.3.

Grid arrays are flat views of the padded grid (axis 0 up). ``state`` holds -1 for a
solid cell, 0 for an empty one (a void) and the tracer layer (>= 1) of the particle in
a filled cell.

Randomness comes from a counter-based hash (SplitMix64 of seed, step, cell, stream), so
a cell's draw does not depend on the order in which cells are visited or on threads.
One step is synchronous: every active void picks a source among the cells of its
migration rule; when several voids pick the same particle the one with the highest
hashed priority wins (a commutative maximum, so no visiting order is preferred); then
the winners move. The plain-Python reference in ``tests/silo/reference.py`` is the
readable statement of the same step.
"""

from __future__ import annotations

import numba
import numpy as np

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_STREAM = np.uint64(0xD1B54A32D192ED03)
_LOW32 = np.uint64(0xFFFFFFFF)
_HIGH32 = np.uint64(0xFFFFFFFF00000000)
_UNIT = 1.0 / 9007199254740992.0  # 2**-53


@numba.njit(cache=True, inline="always")
def splitmix64(value):
    """SplitMix64 finaliser of a uint64 (Steele et al. 2014)."""
    z = value + _GOLDEN
    z = (z ^ (z >> np.uint64(30))) * _MIX1
    z = (z ^ (z >> np.uint64(27))) * _MIX2
    return z ^ (z >> np.uint64(31))


@numba.njit(cache=True, inline="always")
def cell_hash(seed, step, cell, stream):
    """Hash of (seed, step, cell, stream) as uint64: the draw of one cell in one step."""
    h = splitmix64(np.uint64(seed) ^ (np.uint64(stream) * _STREAM))
    h = splitmix64(h ^ np.uint64(step))
    return splitmix64(h ^ np.uint64(cell))


@numba.njit(cache=True, inline="always")
def cell_uniform(seed, step, cell, stream):
    """Uniform number in [0, 1) for (seed, step, cell, stream)."""
    return np.float64(cell_hash(seed, step, cell, stream) >> np.uint64(11)) * _UNIT


@numba.njit(cache=True, inline="always")
def _passable(state, void, parity, k, paths):
    # a move may not cross a wall: one of two L-shaped paths must be free of solid cells
    for path in range(2):
        free = True
        for m in range(paths.shape[3]):
            offset = paths[parity, k, path, m]
            if offset != 0 and state[void + offset] < 0:
                free = False
        if free:
            return True
    return False


@numba.njit(cache=True, inline="always")
def _has_source(state, void, row_length, offsets, weights, paths):
    parity = (void // row_length) & 1
    for k in range(offsets.shape[1]):
        if weights[k] > 0.0 and state[void + offsets[parity, k]] > 0:
            if _passable(state, void, parity, k, paths):
                return True
    return False


@numba.njit(cache=True)
def _activate(state, cell, row_length, offsets, weights, voids, count, listed):
    # a particle arrived in ``cell``: voids that have ``cell`` as a source may move again
    for parity in range(2):
        for k in range(offsets.shape[1]):
            if weights[k] <= 0.0:
                continue
            below = cell - offsets[parity, k]
            if below < 0 or below >= state.size:
                continue
            if ((below // row_length) & 1) != parity:
                continue
            if state[below] == 0 and listed[below] == 0:
                listed[below] = 1
                voids[count] = below
                count += 1
    return count


@numba.njit(cache=True, inline="always")
def _pick(state, mobility, void, row_length, offsets, weights, paths, disturbed, seed, step):
    # the source a void takes its particle from: -2 none possible, -1 none this step
    parity = (void // row_length) & 1
    n_sources = offsets.shape[1]
    total = 0.0
    filled = 0
    for k in range(n_sources):
        w = weights[k]
        cell_state = state[void + offsets[parity, k]]
        if w <= 0.0 or cell_state < 0:
            continue
        if not _passable(state, void, parity, k, paths):
            continue
        if cell_state > 0:
            filled += 1
            total += w
        elif disturbed:
            total += w
    if filled == 0:
        return -2
    target = cell_uniform(seed, step, void, 0) * total
    picked = -1
    for k in range(n_sources):
        w = weights[k]
        cell_state = state[void + offsets[parity, k]]
        if w <= 0.0 or cell_state < 0 or (cell_state == 0 and not disturbed):
            continue
        if not _passable(state, void, parity, k, paths):
            continue
        picked = k
        target -= w
        if target < 0.0:
            break
    source = void + offsets[parity, picked]
    if state[source] <= 0:
        return -1
    if mobility[source] < 1.0 and cell_uniform(seed, step, void, 1) >= mobility[source]:
        return -1
    return source


@numba.njit(cache=True, parallel=True)
def void_steps(state, travel, mobility, flow, voids, count, listed, claim_step, claim_priority,
               choice, priority, offsets, weights, paths, row_length, outlet, seed, first_step,
               steps, interval, disturbed, dilatancy, discharged, created):
    """Advance the void automaton ``steps`` steps in place; return the new void count.

    Parameters
    ----------
    state, travel, mobility, flow : 1-D arrays over all cells
        Cell state (-1 solid, 0 void, >0 tracer layer), cells travelled by the particle
        in the cell (dilatancy), move acceptance probability (rough walls), and the count
        of particles that arrived in each cell (the flow-rate map).
    voids, count, listed : int64 array, int, uint8 array
        The list of possibly active voids (``voids[:count]``) and membership flags.
    claim_step, claim_priority, choice, priority : work arrays
    offsets : int64 array (2, n)
        Flat offsets from a void to its n source cells, for even and odd rows.
    weights : float64 array (n,)
        Transition probabilities p_i of the migration rule (Fig. A.2, A.18, A.19).
    paths : int64 array (2, n, 2, m)
        Flat offsets of the cells each move passes, two alternative paths (0 = none).
    row_length : int
        Cells per row (hexagonal row parity).
    outlet : int64 array
        Outlet cells, emptied every ``interval`` steps (controlled outflow, Fig. A.15).
    disturbed : bool
        Voids may also pick empty cells and then stay ("disturbed" flow, Fig. A.14).
    dilatancy : int
        A particle that has passed this many cells leaves a copy behind (0: off).
    discharged, created : int64 arrays (steps,)
        Out: particles leaving through the outlet, and copies created, per step.
    """
    for s in range(steps):
        step = first_step + s
        out = 0
        if step % interval == 0:
            for c in outlet:
                if state[c] > 0:
                    state[c] = 0
                    travel[c] = 0
                    out += 1
                    if listed[c] == 0:
                        listed[c] = 1
                        voids[count] = c
                        count += 1
        discharged[s] = out
        # phase 1a (threads): every void picks a source, reading the state only; each
        # writes its own choice[a] and priority[a]
        for a in numba.prange(count):
            choice[a] = _pick(state, mobility, voids[a], row_length, offsets, weights, paths,
                              disturbed, seed, step)
            priority[a] = (cell_hash(seed, step, voids[a], 2) & _HIGH32) | \
                (np.uint64(voids[a]) & _LOW32)
        # phase 1b: claims resolved by the largest priority (a commutative maximum, so
        # the order of this serial pass does not matter)
        for a in range(count):
            source = choice[a]
            if source < 0:
                continue
            rank = priority[a]
            if claim_step[source] != step or rank > claim_priority[source]:
                claim_step[source] = step
                claim_priority[source] = rank
        # phase 2: winners move; the void takes the particle's place
        started = count
        made = 0
        for a in range(started):
            source = choice[a]
            if source < 0 or claim_priority[source] != priority[a]:
                continue
            void = voids[a]
            state[void] = state[source]
            travel[void] = travel[source] + 1
            flow[void] += 1
            state[source] = 0
            travel[source] = 0
            listed[void] = 0
            if dilatancy > 0 and travel[void] >= dilatancy:
                # Sect. A.2 after Osinov: the particle leaves a copy in the hole it fills
                travel[void] = 0
                state[source] = state[void]
                made += 1
                choice[a] = -3
                count = _activate(state, source, row_length, offsets, weights, voids, count,
                                  listed)
            else:
                voids[a] = source
                listed[source] = 1
                choice[a] = 0
            count = _activate(state, void, row_length, offsets, weights, voids, count, listed)
        created[s] = made
        # drop voids that cannot move any more (a particle arriving above re-lists them)
        kept = 0
        for a in range(count):
            void = voids[a]
            drop = False
            if a < started and choice[a] == -3:
                drop = True
            elif a < started and choice[a] == -2:
                drop = not _has_source(state, void, row_length, offsets, weights, paths)
                if drop:
                    listed[void] = 0
            if not drop:
                voids[kept] = void
                kept += 1
        count = kept
    return count


@numba.njit(cache=True)
def occupancy_add(state, total):
    """Add 1 to ``total`` where ``state`` holds a particle (density map sampling)."""
    for i in range(state.size):
        if state[i] > 0:
            total[i] += 1.0
