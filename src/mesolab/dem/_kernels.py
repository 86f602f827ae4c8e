"""Compiled kernels of the sphere DEM (thesis Sect. 2.1, Eq. 2.1-2.2; App. B.2).

Every per-element loop of a DEM step lives here; the public, validating wrappers are in
:mod:`mesolab.dem.contacts` and :mod:`mesolab.dem.engines`. The step is written
*gather, don't scatter*: a contact force is computed once per pair into the pair's own
slot (:func:`pair_forces`), then every sphere sums the forces of its own pairs through
the body->pairs CSR list with the sign of its side (:func:`gather_forces`). No two
threads write the same memory, Newton's third law holds exactly for every pair, and
results are bit-identical for any thread count. Reductions over all spheres (kinetic
energy, largest displacement, wall forces) are serial loops, so their summation order
is fixed too.

Conventions: a pair ``(i, j)`` has ``i < j``; its unit normal ``n`` points from ``i`` to
``j``; ``contact_force[p]`` is the force *on i* (j gets its negative); the overlap is
``r_i + r_j - |x_j - x_i|`` (> 0 when touching). The contact point lies at
``a_i = r_i - overlap / 2`` from the centre of ``i`` along ``n`` and ``a_j = r_j -
overlap / 2`` from ``j`` (``a_i + a_j`` = the centre distance, so moments about any
point balance exactly). Walls are the 6 planes of an axis-aligned box, numbered
``2 * axis + side`` (side 0: the lower plane, inward normal ``+e_axis``; side 1: the
upper plane, inward normal ``-e_axis``).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba import prange

# -- neighbour search: a cell list (bins of side >= the largest interaction distance) --


@numba.njit(cache=True)
def _cell_of(position, origin, cell, dims):
    """Cell coordinates of every sphere (clamped: far spheres share the border cell)."""
    count = position.shape[0]
    coordinate = np.empty((count, 3), np.int64)
    for i in range(count):
        for axis in range(3):
            c = int(math.floor((position[i, axis] - origin[axis]) / cell))
            coordinate[i, axis] = min(max(c, 0), dims[axis] - 1)
    return coordinate


@numba.njit(cache=True)
def _bin(coordinate, dims):
    """Counting sort of the spheres by cell: (cell start offsets, spheres by cell)."""
    count = coordinate.shape[0]
    cells = dims[0] * dims[1] * dims[2]
    start = np.zeros(cells + 1, np.int64)
    linear = np.empty(count, np.int64)
    for i in range(count):
        linear[i] = (coordinate[i, 0] * dims[1] + coordinate[i, 1]) * dims[2] + coordinate[i, 2]
        start[linear[i] + 1] += 1
    for c in range(cells):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    member = np.empty(count, np.int64)
    for i in range(count):             # in sphere order: each cell's list is ascending
        member[fill[linear[i]]] = i
        fill[linear[i]] += 1
    return start, member


@numba.njit(cache=True, inline="always")
def _near(position, radius, i, j, gap, factor):
    dx = position[j, 0] - position[i, 0]
    dy = position[j, 1] - position[i, 1]
    dz = position[j, 2] - position[i, 2]
    reach = factor * (radius[i] + radius[j]) + gap
    return dx * dx + dy * dy + dz * dz < reach * reach


@numba.njit(cache=True, parallel=True)
def neighbour_pairs(position, radius, gap, factor, origin, cell, dims):
    """Unique pairs ``i < j`` with centre distance < ``factor (r_i + r_j) + gap``.

    Parameters
    ----------
    position : (n, 3) float64, m
    radius : (n,) float64, m
    gap : float, m
        Extra distance (twice the Verlet margin for contact detection, 0 for bonds).
    factor : float
        Interaction range factor (1 for contacts; >= 1 for Donzé-Hentz bonds).
    origin : (3,) float64, m
        Lower corner of the cell grid.
    cell : float, m
        Cell side, >= the largest interaction distance ``2 factor r_max + gap``.
    dims : (3,) int64
        Cells along each axis.

    Returns
    -------
    (m, 2) int32
        The pairs, sorted by ``i`` then ``j``.
    """
    count = position.shape[0]
    coordinate = _cell_of(position, origin, cell, dims)
    start, member = _bin(coordinate, dims)
    found = np.zeros(count + 1, np.int64)
    for i in prange(count):                    # pass 1: how many pairs each i owns
        n = 0
        for a in range(max(coordinate[i, 0] - 1, 0), min(coordinate[i, 0] + 2, dims[0])):
            for b in range(max(coordinate[i, 1] - 1, 0), min(coordinate[i, 1] + 2, dims[1])):
                for c in range(max(coordinate[i, 2] - 1, 0),
                               min(coordinate[i, 2] + 2, dims[2])):
                    linear = (a * dims[1] + b) * dims[2] + c
                    for k in range(start[linear], start[linear + 1]):
                        j = member[k]
                        if j > i and _near(position, radius, i, j, gap, factor):
                            n += 1
        found[i + 1] = n
    for i in range(count):
        found[i + 1] += found[i]
    pair = np.empty((found[count], 2), np.int32)
    for i in prange(count):                    # pass 2: each i fills its own slots
        n = found[i]
        for a in range(max(coordinate[i, 0] - 1, 0), min(coordinate[i, 0] + 2, dims[0])):
            for b in range(max(coordinate[i, 1] - 1, 0), min(coordinate[i, 1] + 2, dims[1])):
                for c in range(max(coordinate[i, 2] - 1, 0),
                               min(coordinate[i, 2] + 2, dims[2])):
                    linear = (a * dims[1] + b) * dims[2] + c
                    for k in range(start[linear], start[linear + 1]):
                        j = member[k]
                        if j > i and _near(position, radius, i, j, gap, factor):
                            pair[n, 0] = i
                            pair[n, 1] = j
                            n += 1
        for k in range(found[i] + 1, found[i + 1]):      # insertion sort of the j's
            value = pair[k, 1]
            m = k - 1
            while m >= found[i] and pair[m, 1] > value:
                pair[m + 1, 1] = pair[m, 1]
                m -= 1
            pair[m + 1, 1] = value
    return pair


@numba.njit(cache=True, inline="always")
def wall_gap(position, radius, wall_position, sphere, wall):
    """Distance between sphere surface and wall plane [m] (< 0: overlapping)."""
    axis = wall // 2
    if wall % 2 == 0:
        return position[sphere, axis] - wall_position[wall] - radius[sphere]
    return wall_position[wall] - position[sphere, axis] - radius[sphere]


@numba.njit(cache=True)
def wall_candidates(position, radius, wall_position, wall_active, gap):
    """Sphere-wall pairs ``(sphere, wall)`` closer than ``gap``, sorted; (k, 2) int32."""
    count = position.shape[0]
    total = 0
    for i in range(count):
        for w in range(6):
            if wall_active[w] and wall_gap(position, radius, wall_position, i, w) < gap:
                total += 1
    contact = np.empty((total, 2), np.int32)
    k = 0
    for i in range(count):
        for w in range(6):
            if wall_active[w] and wall_gap(position, radius, wall_position, i, w) < gap:
                contact[k, 0] = i
                contact[k, 1] = w
                k += 1
    return contact


@numba.njit(cache=True)
def match_keys(old, new):
    """For each key of ``new``, its index in ``old`` or -1 (both sorted, unique; merge)."""
    index = np.full(new.shape[0], -1, np.int64)
    k = 0
    for m in range(new.shape[0]):
        while k < old.shape[0] and old[k] < new[m]:
            k += 1
        if k < old.shape[0] and old[k] == new[m]:
            index[m] = k
    return index


@numba.njit(cache=True)
def body_csr(pair, count):
    """Body -> pairs CSR: ``offset`` (n+1,) int64 and ``entry`` (2m,) int32 pair indices,
    each body's pairs in ascending pair order (fixed summation order)."""
    offset = np.zeros(count + 1, np.int64)
    for p in range(pair.shape[0]):
        offset[pair[p, 0] + 1] += 1
        offset[pair[p, 1] + 1] += 1
    for i in range(count):
        offset[i + 1] += offset[i]
    fill = offset[:-1].copy()
    entry = np.empty(offset[count], np.int32)
    for p in range(pair.shape[0]):
        for side in range(2):
            body = pair[p, side]
            entry[fill[body]] = p
            fill[body] += 1
    return offset, entry


@numba.njit(cache=True)
def sorted_offsets(owner, count):
    """CSR offsets (n+1,) of a list already sorted by ``owner`` (the wall contacts)."""
    offset = np.zeros(count + 1, np.int64)
    for k in range(owner.shape[0]):
        offset[owner[k] + 1] += 1
    for i in range(count):
        offset[i + 1] += offset[i]
    return offset


@numba.njit(cache=True, parallel=True)
def pair_distances(position, pair):
    """Centre distance of every pair [m], (m,), computed as :func:`pair_forces` does
    (same operations, same rounding: a bond's rest distance is its distance exactly)."""
    distance = np.empty(pair.shape[0])
    for p in prange(pair.shape[0]):
        i = pair[p, 0]
        j = pair[p, 1]
        b0 = position[j, 0] - position[i, 0]
        b1 = position[j, 1] - position[i, 1]
        b2 = position[j, 2] - position[i, 2]
        distance[p] = math.sqrt(b0 * b0 + b1 * b1 + b2 * b2)
    return distance


@numba.njit(cache=True)
def largest_displacement(position, reference):
    """Largest distance a sphere moved since ``reference`` [m] (NaN reference: inf)."""
    largest = 0.0
    for i in range(position.shape[0]):
        dx = position[i, 0] - reference[i, 0]
        dy = position[i, 1] - reference[i, 1]
        dz = position[i, 2] - reference[i, 2]
        d = math.sqrt(dx * dx + dy * dy + dz * dz)
        if not d <= largest:          # also catches NaN: never built
            largest = d if d == d else math.inf
    return largest


# -- contact law (Eq. 2.2 with Coulomb friction, viscous normal damping, Fig. 2.4 bonds) --


@numba.njit(cache=True, inline="always")
def contact_interaction(n0, n1, n2, vc0, vc1, vc2, overlap, bond_overlap, shear, p, bonded,
                        effective_mass, normal_stiffness, tangential_stiffness, friction,
                        bond_friction, damping_ratio, dashpot_pulls, tensile_strength,
                        cohesion, time_step, force, moment):
    """The contact law for one contact; writes ``force[p]``, ``moment[p]`` (= n x F_s)
    and the updated tangential displacement ``shear[p]``; returns the bond state.

    The one law of every contact: sphere pairs and walls here, and the sphere-surface
    contacts of :mod:`mesolab.coupling` (which call it from their own kernels).

    ``overlap`` is ``r_i + r_j - distance`` (a plain contact pushes only while it is
    > 0); ``bond_overlap`` is ``d0 - distance`` with the bond's equilibrium distance d0
    (Donzé-Hentz: the distance at bonding), used while the pair is bonded. With
    ``dashpot_pulls`` false a contact that is not bonded never pulls: its normal force
    is ``max(K_n overlap + dashpot, 0)`` (the dashpot would otherwise attract the
    spheres as they separate)."""
    # the tangential displacement stays in the current tangent plane: project it and
    # keep its length (the contact plane turned with the spheres)
    u0, u1, u2 = shear[p, 0], shear[p, 1], shear[p, 2]
    length = math.sqrt(u0 * u0 + u1 * u1 + u2 * u2)
    along = u0 * n0 + u1 * n1 + u2 * n2
    u0 -= along * n0
    u1 -= along * n1
    u2 -= along * n2
    projected = math.sqrt(u0 * u0 + u1 * u1 + u2 * u2)
    if projected > 0.0:
        u0 *= length / projected
        u1 *= length / projected
        u2 *= length / projected
    approach = vc0 * n0 + vc1 * n1 + vc2 * n2        # > 0: the gap closes
    u0 += (vc0 - approach * n0) * time_step           # Eq. 2.2: incremental Delta u_s
    u1 += (vc1 - approach * n1) * time_step
    u2 += (vc2 - approach * n2) * time_step
    dashpot = 2.0 * damping_ratio * math.sqrt(effective_mass * normal_stiffness)
    elastic = bond_overlap if bonded else overlap
    normal = normal_stiffness * elastic + dashpot * approach   # > 0: compression
    s0 = -tangential_stiffness * u0
    s1 = -tangential_stiffness * u1
    s2 = -tangential_stiffness * u2
    magnitude = math.sqrt(s0 * s0 + s1 * s1 + s2 * s2)
    if bonded:
        # Fig. 2.4: a bond holds while F_n >= -F_n^min and |F_s| <= c + F_n tan(phi_b)
        # (a strength that tension drives below zero counts as zero)
        if -normal > tensile_strength or \
                magnitude > max(cohesion + normal * bond_friction, 0.0):
            bonded = False
            # broken: a plain contact from now on, its spring measured from touching
            normal = normal_stiffness * overlap + dashpot * approach
    if not bonded:
        if overlap <= 0.0:            # not touching (or a bond just broke open): no force
            for axis in range(3):
                force[p, axis] = 0.0
                moment[p, axis] = 0.0
                shear[p, axis] = 0.0
            return False
        if not dashpot_pulls and normal < 0.0:
            normal = 0.0                  # separating faster than the spring relaxes
        limit = friction * max(normal, 0.0)       # Coulomb: |F_s| <= F_n tan(phi_c)
        if magnitude > limit:
            scale = limit / magnitude
            s0 *= scale
            s1 *= scale
            s2 *= scale
            if tangential_stiffness > 0.0:   # slip: the spring keeps only what it holds
                u0 = -s0 / tangential_stiffness
                u1 = -s1 / tangential_stiffness
                u2 = -s2 / tangential_stiffness
    shear[p, 0] = u0
    shear[p, 1] = u1
    shear[p, 2] = u2
    force[p, 0] = -normal * n0 + s0
    force[p, 1] = -normal * n1 + s1
    force[p, 2] = -normal * n2 + s2
    moment[p, 0] = n1 * s2 - n2 * s1
    moment[p, 1] = n2 * s0 - n0 * s2
    moment[p, 2] = n0 * s1 - n1 * s0
    return bonded


@numba.njit(cache=True, parallel=True)
def pair_forces(position, velocity, angular_velocity, radius, mass, pair, shear, bonded,
                rest_distance, normal_stiffness, tangential_stiffness, friction, bond_friction,
                damping_ratio, dashpot_pulls, tensile_strength, cohesion, time_step,
                contact_force, contact_moment, contact_overlap):
    """Force of every sphere pair into its own slot (Eq. 2.2, Fig. 2.4).

    Parameters
    ----------
    position, velocity, angular_velocity : (n, 3) float64
        m, m/s (mid-step), rad/s (mid-step).
    radius, mass : (n,) float64
        m, kg.
    pair : (m, 2) int32
        Candidate pairs ``i < j``.
    shear : (m, 3) float64, m
        Tangential displacement history, updated in place.
    bonded : (m,) bool
        Cohesive bonds, updated in place (a broken bond is never restored).
    rest_distance : (m,) float64, m
        Equilibrium distance d0 of each pair's bond (the distance at bonding); a bonded
        pair's normal force is ``K_n (d0 - distance)``. Set to ``r_i + r_j`` in place
        when the bond breaks.
    normal_stiffness, tangential_stiffness : float, N/m
    friction, bond_friction : float
        ``tan(phi_c)`` of contacts and ``tan(phi_b)`` of bonds.
    damping_ratio : float
        Normal viscous damping ratio zeta (dashpot ``2 zeta sqrt(m_eff K_n)``).
    dashpot_pulls : bool
        False: a contact that is not bonded never pulls (normal force clipped at 0).
    tensile_strength, cohesion : float, N
        F_n^min and the cohesion of the bond criterion.
    time_step : float, s
    contact_force, contact_moment : (m, 3) float64
        Out: the force on ``i`` [N] and ``n x F_s`` [N].
    contact_overlap : (m,) float64
        Out: the overlap [m] (negative: a gap).
    """
    for p in prange(pair.shape[0]):
        i = pair[p, 0]
        j = pair[p, 1]
        b0 = position[j, 0] - position[i, 0]
        b1 = position[j, 1] - position[i, 1]
        b2 = position[j, 2] - position[i, 2]
        distance = math.sqrt(b0 * b0 + b1 * b1 + b2 * b2)
        overlap = radius[i] + radius[j] - distance
        contact_overlap[p] = overlap
        if (overlap <= 0.0 and not bonded[p]) or distance == 0.0:
            for axis in range(3):
                contact_force[p, axis] = 0.0
                contact_moment[p, axis] = 0.0
                shear[p, axis] = 0.0
            continue
        n0, n1, n2 = b0 / distance, b1 / distance, b2 / distance
        arm_i = radius[i] - 0.5 * overlap
        arm_j = radius[j] - 0.5 * overlap
        # velocity of i's contact point relative to j's: v_i + w_i x (a_i n)
        # - v_j - w_j x (-a_j n)
        w0 = arm_i * angular_velocity[i, 0] + arm_j * angular_velocity[j, 0]
        w1 = arm_i * angular_velocity[i, 1] + arm_j * angular_velocity[j, 1]
        w2 = arm_i * angular_velocity[i, 2] + arm_j * angular_velocity[j, 2]
        vc0 = velocity[i, 0] - velocity[j, 0] + w1 * n2 - w2 * n1
        vc1 = velocity[i, 1] - velocity[j, 1] + w2 * n0 - w0 * n2
        vc2 = velocity[i, 2] - velocity[j, 2] + w0 * n1 - w1 * n0
        effective_mass = mass[i] * mass[j] / (mass[i] + mass[j])
        was_bonded = bonded[p]
        bonded[p] = contact_interaction(n0, n1, n2, vc0, vc1, vc2, overlap,
                                        rest_distance[p] - distance, shear, p, was_bonded,
                                        effective_mass, normal_stiffness, tangential_stiffness,
                                        friction, bond_friction, damping_ratio, dashpot_pulls,
                                        tensile_strength, cohesion, time_step, contact_force,
                                        contact_moment)
        if was_bonded and not bonded[p]:
            rest_distance[p] = radius[i] + radius[j]


@numba.njit(cache=True, parallel=True)
def wall_forces(position, velocity, angular_velocity, radius, mass, wall_contact,
                wall_position, wall_velocity, shear, normal_stiffness, tangential_stiffness,
                friction, damping_ratio, dashpot_pulls, time_step, contact_force,
                contact_moment, contact_overlap):
    """Force of every sphere-wall contact on its sphere, into the contact's own slot.

    The wall acts as Donzé's mirror sphere (App. B.2): the same K_n, K_s and friction,
    effective mass the sphere's, never cohesive. ``wall_contact`` is (k, 2) int32
    ``(sphere, wall)``; the outputs are as in :func:`pair_forces` with ``n`` the unit
    vector from the sphere's centre towards the wall.
    """
    no_bond = 0.0
    for q in prange(wall_contact.shape[0]):
        i = wall_contact[q, 0]
        w = wall_contact[q, 1]
        axis = w // 2
        overlap = -wall_gap(position, radius, wall_position, i, w)
        contact_overlap[q] = overlap
        if overlap <= 0.0:
            for k in range(3):
                contact_force[q, k] = 0.0
                contact_moment[q, k] = 0.0
                shear[q, k] = 0.0
            continue
        outward = -1.0 if w % 2 == 0 else 1.0
        n0 = outward if axis == 0 else 0.0
        n1 = outward if axis == 1 else 0.0
        n2 = outward if axis == 2 else 0.0
        arm = radius[i] - 0.5 * overlap
        w0 = arm * angular_velocity[i, 0]
        w1 = arm * angular_velocity[i, 1]
        w2 = arm * angular_velocity[i, 2]
        vc0 = velocity[i, 0] + w1 * n2 - w2 * n1
        vc1 = velocity[i, 1] + w2 * n0 - w0 * n2
        vc2 = velocity[i, 2] + w0 * n1 - w1 * n0
        if axis == 0:
            vc0 -= wall_velocity[w]
        elif axis == 1:
            vc1 -= wall_velocity[w]
        else:
            vc2 -= wall_velocity[w]
        contact_interaction(n0, n1, n2, vc0, vc1, vc2, overlap, overlap, shear, q, False, mass[i],
                            normal_stiffness, tangential_stiffness, friction, no_bond,
                            damping_ratio, dashpot_pulls, no_bond, no_bond, time_step,
                            contact_force, contact_moment)


@numba.njit(cache=True, parallel=True)
def gather_forces(radius, pair, contact_force, contact_moment, contact_overlap,
                  body_offset, body_entry, wall_offset, wall_force_on_sphere,
                  wall_moment, wall_overlap, force, torque):
    """Each sphere adds the forces and torques of its own contacts (CSR gather).

    A pair's force ``F`` counts ``+F`` on its first sphere and ``-F`` on its second;
    both get the torque ``a (n x F_s)`` with their own arm ``a = r - overlap / 2``
    (``(a n) x F`` for i, ``(-a n) x (-F)`` for j). ``force`` and ``torque`` (n, 3) are
    added to in place.
    """
    for b in prange(radius.shape[0]):
        f0 = 0.0
        f1 = 0.0
        f2 = 0.0
        t0 = 0.0
        t1 = 0.0
        t2 = 0.0
        for e in range(body_offset[b], body_offset[b + 1]):
            p = body_entry[e]
            sign = 1.0 if pair[p, 0] == b else -1.0
            arm = radius[b] - 0.5 * contact_overlap[p]
            f0 += sign * contact_force[p, 0]
            f1 += sign * contact_force[p, 1]
            f2 += sign * contact_force[p, 2]
            t0 += arm * contact_moment[p, 0]
            t1 += arm * contact_moment[p, 1]
            t2 += arm * contact_moment[p, 2]
        for q in range(wall_offset[b], wall_offset[b + 1]):
            arm = radius[b] - 0.5 * wall_overlap[q]
            f0 += wall_force_on_sphere[q, 0]
            f1 += wall_force_on_sphere[q, 1]
            f2 += wall_force_on_sphere[q, 2]
            t0 += arm * wall_moment[q, 0]
            t1 += arm * wall_moment[q, 1]
            t2 += arm * wall_moment[q, 2]
        force[b, 0] += f0
        force[b, 1] += f1
        force[b, 2] += f2
        torque[b, 0] += t0
        torque[b, 1] += t1
        torque[b, 2] += t2


@numba.njit(cache=True)
def wall_totals(wall_contact, wall_force_on_sphere, total):
    """Normal force of the spheres on each wall [N] (> 0: pushed outwards); serial, in
    contact order, so the sum does not depend on threads. ``total`` (6,) is overwritten."""
    for w in range(6):
        total[w] = 0.0
    for q in range(wall_contact.shape[0]):
        w = wall_contact[q, 1]
        outward = -1.0 if w % 2 == 0 else 1.0
        total[w] -= outward * wall_force_on_sphere[q, w // 2]


@numba.njit(cache=True)
def wall_touching(wall_contact, wall_overlap, count):
    """Touching sphere contacts of each wall (overlap > 0); ``count`` (6,) int64 is
    overwritten (serial, a few hundred contacts)."""
    for w in range(6):
        count[w] = 0
    for q in range(wall_contact.shape[0]):
        if wall_overlap[q] > 0.0:
            count[wall_contact[q, 1]] += 1


# -- Newton's law (Eq. 2.1): leapfrog with Cundall's non-viscous local damping --------


@numba.njit(cache=True, parallel=True)
def leapfrog(position, velocity, angular_velocity, force, torque, mass, inertia, fixed,
             local_damping, time_step):
    """Advance velocities to t + dt/2 and positions to t + dt (central differences).

    Cundall's local damping replaces each force component ``F`` by
    ``F - alpha |F| sign(v)`` with the mid-step velocity ``v`` of t - dt/2 (likewise for
    torques). A fixed sphere keeps its (prescribed) velocity and moves with it.
    """
    for b in prange(position.shape[0]):
        if not fixed[b]:
            for axis in range(3):
                f = force[b, axis]
                v = velocity[b, axis]
                if local_damping > 0.0 and v != 0.0:
                    f -= local_damping * abs(f) * (1.0 if v > 0.0 else -1.0)
                velocity[b, axis] = v + time_step * f / mass[b]
                t = torque[b, axis]
                w = angular_velocity[b, axis]
                if local_damping > 0.0 and w != 0.0:
                    t -= local_damping * abs(t) * (1.0 if w > 0.0 else -1.0)
                angular_velocity[b, axis] = w + time_step * t / inertia[b]
        for axis in range(3):
            position[b, axis] += time_step * velocity[b, axis]


@numba.njit(cache=True)
def kinetic_energy(velocity, angular_velocity, mass, inertia):
    """Translational plus rotational kinetic energy [J] (serial: fixed summation order)."""
    total = 0.0
    for b in range(mass.shape[0]):
        v2 = velocity[b, 0] ** 2 + velocity[b, 1] ** 2 + velocity[b, 2] ** 2
        w2 = angular_velocity[b, 0] ** 2 + angular_velocity[b, 1] ** 2 \
            + angular_velocity[b, 2] ** 2
        total += 0.5 * (mass[b] * v2 + inertia[b] * w2)
    return total


@numba.njit(cache=True)
def count_active(pair_overlap, bonded):
    """Pairs that carry force: touching or bonded."""
    total = 0
    for p in range(pair_overlap.shape[0]):
        if pair_overlap[p] > 0.0 or bonded[p]:
            total += 1
    return total
