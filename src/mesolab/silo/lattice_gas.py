"""The improved cellular automaton: a 13-velocity hexagonal lattice gas (Sect. A.4-A.5).

Velocities (Fig. A.24a, our numbering): 0-5 to the six nearest neighbours at
0, 60, ..., 300 degrees (unit speed), 6-11 to the six second neighbours at 30, 90, ...,
330 degrees (speed sqrt(3)), plus rest. Momenta are kept in integer units
(x = X/2, y = Y sqrt(3)/2) so the collision table conserves momentum exactly.

Parameters (all in [0, 1]): p stops n particles per collision (p^(n+1) < r < p^n),
q leaves l particles out of the resultant momentum, b wall roughness (``wall_model``
"stop": stopped at the wall with probability b, the variant used for silos; "random":
bounce in a random direction with probability b, after Peng & Herrmann 1994), k replaces
the resultant by a random near-horizontal direction (internal friction), g adds the
downward direction 270 degrees at a collision, h moves resting particles down into an
empty site (directions 240, 270, 300 and 210, 330 degrees).
"""

from __future__ import annotations

import math

import numpy as np

from mesolab.errors import InputError
from mesolab.silo import _kernels_gas

#: integer momenta of the 12 moving states: x = X / 2, y = Y * sqrt(3) / 2
VELOCITY_X = np.array([2, 1, -1, -2, -1, 1, 3, 0, -3, -3, 0, 3], np.int64)
VELOCITY_Y = np.array([0, 1, 1, 0, -1, -1, 1, 2, 1, -1, -2, -1], np.int64)
NEAREST = np.arange(6, dtype=np.int64)
HORIZONTAL = np.array([0, 3, 6, 8, 9, 11], np.int64)   # k: near-horizontal directions
DOWN = np.array([4, 5, 10, 9, 11], np.int64)           # h: downward directions
FALL = 10                                              # g: straight down (second neighbour)
X_OFFSET, Y_OFFSET = 12, 8
X_SIZE, Y_SIZE = 2 * X_OFFSET + 1, 2 * Y_OFFSET + 1


def lattice_steps() -> tuple[np.ndarray, np.ndarray]:
    """Row step (12,) and column step per row parity (2, 12) of each velocity."""
    row_step = VELOCITY_Y.copy()
    column_step = np.zeros((2, 12), np.int64)
    for i in range(12):
        x = VELOCITY_X[i]
        if row_step[i] % 2 == 0:
            column_step[:, i] = x // 2
        else:  # odd rows sit half a site to the right
            column_step[0, i] = (x - 1) // 2
            column_step[1, i] = (x + 1) // 2
    return row_step, column_step


def collision_table():
    """All 4096 masks grouped by (particles, momentum): the precomputed collision table.

    Returns
    -------
    popcount : (4096,) int64
    class_start, class_count : (13 * X_SIZE * Y_SIZE,) int64
        Where each (particles, X, Y) class starts in ``class_masks`` and its size.
    class_masks : (4096,) uint16
        Masks sorted by particle number then momentum.
    count_start : (14,) int64
        Where the masks with m particles start (for random directions).
    """
    masks = np.arange(4096)
    bits = (masks[:, None] >> np.arange(12)) & 1
    popcount = bits.sum(axis=1)
    px, py = bits @ VELOCITY_X, bits @ VELOCITY_Y
    key = (popcount * X_SIZE + px + X_OFFSET) * Y_SIZE + py + Y_OFFSET
    order = np.lexsort((masks, key))
    sorted_keys = key[order]
    size = 13 * X_SIZE * Y_SIZE
    class_count = np.bincount(sorted_keys, minlength=size).astype(np.int64)
    class_start = np.zeros(size, np.int64)
    class_start[1:] = np.cumsum(class_count)[:-1]
    count_start = np.searchsorted(popcount[order], np.arange(14)).astype(np.int64)
    return (popcount.astype(np.int64), class_start, class_count,
            masks[order].astype(np.uint16), count_start)


def reflection_table(kind: np.ndarray, periodic: bool) -> np.ndarray:
    """Specular reflection direction for each site and velocity (smooth walls, b = 0).

    The wall normal at a site is the direction away from the walls within two sites;
    the reflected velocity is snapped to the best-aligned direction of the same speed
    that leads to a fluid site (any speed if none does; the opposite as a last resort).
    """
    rows, columns = kind.shape
    row_step, column_step = lattice_steps()
    vx = VELOCITY_X / 2.0
    vy = VELOCITY_Y * math.sqrt(3.0) / 2.0
    reflect = np.zeros((rows, columns, 12), np.int8)
    r_index, c_index = np.indices((rows, columns))
    fluid_destination = np.zeros((12, rows, columns), bool)
    for i in range(12):
        rd = r_index + row_step[i]
        rd = rd % rows if periodic else rd
        cd = c_index + column_step[r_index % 2, i]
        inside = (rd >= 0) & (rd < rows) & (cd >= 0) & (cd < columns)
        ok = np.zeros((rows, columns), bool)
        ok[inside] = kind[rd[inside], cd[inside]] != 1
        fluid_destination[i] = ok
    normal_x = np.zeros((rows, columns))
    normal_y = np.zeros((rows, columns))
    for i in range(12):
        normal_x -= np.where(fluid_destination[i], 0.0, vx[i])
        normal_y -= np.where(fluid_destination[i], 0.0, vy[i])
    length = np.hypot(normal_x, normal_y)
    length[length == 0] = 1.0
    normal_x /= length
    normal_y /= length
    for i in range(12):
        dot = vx[i] * normal_x + vy[i] * normal_y
        rx, ry = vx[i] - 2 * dot * normal_x, vy[i] - 2 * dot * normal_y
        best = np.full((rows, columns), -np.inf)
        choice = np.full((rows, columns), (i + 3) % 6 if i < 6 else 6 + (i - 6 + 3) % 6)
        for j in range(12):
            same = (j < 6) == (i < 6)
            score = (rx * vx[j] + ry * vy[j]) / math.hypot(vx[j], vy[j]) + (1.0 if same else 0.0)
            better = fluid_destination[j] & (score > best)
            best = np.where(better, score, best)
            choice = np.where(better, j, choice)
        reflect[:, :, i] = choice
    return reflect


class LatticeGas:
    """The lattice gas on a site map ``kind`` (0 fluid, 1 wall, 2 outlet sink).

    Parameters
    ----------
    kind : ndarray of int8 (rows, columns)
        Row 0 at the bottom; odd rows shifted half a site right.
    seed : int
    p, q, b, k, g, h : float
        Model parameters in [0, 1], defaults of Fig. A.27.
    wall_model : {"stop", "random"}
        The two wall-roughness variants of Sect. A.4.
    periodic : bool
        Periodic in the vertical direction (the channel of Fig. A.42; even row count).
    """

    def __init__(self, kind: np.ndarray, seed: int = 1, p: float = 0.2, q: float = 0.2,
                 b: float = 0.05, k: float = 0.05, g: float = 0.2, h: float = 0.05,
                 wall_model: str = "stop", periodic: bool = False):
        for name, value in (("p", p), ("q", q), ("b", b), ("k", k), ("g", g), ("h", h)):
            if not 0.0 <= value <= 1.0:
                raise InputError(f"automaton.{name} must be in [0, 1] (got {value!r})")
        if p >= 1.0 or q >= 1.0:
            raise InputError(f"automaton.p and automaton.q must be < 1 (got {p!r}, {q!r})")
        if wall_model not in ("stop", "random"):
            raise InputError(f"automaton.wall_model must be 'stop' or 'random' (got {wall_model!r})")
        if periodic and kind.shape[0] % 2:
            raise InputError(f"a periodic channel needs an even number of rows (got {kind.shape[0]})")
        self.kind = np.ascontiguousarray(kind, dtype=np.int8)
        self.sink = self.kind == 2
        self.seed, self.periodic = int(seed), bool(periodic)
        self.p, self.q, self.b, self.k, self.g, self.h = p, q, b, k, g, h
        self.stop_at_walls = wall_model == "stop"
        self.moving = np.zeros(kind.shape, np.uint16)
        self.rest = np.zeros(kind.shape, np.int16)
        self._new_moving = np.zeros_like(self.moving)
        self._new_rest = np.zeros_like(self.rest)
        self.flow = np.zeros(kind.shape, np.int64)
        self.tables = collision_table()
        self.row_step, self.column_step = lattice_steps()
        self.reflect = reflection_table(np.where(self.sink, 1, self.kind), periodic)
        self.step = 0
        self.discharged = 0
        self.outlet_open = False
        self._apply_outlet()

    def _apply_outlet(self):
        self.kind[self.sink] = 2 if self.outlet_open else 1

    def open_outlet(self, state: bool = True) -> None:
        """Open (or close) the outlet sink."""
        self.outlet_open = bool(state)
        self._apply_outlet()

    def fill(self, region: np.ndarray, density: float = 1.0) -> None:
        """Put particles at rest in ``region``: ``density`` per site on average."""
        rng = np.random.default_rng(self.seed)
        region = region & (self.kind == 0)
        whole = int(density)
        extra = rng.random(self.rest.shape) < density - whole
        self.rest[region] += (whole + extra[region]).astype(np.int16)

    def add(self, site: tuple[int, int], count: int = 1) -> None:
        """Add ``count`` particles at rest at ``site`` (the sandpile feed)."""
        self.rest[site] += count

    def particles(self) -> np.ndarray:
        """Particles per site (moving + at rest)."""
        return _kernels_gas.particles(self.moving, self.rest, self.tables[0])

    @property
    def total(self) -> int:
        """Particles in the system."""
        return int(self.particles().sum())

    def momentum(self) -> tuple[int, int]:
        """Total momentum of the moving particles in integer units (X, Y)."""
        bits = (self.moving[..., None] >> np.arange(12)) & 1
        return int((bits * VELOCITY_X).sum()), int((bits * VELOCITY_Y).sum())

    def collide(self) -> None:
        """Only the collision step (used to check conservation)."""
        popcount, start, count, masks, count_start = self.tables
        _kernels_gas.collide(self.moving, self.rest, self.kind, self.seed, self.step, self.p,
                             self.q, self.k, self.g, popcount, VELOCITY_X, VELOCITY_Y, start,
                             count, masks, count_start, HORIZONTAL, X_OFFSET, Y_OFFSET, X_SIZE,
                             Y_SIZE, FALL)

    def advance(self, steps: int = 1, feed: tuple | None = None, feed_rate: float = 0.0) -> int:
        """Collision, rest propagation and streaming, ``steps`` times; return discharged."""
        out = 0
        for _ in range(steps):
            if feed is not None and feed_rate > 0:
                added = int((self.step + 1) * feed_rate) - int(self.step * feed_rate)
                if added:
                    self.add(feed, added)
            self.collide()
            out += _kernels_gas.move_rest(self.moving, self.rest, self._new_rest, self.kind,
                                          self.seed, self.step, self.h, self.g, self.row_step,
                                          self.column_step, NEAREST, DOWN, FALL, self.periodic,
                                          self.flow, self.tables[0])
            out += _kernels_gas.stream(self.moving, self._new_moving, self._new_rest, self.kind,
                                       self.reflect, self.seed, self.step, self.b,
                                       self.stop_at_walls, self.row_step, self.column_step,
                                       self.periodic, self.flow)
            self.moving, self._new_moving = self._new_moving, self.moving
            self.rest, self._new_rest = self._new_rest, self.rest
            self.step += 1
        self.discharged += out
        return out
