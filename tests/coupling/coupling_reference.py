"""Plain NumPy/Python references of the coupling kernels, and small coupled systems."""

from __future__ import annotations

import math

import numpy as np

from mesolab.core import Simulation
from mesolab.coupling import CoupledState, EnergyProbe, SurfaceContact, coupled_engines
from mesolab.dem import SphereState
from mesolab.fem import PrescribedMotion, box_mesh, elastic_state


def segment_closest(p, a, b):
    """Closest point of segment ab to p and its parameter t in [0, 1]."""
    t = float(np.clip(np.dot(p - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0))
    return a + t * (b - a), t


def closest_point(p, a, b, c):
    """Reference closest point of triangle abc: the plane projection if inside, else the
    nearest of the three edges. Returns (point, weights (3,), feature code)."""
    normal = np.cross(b - a, c - a)
    projection = p - np.dot(p - a, normal) / np.dot(normal, normal) * normal
    area = np.dot(normal, normal)
    wa = np.dot(np.cross(c - b, projection - b), normal) / area
    wb = np.dot(np.cross(a - c, projection - c), normal) / area
    wc = 1.0 - wa - wb
    if min(wa, wb, wc) > 0:
        return projection, np.array([wa, wb, wc]), 0
    best = None
    for k, (first, second) in enumerate(((0, 1), (1, 2), (2, 0))):
        corners = (a, b, c)
        point, t = segment_closest(p, corners[first], corners[second])
        distance = np.linalg.norm(p - point)
        if best is None or distance < best[0] - 1e-15:
            weights = np.zeros(3)
            weights[first], weights[second] = 1.0 - t, t
            code = 4 + k
            if t == 0.0:
                code = 1 + first
            elif t == 1.0:
                code = 1 + second
            best = (distance, point, weights, code)
    return best[1], best[2], best[3]


def pair_force(x, v, w, r, m, nodes, node_velocity, node_mass, weights, shear,
               normal_stiffness, tangential_stiffness, friction, damping_ratio, dt):
    """One sphere-triangle contact (the DEM law), plain Python: (force on the sphere,
    new shear)."""
    q = weights @ nodes
    d = np.linalg.norm(q - x)
    n = (q - x) / d
    overlap = r - d
    if overlap <= 0:
        return np.zeros(3), np.zeros(3)
    effective = 1.0 / (1.0 / m + np.sum(weights**2 / node_mass))
    relative = v + np.cross(w, d * n) - weights @ node_velocity
    approach = relative @ n
    u = shear - (shear @ n) * n
    if np.linalg.norm(u) > 0:
        u *= np.linalg.norm(shear) / np.linalg.norm(u)
    u = u + (relative - approach * n) * dt
    normal = normal_stiffness * overlap + 2 * damping_ratio * math.sqrt(
        effective * normal_stiffness) * approach
    tangential = -tangential_stiffness * u
    limit = friction * max(normal, 0.0)
    if np.linalg.norm(tangential) > limit:
        tangential *= limit / np.linalg.norm(tangential)
        u = -tangential / tangential_stiffness
    return -normal * n + tangential, u


def block(size=(0.02, 0.02, 0.01), divisions=(4, 4, 2), young_modulus=1e7, density=1000.0,
          poisson_ratio=0.25):
    """An elastic box-meshed block at rest."""
    return elastic_state(box_mesh(*size, divisions), young_modulus, poisson_ratio, density)


def impact(solid, position=(0.0105, 0.0095, 0.0125), velocity=(0.0, 0.0, -1.0),
           radius=0.002, density=7800.0, normal_stiffness=1e3, damping_ratio=0.0,
           fixed_base=False, safety=0.3, margin=2e-4, dashpot_pulls=True):
    """A sphere thrown at ``solid``: (simulation, contact, probe)."""
    spheres = SphereState.from_spheres([position], radius, density, velocity=[velocity])
    state = CoupledState.build(spheres, solid)
    contact = SurfaceContact(normal_stiffness, damping_ratio=damping_ratio, margin=margin,
                             dashpot_pulls=dashpot_pulls)
    probe = EnergyProbe(contact, 1)
    supports = None
    if fixed_base:
        held = np.zeros((solid.nodes, 3), bool)
        held[solid.initial_position[:, 2] == 0.0] = True
        supports = PrescribedMotion(held, np.zeros((solid.nodes, 3)))
    simulation = Simulation(state, coupled_engines(contact, supports=supports, probe=probe),
                            safety=safety)
    return simulation, contact, probe


def cli_main(argv):
    """``mesolab couple ARGV`` through the top-level CLI (exit statuses 0/2/130)."""
    from mesolab.cli import main

    return main(["couple", *argv])
