"""``mesolab bench``: throughput figures for this machine.

Lattice: beam + spring updates per second and bytes per beam (springs included), 2D
and 3D, with 1 and all threads. With ``--all`` also DIC points per second, silo cell
updates per second, DEM contact updates per second, FEM element updates per second and
the coupled DEM-FEM step (one thread each; ``benchmarks/bench_dem.py`` and ``bench_fem.py`` measure more). The fuller study, with runs to failure and the projection of the
thesis's 1 mm 3D cube, is ``benchmarks/bench_lattice.py``.
"""

from __future__ import annotations

import argparse
import time

import numba
import numpy as np

from mesolab.lattice.material import Material
from mesolab.lattice.model import Lattice
from mesolab.lattice.state import build_state
from mesolab.loading.setups import build_setup
from mesolab.specimen.build import SpecimenConfig, build_specimen


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--all", action="store_true", help="also DIC, silo, DEM, FEM and DEM-on-FEM figures")


def lattice_case(dimension: int, size, cell: float, dtype=np.float64, seed: int = 1):
    """A one-phase specimen in smooth tension, ready to advance."""
    specimen = build_specimen(SpecimenConfig(dimension=dimension, size=list(size), cell=cell,
                                             seed=seed))
    state = build_state(specimen.position, specimen.beams, dtype=dtype)
    material = Material(eps_min=2e-4, p=0.6, k_t=0.6)
    axis = "y" if dimension == 2 else "z"
    setup = build_setup("tension", specimen.position, size, axis, "smooth",
                        cell * material.eps_min / 500, cell)
    return Lattice(state, [material], setup.boundary), setup


def measure_steps(lattice: Lattice, steps: int, threads: int | None = None) -> float:
    """Seconds per step over ``steps`` steps (after a compiling warm-up step)."""
    if threads is not None:
        numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    # the count asked for, not the one the run's thread chooser would pick
    previous, lattice.threads.fixed = lattice.threads.fixed, numba.get_num_threads()
    lattice.advance(1)
    start = time.perf_counter()
    lattice.advance(steps)
    elapsed = (time.perf_counter() - start) / steps
    lattice.threads.fixed = previous
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    return elapsed


def lattice_figures(dimension: int, size, cell: float, steps: int, dtype=np.float64) -> dict:
    lattice, _ = lattice_case(dimension, size, cell, dtype)
    s = lattice.state
    elements = s.n_beams + s.n_springs
    result = {"dimension": dimension, "size_m": list(size), "cell_m": cell,
              "nodes": s.n_nodes, "beams": s.n_beams, "springs": s.n_springs,
              "bytes_per_beam": s.nbytes() / s.n_beams, "dtype": np.dtype(dtype).name}
    for threads in sorted({1, numba.config.NUMBA_NUM_THREADS}):
        per_step = measure_steps(lattice, steps, threads)
        result[f"seconds_per_step_{threads}t"] = per_step
        result[f"updates_per_second_{threads}t"] = elements / per_step
        result[f"spring_updates_per_second_{threads}t"] = s.n_springs / per_step
    return result


def _print(result: dict) -> None:
    threads = sorted(int(k.split("_")[-1][:-1]) for k in result if k.startswith("seconds_"))
    print(f"{result['dimension']}D {' x '.join(f'{v * 100:g}' for v in result['size_m'])} cm, "
          f"g = {result['cell_m'] * 1000:g} mm ({result['dtype']}): {result['nodes']} nodes, "
          f"{result['beams']} beams, {result['springs']} springs, "
          f"{result['bytes_per_beam']:.0f} bytes/beam")
    for t in threads:
        print(f"   {t} thread(s): {result[f'updates_per_second_{t}t'] / 1e6:7.1f} M beam+spring "
              f"updates/s ({result[f'seconds_per_step_{t}t'] * 1e3:.2f} ms/step)")


def run(args) -> int:
    print(f"mesolab bench: {numba.config.NUMBA_NUM_THREADS} threads available")
    _print(lattice_figures(2, (0.1, 0.1), 0.001, 300))
    _print(lattice_figures(3, (0.05, 0.05, 0.05), 0.0033, 20))
    if getattr(args, "all", False):
        _dic_figure()
        _silo_figure()
        _dem_figure()
        _fem_figure()
        _coupling_figure()
    return 0


def _dic_figure() -> None:
    from mesolab.dic import synthetic
    from mesolab.dic.grid import make_grid
    from mesolab.dic.icgn import correlate_icgn

    shape = (500, 1000)
    pattern = synthetic.SpecklePattern(shape, size=4.0, seed=5)
    reference = synthetic.render(pattern, shape, supersample=2)
    deformed = synthetic.render(pattern, shape, lambda x, y: (x * 0 + 1.3, y * 0 - 0.7),
                                supersample=2)
    grid = make_grid(shape, subset=31, step=5)
    correlate_icgn(reference, deformed, make_grid(shape, subset=31, step=50))
    start = time.perf_counter()
    correlate_icgn(reference, deformed, grid)
    elapsed = time.perf_counter() - start
    count = grid.shape[0] * grid.shape[1]
    print(f"DIC IC-GN: {count / elapsed:,.0f} points/s (1000 x 500 px, subset 31)")


def _silo_figure() -> None:
    from mesolab.silo import PRESETS, build_silo
    from mesolab.silo.voids import VoidAutomaton

    silo = build_silo(**PRESETS["mass_flow"], cell=0.001)
    automaton = VoidAutomaton(silo, "B", seed=1)
    automaton.advance(1)
    start = time.perf_counter()
    automaton.advance(2000)
    elapsed = time.perf_counter() - start
    cells = int(np.count_nonzero(silo.interior))
    print(f"silo voids: {cells * 2000 / elapsed / 1e6:,.1f} M cell updates/s (2D mass flow)")


def _on_one_thread(measure):
    """Run ``measure()`` on one thread (the DEM and FEM runs' fair single-core figure)."""
    previous = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        return measure()
    finally:
        numba.set_num_threads(previous)


def _dem_figure(steps: int = 200, count: int = 5000) -> None:
    from mesolab.core import Simulation
    from mesolab.dem import (
        ContactLaw,
        SphereState,
        random_packing,
        rebuild_contacts,
        standard_engines,
    )

    # 5 000 spheres placed apart at 1 mm radius in a 4.1 cm box (solid fraction 0.31),
    # then swollen by 5 %, so that each overlaps its nearest neighbours, moving randomly
    rng = np.random.default_rng(1)
    radius = np.full(count, 0.001)
    upper = np.full(3, 0.040 * (count / 5000) ** (1 / 3) + 0.001)   # + room at the walls
    position = random_packing(np.zeros(3), upper, radius, seed=1)
    state = SphereState.from_spheres(position, 1.05 * radius, 2600.0,
                                     box=(np.zeros(3), upper))
    state.velocity = rng.normal(0.0, 0.05, position.shape)
    law = ContactLaw(1.0e5, 4.0e4, friction_angle=30.0, damping_ratio=0.1)
    rebuild_contacts(state, 1e-4)
    simulation = Simulation(state, standard_engines(law, 1e-4, gravity=None), safety=0.3)

    def measure():
        simulation.run(5)                                 # compile outside the timing
        start = time.perf_counter()
        simulation.run(steps)
        return time.perf_counter() - start

    elapsed = _on_one_thread(measure)
    pairs = state.pair.shape[0] + state.wall_contact.shape[0]
    print(f"DEM: {pairs * steps / elapsed / 1e6:,.2f} M contact updates/s, "
          f"{state.count * steps / elapsed / 1e6:,.2f} M sphere updates/s "
          f"({state.count} spheres, {pairs} listed contacts, 1 thread)")


def _fem_figure(steps: int = 200, cells: int = 10) -> None:
    from mesolab.core import Simulation
    from mesolab.fem import box_mesh
    from mesolab.fem.setups import uniaxial_extension

    setup = uniaxial_extension(box_mesh(0.4, 0.1, 0.1, (4 * cells, cells, cells), scheme="six"),
                               30e9, 0.2, 2400.0, strain=1e-3)
    simulation = Simulation(setup.state, setup.engines, safety=0.8)

    def measure():
        simulation.run(2)
        start = time.perf_counter()
        simulation.run(steps)
        return time.perf_counter() - start

    elapsed = _on_one_thread(measure)
    elements = setup.state.elements
    print(f"FEM: {elements * steps / elapsed / 1e6:,.2f} M tetrahedron updates/s "
          f"({elements} linear tetrahedra, whole explicit step, 1 thread)")


def _coupling_figure(steps: int = 200, spheres: int = 3000) -> None:
    from mesolab.coupling.bench import measure, slab_case

    simulation, contact = slab_case(spheres)
    result = _on_one_thread(lambda: measure(simulation, contact, steps))
    total = result["dem"] + result["fem"] + result["coupling"]
    print(f"DEM on FEM: {1e3 * total / steps:.3f} ms per step, "
          f"{result['listed'] * steps / result['coupling'] / 1e6:,.2f} M sphere-surface "
          f"pair updates/s ({spheres} spheres, "
          f"{simulation.state.solid.elements} tetrahedra, {result['listed']:.0f} pairs "
          f"listed, {result['touching']:.0f} touching, 1 thread)")
