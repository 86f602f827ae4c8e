"""3D-only state: second beam direction t and the flexural-torsional springs (Table 4.4).

Stored in ``LatticeState.extra``:

==============  ============  =====================================================
name            shape         meaning
==============  ============  =====================================================
other           (B, 3)        second direction t of each beam (tracks its twist)
last_cross      (S, 3) f32    unit plane normal p, orientation kept continuous (used
                              only where n_C, n_D are near parallel; else recomputed)
beta0           (S, 4)        (cos, sin) of the initial off-plane angles beta_1, beta_2
                              of t_C, t_D against p
last_delta      (S, 2) f32    last off-plane angle differences (swirl detection only)
swirl           (S, 2) int16  swirl counters c_1,2 (twists beyond +-pi)
bend, twist     (B, 2, 4)     per beam end: products of bending / torsion quaternions
omega_total     (B,)          torsion angle omega of the step (Eq. 4.16)
==============  ============  =====================================================

``state.spring_angle0`` (S, 2) holds (cos, sin) of the initial planar angle alpha_init;
``state.bend_end`` holds the per-end torsion angle sums.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from mesolab.errors import InputError
from mesolab.lattice import _kernels3d, _springs3d


@numba.njit(cache=True)
def _perpendicular(ux, uy, uz):
    # cross with the coordinate axis least aligned with u
    ax, ay, az = abs(ux), abs(uy), abs(uz)
    if ax <= ay and ax <= az:
        ex, ey, ez = 1.0, 0.0, 0.0
    elif ay <= az:
        ex, ey, ez = 0.0, 1.0, 0.0
    else:
        ex, ey, ez = 0.0, 0.0, 1.0
    px = uy * ez - uz * ey
    py = uz * ex - ux * ez
    pz = ux * ey - uy * ex
    n = math.sqrt(px * px + py * py + pz * pz)
    return px / n, py / n, pz / n


@numba.njit(cache=True)
def initial_springs(node_indptr, node_beams, direction):
    """Other directions t and the initial spring state, node-major (see module doc)."""
    n_beams = direction.shape[0]
    other = np.empty((n_beams, 3))
    for i in range(n_beams):
        other[i, 0], other[i, 1], other[i, 2] = _perpendicular(
            -direction[i, 0], -direction[i, 1], -direction[i, 2])
    n_nodes = node_indptr.shape[0] - 1
    indptr = np.zeros(n_nodes + 1, dtype=np.int64)
    for node in range(n_nodes):
        degree = node_indptr[node + 1] - node_indptr[node]
        indptr[node + 1] = indptr[node] + degree * (degree - 1) // 2
    n_springs = indptr[n_nodes]
    angle0 = np.empty((n_springs, 2))
    last_cross = np.empty((n_springs, 3))
    beta0 = np.empty((n_springs, 4))
    for node in range(n_nodes):
        s = indptr[node]
        for p in range(node_indptr[node], node_indptr[node + 1]):
            c = node_beams[p]
            ucx, ucy, ucz = -direction[c, 0], -direction[c, 1], -direction[c, 2]
            for q in range(p + 1, node_indptr[node + 1]):
                d = node_beams[q]
                udx, udy, udz = -direction[d, 0], -direction[d, 1], -direction[d, 2]
                dot = ucx * udx + ucy * udy + ucz * udz
                px = ucy * udz - ucz * udy
                py = ucz * udx - ucx * udz
                pz = ucx * udy - ucy * udx
                n = math.sqrt(px * px + py * py + pz * pz)
                radius = math.sqrt(n * n + dot * dot)
                angle0[s, 0] = dot / radius
                angle0[s, 1] = n / radius
                if n > 1e-12:
                    px, py, pz = px / n, py / n, pz / n
                else:  # collinear beams: any normal of u_C
                    px, py, pz = _perpendicular(ucx, ucy, ucz)
                last_cross[s, 0] = px
                last_cross[s, 1] = py
                last_cross[s, 2] = pz
                cos_c, sin_c = _springs3d.off_plane(ucx, ucy, ucz, px, py, pz,
                                                    other[c, 0], other[c, 1], other[c, 2])
                cos_d, sin_d = _springs3d.off_plane(udx, udy, udz, px, py, pz,
                                                    other[d, 0], other[d, 1], other[d, 2])
                radius_c = math.sqrt(cos_c * cos_c + sin_c * sin_c)
                radius_d = math.sqrt(cos_d * cos_d + sin_d * sin_d)
                beta0[s, 0] = cos_c / radius_c
                beta0[s, 1] = sin_c / radius_c
                beta0[s, 2] = cos_d / radius_d
                beta0[s, 3] = sin_d / radius_d
                s += 1
    return other, indptr, angle0, last_cross, beta0


def initialise(state) -> None:
    """Fill the 3D parts of a freshly built :class:`LatticeState`."""
    dtype = state.length.dtype
    degree = int(np.diff(state.node_indptr).max(initial=0))
    if degree > _springs3d.MAX_DEGREE:
        raise InputError(f"a node has {degree} beams; the 3D spring pass handles at most "
                         f"{_springs3d.MAX_DEGREE} (use a smaller beam search radius)")
    other, indptr, angle0, last_cross, beta0 = initial_springs(
        state.node_indptr, state.node_beams, state.direction.astype(np.float64))
    n_springs = len(angle0)
    n_beams = state.n_beams
    state.spring_indptr = indptr
    state.spring_angle0 = angle0.astype(dtype)
    identity = np.zeros((n_beams, 2, 4), dtype=dtype)
    identity[:, :, 0] = 1.0
    state.extra = {
        "other": other.astype(dtype),
        "last_cross": last_cross.astype(np.float32),
        "beta0": beta0.astype(dtype),
        "last_delta": np.zeros((n_springs, 2), dtype=np.float32),
        "swirl": np.zeros((n_springs, 2), dtype=np.int16),
        "bend": identity,
        "twist": identity.copy(),
        "omega_total": np.zeros(n_beams, dtype=dtype),
    }


def run_steps(lattice, n_steps: int, table: np.ndarray, group: tuple,
              nonlocal_args: tuple = ()) -> None:
    """Advance a 3D lattice ``n_steps`` steps (called by ``Lattice.advance``);
    ``nonlocal_args`` (neighbour CSR, weights, blocks, scratch arrays) switch on the
    non-local fracture criterion."""
    s, b, e = lattice.state, lattice.boundary, lattice.state.extra
    torsion = bool(np.any(table[:, _kernels3d.K_T] > 0))
    kernel = _kernels3d.run_steps_nonlocal if nonlocal_args else _kernels3d.run_steps
    kernel(
        n_steps, s.step, lattice.fracture, torsion, s.node_indptr, s.node_beams,
        s.spring_indptr, s.spring_angle0, e["last_cross"], e["beta0"],
        e["last_delta"], e["swirl"], s.node_a, s.node_b, s.initial_length, s.length,
        s.direction, e["other"], s.translation, s.rotation, s.alive, s.phase, table,
        s.live_degree, e["bend"], e["twist"], s.bend_end, e["omega_total"], s.align,
        s.weight, s.broken_step, b.node_group, b.mode, *group, s.position, s.displacement,
        *nonlocal_args)
