"""State of a lattice: struct-of-arrays of nodes, beams and springs (Tables 4.2-4.4).

Springs are not stored as beam pairs. Every pair of beams that share a node is a spring
(Sect. 4.3.3), so the springs of node j are the pairs (p < q) of node j's beam list, in
that order; their state lives in node-major arrays indexed through ``spring_indptr``.
This needs no beam indices per spring and lets a node's springs be processed together,
with each beam end written by exactly one node (gather form).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from mesolab.errors import InputError
from mesolab.lattice import _kernels2d


def node_beam_csr(n_nodes: int, node_a: np.ndarray, node_b: np.ndarray):
    """CSR list of the beams at each node, beam indices ascending within a node."""
    ends = np.concatenate((node_a, node_b)).astype(np.int64)
    beams = np.concatenate((np.arange(len(node_a)), np.arange(len(node_b))))
    order = np.lexsort((beams, ends))
    counts = np.bincount(ends, minlength=n_nodes)
    indptr = np.zeros(n_nodes + 1, dtype=np.int64)
    np.cumsum(counts, out=indptr[1:])
    return indptr, beams[order].astype(np.int32)


@dataclass
class LatticeState:
    """All arrays of a lattice. Positions in m; float dtype float64 (or float32).

    Attributes (N nodes, B beams, S springs, dim = 2 or 3)
    ----------------------------------------------------
    position, displacement : (N, dim)  node position and its last-step displacement
    live_degree : (N,) int32           live beams at each node
    node_indptr, node_beams : CSR      beams of each node
    node_a, node_b : (B,) int32        end nodes; ``direction`` points from A to B
    initial_length, length : (B,)      d_init and d
    direction : (B, dim)               unit vector n
    translation, rotation : (B, dim)   W and R of the last step (Eq. 4.13-4.14)
    alive : (B,) bool, broken_step : (B,) int32 (-1 while alive)
    phase : (B,) int8                  row of the material table
    spring_indptr : (N+1,)             springs of each node (node-major)
    spring_angle0 : (S, 2)             (cos, sin) of the spring's initial angle
    bend_end, align, weight            per-step scratch
    step : int                         steps done
    """

    dimension: int
    position: np.ndarray
    displacement: np.ndarray
    live_degree: np.ndarray
    node_indptr: np.ndarray
    node_beams: np.ndarray
    node_a: np.ndarray
    node_b: np.ndarray
    initial_length: np.ndarray
    length: np.ndarray
    direction: np.ndarray
    translation: np.ndarray
    rotation: np.ndarray
    alive: np.ndarray
    broken_step: np.ndarray
    phase: np.ndarray
    spring_indptr: np.ndarray
    spring_angle0: np.ndarray
    bend_end: np.ndarray
    align: np.ndarray
    weight: np.ndarray
    step: int = 0
    extra: dict = field(default_factory=dict)  # 3D: torsion state (see state3d)

    @property
    def n_nodes(self) -> int:
        return len(self.position)

    @property
    def n_beams(self) -> int:
        return len(self.node_a)

    @property
    def n_springs(self) -> int:
        return len(self.spring_angle0)

    def nbytes(self) -> int:
        """Bytes held by the state's arrays."""
        total = 0
        for item in dataclasses.fields(self):
            value = getattr(self, item.name)
            if isinstance(value, np.ndarray):
                total += value.nbytes
        total += sum(v.nbytes for v in self.extra.values())
        return total

    def arrays(self) -> dict[str, np.ndarray]:
        """Every array, by name (for checkpoints); 3D extras prefixed ``extra_``."""
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)
               if isinstance(getattr(self, f.name), np.ndarray)}
        out.update({f"extra_{k}": v for k, v in self.extra.items()})
        return out

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray], dimension: int, step: int):
        names = {f.name for f in dataclasses.fields(cls)}
        kwargs = {k: np.array(v) for k, v in arrays.items() if k in names}
        extra = {k[6:]: np.array(v) for k, v in arrays.items() if k.startswith("extra_")}
        return cls(dimension=dimension, step=step, extra=extra, **kwargs)


def build_state(position: np.ndarray, beams: np.ndarray, phase: np.ndarray | None = None,
                dtype=np.float64) -> LatticeState:
    """Initial state of a relaxed lattice: every beam and spring at its initial geometry.

    Parameters
    ----------
    position : ndarray, shape (N, dim)
        Node positions, m.
    beams : ndarray of int, shape (B, 2)
        End nodes (A, B) of each beam.
    phase : ndarray of int8, shape (B,), optional
        Material row of each beam (default: all 0).
    dtype : numpy float dtype
        float64 (default) or float32 for large models: beams and springs in float32,
        node positions and displacements always float64.
    """
    # Positions stay float64 whatever ``dtype``: a step moves a boundary by ~1e-9 m,
    # below float32's resolution of a coordinate of ~0.1 m (7e-9 m), so float32
    # positions would never move. Everything per beam and per spring follows ``dtype``.
    position = np.ascontiguousarray(position, dtype=np.float64)
    n_nodes, dimension = position.shape
    if dimension not in (2, 3):
        raise InputError(f"positions must have 2 or 3 columns (got {dimension})")
    beams = np.asarray(beams)
    if beams.ndim != 2 or beams.shape[1] != 2 or len(beams) == 0:
        raise InputError(f"beams must be a non-empty (B, 2) array (got shape {beams.shape})")
    node_a = np.ascontiguousarray(beams[:, 0], dtype=np.int32)
    node_b = np.ascontiguousarray(beams[:, 1], dtype=np.int32)
    vector = position[node_b] - position[node_a]
    length = np.linalg.norm(vector, axis=1).astype(dtype)
    if np.any(length <= 0):
        raise InputError("beams must join distinct points (found a zero-length beam)")
    direction = np.ascontiguousarray(vector / length[:, None], dtype=dtype)
    n_beams = len(node_a)
    node_indptr, node_beams = node_beam_csr(n_nodes, node_a, node_b)
    live_degree = np.diff(node_indptr).astype(np.int32)
    if phase is None:
        phase = np.zeros(n_beams, dtype=np.int8)
    state = LatticeState(
        dimension=dimension, position=position,
        displacement=np.zeros_like(position), live_degree=live_degree,
        node_indptr=node_indptr, node_beams=node_beams, node_a=node_a, node_b=node_b,
        initial_length=length.copy(), length=length, direction=direction,
        translation=np.zeros((n_beams, dimension), dtype=dtype),
        rotation=np.zeros((n_beams, dimension), dtype=dtype),
        alive=np.ones(n_beams, dtype=np.bool_),
        broken_step=np.full(n_beams, -1, dtype=np.int32),
        phase=np.ascontiguousarray(phase, dtype=np.int8),
        spring_indptr=np.zeros(1, dtype=np.int64), spring_angle0=np.zeros((0, 2), dtype=dtype),
        bend_end=np.zeros((n_beams, 2), dtype=dtype),
        align=np.zeros((n_beams, dimension), dtype=dtype),
        weight=np.zeros(n_beams, dtype=dtype))
    if dimension == 2:
        state.spring_indptr, angle0 = _kernels2d.initial_spring_angles(
            node_indptr, node_beams, node_a, direction.astype(np.float64))
        state.spring_angle0 = angle0.astype(dtype)
    else:
        from mesolab.lattice import state3d

        state3d.initialise(state)
    return state
