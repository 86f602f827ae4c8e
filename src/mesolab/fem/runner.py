"""Run a validated FEM scenario and write its results (the ``mesolab fem`` outputs).

Outputs in the result folder:

=====================  ==========================================================
``curve.csv``          ``step,strain,stress,lateral_strain`` (stress in Pa)
``curve.png``          the stress-strain curve
``mesh_NNNNNN.vtu``    snapshots at step NNNNNN: displacement and velocity (point
                       data), strain and stress tensors (cell data, 9 components)
``summary.json``       scenario echo, sizes, time step, fitted ``young_modulus`` and
                       ``poisson_ratio``, ``wall_time_s``
``checkpoint.npz``     while the run is unfinished: what ``--resume`` continues
=====================  ==========================================================
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from mesolab.core import Simulation, checkpoint
from mesolab.errors import InputError
from mesolab.fem.mesh import TetraMesh, box_mesh, read_mesh
from mesolab.fem.scenario import MeshTable, Scenario
from mesolab.fem.setups import UniaxialExtension, fit_elastic, uniaxial_extension
from mesolab.fem.state import ElasticState, strain_stress
from mesolab.record.files import write_csv, write_json

#: files whose presence means the folder holds (possibly partial) FEM results
RESULT_FILES = ("summary.json", "curve.csv", checkpoint.CHECKPOINT)
CURVE_HEADER = ("step", "strain", "stress", "lateral_strain")


def build_mesh(table: MeshTable) -> TetraMesh:
    """The mesh of a ``[mesh]`` table (a box, or the file relative to the working folder)."""
    if table.file is not None:
        return read_mesh(table.file)
    return box_mesh(table.length, table.width, table.height, table.divisions, table.scheme,
                    table.distortion, table.seed)


@dataclasses.dataclass
class Prepared:
    """Everything a run needs, built (and validated) before anything is written."""

    setup: UniaxialExtension
    simulation: Simulation
    steps: int
    record_every: int
    snapshot_steps: list[int]
    fit_from_strain: float


def prepare(scenario: Scenario) -> Prepared:
    """Build mesh, state, engines and the simulation; all input errors surface here."""
    mesh = build_mesh(scenario.mesh)
    material, test, run = scenario.material, scenario.test, scenario.run
    setup = uniaxial_extension(mesh, material.young_modulus, material.poisson_ratio,
                               material.density, strain=test.strain,
                               strain_rate=test.strain_rate, ramp_fraction=test.ramp_fraction,
                               mass_damping=run.mass_damping, local_damping=run.local_damping,
                               gravity=test.gravity)
    simulation = Simulation(setup.state, setup.engines,
                            time_step="auto" if run.time_step is None else run.time_step,
                            safety=run.safety)
    critical = simulation.critical_time_step()
    if simulation.time_step > critical * 1.0000001:
        raise InputError(f"run.time_step must be <= the critical time step {critical:.4g} s "
                         f"(got {run.time_step!r})")
    steps = max(1, math.ceil(setup.loading_time / simulation.time_step - 1e-9))
    if steps > 50_000_000:
        raise InputError(f"the run would take {steps} steps (> 5e7); raise test.strain_rate "
                         "or coarsen the mesh")
    record_every = run.record_every or max(1, steps // 200)
    snapshot_steps = (sorted({int(round(s)) for s in np.linspace(0, steps, run.snapshots)})
                      if run.snapshots > 1 else ([steps] if run.snapshots == 1 else []))
    # the ramp covers the strain fraction f / (2 - f); fit past it, and past 1/4
    ramp_strain = test.ramp_fraction / (2.0 - test.ramp_fraction)
    fit_from = test.strain * min(0.9, max(0.25, 2.0 * ramp_strain))
    return Prepared(setup, simulation, steps, record_every, snapshot_steps, fit_from)


def write_vtu(path: Path, state: ElasticState) -> None:
    """A VTK snapshot (reference positions; warp by ``displacement`` in ParaView)."""
    import meshio

    strain, stress = strain_stress(state)
    mesh = meshio.Mesh(state.initial_position, [("tetra", state.tetrahedra)],
                       point_data={"displacement": state.displacement,
                                   "velocity": state.velocity},
                       cell_data={"strain": [strain.reshape(-1, 9)],
                                  "stress": [stress.reshape(-1, 9)]})
    temporary = path.with_name(f".{path.stem}.tmp.vtu")
    meshio.write(temporary, mesh)
    temporary.replace(path)


def run_prepared(prepared: Prepared, scenario: Scenario, out: Path, progress: bool = False,
                 resume: bool = False) -> dict:
    """Run (or continue from ``out/checkpoint.npz``) and write every output to ``out``."""
    setup, simulation = prepared.setup, prepared.simulation
    state = setup.state
    loop = {"wall": 0.0, "written": []}
    rows = [(0, 0.0, 0.0, 0.0)]

    def snapshot():
        path = out / f"mesh_{simulation.step:06d}.vtu"
        write_vtu(path, state)
        loop["written"].append(path.name)

    def save():
        arrays = {**simulation.arrays(), "loop.rows": np.array(rows, np.float64).reshape(-1, 4)}
        checkpoint.save(out, arrays, {"scenario": checkpoint.scenario_echo(scenario),
                                      "model": "fem", "loop": loop})
        write_csv(out / "curve.csv", CURVE_HEADER, _csv_rows(rows))

    if resume:
        arrays, meta = checkpoint.load(out, scenario)
        if meta.get("model") != "fem":
            raise InputError(f"{str(out / checkpoint.CHECKPOINT)!r} is not an FEM checkpoint")
        simulation.restore(arrays)
        rows = [tuple(row) for row in arrays["loop.rows"]]
        loop.update(meta["loop"])
    elif 0 in prepared.snapshot_steps:
        snapshot()
    started = time.perf_counter()
    bar = tqdm(total=prepared.steps, initial=simulation.step, disable=not progress,
               unit="step", file=sys.stderr)
    with checkpoint.Guard(scenario.run.checkpoint_seconds) as guard:
        try:
            while simulation.step < prepared.steps:
                step = simulation.step
                chunk = min(prepared.record_every - step % prepared.record_every,
                            prepared.steps - step)
                upcoming = [s for s in prepared.snapshot_steps if s > step]
                if upcoming:
                    chunk = min(chunk, upcoming[0] - step)
                simulation.run(chunk)
                if (simulation.step % prepared.record_every == 0
                        or simulation.step == prepared.steps):
                    rows.append((simulation.step, *setup.measure()))
                if simulation.step in prepared.snapshot_steps:
                    snapshot()
                bar.update(chunk)
                started = checkpoint.save_if_due(guard, loop, started, save)
        finally:
            bar.close()
    wall = loop["wall"] + time.perf_counter() - started
    curve = np.array(rows, np.float64).reshape(-1, 4)
    write_csv(out / "curve.csv", CURVE_HEADER, _csv_rows(rows))
    from mesolab.record.plots import plot_curve

    plot_curve(out / "curve.png", curve[:, 1], curve[:, 2],
               title=f"uniaxial extension, {state.elements} tetrahedra")
    young, poisson = fit_elastic(curve, prepared.fit_from_strain)
    material = scenario.material
    summary = {
        "scenario": scenario.model_dump(mode="json"),
        "test": scenario.test.type,
        "nodes": state.nodes,
        "elements": state.elements,
        "steps": simulation.step,
        "time_step": simulation.time_step,
        "critical_time_step": simulation.critical_time_step(),
        "loading_time": setup.loading_time,
        "strain_rate": abs(scenario.test.strain) / setup.loading_time,
        "final_strain": float(curve[-1, 1]),
        "final_stress": float(curve[-1, 2]),
        "young_modulus": young,
        "poisson_ratio": poisson,
        "young_modulus_relative_error": young / material.young_modulus - 1.0,
        "poisson_ratio_error": poisson - material.poisson_ratio,
        "fitted_from_strain": prepared.fit_from_strain,
        "snapshots": loop["written"],
        "wall_time_s": wall,
        "element_updates_per_s": state.elements * simulation.step / wall if wall > 0 else None,
    }
    write_json(out / "summary.json", summary)
    checkpoint.remove(out)
    return summary


def _csv_rows(rows):
    return [(int(step), float(strain), float(stress), float(lateral))
            for step, strain, stress, lateral in rows]


def run_scenario(scenario: Scenario, out: Path, progress: bool = False, resume: bool = False,
                 overwrite: bool = False) -> dict:
    """Prepare (validating everything), check ``out`` (:func:`checkpoint.prepare_output`),
    then run, or with ``resume`` continue from the checkpoint, and write results."""
    prepared = prepare(scenario)
    out = Path(out)
    checkpoint.prepare_output(out, resume, overwrite, RESULT_FILES)
    return run_prepared(prepared, scenario, out, progress, resume)
