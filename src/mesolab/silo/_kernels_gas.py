"""Compiled kernels of the improved (lattice-gas) automaton, thesis Sect. A.4.

Sites of a hexagonal lattice (rows ``sqrt(3)/2`` apart, odd rows shifted half a site)
hold up to 12 moving particles, one per velocity direction (a 12-bit mask ``moving``),
and any number of particles at rest (``rest``). ``kind`` is 0 for a fluid site, 1 for a
wall, 2 for an open outlet sink. Every phase reads the state of the previous phase and
writes a new one, and each draw is a hash of (seed, step, site, stream), so the site
visiting order has no influence on the result (Sect. A.4: "the calculation order of the
lattice sites has no influence on the results").
"""

from __future__ import annotations

import numba
import numpy as np

from mesolab.silo._kernels import cell_uniform


@numba.njit(cache=True, inline="always")
def _geometric(u, probability, limit):
    # the thesis's p^(n+1) < r < p^n: n particles are stopped (or left out)
    n = 0
    threshold = probability
    while u < threshold and n < limit:
        n += 1
        threshold *= probability
    return n


@numba.njit(cache=True)
def collide(moving, rest, kind, seed, step, p, q, k, g, popcount, velocity_x, velocity_y,
            class_start, class_count, class_masks, count_start, horizontal, x_offset,
            y_offset, x_size, y_size, gravity):
    """Collision step at every fluid site with moving particles (in place).

    The outgoing particles carry the incoming momentum (integer units, ``velocity_x``,
    ``velocity_y``) minus that of ``l`` left-out particles (q), replaced by a random
    horizontal direction with probability k, plus the downward ``gravity`` direction with
    probability g; ``n`` particles stop (p). The outgoing configuration is drawn from the
    precomputed table of all masks with the same number of particles and momentum;
    when none exists fewer particles move and the rest stop, and if even that fails the
    particles leave in random directions (Sect. A.4).
    """
    rows, columns = moving.shape
    for r in range(rows):
        for c in range(columns):
            mask = np.int64(moving[r, c])
            if mask == 0 or kind[r, c] != 0:
                continue
            site = r * columns + c
            n = popcount[mask]
            px = 0
            py = 0
            for i in range(12):
                if (mask >> i) & 1:
                    px += velocity_x[i]
                    py += velocity_y[i]
            stopped = _geometric(cell_uniform(seed, step, site, 10), p, n) if p > 0 else 0
            if q > 0:
                left_out = _geometric(cell_uniform(seed, step, site, 11), q, n)
                bits = mask
                for t in range(left_out):
                    pick = int(cell_uniform(seed, step, site, 20 + t) * popcount[bits])
                    for i in range(12):
                        if (bits >> i) & 1:
                            if pick == 0:
                                px -= velocity_x[i]
                                py -= velocity_y[i]
                                bits &= ~(1 << i)
                                break
                            pick -= 1
            if k > 0 and cell_uniform(seed, step, site, 12) < k:
                j = horizontal[int(cell_uniform(seed, step, site, 13) * horizontal.size)]
                px = velocity_x[j]
                py = velocity_y[j]
            if g > 0 and cell_uniform(seed, step, site, 14) < g:
                px += velocity_x[gravity]
                py += velocity_y[gravity]
            movers = n - stopped
            new_mask = np.int64(0)
            found = movers == 0
            if 0 <= px + x_offset < x_size and 0 <= py + y_offset < y_size:
                for m in range(movers, 0, -1):
                    index = (m * x_size + px + x_offset) * y_size + py + y_offset
                    size = class_count[index]
                    if size > 0:
                        pick = int(cell_uniform(seed, step, site, 15) * size)
                        new_mask = np.int64(class_masks[class_start[index] + pick])
                        found = True
                        break
            if not found:
                # momentum cannot be conserved: the movers leave in random directions
                size = count_start[movers + 1] - count_start[movers]
                pick = int(cell_uniform(seed, step, site, 16) * size)
                new_mask = np.int64(class_masks[count_start[movers] + pick])
            moving[r, c] = new_mask
            rest[r, c] += n - popcount[new_mask]


@numba.njit(cache=True, inline="always")
def _neighbour(r, c, i, row_step, column_step, rows, columns, periodic):
    rd = r + row_step[i]
    if periodic:
        rd %= rows
    elif rd < 0 or rd >= rows:
        return -1, -1
    cd = c + column_step[r & 1, i]
    if cd < 0 or cd >= columns:
        return -1, -1
    return rd, cd


@numba.njit(cache=True)
def move_rest(moving, rest, new_rest, kind, seed, step, h, g, row_step, column_step, nearest,
              down, fall, periodic, flow, popcount):
    """First propagation step: particles at rest move to empty neighbouring sites.

    Extra particles at rest (more than one per site) scatter to a random empty nearest
    neighbour; with probability h the last one moves (still at rest) to an empty site in
    one of the ``down`` directions; otherwise, with probability g, a particle at rest
    above an empty site starts to fall in direction ``fall`` (gravity on resting grains,
    our addition: without it a resting fill never starts to flow). Returns the particles
    that left through an open outlet.
    """
    rows, columns = rest.shape
    new_rest[:, :] = rest
    out = 0
    for r in range(rows):
        for c in range(columns):
            count = rest[r, c]
            if count == 0 or kind[r, c] != 0:
                continue
            site = r * columns + c
            here = count + popcount[moving[r, c]]
            for e in range(count):
                if e < count - 1:
                    # "scattered to the nearest empty sites with low numbers of particles":
                    # one extra particle per step goes to the least occupied neighbour
                    if e > 0:
                        continue
                    start = int(cell_uniform(seed, step, site, 30) * nearest.size)
                    i = -1
                    lowest = here - 1
                    for t in range(nearest.size):
                        m = nearest[(start + t) % nearest.size]
                        rd, cd = _neighbour(r, c, m, row_step, column_step, rows, columns,
                                            periodic)
                        if rd < 0 or kind[rd, cd] == 1:
                            continue
                        there = rest[rd, cd] + popcount[moving[rd, cd]]
                        if kind[rd, cd] == 2:
                            there = 0
                        if there < lowest:
                            lowest = there
                            i = m
                    if i < 0:
                        continue
                elif h > 0 and cell_uniform(seed, step, site, 31) < h:
                    i = down[int(cell_uniform(seed, step, site, 32) * down.size)]
                else:
                    i = -1
                if i >= 0:
                    rd, cd = _neighbour(r, c, i, row_step, column_step, rows, columns, periodic)
                    if rd < 0:
                        continue
                    destination = kind[rd, cd]
                    if destination == 2:
                        new_rest[r, c] -= 1
                        out += 1
                    elif destination == 0 and (e < count - 1 or (rest[rd, cd] == 0
                                                                  and moving[rd, cd] == 0)):
                        new_rest[r, c] -= 1
                        new_rest[rd, cd] += 1
                        flow[rd, cd] += 1
                elif g > 0 and (np.int64(moving[r, c]) >> fall) & 1 == 0:
                    if cell_uniform(seed, step, site, 33) < g:
                        below = False
                        for j in down:
                            rd, cd = _neighbour(r, c, j, row_step, column_step, rows, columns,
                                                periodic)
                            if rd >= 0 and kind[rd, cd] != 1 and rest[rd, cd] == 0 and \
                                    moving[rd, cd] == 0:
                                below = True
                        if below:
                            new_rest[r, c] -= 1
                            moving[r, c] = np.int64(moving[r, c]) | (1 << fall)
    return out


@numba.njit(cache=True)
def stream(moving, new_moving, rest, kind, reflect, seed, step, b, stop_at_walls, row_step,
           column_step, periodic, flow):
    """Second propagation step: moving particles hop to the neighbour their velocity
    points at; at a wall they reflect specularly (``reflect``), or with probability b
    bounce in a random direction (wall model 1) or stop (wall model 2, the one used for
    the silo, Sect. A.5). Returns the particles that left through an open outlet."""
    rows, columns = moving.shape
    new_moving[:, :] = 0
    out = 0
    for r in range(rows):
        for c in range(columns):
            if kind[r, c] != 0:
                continue
            arrived = 0
            for i in range(12):
                rs = r - row_step[i]
                if periodic:
                    rs %= rows
                elif rs < 0 or rs >= rows:
                    continue
                cs = c - column_step[rs & 1, i]
                if 0 <= cs < columns and kind[rs, cs] == 0 and (np.int64(moving[rs, cs]) >> i) & 1:
                    new_moving[r, c] = np.int64(new_moving[r, c]) | (1 << i)
                    arrived += 1
            flow[r, c] += arrived
    for r in range(rows):
        for c in range(columns):
            mask = np.int64(moving[r, c])
            if mask == 0 or kind[r, c] != 0:
                continue
            site = r * columns + c
            for i in range(12):
                if (mask >> i) & 1 == 0:
                    continue
                rd, cd = _neighbour(r, c, i, row_step, column_step, rows, columns, periodic)
                target = 1 if rd < 0 else kind[rd, cd]
                if target == 2:
                    out += 1
                    continue
                if target == 0:
                    continue
                j = np.int64(reflect[r, c, i])
                if b > 0 and cell_uniform(seed, step, site, 40 + i) < b:
                    if stop_at_walls:
                        rest[r, c] += 1
                        continue
                    free = 0
                    for m in range(12):
                        rd, cd = _neighbour(r, c, m, row_step, column_step, rows, columns,
                                            periodic)
                        if rd >= 0 and kind[rd, cd] == 0:
                            free += 1
                    pick = int(cell_uniform(seed, step, site, 60 + i) * free)
                    for m in range(12):
                        rd, cd = _neighbour(r, c, m, row_step, column_step, rows, columns,
                                            periodic)
                        if rd >= 0 and kind[rd, cd] == 0:
                            if pick == 0:
                                j = m
                                break
                            pick -= 1
                if (np.int64(new_moving[r, c]) >> j) & 1:
                    rest[r, c] += 1
                else:
                    new_moving[r, c] = np.int64(new_moving[r, c]) | (1 << j)
    return out


@numba.njit(cache=True)
def particles(moving, rest, popcount):
    """Particles per site (moving + at rest)."""
    total = np.empty(rest.shape, np.float64)
    for r in range(rest.shape[0]):
        for c in range(rest.shape[1]):
            total[r, c] = popcount[moving[r, c]] + rest[r, c]
    return total
