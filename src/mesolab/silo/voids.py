"""The simplified cellular automaton: voids migrating up through a silo fill.

Thesis Sect. A.2-A.3. Granular flow is the upward propagation of holes: a void is
filled by a particle from one of the cells of its migration rule (Fig. A.2), chosen with
the transition probabilities p_i (sum 1), and the hole moves to where the particle was.

Migration rules (source cells of a void at column i of row j):

* ``A``: the 3 cells above, (j+1, i-1..i+1); ``B``: the 5 cells above, (j+1, i-2..i+2);
* ``C``: left, above, right: (j, i-1), (j+1, i), (j, i+1);
* ``D``: left, the 3 cells above, right;
* ``H`` (hexagonal grid, Fig. A.19a): left, upper left, upper right, right;
* 3D (cubic grid): ``A`` the 3 x 3 cells of the layer above, ``B`` the 5 x 5 cells
  (Fig. A.18a); probabilities as a 5 x 5 (3 x 3) table or a list of 5 (3) whose outer
  product is used.

Choices where the thesis is silent, stated once here: a void chooses only among source
cells that hold a particle (probabilities renormalised; in "disturbed" flow empty cells
count too and the void then stays); a move may not pass a wall (one of the two L-shaped
paths from source to void must be free of solid cells); rough walls scale the
probability that the chosen particle accepts the move.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mesolab.errors import InputError
from mesolab.silo import _kernels
from mesolab.silo.geometry import SiloGrid

#: Fig. A.2 source cells as (up, across) offsets in cells.
RULES_2D = {
    "A": [(1, -1), (1, 0), (1, 1)],
    "B": [(1, -2), (1, -1), (1, 0), (1, 1), (1, 2)],
    "C": [(0, -1), (1, 0), (0, 1)],
    "D": [(0, -1), (1, -1), (1, 0), (1, 1), (0, 1)],
}

#: Fig. A.18: the 3D 5 x 5 rule (its values sum to 0.999; normalised when used).
FIG_A18 = np.array([
    [0.060, 0.053, 0.045, 0.053, 0.060],
    [0.053, 0.023, 0.015, 0.023, 0.053],
    [0.045, 0.015, 0.003, 0.015, 0.045],
    [0.053, 0.023, 0.015, 0.023, 0.053],
    [0.060, 0.053, 0.045, 0.053, 0.060],
])

#: Sect. A.3 default probabilities per rule (the "decreasing towards the mid-point" sets).
DEFAULT_PROBABILITIES = {
    "A": [0.45, 0.1, 0.45], "B": [0.3, 0.15, 0.1, 0.15, 0.3], "C": [0.45, 0.1, 0.45],
    "D": [0.3, 0.15, 0.1, 0.15, 0.3], "H": [0.4, 0.1, 0.1, 0.4],
}


@dataclass
class MigrationRule:
    """A migration rule resolved on a grid.

    Attributes
    ----------
    moves : list of tuple
        Source offsets (up, across...) in cells; for hexagonal grids per row parity.
    weights : ndarray (n,)
        Transition probabilities p_i, summing to 1.
    displacement : ndarray (n, d)
        Physical displacement (m) of the void for each move (height first).
    """

    name: str
    moves: list
    weights: np.ndarray
    displacement: np.ndarray

    def diffusion_length(self) -> float:
        """Kinematic-model diffusion length B (m) of this rule (Nedderman & Tuzun 1979).

        A void rises by dz and drifts by dx per move; by the renewal theorem the variance
        of its horizontal position grows by E[dx^2] / E[dz] per unit rise, and the
        kinematic model's Gaussian has variance 2 B z, so B = E[dx^2] / (2 E[dz]).
        """
        rise = float(self.weights @ self.displacement[:, 0])
        drift = float(self.weights @ self.displacement[:, 1] ** 2)
        return drift / (2.0 * rise)


def _check_probabilities(values, count: int, rule: str) -> np.ndarray:
    weights = np.asarray(values, dtype=np.float64).ravel()
    if weights.size != count:
        raise InputError(f"automaton.probabilities must have {count} values for rule {rule!r} "
                         f"(got {len(weights)})")
    if not np.all(np.isfinite(weights)) or np.any(weights < 0):
        raise InputError(f"automaton.probabilities must be >= 0 (got {list(values)!r})")
    total = weights.sum()
    if abs(total - 1.0) > 0.01:
        raise InputError(f"automaton.probabilities must sum to 1 (got sum {total:.4g})")
    return weights / total


def make_rule(grid: str, rule: str | None, probabilities=None, cell: float = 1.0) -> MigrationRule:
    """Resolve a migration rule and its probabilities on ``grid`` (Figs. A.2, A.18, A.19)."""
    if grid == "hexagonal":
        rule = rule or "H"
        if rule != "H":
            raise InputError(f"automaton.rule must be 'H' on a hexagonal grid (got {rule!r})")
        weights = _check_probabilities(
            DEFAULT_PROBABILITIES["H"] if probabilities is None else probabilities, 4, rule)
        rise = math.sqrt(3.0) / 2.0 * cell
        displacement = np.array([[0, -cell], [rise, -cell / 2], [rise, cell / 2], [0, cell]])
        return MigrationRule("H", ["left", "upper left", "upper right", "right"], weights,
                             displacement)
    rule = rule or "B"
    if grid == "cubic":
        if rule not in ("A", "B"):
            raise InputError(f"automaton.rule must be 'A' or 'B' on a cubic grid (got {rule!r})")
        size = 3 if rule == "A" else 5
        if probabilities is None:
            table = FIG_A18 if rule == "B" else np.outer([0.45, 0.1, 0.45], [0.45, 0.1, 0.45])
        else:
            table = np.asarray(probabilities, dtype=np.float64)
            if table.shape == (size,):
                table = np.outer(table, table)
            if table.shape != (size, size):
                raise InputError(f"automaton.probabilities must be {size} values or a {size} x "
                                 f"{size} table for 3D rule {rule!r} (got shape {table.shape})")
        weights = _check_probabilities(table, size * size, rule)
        half = size // 2
        moves = [(1, dy, dx) for dy in range(-half, half + 1) for dx in range(-half, half + 1)]
        displacement = np.array([[cell, dx * cell] for _, _dy, dx in moves], dtype=np.float64)
        return MigrationRule(rule, moves, weights, displacement)
    if rule not in RULES_2D:
        raise InputError(f"automaton.rule must be one of 'A', 'B', 'C', 'D' (got {rule!r})")
    moves = RULES_2D[rule]
    weights = _check_probabilities(
        DEFAULT_PROBABILITIES[rule] if probabilities is None else probabilities, len(moves), rule)
    displacement = np.array([[up * cell, across * cell] for up, across in moves], dtype=np.float64)
    return MigrationRule(rule, moves, weights, displacement)


def _round_away(value: float) -> int:
    return int(math.copysign(math.floor(abs(value) + 0.5), value))


def flat_tables(shape: tuple, grid: str, rule: MigrationRule):
    """Flat offsets (2, n), path offsets (2, n, 2, 2) and row length for the kernels."""
    strides = np.cumprod((1,) + tuple(shape[::-1]))[:-1][::-1]  # elements per step on each axis
    n = len(rule.moves)
    offsets = np.zeros((2, n), np.int64)
    paths = np.zeros((2, n, 2, 2), np.int64)
    row_length = int(shape[-1]) if len(shape) == 2 else int(shape[-1])
    if grid == "hexagonal":
        # upper neighbours sit half a column left/right: index shift depends on row parity
        for parity in range(2):
            upper_left, upper_right = (-1, 0) if parity == 0 else (0, 1)
            offsets[parity] = [-1, strides[0] + upper_left, strides[0] + upper_right, 1]
        return offsets, paths, row_length
    for k, move in enumerate(rule.moves):
        up, across = move[0], np.array(move[1:])
        flat = up * strides[0] + int(across @ strides[1:])
        offsets[:, k] = flat
        if up == 0 or not across.any():
            continue
        # two L-shaped paths: along the upper row then down, or down then along the row
        upper = {tuple(_round_away(t * a) for a in across) for t in (0.0, 0.5)}
        upper.discard(tuple(across))
        lower = {tuple(_round_away(t * a) for a in across) for t in (0.5, 1.0)}
        lower.discard((0,) * len(across))
        for m, point in enumerate(sorted(upper)):
            paths[:, k, 0, m] = strides[0] + int(np.array(point) @ strides[1:])
        for m, point in enumerate(sorted(lower)):
            paths[:, k, 1, m] = int(np.array(point) @ strides[1:])
    return offsets, paths, row_length


class VoidAutomaton:
    """The simplified automaton on a :class:`SiloGrid` (Sect. A.2).

    Parameters
    ----------
    silo : SiloGrid
    rule : str, optional
        Migration rule (module docstring); default B (square, cubic) or H (hexagonal).
    probabilities : sequence, optional
        Transition probabilities p_i (sum 1).
    seed : int
        Seed of the counter-based random draws; the same seed gives the same flow.
    disturbed : bool
        "Disturbed" flow: empty cells propagate like filled ones (Fig. A.14).
    outflow_interval : int
        The outlet is emptied every this many steps (controlled outflow, Fig. A.15).
    dilatancy : int
        A particle that has passed this many cells leaves a copy (0 = off; Sect. A.2).
    layers : int
        Number of horizontal tracer layers of alternating shade.
    """

    def __init__(self, silo: SiloGrid, rule: str | None = None, probabilities=None,
                 seed: int = 1, disturbed: bool = False, outflow_interval: int = 1,
                 dilatancy: int = 0, layers: int = 8):
        if not isinstance(seed, (int, np.integer)) or seed < 0:
            raise InputError(f"automaton.seed must be an integer >= 0 (got {seed!r})")
        if outflow_interval < 1:
            raise InputError(f"automaton.outflow_interval must be >= 1 (got {outflow_interval!r})")
        if dilatancy < 0:
            raise InputError(f"automaton.dilatancy must be >= 0 cells (got {dilatancy!r})")
        if layers < 1:
            raise InputError(f"silo.layers must be >= 1 (got {layers!r})")
        self.silo = silo
        self.rule = make_rule(silo.grid, rule, probabilities, silo.cell)
        self.seed = int(seed)
        self.disturbed = bool(disturbed)
        self.outflow_interval = int(outflow_interval)
        self.dilatancy = int(dilatancy)
        shape = silo.interior.shape
        height = silo.coordinates()[0]
        layer = np.floor(height / silo.height * layers).astype(np.int32) + 1
        state = np.where(silo.interior, 0, -1).astype(np.int32)
        state[silo.fill] = np.clip(layer[silo.fill], 1, layers)
        self.state = state
        self.travel = np.zeros(shape, np.int32)
        self.flow = np.zeros(shape, np.int64)
        self.mobility = np.ascontiguousarray(silo.mobility, dtype=np.float64)
        size = state.size
        self._voids = np.zeros(size, np.int64)
        self._count = 0
        self._listed = np.zeros(size, np.uint8)
        self._claim_step = np.full(size, -1, np.int64)
        self._claim_priority = np.zeros(size, np.uint64)
        self._choice = np.zeros(size, np.int64)
        self._priority = np.zeros(size, np.uint64)
        self._offsets, self._paths, self._row_length = flat_tables(shape, silo.grid, self.rule)
        self.step = 0
        self.initial = int(np.count_nonzero(state > 0))
        self.discharged = 0
        self.created = 0

    def checkpoint_arrays(self) -> dict:
        """Arrays that, with :meth:`checkpoint_meta`, restore this automaton exactly.

        The claim and choice arrays are scratch: they are rewritten for every void in
        each step before they are read (claims carry the step they were made in).
        """
        return {"state": self.state, "travel": self.travel, "flow": self.flow,
                "voids": self._voids[:self._count], "listed": self._listed}

    def checkpoint_meta(self) -> dict:
        """Counters of the run: the step is the whole random state (counter-based draws)."""
        return {"step": self.step, "initial": self.initial, "discharged": self.discharged,
                "created": self.created, "count": self._count}

    def restore(self, arrays: dict, meta: dict) -> None:
        """Continue from :meth:`checkpoint_arrays` / :meth:`checkpoint_meta` (same silo)."""
        if arrays["state"].shape != self.state.shape:
            raise InputError(f"checkpoint grid shape {arrays['state'].shape} does not match "
                             f"the scenario's {self.state.shape}")
        self.state[...] = arrays["state"]
        self.travel[...] = arrays["travel"]
        self.flow[...] = arrays["flow"]
        self._listed[...] = arrays["listed"]
        self._count = int(meta["count"])
        self._voids[:self._count] = arrays["voids"]
        self.step, self.initial = int(meta["step"]), int(meta["initial"])
        self.discharged, self.created = int(meta["discharged"]), int(meta["created"])

    @property
    def in_silo(self) -> int:
        """Particles now in the silo."""
        return int(np.count_nonzero(self.state > 0))

    def advance(self, steps: int) -> np.ndarray:
        """Run ``steps`` steps in compiled code; return the particles discharged per step."""
        discharged = np.zeros(steps, np.int64)
        created = np.zeros(steps, np.int64)
        self._count = _kernels.void_steps(
            self.state.reshape(-1), self.travel.reshape(-1), self.mobility.reshape(-1),
            self.flow.reshape(-1), self._voids, self._count, self._listed, self._claim_step,
            self._claim_priority, self._choice, self._priority, self._offsets,
            self.rule.weights, self._paths, self._row_length, self.silo.outlet, self.seed,
            self.step, steps, self.outflow_interval, self.disturbed, self.dilatancy,
            discharged, created)
        self.step += steps
        self.discharged += int(discharged.sum())
        self.created += int(created.sum())
        return discharged
