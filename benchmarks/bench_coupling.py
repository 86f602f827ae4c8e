"""Throughput of the DEM-FEM coupling (a script, not a test): sphere-surface pair updates
per second and the coupled step's cost split into DEM, FEM and coupling engines.

A slab (0.1 x 0.1 x 0.01 m, 20 x 20 x 2 cells, 4 800 tetrahedra) is held at its base;
a few thousand 1 mm spheres lie on it in square-lattice layers (the first resting on it
at its static overlap m g / K_n), under gravity with friction, so every step runs the DEM contact list and law, the FEM
element forces, the Verlet check and the sphere-surface passes (closest points, feature
selection, forces, the two gathers), and the surface list is rebuilt as spheres move.

    python benchmarks/bench_coupling.py                # 1 thread
    python benchmarks/bench_coupling.py --steps 500 --spheres 4000
"""

from __future__ import annotations

import argparse
import time

import numba
import numpy as np

from mesolab.core import Simulation
from mesolab.coupling import CoupledState, On, SurfaceContact, coupled_engines
from mesolab.dem import ContactLaw, SphereState
from mesolab.fem import PrescribedMotion, box_mesh, elastic_state


def build(spheres: int, seed: int = 1):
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=400)
    parser.add_argument("--spheres", type=int, default=3000)
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    numba.set_num_threads(args.threads)
    simulation, contact = build(args.spheres)
    simulation.run(50)                            # compile and build the lists
    cost = {"dem": 0.0, "fem": 0.0, "coupling": 0.0}
    pairs = 0
    touching = 0
    rebuilds = contact.rebuilds
    for _ in range(args.steps):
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
    total = sum(cost.values())
    state = simulation.state
    print(f"{state.spheres.count} spheres, {state.solid.elements} tetrahedra, "
          f"{len(state.surface.face)} boundary faces, {args.threads} thread(s)")
    print(f"surface pairs listed {pairs / args.steps:.0f} per step, touching {touching / args.steps:.0f}, "
          f"rebuilds {contact.rebuilds - rebuilds} in {args.steps} steps")
    print(f"step {1e3 * total / args.steps:.3f} ms: " + ", ".join(
        f"{name} {100 * value / total:.0f} % ({1e3 * value / args.steps:.3f} ms)"
        for name, value in cost.items()))
    print(f"sphere-surface pair updates per second: {pairs / cost['coupling']:.3g}")


if __name__ == "__main__":
    main()
