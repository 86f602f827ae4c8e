"""A proven time-step bound of the sphere-surface contact springs.

The linearised coupled system is ``M a = -(K_fem + K_contact) u``. A contact c of sphere
s at the point ``q = sum_k w_k x_k`` of a boundary triangle stretches its springs by
``delta_c = u_s + d theta_s x n - sum_k w_k u_k`` (normal part ``K_n``, tangential part
``K_s``). With the Cauchy-Schwarz inequality ``|sum_j a_j u_j|^2 <= (sum_j a_j^2 / g_j)
(sum_j g_j |u_j|^2)`` and each sphere's mass shared equally among its ``N`` surface
contacts, each node's mass among its contacts in proportion to ``w_ck / W_k``
(``W_k = sum_c w_ck``), every contact's Rayleigh quotient is at most

    lambda_contact <= max(K_n, 3.5 K_s) N / m_s + max(K_n, K_s) max_k W_k / m_k

(3.5 = 1 + r^2 / I: a solid sphere's contact point moves 3.5 times as readily sideways;
``W_k`` replaces the ``w_k^2`` of one node's diagonal by its Gershgorin row sum). As
``u.K u / u.M u`` adds, ``omega^2 <= omega_fem^2 + omega_contact^2 (+ omega_dem^2 of the
sphere-sphere contacts, :mod:`mesolab.dem.timestep`)``: a time step below ``1 / sqrt(sum
dt_e^-2)`` of the limits ``dt_e = 2 / omega_e`` is stable (the simulation's combined
limit).

``N`` and ``W_k`` are bounded for *any* arrangement of spheres under these assumptions:

* sphere-sphere and sphere-surface overlaps are at most ``overlap`` (default 5 %) of the
  smallest radius ``r_min``, and the surface moves little from its initial shape;
* ``N = 1`` on a convex solid (outside it, every point has one closest feature, and
  :func:`mesolab.coupling._kernels.select_contacts` keeps one contact per feature); on a
  non-convex solid, ``N`` is the most face centroids within ``2 (r_max + R)`` of a face
  centroid (``R`` the largest centroid-to-corner distance), every face a sphere touches
  having its centroid within ``r_max + R`` of the sphere's centre;
* ``W_k``: the weight ``w_k`` of a point of node k's boundary patch (its *star*) is the
  patch's hat function, whose level sets ``{w > 1 - lambda}`` are the star scaled by
  ``lambda`` about the node. So ``W_k = int_0^1 N(lambda) d lambda`` with ``N(lambda)``
  the contacts in the scaled star. Contacts come in three kinds, counted separately:
  (1) *foot points* on each plane of the star (the centre in front of a triangle): two
  spheres' foot points on one plane are at least ``2 r_min sqrt(1 - overlap)`` apart
  (``s^2 = D^2 - (h_2 - h_1)^2 >= 4 r_2 (r_1 - overlap r_min)``), so Oler's inequality
  bounds the points in the scaled convex hull ``K``: ``N <= 2 A / (sqrt(3) s^2) + P / (2
  s) + 1`` (area A, perimeter P), and ``N <= 1`` while ``K``'s diameter is below ``s``;
  (2) points on each convex crease edge (two non-coplanar faces, exterior angle
  ``beta``): at least ``r_min sqrt(2 (1 + c - 2 overlap))`` apart, ``c = (1 -
  overlap)^2 cos(beta)`` (or ``cos(beta)`` when negative), so ``N <= lambda l / s + 1``;
  (3) the node itself as a corner: one contact.
  If a crease is so sharp that (2) gives no spacing, the node's ``W_k`` is bounded by
  the count of spheres whose centres fit within ``r_max`` of the star.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import ConvexHull, cKDTree

#: default largest overlap (sphere-sphere and sphere-surface), fraction of r_min
OVERLAP = 0.05
#: relative tolerance of "coplanar" and "behind the plane", of the solid's size
FLAT = 1e-9
#: levels of the upper Riemann sum of int_0^1 N(lambda) (N grows with lambda)
LEVELS = 200


def _planes(position, face):
    """Unit outward normals (k, 3) and plane offsets (k,) of the faces."""
    corners = position[face]
    normal = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    normal /= np.linalg.norm(normal, axis=1)[:, None]
    return normal, np.einsum("ij,ij->i", normal, corners[:, 0])


def is_convex(position: np.ndarray, face: np.ndarray) -> bool:
    """True when every node lies on or behind every boundary face's plane."""
    normal, offset = _planes(position, face)
    nodes = position[np.unique(face)]
    size = float(np.ptp(nodes, axis=0).max()) or 1.0
    for start in range(0, len(face), 256):
        ahead = nodes @ normal[start:start + 256].T - offset[start:start + 256]
        if ahead.max() > FLAT * size:
            return False
    return True


def contacts_per_sphere(position, face, largest_radius) -> int:
    """Bound on the surface contacts one sphere can have at once (module docstring)."""
    if is_convex(position, face):
        return 1
    corners = position[face]
    centroid = corners.mean(axis=1)
    reach = float(np.sqrt(((corners - centroid[:, None]) ** 2).sum(axis=2)).max())
    counts = cKDTree(centroid).query_ball_point(centroid, 2.0 * (largest_radius + reach),
                                                return_length=True)
    return int(np.max(counts))


def _oler_integral(points2d, node2d, spacing) -> float:
    """Upper sum of ``int_0^1 N(lambda)`` for points ``spacing`` apart in the hull of
    ``points2d`` scaled by ``lambda`` about ``node2d``."""
    relative = points2d - node2d
    try:
        hull = ConvexHull(relative)
        area, perimeter = float(hull.volume), float(hull.area)
    except Exception:              # degenerate (collinear) hull: a segment
        area = 0.0
        perimeter = 2.0 * float(np.ptp(relative, axis=0).max())
    diameter = float(np.max(np.linalg.norm(relative[:, None] - relative[None], axis=2)))
    level = np.arange(1, LEVELS + 1) / LEVELS
    oler = np.floor(2.0 * area * level**2 / (math.sqrt(3.0) * spacing**2)
                    + perimeter * level / (2.0 * spacing) + 1.0)
    count = np.where(level * diameter < spacing, 1.0, oler)
    return float(count.mean())


def _segment_integral(length, spacing) -> float:
    """Upper sum of ``int_0^1 (floor(lambda l / s) + 1)``."""
    level = np.arange(1, LEVELS + 1) / LEVELS
    return float((np.floor(level * length / spacing) + 1.0).mean())


def node_weight_bound(position: np.ndarray, face: np.ndarray, smallest_radius: float,
                      largest_radius: float, overlap: float = OVERLAP) -> np.ndarray:
    """Bound on ``W_k = sum_c w_ck`` over any contacts at once, shape (n,) (0 off the
    surface). ``position`` (n, 3) [m] nodes, ``face`` (k, 3) outward triangles, radii [m];
    the argument is the module docstring's."""
    position = np.asarray(position, np.float64)
    face = np.asarray(face, np.int64)
    normal, offset = _planes(position, face)
    size = float(np.ptp(position[np.unique(face)], axis=0).max()) or 1.0
    foot = 2.0 * smallest_radius * math.sqrt(1.0 - overlap)
    # edges -> their two faces (a closed surface); crease spacing by exterior angle
    edge = np.sort(face[:, [[0, 1], [1, 2], [2, 0]]].reshape(-1, 2), axis=1)
    owner = np.repeat(np.arange(len(face)), 3)
    order = np.lexsort((edge[:, 1], edge[:, 0]))
    edge, owner = edge[order], owner[order]
    crease = {}
    for i in range(0, len(edge) - 1):
        if not np.array_equal(edge[i], edge[i + 1]):
            continue
        f, g = owner[i], owner[i + 1]
        cosine = float(np.clip(normal[f] @ normal[g], -1.0, 1.0))
        far = face[g][~np.isin(face[g], edge[i])][0]
        if cosine > 1.0 - 1e-12 or position[far] @ normal[f] - offset[f] > FLAT * size:
            continue                                 # coplanar, or a concave crease
        c = (1.0 - overlap) ** 2 * cosine if cosine >= 0 else cosine
        factor = 2.0 * (1.0 + c - 2.0 * overlap)
        crease[tuple(edge[i])] = smallest_radius * math.sqrt(factor) if factor > 0 else 0.0
    bound = np.zeros(len(position))
    star = [[] for _ in range(len(position))]
    for f, corners in enumerate(face):
        for node in corners:
            star[node].append(f)
    for node in np.unique(face):
        faces = np.array(star[node])
        total = 0.0
        # (1) foot points, plane by plane
        remaining = list(faces)
        while remaining:
            first = remaining[0]
            same = [g for g in remaining if normal[g] @ normal[first] > 1.0 - 1e-12
                    and abs(offset[g] - offset[first]) <= FLAT * size]
            remaining = [g for g in remaining if g not in same]
            points = position[np.unique(face[same])]
            u = points[1] - points[0] if len(points) > 1 else np.array([1.0, 0, 0])
            u = np.cross(normal[first], np.cross(u, normal[first]))
            u /= np.linalg.norm(u) or 1.0
            v = np.cross(normal[first], u)
            total += _oler_integral(np.column_stack([points @ u, points @ v]),
                                    np.array([position[node] @ u, position[node] @ v]), foot)
        # (2) convex creases at the node, (3) the node as a corner
        on_crease = False
        for other in np.unique(face[faces]):
            key = (min(node, other), max(node, other))
            if other == node or key not in crease:
                continue
            on_crease = True
            if crease[key] <= 0.0:
                total = math.inf
                break
            total += _segment_integral(float(np.linalg.norm(position[other] - position[node])),
                                       crease[key])
        if on_crease:
            total += 1.0
        if not math.isfinite(total):
            # volume count: centres pairwise >= 2 r_min (1 - overlap) apart, within
            # (longest edge + r_max) of the node
            reach = float(np.linalg.norm(position[face[faces]] - position[node], axis=2).max())
            half = smallest_radius * (1.0 - overlap)
            total = ((reach + largest_radius + half) / half) ** 3
        bound[node] = total
    return bound
