"""The coupled DEM-FEM system that ``benchmarks/bench_coupling.py`` and ``mesolab bench
--all`` time: contact pair updates per second and the step's split into DEM, FEM and
coupling engines (measurements, never asserted)."""

from __future__ import annotations

import time

import numpy as np

from mesolab.core import Simulation
from mesolab.coupling.contact import SurfaceContact, coupled_engines
from mesolab.coupling.state import CoupledState, On
from mesolab.dem import ContactLaw, SphereState
from mesolab.fem import PrescribedMotion, box_mesh, elastic_state


def slab_case(spheres: int = 3000, seed: int = 1):
    """The benchmark's coupled system: ``spheres`` 1 mm spheres in square-lattice layers
    on a 0.1 x 0.1 x 0.01 m slab (20 x 20 x 2 cells, 4 800 tetrahedra) held at its base,
    the first layer resting on it, gravity and friction; returns (simulation, contact)."""
    solid = elastic_state(box_mesh(0.1, 0.1, 0.01, (20, 20, 2)), 1e6, 0.25, 1000.0)
    rng = np.random.default_rng(seed)
    # layers of a square lattice (spacing 2.05 mm), the first one at its static overlap
    # m g / K_n on the slab's top, jittered sideways: the first layer touches the surface
    per_side = 48
    grid = (np.arange(per_side) + 0.5) * (0.1 / per_side)
    x, y = (value.ravel() for value in np.meshgrid(grid, grid, indexing="ij"))
    layers = -(-spheres // x.size)
    position = np.concatenate([np.column_stack([x, y, np.full(x.size, 0.01 + 0.001 - 1e-7
                                                              + 0.00205 * k)])
                               for k in range(layers)])[:spheres]
    position[:, :2] += rng.uniform(-1e-5, 1e-5, (spheres, 2))
    radius = np.full(spheres, 0.001)
    state = CoupledState.build(SphereState.from_spheres(position, radius, 2600.0), solid)
    held = np.zeros((solid.nodes, 3), bool)
    held[solid.initial_position[:, 2] == 0] = True
    contact = SurfaceContact(1e3, 500.0, friction_angle=25.0, damping_ratio=0.2, margin=1e-4)
    law = ContactLaw(1e3, 500.0, friction_angle=25.0, damping_ratio=0.2)
    engines = coupled_engines(contact, law, dem_margin=1e-4, gravity=(0, 0, -9.81),
                              sphere_damping=0.1,
                              supports=PrescribedMotion(held, np.zeros((solid.nodes, 3))))
    return Simulation(state, engines, safety=0.5), contact


def measure(simulation: Simulation, contact: SurfaceContact, steps: int) -> dict:
    """Time ``steps`` steps engine by engine (after 50 that compile and build the lists).

    Returns the seconds spent in the DEM, FEM and coupling engines (``dem``, ``fem``,
    ``coupling``), the mean listed and touching sphere-surface pairs per step and the
    surface-list rebuilds during the timed steps.
    """
    simulation.run(50)                            # compile and build the lists
    cost = {"dem": 0.0, "fem": 0.0, "coupling": 0.0}
    pairs = 0
    touching = 0
    rebuilds = contact.rebuilds
    for _ in range(steps):
        for engine in simulation.engines:
            started = time.perf_counter()
            engine.apply(simulation.state, simulation)
            spent = time.perf_counter() - started
            part = ("coupling" if not isinstance(engine, On) else
                    "dem" if engine.part == "spheres" else "fem")
            cost[part] += spent
        simulation.step += 1
        simulation.time = simulation.step * simulation.time_step
        pairs += len(simulation.state.surface.pair)
        touching += int((simulation.state.surface.overlap > 0).sum())
    return {**cost, "listed": pairs / steps, "touching": touching / steps,
            "rebuilds": contact.rebuilds - rebuilds}
