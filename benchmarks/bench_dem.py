"""Throughput of the sphere DEM (a script, not a test): contact and sphere updates per
second, bytes per sphere.

The specimen is a face-centred cubic stack of about 20 000 spheres (radii jittered by
+-2 %, spacing 1 % below the mean diameter, so each sphere touches up to 12 others) in
a box of walls, with random velocities and no gravity: every step exercises the Verlet
check, the contact law of every pair and wall contact, the CSR gather and the leapfrog.
"Contact updates" counts listed pairs x steps, "sphere updates" spheres x steps; the
timing includes contact-list rebuilds as they come.

    python benchmarks/bench_dem.py            # 1 thread, then all threads
    python benchmarks/bench_dem.py --steps 100
"""

from __future__ import annotations

import argparse
import time

import numba
import numpy as np

from mesolab.core import Simulation
from mesolab.dem import ContactLaw, SphereState, standard_engines


def fcc_specimen(cells: int, radius: float = 0.001, seed: int = 1) -> SphereState:
    """``4 cells^3`` spheres on an FCC lattice, slightly overlapping, moving randomly."""
    rng = np.random.default_rng(seed)
    spacing = 2 * radius * 0.99 * np.sqrt(2.0)            # cube side of the FCC cell
    basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    grid = np.stack(np.meshgrid(*[np.arange(cells)] * 3, indexing="ij"), -1).reshape(-1, 3)
    position = ((grid[:, None, :] + basis[None]) * spacing).reshape(-1, 3) + 1.5 * radius
    count = position.shape[0]
    radii = radius * rng.uniform(0.98, 1.02, count)
    upper = position.max(axis=0) + 1.49 * radius
    state = SphereState.from_spheres(position, radii, 2600.0, box=(np.zeros(3), upper))
    state.velocity = rng.normal(0.0, 0.01, (count, 3))
    state.angular_velocity = rng.normal(0.0, 5.0, (count, 3))
    return state


def state_bytes(state: SphereState) -> int:
    return sum(np.asarray(value).nbytes for value in state.arrays().values())


def measure(threads: int, steps: int, cells: int) -> dict:
    numba.set_num_threads(threads)
    state = fcc_specimen(cells)
    law = ContactLaw(1.0e5, 4.0e4, friction_angle=30.0, damping_ratio=0.1)
    margin = 0.1 * float(state.radius.min())
    sim = Simulation(state, standard_engines(law, margin, gravity=None, local_damping=0.2),
                     safety=0.3)
    sim.run(5)                                   # compile and first build outside the timing
    started = time.perf_counter()
    sim.run(steps)
    wall = time.perf_counter() - started
    pairs = state.pair.shape[0] + state.wall_contact.shape[0]
    return {"threads": threads, "spheres": state.count, "pairs": pairs,
            "active": state.active_contacts(), "wall": wall,
            "contact_updates": pairs * steps / wall,
            "sphere_updates": state.count * steps / wall,
            "bytes_per_sphere": state_bytes(state) / state.count,
            "step_ms": 1e3 * wall / steps}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--cells", type=int, default=17, help="FCC cells per side (4 n^3 spheres)")
    args = parser.parse_args()
    counts = sorted({1, numba.config.NUMBA_NUM_THREADS})
    for threads in counts:
        r = measure(threads, args.steps, args.cells)
        print(f"threads {r['threads']}: {r['spheres']} spheres, {r['pairs']} listed contacts "
              f"({r['active']} touching), {r['step_ms']:.2f} ms/step, "
              f"{r['contact_updates']:.3g} contact updates/s, "
              f"{r['sphere_updates']:.3g} sphere updates/s, "
              f"{r['bytes_per_sphere']:.0f} bytes/sphere")


if __name__ == "__main__":
    main()
