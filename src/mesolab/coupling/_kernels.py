"""Compiled kernels of the sphere-surface contact between DEM spheres and an FEM solid.

A step is five passes, each writing only memory it owns (*gather, don't scatter*), so the
result is bit-identical for any thread count:

1. :func:`pair_geometry` (one pair per iteration): the closest point of the pair's
   boundary triangle to the sphere centre (Ericson, *Real-Time Collision Detection*
   5.1.5: face, 3 edges, 3 vertices), its barycentric weights, the Voronoi feature and
   the distance;
2. :func:`select_contacts` (one sphere per iteration, over its own pairs): an edge or
   vertex feature shared by several boundary faces is kept only once, and only where no
   incident face of that feature is closer (see the function);
3. :func:`pair_forces` (one pair per iteration): the DEM contact law
   (:func:`mesolab.dem._kernels.contact_interaction`: linear ``K_n``, normal dashpot,
   incremental tangential spring with Coulomb friction) into the pair's own slot;
4. :func:`gather_spheres` (one sphere per iteration): force and torque of its pairs;
5. :func:`gather_nodes` (one node per iteration): ``-w_k F`` of its (pair, corner)
   entries, through a node -> entries CSR list.

Conventions: ``pair[p] = (sphere, face)``, sorted; ``face[f]`` are the triangle's three
nodes, counter-clockwise seen from outside; ``contact_force[p]`` is the force *on the
sphere* (the triangle's nodes get ``-weight[p, k] * contact_force[p]``); the contact
point is the closest point ``q = sum_k weight[p, k] x_k``, on the surface.
Feature codes: 0 face interior; 1, 2, 3 the vertices of corners 0, 1, 2; 4, 5, 6 the
edges (0, 1), (1, 2), (2, 0).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba import prange

from mesolab.dem._kernels import contact_interaction

FACE = 0


@numba.njit(cache=True, inline="always")
def _dot(a0, a1, a2, b0, b1, b2):
    return a0 * b0 + a1 * b1 + a2 * b2


@numba.njit(cache=True)
def closest_point(p, a, b, c):
    """Closest point of triangle ``abc`` to ``p`` (each (3,) float64): returns the
    barycentric weights ``(wa, wb, wc)`` and the feature code (module docstring)."""
    ab0, ab1, ab2 = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    ac0, ac1, ac2 = c[0] - a[0], c[1] - a[1], c[2] - a[2]
    ap0, ap1, ap2 = p[0] - a[0], p[1] - a[1], p[2] - a[2]
    d1 = _dot(ab0, ab1, ab2, ap0, ap1, ap2)
    d2 = _dot(ac0, ac1, ac2, ap0, ap1, ap2)
    if d1 <= 0.0 and d2 <= 0.0:
        return 1.0, 0.0, 0.0, 1
    bp0, bp1, bp2 = p[0] - b[0], p[1] - b[1], p[2] - b[2]
    d3 = _dot(ab0, ab1, ab2, bp0, bp1, bp2)
    d4 = _dot(ac0, ac1, ac2, bp0, bp1, bp2)
    if d3 >= 0.0 and d4 <= d3:
        return 0.0, 1.0, 0.0, 2
    vc = d1 * d4 - d3 * d2
    if vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
        v = d1 / (d1 - d3)
        return 1.0 - v, v, 0.0, 4
    cp0, cp1, cp2 = p[0] - c[0], p[1] - c[1], p[2] - c[2]
    d5 = _dot(ab0, ab1, ab2, cp0, cp1, cp2)
    d6 = _dot(ac0, ac1, ac2, cp0, cp1, cp2)
    if d6 >= 0.0 and d5 <= d6:
        return 0.0, 0.0, 1.0, 3
    vb = d5 * d2 - d1 * d6
    if vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
        w = d2 / (d2 - d6)
        return 1.0 - w, 0.0, w, 6
    va = d3 * d6 - d5 * d4
    if va <= 0.0 and d4 - d3 >= 0.0 and d5 - d6 >= 0.0:
        w = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        return 0.0, 1.0 - w, w, 5
    denominator = 1.0 / (va + vb + vc)
    v = vb * denominator
    w = vc * denominator
    return 1.0 - v - w, v, w, FACE


@numba.njit(cache=True, parallel=True)
def pair_geometry(sphere_position, node_position, face, pair, weight, point, distance,
                  feature, in_front):
    """Closest point of every pair's triangle to its sphere's centre.

    Writes ``weight`` (m, 3), ``point`` (m, 3) [m] (``sum_k weight_k x_k``, so forces and
    moments balance exactly), ``distance`` (m,) [m] from the centre to the point,
    ``feature`` (m,) int32 and ``in_front`` (m,) bool: the centre lies on the outer side
    of the triangle's plane (``(x - q) . n_out >= 0``).
    """
    for p in prange(pair.shape[0]):
        s = pair[p, 0]
        f = face[pair[p, 1]]
        a = node_position[f[0]]
        b = node_position[f[1]]
        c = node_position[f[2]]
        x = sphere_position[s]
        wa, wb, wc, code = closest_point(x, a, b, c)
        weight[p, 0] = wa
        weight[p, 1] = wb
        weight[p, 2] = wc
        feature[p] = code
        squared = 0.0
        for axis in range(3):
            point[p, axis] = wa * a[axis] + wb * b[axis] + wc * c[axis]
            squared += (x[axis] - point[p, axis]) ** 2
        distance[p] = math.sqrt(squared)
        # outward normal (b - a) x (c - a), unnormalised: only its sign matters here
        n0 = (b[1] - a[1]) * (c[2] - a[2]) - (b[2] - a[2]) * (c[1] - a[1])
        n1 = (b[2] - a[2]) * (c[0] - a[0]) - (b[0] - a[0]) * (c[2] - a[2])
        n2 = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
        in_front[p] = _dot(x[0] - point[p, 0], x[1] - point[p, 1], x[2] - point[p, 2],
                           n0, n1, n2) >= 0.0


@numba.njit(cache=True, inline="always")
def _dimension(code):
    return 2 if code == FACE else (0 if code <= 3 else 1)


@numba.njit(cache=True, inline="always")
def _feature_nodes(face, f, code):
    """The nodes of feature ``code`` of face ``f`` (-1 where the feature has fewer)."""
    if code == FACE:
        return face[f, 0], face[f, 1], face[f, 2]
    if code <= 3:
        return face[f, code - 1], -1, -1
    first = code - 4
    return face[f, first], face[f, (first + 1) % 3], -1


@numba.njit(cache=True, inline="always")
def _has_node(face, f, node):
    return node < 0 or face[f, 0] == node or face[f, 1] == node or face[f, 2] == node


@numba.njit(cache=True, parallel=True)
def select_contacts(radius, face, pair, sphere_offset, distance, feature, in_front,
                    tolerance, active):
    """Which pairs are contacts: each sphere decides for its own pairs.

    A pair touches when ``distance < radius``. A face-interior contact counts if the
    centre is in front of the face. An edge or vertex contact X of face f counts only if
    no other pair ``p'`` of the same sphere whose face contains X (shares the edge's two
    nodes or the vertex) is closer by more than ``tolerance`` [m], or equally close
    (within ``tolerance``) on a feature of higher dimension (face > edge > vertex), or
    equally close on a feature of the same dimension with a lower face index. So a
    sphere on an edge or a corner shared by several boundary faces is pushed once, by the
    face with the lowest index; a sphere over a face near its edge is pushed by that face
    only (the neighbour's edge contact is farther); on a convex body an edge or vertex
    contact survives only where it is the body's closest point.
    """
    for s in prange(radius.shape[0]):
        for p in range(sphere_offset[s], sphere_offset[s + 1]):
            touching = distance[p] < radius[s]
            code = feature[p]
            if not touching or code == FACE:
                active[p] = touching and in_front[p]
                continue
            f = pair[p, 1]
            u, v, _ = _feature_nodes(face, f, code)
            dimension = _dimension(code)
            keep = True
            for other in range(sphere_offset[s], sphere_offset[s + 1]):
                if other == p:
                    continue
                g = pair[other, 1]
                if not (_has_node(face, g, u) and _has_node(face, g, v)):
                    continue
                gap = distance[other] - distance[p]
                if gap < -tolerance:
                    keep = False
                elif gap <= tolerance:
                    higher = _dimension(feature[other])
                    if higher > dimension or (higher == dimension and g < f):
                        keep = False
                if not keep:
                    break
            active[p] = keep


@numba.njit(cache=True, parallel=True)
def pair_forces(sphere_position, sphere_velocity, angular_velocity, radius, sphere_mass,
                node_velocity, node_mass, face, pair, weight, point, distance, active,
                shear, normal_stiffness, tangential_stiffness, friction, damping_ratio,
                dashpot_pulls, time_step, contact_force, contact_moment, overlap):
    """The DEM contact law for every active pair, into the pair's own slot.

    The surface acts as a body whose contact point moves with ``sum_k w_k v_k`` (the
    nodes' mid-step velocities interpolated with the closest point's weights); the
    effective mass of the dashpot is ``1 / (1 / m_s + sum_k w_k^2 / m_k)``, the inverse
    of the combined mobility of the sphere and of the surface point. The unit normal
    points from the centre to the contact point; ``overlap = r - distance``. Writes the
    force on the sphere [N], ``n x F_s`` [N] and the overlap [m] (0 for inactive pairs);
    the tangential displacement ``shear`` [m] is updated (zeroed off contact).
    """
    no_bond = 0.0
    for p in prange(pair.shape[0]):
        s = pair[p, 0]
        d = distance[p]
        if not active[p] or d <= 0.0:
            overlap[p] = 0.0
            for axis in range(3):
                contact_force[p, axis] = 0.0
                contact_moment[p, axis] = 0.0
                shear[p, axis] = 0.0
            continue
        overlap[p] = radius[s] - d
        n0 = (point[p, 0] - sphere_position[s, 0]) / d
        n1 = (point[p, 1] - sphere_position[s, 1]) / d
        n2 = (point[p, 2] - sphere_position[s, 2]) / d
        f = pair[p, 1]
        mobility = 1.0 / sphere_mass[s]
        surface0 = 0.0
        surface1 = 0.0
        surface2 = 0.0
        for k in range(3):
            node = face[f, k]
            mobility += weight[p, k] ** 2 / node_mass[node]
            surface0 += weight[p, k] * node_velocity[node, 0]
            surface1 += weight[p, k] * node_velocity[node, 1]
            surface2 += weight[p, k] * node_velocity[node, 2]
        # velocity of the sphere's contact point (arm d n) relative to the surface's
        w0 = d * angular_velocity[s, 0]
        w1 = d * angular_velocity[s, 1]
        w2 = d * angular_velocity[s, 2]
        vc0 = sphere_velocity[s, 0] + w1 * n2 - w2 * n1 - surface0
        vc1 = sphere_velocity[s, 1] + w2 * n0 - w0 * n2 - surface1
        vc2 = sphere_velocity[s, 2] + w0 * n1 - w1 * n0 - surface2
        contact_interaction(n0, n1, n2, vc0, vc1, vc2, overlap[p], overlap[p], shear, p, False,
                            1.0 / mobility, normal_stiffness, tangential_stiffness, friction,
                            no_bond, damping_ratio, dashpot_pulls, no_bond, no_bond, time_step,
                            contact_force, contact_moment)


@numba.njit(cache=True, parallel=True)
def gather_spheres(sphere_position, sphere_offset, point, contact_force, force, torque):
    """Each sphere adds its pairs' forces and the torques ``(q - x) x F`` (in place)."""
    for s in prange(sphere_offset.shape[0] - 1):
        f0 = 0.0
        f1 = 0.0
        f2 = 0.0
        t0 = 0.0
        t1 = 0.0
        t2 = 0.0
        for p in range(sphere_offset[s], sphere_offset[s + 1]):
            c0, c1, c2 = contact_force[p, 0], contact_force[p, 1], contact_force[p, 2]
            if c0 == 0.0 and c1 == 0.0 and c2 == 0.0:
                continue
            r0 = point[p, 0] - sphere_position[s, 0]
            r1 = point[p, 1] - sphere_position[s, 1]
            r2 = point[p, 2] - sphere_position[s, 2]
            f0 += c0
            f1 += c1
            f2 += c2
            t0 += r1 * c2 - r2 * c1
            t1 += r2 * c0 - r0 * c2
            t2 += r0 * c1 - r1 * c0
        force[s, 0] += f0
        force[s, 1] += f1
        force[s, 2] += f2
        torque[s, 0] += t0
        torque[s, 1] += t1
        torque[s, 2] += t2


@numba.njit(cache=True, parallel=True)
def gather_nodes(node_offset, node_entry, weight, contact_force, force):
    """Each node adds ``-w_k F`` of its entries ``3 p + k`` (pair p, corner k), in place."""
    for n in prange(node_offset.shape[0] - 1):
        f0 = 0.0
        f1 = 0.0
        f2 = 0.0
        for e in range(node_offset[n], node_offset[n + 1]):
            p = node_entry[e] // 3
            w = weight[p, node_entry[e] % 3]
            f0 -= w * contact_force[p, 0]
            f1 -= w * contact_force[p, 1]
            f2 -= w * contact_force[p, 2]
        force[n, 0] += f0
        force[n, 1] += f1
        force[n, 2] += f2


@numba.njit(cache=True)
def largest_displacement(position, reference):
    """Largest distance [m] between rows of ``position`` and ``reference`` (serial);
    ``inf`` if a reference is NaN (never built)."""
    largest = 0.0
    for i in range(position.shape[0]):
        squared = 0.0
        for axis in range(3):
            squared += (position[i, axis] - reference[i, axis]) ** 2
        if not squared <= largest * largest:
            largest = math.sqrt(squared) if squared == squared else np.inf
    return largest


@numba.njit(cache=True)
def contact_energy(overlap, normal_stiffness):
    """``sum_p 1/2 K_n overlap_p^2`` [J] of the normal springs (serial, fixed order)."""
    total = 0.0
    for p in range(overlap.shape[0]):
        if overlap[p] > 0.0:
            total += 0.5 * normal_stiffness * overlap[p] ** 2
    return total
