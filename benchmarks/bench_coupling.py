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

import numba

from mesolab.coupling.bench import measure, slab_case


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=400)
    parser.add_argument("--spheres", type=int, default=3000)
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    numba.set_num_threads(args.threads)
    simulation, contact = slab_case(args.spheres)
    result = measure(simulation, contact, args.steps)
    cost = {name: result[name] for name in ("dem", "fem", "coupling")}
    total = sum(cost.values())
    state = simulation.state
    print(f"{state.spheres.count} spheres, {state.solid.elements} tetrahedra, "
          f"{len(state.surface.face)} boundary faces, {args.threads} thread(s)")
    print(f"surface pairs listed {result['listed']:.0f} per step, touching "
          f"{result['touching']:.0f}, rebuilds {result['rebuilds']} in {args.steps} steps")
    print(f"step {1e3 * total / args.steps:.3f} ms: " + ", ".join(
        f"{name} {100 * value / total:.0f} % ({1e3 * value / args.steps:.3f} ms)"
        for name, value in cost.items()))
    print(f"sphere-surface pair updates per second: {result['listed'] * args.steps / cost['coupling']:.3g}")


if __name__ == "__main__":
    main()
