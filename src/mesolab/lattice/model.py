"""The lattice model: a state, its materials and its boundary, advanced step by step.

One step is one displacement increment of the loaded boundary (Sect. 4.3, Eq. 4.26);
the model has no mass and no time. ``Lattice.advance(n)`` runs ``n`` steps inside
compiled code, so recorders cost nothing between their calls.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from mesolab.errors import InputError
from mesolab.lattice import _kernels2d
from mesolab.lattice.material import Material, material_table
from mesolab.lattice.state import LatticeState
from mesolab.lattice.threads import ThreadChooser, use_threads

ALONG_AXIS, FULL_VECTOR, ROTATION = (_kernels2d.ALONG_AXIS, _kernels2d.FULL_VECTOR,
                                     _kernels2d.ROTATION)


@dataclass
class Boundary:
    """Groups of constrained nodes and what each group does every step.

    Attributes
    ----------
    node_group : (N,) int32
        Group of each node, -1 for free nodes.
    mode : (G,) int8
        ``ALONG_AXIS`` (smooth edge: only the component along ``axis`` is imposed, the
        others follow the lattice), ``FULL_VECTOR`` (rough edge: the whole displacement is
        imposed) or ``ROTATION`` (rotation by ``angle`` about ``axis`` through ``centre``
        plus the translation ``vector``; all components imposed).
    vector : (G, dim)
        Imposed translation per step, m.
    axis : (G, dim)
        Unit vector: loaded direction (ALONG_AXIS) or rotation axis (ROTATION, 3D).
    centre : (G, dim)
        Centre of rotation, m.
    angle : (G,)
        Rotation per step, rad.
    """

    node_group: np.ndarray
    mode: np.ndarray
    vector: np.ndarray
    axis: np.ndarray
    centre: np.ndarray
    angle: np.ndarray

    @classmethod
    def empty(cls, n_nodes: int, dimension: int) -> Boundary:
        return cls(np.full(n_nodes, -1, np.int32), np.zeros(0, np.int8),
                   np.zeros((0, dimension)), np.zeros((0, dimension)),
                   np.zeros((0, dimension)), np.zeros(0))

    def add_group(self, nodes: np.ndarray, mode: int, vector=None, axis=None,
                  centre=None, angle: float = 0.0) -> int:
        """Add a group of nodes; returns its index. Unset vectors default to zero."""
        dimension = self.vector.shape[1]
        zero = np.zeros(dimension)
        index = len(self.mode)
        if np.any(self.node_group[nodes] >= 0):
            raise InputError("a node cannot belong to two boundary groups")
        self.node_group[nodes] = index
        self.mode = np.append(self.mode, np.int8(mode))
        rows = [np.asarray(v if v is not None else zero, float)[None] for v in
                (vector, axis, centre)]
        self.vector = np.concatenate((self.vector, rows[0]))
        self.axis = np.concatenate((self.axis, rows[1]))
        self.centre = np.concatenate((self.centre, rows[2]))
        self.angle = np.append(self.angle, float(angle))
        return index

    def arrays(self) -> dict[str, np.ndarray]:
        return {f"boundary_{k}": getattr(self, k) for k in
                ("node_group", "mode", "vector", "axis", "centre", "angle")}

    @classmethod
    def from_arrays(cls, arrays) -> Boundary:
        return cls(**{k: np.array(arrays[f"boundary_{k}"]) for k in
                      ("node_group", "mode", "vector", "axis", "centre", "angle")})


class Lattice:
    """A lattice state with its materials and boundary conditions.

    Parameters
    ----------
    state : LatticeState
    materials : list of Material
        One per phase; ``state.phase`` indexes this list.
    boundary : Boundary
    fracture : bool
        False: beams are never removed (elastic runs, e.g. Poisson's ratio).
    nonlocal_ : NonlocalConfig or None
        When given (``length`` l_c, ``radius_factor``), removal is decided by the
        non-local strain of Eq. 4.20, recomputed every step inside the compiled loop from
        neighbour lists built once on the initial beam centres (mesolab.lattice.nonlocal_).
    """

    def __init__(self, state: LatticeState, materials: list[Material], boundary: Boundary,
                 fracture: bool = True, nonlocal_=None):
        if state.phase.size and int(state.phase.max()) >= len(materials):
            raise InputError(f"beam phase {int(state.phase.max())} has no material "
                             f"(got {len(materials)} materials)")
        self.state = state
        self.materials = list(materials)
        self.table = material_table(self.materials)
        self.boundary = boundary
        self.fracture = bool(fracture)
        self.threads = ThreadChooser(state.n_beams + state.n_springs)
        self.nonlocal_args: tuple = ()
        if nonlocal_ is not None:
            from mesolab.lattice.nonlocal_ import build_blocks, build_memo, build_neighbours

            centres = 0.5 * (state.position[state.node_a] + state.position[state.node_b])
            self.neighbours = build_neighbours(centres, state.initial_length,
                                               nonlocal_.length, nonlocal_.radius_factor)
            # blocks bound the non-local strain, so a step sums Eq. 4.20 only where it
            # could remove a beam (same removals, bit for bit)
            self.blocks = build_blocks(centres, self.neighbours)
            # and each beam's last exact value bounds its present one where the blocks
            # cannot (the memo; also bit for bit)
            self.memo = build_memo(state.alive, state.dimension, self.blocks,
                                   state.direction.dtype)
            n = state.n_beams
            self.nonlocal_args = (self.neighbours.indptr, self.neighbours.indices,
                                  self.neighbours.weight, np.empty(len(self.table)),
                                  np.empty(len(self.table)),
                                  *self.blocks.kernel_args(), *self.memo.kernel_args(),
                                  np.zeros(n), np.zeros(n))
            self.skip_nonlocal(True)

    def skip_nonlocal(self, on: bool) -> None:
        """Whether a step skips Eq. 4.20 for beams whose block bounds keep them inside
        their limits (default; see ``_kernels_nonlocal.removal_criterion``). Off, every
        live beam's non-local strain is summed every step: the reference the skipping
        is tested against (same removals, bit-identical runs). No effect without a
        non-local criterion."""
        if not self.nonlocal_args:
            return
        eps_min, eps_max = self.nonlocal_args[3], self.nonlocal_args[4]
        # the limits as the beam pass compares them: in the state's float type (a
        # float32 eps_min lies up to 6e-8 of itself away from the float64 one)
        table = self.table.astype(self.state.length.dtype).astype(np.float64)
        eps_min[:] = table[:, _kernels2d.EPS_MIN] if on else -np.inf
        eps_max[:] = table[:, _kernels2d.EPS_MAX] if on else -np.inf

    def advance(self, n_steps: int) -> None:
        """Run ``n_steps`` steps of the model (Eq. 4.10-4.12) in compiled code."""
        if n_steps <= 0:
            return
        s, b = self.state, self.boundary
        float_type = s.length.dtype
        group = tuple(np.ascontiguousarray(getattr(b, k), dtype=float_type) for k in
                      ("vector", "axis", "centre", "angle"))
        table = self.table.astype(float_type)
        # the thread count is chosen by timing (mesolab.lattice.threads); results do not
        # depend on it
        threads = self.threads.choose()
        started = time.perf_counter()
        with use_threads(threads):
            self._run(n_steps, table, group)
        self.threads.record(threads, time.perf_counter() - started, n_steps)
        s.step += n_steps

    def _run(self, n_steps: int, table: np.ndarray, group: tuple) -> None:
        s, b = self.state, self.boundary
        if s.dimension == 2:
            kernel = (_kernels2d.run_steps_nonlocal if self.nonlocal_args
                      else _kernels2d.run_steps)
            kernel(
                n_steps, s.step, self.fracture, s.node_indptr, s.node_beams,
                s.spring_indptr, s.spring_angle0, s.node_a, s.node_b, s.initial_length,
                s.length, s.direction, s.translation, s.rotation, s.alive, s.phase, table,
                s.live_degree, s.bend_end, s.align, s.weight, s.broken_step, b.node_group,
                b.mode, *group, s.position, s.displacement, *self.nonlocal_args)
        else:
            from mesolab.lattice import state3d

            state3d.run_steps(self, n_steps, table, group, self.nonlocal_args)

    # -- measurements used everywhere -------------------------------------------------
    def strain(self) -> np.ndarray:
        """Current strain of every beam, (d - d_init)/d_init (dead beams: at removal)."""
        s = self.state
        return (s.length - s.initial_length) / s.initial_length
