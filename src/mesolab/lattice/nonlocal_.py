"""Non-local beam strain (Sect. 4.6, Eq. 4.20-4.21).

The strain that decides a beam's removal may be replaced by a weighted mean over the
beams whose centres lie within ``radius_factor * l_c`` (3 l_c in the thesis, where the
Gauss weight has fallen to about 0.1 %):

    eps_bar_k = sum_i w(r_ki) eps_i d_i |cos a_ki| / sum_i w(r_ki) d_i |cos a_ki|,
    w(r) = exp(-(r / l_c)^2) / (l_c sqrt(pi)),                               (4.20, 4.21)

r_ki the distance between beam centres, d_i the beam length and a_ki the angle between
the beams. The mean is normalised, so a uniform strain field stays uniform; the beam
itself is included (r = 0, cos = 1); only live beams contribute.

Choices made here:

* the neighbour lists and the factors ``w(r_ki) d_i`` are built once, from the initial
  centres and lengths (strains before failure are ~1e-3, so distances change by far
  less than l_c); rebuild with :func:`build_neighbours` if a run needs otherwise;
* ``|cos a_ki|`` is recomputed at every call from the *current* unit directions, since
  beams rotate, and it costs one dot product per pair;
* "all beams within the radius" (Sect. 4.6) is read as all *live* beams: a removed beam
  carries neither load nor strain. The other reading, removed beams with the strain of
  their current node distance, was tried (one-phase 5 x 5 cm, g = 2 mm, p = 0.6,
  eps_min = 0.0002, l_c = 2 g): every removal then raises its neighbours' non-local
  strain, removals cascade (624 beams broken at once instead of 130) and the specimen
  is weaker and more brittle (5.15 MPa, ductility 1.006) than with live beams only
  (5.77 MPa, 1.17) - the opposite of the trend of Sect. 5.5;
* beams of every phase are averaged together. The thesis uses the non-local strain for
  one-phase material (Sect. 4.6, 5.5); in three-phase concrete the mean mixes bond beams
  (eps_min 0.0005) with stiff aggregate beams, lifting the bond's effective threshold
  (5 cm, g = 2 mm, Table 5.6, 40 %: 7.5 MPa at l_c = 0, 16.0 MPa at l_c = 2 mm, with a
  rising plateau of diffuse damage instead of a softening branch).

* a run sums Eq. 4.20 only for beams it could remove: the mean lies between the least
  and the largest live strain of the neighbourhood, bounded per block of beams
  (:func:`build_blocks`), and, where that fails, within a drift of the beam's last
  exact value (:func:`build_memo`; both in ``_kernels_nonlocal.removal_criterion``);
  the removals are those of the full sum, bit for bit (``Lattice.skip_nonlocal(False)``
  sums every beam).

The pair search uses :class:`scipy.spatial.cKDTree`, O(M) for a fixed l_c. Memory:
about 12 bytes per pair, pairs ~ M * (area or volume of the 3 l_c ball) / (space per
beam); e.g. 2D, l_c = 1 mm, 0.22 mm^2 per beam: ~130 pairs per beam.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from mesolab.errors import InputError
from mesolab.lattice import _kernels_nonlocal


@dataclass(frozen=True)
class NonlocalNeighbours:
    """CSR lists of neighbouring beams with their weights.

    Attributes
    ----------
    indptr : ndarray of int64, shape (M + 1,)
        Beam k's neighbours are ``indices[indptr[k]:indptr[k + 1]]`` (sorted, k included).
    indices : ndarray of int32, shape (nnz,)
    weight : ndarray of float64, shape (nnz,)
        ``w(r_ki) d_i``, units 1/m * m = dimensionless.
    length_scale : float
        Characteristic length l_c, m.
    radius : float
        Cut-off distance between centres, m.
    """

    indptr: np.ndarray
    indices: np.ndarray
    weight: np.ndarray
    length_scale: float
    radius: float

    @property
    def beams(self) -> int:
        """Number of beams M."""
        return self.indptr.shape[0] - 1


@dataclass(frozen=True)
class NonlocalBlocks:
    """Beams grouped into blocks, for the bounds that let a step skip Eq. 4.20 where it
    cannot remove a beam (:func:`mesolab.lattice._kernels_nonlocal.removal_criterion`).

    Attributes
    ----------
    block_of : ndarray of int64, shape (M,)
        Block of every beam.
    members_indptr, members : ndarray of int64
        Beams of every block (CSR).
    adj_indptr, adj : ndarray of int64
        Blocks that hold a neighbour of some beam of every block (CSR, itself included).
    high, low : ndarray of float64, shape (blocks, 2)
        Scratch: largest and least live strain per block and over its adjacent blocks.
    """

    block_of: np.ndarray
    members_indptr: np.ndarray
    members: np.ndarray
    adj_indptr: np.ndarray
    adj: np.ndarray
    high: np.ndarray
    low: np.ndarray

    def kernel_args(self) -> tuple:
        """The arguments of ``removal_criterion`` after the material limits."""
        return (self.block_of, self.members_indptr, self.members, self.adj_indptr,
                self.adj, self.high, self.low)


def build_blocks(centres: np.ndarray, neighbours: NonlocalNeighbours,
                 side: float | None = None) -> NonlocalBlocks:
    """Square (cubic) blocks of side ``side`` (default: the cut-off radius) over the
    beam centres, with the blocks adjacent to each through the neighbour lists.

    With the radius as side a block's adjacent blocks are its 3 x 3 (3 x 3 x 3) ring: the
    bounds span about 9 / pi (27 / (4 pi / 3)) times a neighbourhood, cheap to update and
    still local enough to skip everything away from the fracture zone.
    """
    centres = np.asarray(centres, dtype=np.float64)
    side = float(neighbours.radius if side is None else side)
    if not side > 0:
        raise InputError(f"block side must be > 0 m (got {side!r})")
    cell = np.floor((centres - centres.min(axis=0)) / side).astype(np.int64)
    _, block_of = np.unique(cell, axis=0, return_inverse=True)
    block_of = np.ascontiguousarray(block_of.ravel(), dtype=np.int64)
    n_blocks = int(block_of.max()) + 1 if len(block_of) else 0
    members_indptr, members, adj_indptr, adj = _kernels_nonlocal.block_adjacency(
        block_of, n_blocks, neighbours.indptr, neighbours.indices)
    return NonlocalBlocks(block_of, members_indptr, members, adj_indptr, adj,
                          np.zeros((n_blocks, 2)), np.zeros((n_blocks, 2)))


@dataclass(frozen=True)
class NonlocalMemo:
    """What :func:`mesolab.lattice._kernels_nonlocal.removal_criterion` keeps between
    steps so that a beam's last exact Eq. 4.20 bounds its present value (its second
    bound, "time"): 98 bytes per beam in 2D, 106 in 3D.

    Attributes
    ----------
    memo : ndarray of float64, shape (M, 9)
        Per beam: the last exact value, its denominator sum w |cos|, the weight sum, the
        rise, fall and turn and the largest and least strain of its adjacent blocks when
        it was taken, and the weight of its neighbours removed since (columns ``MEMO_*``
        of the kernel module).
    memo_valid : ndarray of uint8, shape (M,)
        Whether the memo may be used (0 before the first sum, after a snapshot and for
        a removed beam).
    snapshot_strain : ndarray of float64, shape (M,)
    snapshot_direction : ndarray of float64, shape (M, 2 or 3)
        Strains and directions the drifts are measured from.
    alive_seen : ndarray of bool, shape (M,)
        Liveness at the last call, to find the beams removed since.
    block_drift : ndarray of float64, shape (blocks, 6)
        Scratch: largest rise, fall and turn per block, then over its adjacent blocks.
    control : ndarray of float64, shape (4,)
        Snapshot due, the share of summed beams that makes one due, the rounding
        allowance of a computed |cos|, the beams summed in the last call.
    """

    memo: np.ndarray
    memo_valid: np.ndarray
    snapshot_strain: np.ndarray
    snapshot_direction: np.ndarray
    alive_seen: np.ndarray
    block_drift: np.ndarray
    control: np.ndarray

    def kernel_args(self) -> tuple:
        """The arguments of ``removal_criterion`` after the blocks' scratch."""
        return (self.memo, self.memo_valid, self.snapshot_strain, self.snapshot_direction,
                self.alive_seen, self.block_drift, self.control)

    @property
    def summed_last(self) -> int:
        """Beams whose Eq. 4.20 the last call summed (the others were bounded)."""
        return int(self.control[_kernels_nonlocal.CONTROL_SUMMED])


#: share of the beams summed in one step above which the next step takes a new snapshot
#: (and sums every beam once, the cost of a step without bounds). Measured on verify's
#: 5 cm one-phase tension, lattice 1, one thread, 2026-12-24, at 1/16, 1/8, 1/4 and 1/2:
#: 26 (compilation included) / 12.1 / 9.4 / 13.8 s at l_c = 2 g, 163 / 134 / 97 / 147 s
#: at 3 g, every run the same (the share only decides which beams are summed)
SNAPSHOT_FRACTION = 0.25


def build_memo(alive: np.ndarray, dimension: int, blocks: NonlocalBlocks,
               direction_dtype=np.float64) -> NonlocalMemo:
    """A fresh memo for ``removal_criterion`` (every entry invalid, a snapshot due).

    ``direction_dtype`` is the state's float type: a |cos| computed from float32
    directions may differ from the exact one by a few float32 roundings, which the
    bound allows for.
    """
    alive = np.ascontiguousarray(alive, dtype=np.bool_)
    count = alive.shape[0]
    rounding = 2.0 * dimension * float(np.finfo(direction_dtype).eps)
    control = np.zeros(_kernels_nonlocal.CONTROL_ENTRIES)
    control[_kernels_nonlocal.CONTROL_REFRESH] = 1.0  # the first call takes a snapshot
    control[_kernels_nonlocal.CONTROL_FRACTION] = SNAPSHOT_FRACTION
    control[_kernels_nonlocal.CONTROL_ROUNDING] = rounding
    return NonlocalMemo(np.zeros((count, _kernels_nonlocal.MEMO_COLUMNS)),
                        np.zeros(count, np.uint8), np.zeros(count),
                        np.zeros((count, dimension)), alive.copy(),
                        np.zeros((blocks.high.shape[0], 6)), control)


def gauss_weight(distance: np.ndarray | float, length_scale: float) -> np.ndarray:
    """Gauss weighting function of Eq. 4.21, 1/m: exp(-(r/l_c)^2) / (l_c sqrt(pi))."""
    if not length_scale > 0:
        raise InputError(f"length_scale must be > 0 m (got {length_scale!r})")
    ratio = np.asarray(distance, dtype=np.float64) / length_scale
    return np.exp(-ratio * ratio) / (length_scale * np.sqrt(np.pi))


def build_neighbours(centres: np.ndarray, length: np.ndarray, length_scale: float,
                     radius_factor: float = 3.0) -> NonlocalNeighbours:
    """Neighbour lists of Eq. 4.20 over beam centres within ``radius_factor * l_c``.

    Parameters
    ----------
    centres : ndarray, shape (M, 2) or (M, 3)
        Beam centres, m.
    length : ndarray, shape (M,)
        Beam lengths d_i, m (initial lengths in a run).
    length_scale : float
        Characteristic length l_c, m (Eq. 4.21).
    radius_factor : float
        Cut-off in units of l_c (3 in Sect. 4.6).

    Returns
    -------
    NonlocalNeighbours
    """
    centres = np.asarray(centres, dtype=np.float64)
    length = np.asarray(length, dtype=np.float64).ravel()
    if centres.ndim != 2 or centres.shape[1] not in (2, 3):
        raise InputError(f"centres must have shape (M, 2) or (M, 3) (got {centres.shape})")
    count = centres.shape[0]
    if length.shape[0] != count:
        raise InputError(f"length must have one entry per beam ({count}) "
                         f"(got {length.shape[0]})")
    if not np.all(np.isfinite(centres)) or not np.all(length > 0):
        raise InputError("centres must be finite and length > 0 m")
    if not length_scale > 0:
        raise InputError(f"nonlocal.length_scale must be > 0 m (got {length_scale!r})")
    if not radius_factor > 0:
        raise InputError(f"nonlocal.radius_factor must be > 0 (got {radius_factor!r})")
    radius = float(radius_factor * length_scale)
    pairs = cKDTree(centres).query_pairs(radius, output_type="ndarray")
    indptr, columns = _kernels_nonlocal.csr_from_pairs(pairs[:, 0], pairs[:, 1], count)
    weight = _kernels_nonlocal.pair_weights(np.ascontiguousarray(centres), length, indptr,
                                            columns, float(length_scale))
    return NonlocalNeighbours(indptr, columns, weight, float(length_scale), radius)


def nonlocal_strain(strain: np.ndarray, direction: np.ndarray, alive: np.ndarray,
                    neighbours: NonlocalNeighbours, out: np.ndarray | None = None
                    ) -> np.ndarray:
    """Non-local strain of every beam, Eq. 4.20, from the current directions.

    Parameters
    ----------
    strain : ndarray, shape (M,)
        Local strains (d - d_init) / d_init.
    direction : ndarray, shape (M, 2) or (M, 3)
        Current unit directions of the beams.
    alive : ndarray of bool, shape (M,)
        Live beams; removed beams neither contribute nor get a new value.
    neighbours : NonlocalNeighbours
        From :func:`build_neighbours`.
    out : ndarray, shape (M,), optional
        Written in place when given.

    Returns
    -------
    ndarray, shape (M,)
        Non-local strains; a removed beam keeps its local strain.
    """
    count = neighbours.beams
    strain = np.ascontiguousarray(strain, dtype=np.float64)
    direction = np.ascontiguousarray(direction, dtype=np.float64)
    alive = np.ascontiguousarray(alive, dtype=np.bool_)
    if strain.shape != (count,) or alive.shape != (count,):
        raise InputError(f"strain and alive must have shape ({count},) "
                         f"(got {strain.shape} and {alive.shape})")
    if direction.ndim != 2 or direction.shape[0] != count or direction.shape[1] not in (2, 3):
        raise InputError(f"direction must have shape ({count}, 2 or 3) "
                         f"(got {direction.shape})")
    if out is None:
        out = np.empty(count, dtype=np.float64)
    elif out.shape != (count,) or out.dtype != np.float64:
        raise InputError(f"out must be float64 of shape ({count},) (got {out.dtype} "
                         f"{out.shape})")
    _kernels_nonlocal.nonlocal_strain(strain, direction, alive, neighbours.indptr,
                                      neighbours.indices, neighbours.weight, out)
    return out
