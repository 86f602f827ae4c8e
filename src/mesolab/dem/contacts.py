"""Contact detection and the contact list of a sphere DEM (App. B.2, Sect. 2.1).

Public, validating wrappers of :mod:`mesolab.dem._kernels`: the cell-list neighbour
search, the sphere-wall candidates, the rebuild of a :class:`SphereState`'s contact
list that carries the tangential displacement history and the bonds over (old pairs are
matched to new ones by a merge of sorted keys), and the Donzé-Hentz bonds within an
interaction range.
"""

from __future__ import annotations

import numpy as np

from mesolab.dem import _kernels
from mesolab.dem.state import SphereState
from mesolab.errors import InputError

#: the cell grid never has more cells than this many per sphere (far-flung spheres
#: would otherwise make a huge, empty grid; larger cells stay correct, only slower)
CELLS_PER_SPHERE = 8


def _grid(position: np.ndarray, reach: float):
    lower = position.min(axis=0)
    extent = position.max(axis=0) - lower
    cell = float(reach)
    limit = max(CELLS_PER_SPHERE * position.shape[0], 27)
    while True:
        dims = np.maximum(np.floor(extent / cell).astype(np.int64) + 1, 1)
        if int(np.prod(dims)) <= limit:
            return lower, cell, dims
        cell *= 1.5


def find_pairs(position, radius, gap: float = 0.0, factor: float = 1.0) -> np.ndarray:
    """Unique sphere pairs closer than ``factor (r_i + r_j) + gap`` (cell list).

    Parameters
    ----------
    position : (n, 3) float array, m
    radius : (n,) float array, m
    gap : float, m
        Extra reach (>= 0): twice the Verlet margin for contact detection.
    factor : float
        Interaction range factor (>= 1), Donzé and Hentz's bond range (Sect. 2.1).

    Returns
    -------
    (m, 2) int32
        Pairs ``i < j`` sorted by ``i`` then ``j``.
    """
    position = np.ascontiguousarray(position, dtype=np.float64)
    radius = np.ascontiguousarray(radius, dtype=np.float64)
    if position.ndim != 2 or position.shape[1] != 3:
        raise InputError(f"position must have shape (n, 3) (got {position.shape})")
    if radius.shape != (position.shape[0],):
        raise InputError(f"radius must have shape ({position.shape[0]},) (got {radius.shape})")
    if not gap >= 0:
        raise InputError(f"gap must be >= 0 m (got {gap})")
    if not factor >= 1:
        raise InputError(f"interaction range factor must be >= 1 (got {factor})")
    if position.shape[0] < 2:
        return np.zeros((0, 2), np.int32)
    reach = 2.0 * factor * float(radius.max()) + gap
    origin, cell, dims = _grid(position, reach)
    return _kernels.neighbour_pairs(position, radius, float(gap), float(factor), origin,
                                    cell, dims)


def find_wall_contacts(state: SphereState, gap: float = 0.0) -> np.ndarray:
    """Sphere-wall candidates ``(sphere, wall)`` whose gap is < ``gap`` [m]; (k, 2) int32."""
    if not gap >= 0:
        raise InputError(f"gap must be >= 0 m (got {gap})")
    return _kernels.wall_candidates(state.position, state.radius, state.wall_position,
                                    state.wall_active, float(gap))


def _keys(contact: np.ndarray, base: int) -> np.ndarray:
    return contact[:, 0].astype(np.int64) * base + contact[:, 1]


def rebuild_contacts(state: SphereState, margin: float) -> None:
    """Rebuild the candidate contact lists of ``state`` with a Verlet margin [m].

    Pairs with a gap below ``2 margin`` and wall contacts with a gap below ``2 margin``
    are listed, so no contact can be missed until a sphere or a wall has moved more than
    ``margin``. Intact bonds stay listed at any distance (they break by force only).
    Pairs present before keep their tangential displacement, bond flag and rest
    distance; new pairs get ``r_i + r_j`` (a plain contact).
    """
    if state.rest_distance.shape != (state.pair.shape[0],):
        raise InputError(f"state.rest_distance must have shape ({state.pair.shape[0]},) "
                         f"(got {state.rest_distance.shape})")
    count = state.count
    old_pair, old_shear, old_bonded = state.pair, state.shear, state.bonded
    old_rest = state.rest_distance
    pair = find_pairs(state.position, state.radius, gap=2.0 * margin)
    if old_bonded.any():
        # a stretched bond may reach beyond the search: keep it (union of sorted lists)
        pair = np.unique(np.concatenate([pair, old_pair[old_bonded]]), axis=0)
        pair = np.ascontiguousarray(pair, dtype=np.int32)
    index = _kernels.match_keys(_keys(old_pair, count), _keys(pair, count))
    kept = index >= 0
    state.shear = np.zeros((pair.shape[0], 3))
    state.shear[kept] = old_shear[index[kept]]
    state.bonded = np.zeros(pair.shape[0], bool)
    state.bonded[kept] = old_bonded[index[kept]]
    state.rest_distance = state.radius[pair[:, 0]] + state.radius[pair[:, 1]]
    state.rest_distance[kept] = old_rest[index[kept]]
    state.pair = pair
    state.contact_force = np.zeros((pair.shape[0], 3))
    state.contact_moment = np.zeros((pair.shape[0], 3))
    state.contact_overlap = np.zeros(pair.shape[0])
    state.body_offset, state.body_entry = _kernels.body_csr(pair, count)

    old_wall, old_wall_shear = state.wall_contact, state.wall_shear
    wall = find_wall_contacts(state, gap=2.0 * margin)
    index = _kernels.match_keys(_keys(old_wall, 6), _keys(wall, 6))
    kept = index >= 0
    state.wall_shear = np.zeros((wall.shape[0], 3))
    state.wall_shear[kept] = old_wall_shear[index[kept]]
    state.wall_contact = wall
    state.wall_contact_force = np.zeros((wall.shape[0], 3))
    state.wall_contact_moment = np.zeros((wall.shape[0], 3))
    state.wall_overlap = np.zeros(wall.shape[0])
    state.wall_offset = _kernels.sorted_offsets(wall[:, 0], count)
    state.reference_position = state.position.copy()
    state.reference_wall_position = state.wall_position.copy()


def bond_pairs(state: SphereState, interaction_range: float = 1.0, margin: float = 0.0) -> int:
    """Bond every pair closer than ``interaction_range (r_i + r_j)`` (Donzé-Hentz).

    The bonds join the contact list (rebuilt with ``margin``); returns how many pairs
    are bonded. Bonded pairs sustain tension up to F_n^min (Fig. 2.4). As in Donzé and
    Hentz's model (and YADE's CpmMat) a bond's equilibrium distance d0 is the centre
    distance at bonding, its normal force ``K_n (d0 - distance)``: a freshly bonded
    packing carries no bond force, whether the pair overlapped or spanned a gap. A pair
    already bonded keeps its d0.
    """
    if not interaction_range >= 1:
        raise InputError(f"interaction_range must be >= 1 (got {interaction_range})")
    bonds = find_pairs(state.position, state.radius, factor=interaction_range)
    count = state.count
    merged = np.unique(np.concatenate([state.pair, bonds]), axis=0).astype(np.int32)
    index = _kernels.match_keys(_keys(state.pair, count), _keys(merged, count))
    shear = np.zeros((merged.shape[0], 3))
    shear[index >= 0] = state.shear[index[index >= 0]]
    bonded = np.zeros(merged.shape[0], bool)
    bonded[_kernels.match_keys(_keys(merged, count), _keys(bonds, count))] = True
    rest = _kernels.pair_distances(state.position, merged)    # d0: the distance now
    old = index >= 0
    already = np.zeros(merged.shape[0], bool)
    already[old] = state.bonded[index[old]]
    rest[already] = state.rest_distance[index[already]]      # an existing bond keeps d0
    bonded |= already
    plain = ~bonded
    rest[plain] = state.radius[merged[plain, 0]] + state.radius[merged[plain, 1]]
    state.pair, state.shear, state.bonded = merged, shear, bonded
    state.rest_distance = rest
    rebuild_contacts(state, margin)
    return int(state.bonded.sum())
