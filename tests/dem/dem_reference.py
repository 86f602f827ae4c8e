"""Plain-Python reference of the DEM kernels (readable, slow): brute-force pair search
and the contact law of Sect. 2.1 written per contact with NumPy vectors, summed by
scattering into the spheres (the fast kernels gather instead)."""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp


def pairs_brute_force(position, radius, gap=0.0, factor=1.0):
    """Every pair i < j closer than factor (r_i + r_j) + gap, sorted."""
    found = []
    for i in range(len(radius)):
        for j in range(i + 1, len(radius)):
            if np.linalg.norm(position[j] - position[i]) < factor * (radius[i] + radius[j]) + gap:
                found.append((i, j))
    return np.array(found, dtype=np.int32).reshape(-1, 2)


def contact(n, relative_velocity, overlap, shear, bonded, effective_mass, law, dt,
            bond_overlap=None):
    """One contact: returns (force on the first body, new shear, bonded).

    ``overlap`` is r_i + r_j - distance; ``bond_overlap`` d0 - distance (the bond's
    spring, measured from its equilibrium distance d0), used while bonded."""
    kn, ks = law["normal_stiffness"], law["tangential_stiffness"]
    length = np.linalg.norm(shear)
    shear = shear - np.dot(shear, n) * n
    if np.linalg.norm(shear) > 0:
        shear = shear * length / np.linalg.norm(shear)
    approach = np.dot(relative_velocity, n)
    shear = shear + (relative_velocity - approach * n) * dt
    dashpot = 2 * law["damping_ratio"] * math.sqrt(effective_mass * kn) * approach
    normal = kn * (bond_overlap if bonded else overlap) + dashpot
    tangential = -ks * shear
    strength = law["cohesion"] + normal * math.tan(math.radians(law["bond_friction_angle"]))
    if bonded and (-normal > law["tensile_strength"]
                   or np.linalg.norm(tangential) > max(strength, 0.0)):
        bonded = False
        normal = kn * overlap + dashpot            # broken: a plain contact
    if not bonded:
        if overlap <= 0:
            return np.zeros(3), np.zeros(3), False
        if not law.get("dashpot_pulls", True):
            normal = max(normal, 0.0)
        limit = math.tan(math.radians(law["friction_angle"])) * max(normal, 0.0)
        if np.linalg.norm(tangential) > limit:
            tangential = tangential * limit / np.linalg.norm(tangential)
            shear = -tangential / ks
    return -normal * n + tangential, shear, bonded


def forces(state, law, dt):
    """Sphere forces and torques of one contact-law pass (copies; state untouched).

    Returns (force, torque, shear, bonded, rest_distance)."""
    count = len(state.radius)
    force = np.zeros((count, 3))
    torque = np.zeros((count, 3))
    shear = state.shear.copy()
    bonded = state.bonded.copy()
    rest = state.rest_distance.copy()
    x, v, w, r, m = (state.position, state.velocity, state.angular_velocity, state.radius,
                     state.mass)
    for p, (i, j) in enumerate(state.pair):
        branch = x[j] - x[i]
        distance = np.linalg.norm(branch)
        overlap = r[i] + r[j] - distance
        if overlap <= 0 and not bonded[p]:
            shear[p] = 0
            continue
        n = branch / distance
        arm_i, arm_j = r[i] - overlap / 2, r[j] - overlap / 2
        relative = v[i] + np.cross(w[i], arm_i * n) - v[j] - np.cross(w[j], -arm_j * n)
        was_bonded = bonded[p]
        f, shear[p], bonded[p] = contact(n, relative, overlap, shear[p], bonded[p],
                                         m[i] * m[j] / (m[i] + m[j]), law, dt,
                                         bond_overlap=rest[p] - distance)
        if was_bonded and not bonded[p]:
            rest[p] = r[i] + r[j]
        force[i] += f
        force[j] -= f
        torque[i] += np.cross(arm_i * n, f)
        torque[j] += np.cross(-arm_j * n, -f)
    for q, (i, wall) in enumerate(state.wall_contact):
        axis, side = divmod(wall, 2)
        inward = np.eye(3)[axis] * (1.0 if side == 0 else -1.0)
        gap = np.dot(x[i], inward) - state.wall_position[wall] * inward[axis] - r[i]
        if gap >= 0:
            continue
        n = -inward
        arm = r[i] + gap / 2
        relative = v[i] + np.cross(w[i], arm * n) - state.wall_velocity[wall] * np.eye(3)[axis]
        f, _, _ = contact(n, relative, -gap, state.wall_shear[q], False, m[i],
                          {**law, "tensile_strength": 0, "cohesion": 0,
                           "bond_friction_angle": 0}, dt)
        force[i] += f
        torque[i] += np.cross(arm * n, f)
    return force, torque, shear, bonded, rest


def pushing_only_restitution(zeta):
    """Restitution of ``x'' = -max(x + 2 zeta x', 0)`` (time in 1 / omega): the contact
    ends where the spring-dashpot force would turn to a pull (Schwager and Pöschel
    2007); integrated by SciPy to 1e-12."""

    def force_ends(_, y):
        return y[0] + 2.0 * zeta * y[1]

    force_ends.terminal, force_ends.direction = True, -1
    solution = solve_ivp(lambda _, y: [y[1], -(y[0] + 2.0 * zeta * y[1])], (0.0, 10.0),
                         [0.0, 1.0], events=force_ends, rtol=1e-12, atol=1e-14)
    return -solution.y_events[0][0][1]
