"""Run a validated FEM scenario and write its results (the ``mesolab fem`` outputs).

Outputs in the result folder:

=====================  ==========================================================
``curve.csv``          one row per record: ``step`` and the setup's columns:
                       uniaxial_extension ``strain,stress,lateral_strain`` (Pa);
                       wave ``time,stress_1,...,stress_k`` (sigma_xx [Pa] at
                       each station); cantilever ``time,tip_deflection,
                       kinetic_energy`` (s, m along g, J)
``curve.png``          stress-strain curve; station stress histories; tip
                       deflection against time
``mesh_NNNNNN.vtu``    snapshots at step NNNNNN: displacement and velocity (point
                       data), strain and stress tensors (cell data, 9 components)
``summary.json``       scenario echo, sizes, time step, ``wall_time_s`` and the
                       setup's results: fitted ``young_modulus`` and
                       ``poisson_ratio``; ``front_speed`` against ``bar_speed``,
                       arrival times and tolerances, reflection peaks and ratios;
                       ``tip_deflection`` against Timoshenko and Euler-Bernoulli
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
from mesolab.fem.setups import uniaxial_extension
from mesolab.fem.state import ElasticState, strain_stress
from mesolab.record.files import write_csv, write_json

#: files whose presence means the folder holds (possibly partial) FEM results
RESULT_FILES = ("summary.json", "curve.csv", checkpoint.CHECKPOINT)
#: damping (local, mass) of each test type where [run] leaves it out
DEFAULT_DAMPING = {"uniaxial_extension": (0.3, 0.0), "wave": (0.0, 0.0),
                   "cantilever": (0.0, None)}


def build_mesh(table: MeshTable) -> TetraMesh:
    """The mesh of a ``[mesh]`` table: a box, or the file (``mesolab fem`` makes a relative
    path relative to the scenario file; from Python it is relative to the working folder)."""
    if table.file is not None:
        return read_mesh(table.file)
    return box_mesh(table.length, table.width, table.height, table.divisions, table.scheme,
                    table.distortion, table.seed)


@dataclasses.dataclass
class Prepared:
    """Everything a run needs, built (and validated) before anything is written."""

    setup: object
    simulation: Simulation
    steps: int
    record_every: int
    snapshot_steps: list[int]

    @property
    def header(self) -> tuple[str, ...]:
        return ("step", *self.setup.header)


def build_setup(scenario: Scenario, mesh: TetraMesh):
    """The setup object of ``test.type`` (see :mod:`mesolab.fem.setups`)."""
    material, test, run = scenario.material, scenario.test, scenario.run
    local, mass = DEFAULT_DAMPING[test.type]
    local = local if run.local_damping is None else run.local_damping
    mass = mass if run.mass_damping is None else run.mass_damping
    elastic = (mesh, material.young_modulus, material.poisson_ratio, material.density)
    if test.type == "wave":
        from mesolab.fem.wave import bar_wave

        return bar_wave(*elastic, pulse_stress=test.pulse_stress,
                         pulse_duration=test.pulse_duration, far_end=test.far_end,
                         stations=test.stations, duration=test.duration,
                         mass_damping=mass, local_damping=local)
    if test.type == "cantilever":
        from mesolab.fem.cantilever import cantilever

        return cantilever(*elastic, gravity=test.gravity, periods=test.periods,
                          mass_damping=mass, local_damping=local)
    return uniaxial_extension(*elastic, strain=test.strain, strain_rate=test.strain_rate,
                              ramp_fraction=test.ramp_fraction, mass_damping=mass,
                              local_damping=local, gravity=test.gravity)


def prepare(scenario: Scenario) -> Prepared:
    """Build mesh, state, engines and the simulation; all input errors surface here."""
    mesh = build_mesh(scenario.mesh)
    run = scenario.run
    setup = build_setup(scenario, mesh)
    simulation = Simulation(setup.state, setup.engines,
                            time_step="auto" if run.time_step is None else run.time_step,
                            safety=run.safety)
    critical = simulation.critical_time_step()
    if simulation.time_step > critical * 1.0000001:
        raise InputError(f"run.time_step must be <= the critical time step {critical:.4g} s "
                         f"(got {run.time_step!r})")
    steps = max(1, math.ceil(setup.duration / simulation.time_step - 1e-9))
    if steps > 50_000_000:
        raise InputError(f"the run would take {steps} steps (> 5e7); shorten the test "
                         "(test.strain_rate, test.duration, test.periods) or coarsen the mesh")
    record_every = run.record_every or max(1, steps // setup.records)
    _check_records(setup, simulation.time_step, steps, record_every)
    snapshot_steps = (sorted({int(round(s)) for s in np.linspace(0, steps, run.snapshots)})
                      if run.snapshots > 1 else ([steps] if run.snapshots == 1 else []))
    return Prepared(setup, simulation, steps, record_every, snapshot_steps)


def _check_records(setup, time_step: float, steps: int, record_every: int) -> None:
    """InputError when ``run.record_every`` leaves too few curve rows for the setup's
    measure, which would come out NaN (uniaxial: E and nu fitted on at least 3 rows past
    the ramp) or vacuous (cantilever: the settling over the last tenth needs 2 rows)."""
    recorded = np.unique(np.append(np.arange(0, steps + 1, record_every), steps))
    time = recorded * time_step
    from mesolab.fem.cantilever import Cantilever
    from mesolab.fem.setups import UniaxialExtension

    if isinstance(setup, UniaxialExtension):
        ramp = setup.ramp_time
        # the prescribed face's travel: quadratic over the ramp, then linear
        travel = np.where(time < ramp, 0.5 * time**2 / ramp if ramp > 0 else 0.0,
                          time - 0.5 * ramp) * abs(setup.velocity)
        usable = int(np.count_nonzero(travel / setup.length >= abs(setup.fit_from_strain)
                                      * (1.0 - 1e-9)))
        needed, what = 3, f"past the fit's start at strain {setup.fit_from_strain:.3g}"
    elif isinstance(setup, Cantilever):
        usable = int(np.count_nonzero(time >= 0.9 * time[-1]))
        needed, what = 2, "in the run's last tenth (the settling measure)"
    else:
        return
    if usable < needed:
        raise InputError(f"run.record_every {record_every} leaves {usable} curve rows {what} "
                         f"of the run's {steps} steps; {needed} are needed: lower it")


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
    header = prepared.header
    rows = [(0, *setup.record(simulation))]

    def snapshot():
        path = out / f"mesh_{simulation.step:06d}.vtu"
        write_vtu(path, state)
        loop["written"].append(path.name)

    def save():
        checkpoint.save_run(out, simulation, scenario, "fem", loop, rows, len(header))
        write_csv(out / "curve.csv", header, _csv_rows(rows))

    if resume:
        rows, saved = checkpoint.resume_run(out, simulation, scenario, "fem", "an FEM")
        loop.update(saved)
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
                    rows.append((simulation.step, *setup.record(simulation)))
                if simulation.step in prepared.snapshot_steps:
                    snapshot()
                bar.update(chunk)
                started = checkpoint.save_if_due(guard, loop, started, save)
        finally:
            bar.close()
    wall = loop["wall"] + time.perf_counter() - started
    curve = np.array(rows, np.float64).reshape(-1, len(header))
    write_csv(out / "curve.csv", header, _csv_rows(rows))
    setup.plot(out / "curve.png", curve)
    summary = {
        "scenario": scenario.model_dump(mode="json"),
        "test": scenario.test.type,
        "nodes": state.nodes,
        "elements": state.elements,
        "steps": simulation.step,
        "time_step": simulation.time_step,
        "critical_time_step": simulation.critical_time_step(),
        **setup.results(curve, simulation.time_step),
        "snapshots": loop["written"],
        "wall_time_s": wall,
        "element_updates_per_s": state.elements * simulation.step / wall if wall > 0 else None,
    }
    write_json(out / "summary.json", summary)
    checkpoint.remove(out)
    return summary


def headline(summary: dict) -> str:
    """The one-line result of a run, as its setup words it."""
    if summary["test"] == "wave":
        from mesolab.fem.wave import BarWave as kind
    elif summary["test"] == "cantilever":
        from mesolab.fem.cantilever import Cantilever as kind
    else:
        from mesolab.fem.setups import UniaxialExtension as kind
    return kind.headline(summary)


def _csv_rows(rows):
    return [(int(row[0]), *(float(value) for value in row[1:])) for row in rows]


def run_scenario(scenario: Scenario, out: Path, progress: bool = False, resume: bool = False,
                 overwrite: bool = False) -> dict:
    """Prepare (validating everything), check ``out`` (:func:`checkpoint.prepare_output`),
    then run, or with ``resume`` continue from the checkpoint, and write results."""
    prepared = prepare(scenario)
    out = Path(out)
    checkpoint.prepare_output(out, resume, overwrite, RESULT_FILES)
    return run_prepared(prepared, scenario, out, progress, resume)
