"""Run a validated coupled scenario and write its results (``mesolab couple`` outputs).

=======================  ==========================================================
``curve.csv``            one row per record; impact: ``step,time,velocity_x,
                         velocity_y,velocity_z`` (mean sphere velocity, m/s),
                         ``contact_force_x,_y,_z`` (surface on spheres, N),
                         ``momentum_x,_y,_z`` (spheres + nodes, kg m/s),
                         ``sphere_kinetic,solid_kinetic,strain_energy,
                         contact_energy,total_energy`` (J), all at the step's time
                         (synchronised velocities, :class:`EnergyProbe`);
                         granular_load: ``step,time,kinetic_energy,contact_force,
                         wall_force,mid_strain,top_displacement`` (J, N upward on
                         the spheres from the column and from the walls' friction,
                         mean axial strain of the column's middle third, m)
``curve.png``            sphere velocity and contact force (impact); contact force
                         against the weight and mid-third strain (granular_load)
``spheres_NNNNNN.vtu``   spheres as points with radius, velocity, force magnitude
``solid_NNNNNN.vtu``     the solid mesh with displacement, velocity, strain, stress
``summary.json``         scenario echo, sizes, time step, wall time and the results
``checkpoint.npz``       while unfinished: what ``--resume`` continues from
=======================  ==========================================================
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
from mesolab.coupling import _kernels
from mesolab.coupling.contact import EnergyProbe, SurfaceContact, coupled_engines
from mesolab.coupling.scenario import Scenario
from mesolab.coupling.state import CoupledState, boundary_faces
from mesolab.dem import output as dem_output
from mesolab.dem import timestep as dem_timestep
from mesolab.dem.engines import ContactLaw, WallMotion
from mesolab.dem.packing import draw_radii, random_packing
from mesolab.dem.state import SphereState
from mesolab.errors import InputError
from mesolab.fem.engines import PrescribedMotion
from mesolab.fem.mesh import box_mesh
from mesolab.fem.runner import build_mesh, write_vtu
from mesolab.fem.scenario import MeshTable
from mesolab.fem.state import elastic_state
from mesolab.record.files import write_csv, write_json

RESULT_FILES = ("summary.json", "curve.csv", checkpoint.CHECKPOINT)
IMPACT_HEADER = ("step", "time", "velocity_x", "velocity_y", "velocity_z", "contact_force_x",
                 "contact_force_y", "contact_force_z", "momentum_x", "momentum_y",
                 "momentum_z", "sphere_kinetic", "solid_kinetic", "strain_energy",
                 "contact_energy", "total_energy")
LOAD_HEADER = ("step", "time", "kinetic_energy", "contact_force", "wall_force", "mid_strain",
               "top_displacement")
RECORDS = 2000


@dataclasses.dataclass
class Prepared:
    """Everything a run needs, built and validated before anything is written."""

    simulation: Simulation
    contact: SurfaceContact
    probe: EnergyProbe
    steps: int
    record_every: int
    snapshot_steps: list[int]
    header: tuple[str, ...]
    thirds: tuple[np.ndarray, np.ndarray] | None = None
    top: np.ndarray | None = None


def _law(scenario: Scenario) -> tuple[dict, float]:
    table = scenario.contact
    shear = (0.5 * table.normal_stiffness if table.tangential_stiffness is None
             else table.tangential_stiffness)
    return {"normal_stiffness": table.normal_stiffness, "tangential_stiffness": shear,
            "friction_angle": table.friction_angle, "damping_ratio": table.damping_ratio,
            "dashpot_pulls": table.dashpot_pulls}, shear


def _outside_gap(position, radius, nodes, face) -> np.ndarray:
    """Gap [m] between each sphere and the closed surface ``face`` of ``nodes`` (< 0:
    overlapping, or the centre inside: its solid angle sum is 4 pi)."""
    corners = nodes[face]                                            # (k, 3, 3)
    gap = np.empty(len(position))
    for i, centre in enumerate(position):
        pair = np.column_stack([np.zeros(len(face), np.int32),
                                np.arange(len(face), dtype=np.int32)])
        distance = np.empty(len(face))
        k = len(face)
        _kernels.pair_geometry(centre[None], nodes, face, pair, np.empty((k, 3)),
                               np.empty((k, 3)), distance, np.empty(k, np.int32),
                               np.empty(k, bool))
        # Van Oosterom and Strackee: solid angle of each triangle seen from the centre
        a, b, c = (corners[:, j] - centre for j in range(3))
        la, lb, lc = (np.linalg.norm(v, axis=1) for v in (a, b, c))
        numerator = np.einsum("ij,ij->i", a, np.cross(b, c))
        denominator = (la * lb * lc + np.einsum("ij,ij->i", a, b) * lc
                       + np.einsum("ij,ij->i", a, c) * lb + np.einsum("ij,ij->i", b, c) * la)
        inside = abs(2.0 * np.arctan2(numerator, denominator).sum()) > 2.0 * math.pi
        gap[i] = -np.inf if inside else float(distance.min()) - radius
    return gap


def build_solid(table):
    """The mesh of ``[solid]``: ``mesh`` read by :func:`mesolab.fem.read_mesh` (through
    the FEM's own ``[mesh] file`` code, its messages naming ``solid.mesh``), or the box."""
    if table.mesh is not None:
        try:
            return build_mesh(MeshTable(file=table.mesh))
        except InputError as error:
            raise InputError(str(error).replace("mesh.file", "solid.mesh", 1)) from None
    return box_mesh(table.length, table.width, table.height, table.divisions, table.scheme)


def prepare(scenario: Scenario) -> Prepared:
    """Build the solid, the spheres, the engines and the simulation (all input errors)."""
    table, kind, run = scenario.solid, scenario.test.type, scenario.run
    mesh = build_solid(table)
    solid = elastic_state(mesh, table.young_modulus, table.poisson_ratio, table.density)
    lowest = float(solid.initial_position[:, 2].min())
    size = float(np.ptp(solid.initial_position, axis=0).max())
    law_arguments, _ = _law(scenario)
    gravity = (0.0, 0.0, -scenario.test.gravity)
    default_damping = 0.0 if kind == "impact" else 0.3
    sphere_damping = default_damping if run.sphere_damping is None else run.sphere_damping
    solid_damping = sphere_damping if run.solid_damping is None else run.solid_damping
    walls = None
    if kind == "impact":
        bodies = scenario.spheres
        position = np.array(bodies.positions, np.float64)
        gap = _outside_gap(position, bodies.radius, solid.initial_position,
                           boundary_faces(solid.tetrahedra, solid.initial_position))
        if (gap <= 0).any():
            first = int(np.argmax(gap <= 0))
            raise InputError(f"spheres.positions[{first}] must lie outside the solid by more "
                             f"than spheres.radius (got {bodies.positions[first]})")
        spheres = SphereState.from_spheres(position, bodies.radius, bodies.density,
                                           velocity=np.broadcast_to(bodies.velocity,
                                                                    position.shape))
        law = ContactLaw(**law_arguments) if len(position) > 1 else None
    else:
        if table.support != "base":
            raise InputError("solid.support must be 'base' for test.type = 'granular_load' "
                             f"(got {table.support!r})")
        if table.divisions[2] % 3:
            raise InputError("solid.divisions[2] must be a multiple of 3 for the middle "
                             f"third's strain (got {table.divisions[2]})")
        packing = scenario.packing
        rng = np.random.default_rng(packing.seed)
        radius = draw_radii(packing.count, packing.radius_min, packing.radius_max, rng)
        bottom = table.height + 0.5 * packing.radius_max
        lower_box = np.array([0.0, 0.0, bottom])
        upper_box = np.array([table.length, table.width, bottom + packing.fill_height])
        position = random_packing(lower_box, upper_box, radius, seed=int(rng.integers(2**62)))
        spheres = SphereState.from_spheres(position, radius, packing.density,
                                           box=(np.zeros(3), upper_box))
        spheres.wall_active[4:] = False          # the column is the floor
        law = ContactLaw(**law_arguments)
        walls = WallMotion()
    state = CoupledState.build(spheres, solid)
    margin = run.margin * float(spheres.radius.min())
    contact = SurfaceContact(**law_arguments, margin=margin)
    supports = None
    if table.support == "base":
        held = np.zeros((solid.nodes, 3), bool)
        held[np.abs(solid.initial_position[:, 2] - lowest) <= 1e-9 * size] = True
        supports = PrescribedMotion(held, np.zeros((solid.nodes, 3)))
    # the potential of the spheres' weight (and the column's, solid_gravity) from the
    # start: the energy is then conserved under gravity too
    probe = EnergyProbe(contact, gravity=gravity,
                        solid_gravity=getattr(scenario.test, "solid_gravity", False),
                        reference_position=spheres.position)
    engines = coupled_engines(contact, law, dem_margin=margin, gravity=gravity,
                              sphere_damping=sphere_damping, solid_damping=solid_damping,
                              supports=supports,
                              solid_gravity=getattr(scenario.test, "solid_gravity", False),
                              walls=walls, probe=probe)
    simulation = Simulation(state, engines,
                            time_step="auto" if run.time_step is None else run.time_step,
                            safety=run.safety)
    critical = simulation.critical_time_step()
    if simulation.time_step > critical:
        raise InputError(f"run.time_step must be <= the critical time step {critical:.4g} s "
                         f"(got {run.time_step!r})")
    thirds = top = None
    if kind == "impact":
        duration = scenario.test.duration
        if duration is None:
            speed = float(np.linalg.norm(scenario.spheres.velocity))
            if speed == 0.0:
                raise InputError("test.duration is required when spheres.velocity is zero")
            mass = float(spheres.mass[0])
            duration = (2.0 * float(gap.max()) / speed
                        + 3.0 * math.pi * math.sqrt(mass / contact.normal_stiffness))
        header = IMPACT_HEADER
    else:
        duration = scenario.test.settle_time
        z = solid.initial_position[:, 2]
        tolerance = 1e-9 * table.height
        thirds = (np.flatnonzero(np.abs(z - table.height / 3) <= tolerance),
                  np.flatnonzero(np.abs(z - 2 * table.height / 3) <= tolerance))
        top = np.flatnonzero(np.abs(z - table.height) <= tolerance)
        header = LOAD_HEADER
    steps = max(1, math.ceil(duration / simulation.time_step - 1e-9))
    if steps > 20_000_000:
        raise InputError(f"the run would take {steps} steps (> 2e7); shorten the test or "
                         "soften contact.normal_stiffness")
    record_every = run.record_every or max(1, steps // RECORDS)
    probe.every = record_every
    snapshot_steps = (sorted({int(round(s)) for s in np.linspace(0, steps, run.snapshots)})
                      if run.snapshots > 1 else ([steps] if run.snapshots == 1 else []))
    return Prepared(simulation, contact, probe, steps, record_every, snapshot_steps, header,
                    thirds, top)


def mid_third_strain(state: CoupledState, thirds) -> float:
    """Mean axial strain of the column's middle third: the mean ``u_z`` change between
    the node planes at ``H/3`` and ``2H/3`` over their distance."""
    low, high = thirds
    position = state.solid.initial_position
    length = float(position[high[0], 2] - position[low[0], 2])
    return float((state.solid.displacement[high, 2].mean()
                  - state.solid.displacement[low, 2].mean()) / length)


def _row(prepared: Prepared, simulation: Simulation, measured: dict | None) -> tuple:
    state = simulation.state
    if prepared.thirds is None:
        m = measured or prepared.probe.measure(state, simulation)
        return (simulation.step, m["time"], *m["sphere_velocity"], *m["contact_force"],
                *m["momentum"], m["sphere_kinetic"], m["solid_kinetic"], m["strain_energy"],
                m["contact_energy"], m["total_energy"])
    kinetic = state.spheres.kinetic_energy() + 0.5 * float(
        np.einsum("n,ni,ni->", state.solid.mass, state.solid.velocity, state.solid.velocity))
    return (simulation.step, simulation.time, kinetic,
            float(state.surface.contact_force[:, 2].sum()),
            float(state.spheres.wall_contact_force[:, 2].sum()),
            mid_third_strain(state, prepared.thirds),
            float(state.solid.displacement[prepared.top, 2].mean()))


def write_snapshots(out: Path, state: CoupledState, step: int) -> list[str]:
    """``spheres_NNNNNN.vtu`` and ``solid_NNNNNN.vtu`` of the current state."""
    names = [f"spheres_{step:06d}.vtu", f"solid_{step:06d}.vtu"]
    dem_output.write_snapshot(out / names[0], state.spheres)
    write_vtu(out / names[1], state.solid)
    return names


def rigid_rebound(damping_ratio: float, dashpot_pulls: bool = True) -> tuple[float, float]:
    """Overlap duration (in units of ``1 / omega``, ``omega = sqrt(K_n / m)``) and
    restitution of a sphere's linear spring-dashpot contact with a rigid, immovable
    surface.

    With a dashpot that pulls, the overlap returns to zero after half the damped
    period, ``pi / omega_d`` with ``omega_d = sqrt(1 - zeta^2)``; restitution
    ``exp(-zeta pi / omega_d)``. A contact that only pushes lets go earlier, when the
    force ``x + 2 zeta x'`` would turn to a pull: with ``x = e^(-zeta t) sin(omega_d t)
    / omega_d`` at ``tan(omega_d t) = -2 zeta omega_d / (1 - 2 zeta^2)``, and the
    sphere leaves with ``x'`` then (Schwager and Pöschel 2007; the closed form equals the
    ODE's numerical solution to 1e-12, ``tests/dem/dem_reference.py``); the overlap,
    which the run's ``contact_duration`` counts, then closes at that speed.
    """
    damped = math.sqrt(1.0 - damping_ratio**2)
    if dashpot_pulls:
        return math.pi / damped, math.exp(-damping_ratio * math.pi / damped)
    angle = math.atan2(2.0 * damping_ratio * damped, -(1.0 - 2.0 * damping_ratio**2))
    release = angle / damped
    decay = math.exp(-damping_ratio * release)
    overlap = decay * math.sin(angle) / damped
    speed = decay * (math.cos(angle) - damping_ratio / damped * math.sin(angle))   # < 0
    return release + overlap / -speed, -speed


def summarise(scenario: Scenario, prepared: Prepared, curve: np.ndarray) -> dict:
    """The test's results (restitution, contact duration, errors; load balance)."""
    simulation = prepared.simulation
    state = simulation.state
    spheres = state.spheres
    if prepared.thirds is None:
        zeta = scenario.contact.damping_ratio
        gravity = np.array([0.0, 0.0, -scenario.test.gravity])
        counters = prepared.probe.counters
        touched = counters[0] > 0
        dt = simulation.time_step
        # restitution from the velocities at the contact's start and end: gravity acts
        # on the flights before and after it (exactly so in the leapfrog), which would
        # otherwise count in the ratio; without gravity these are the initial and
        # final velocities
        initial = (np.asarray(scenario.spheres.velocity, np.float64)
                   + gravity * counters[1] * dt)
        speed = float(np.linalg.norm(initial))
        final = curve[-1, 2:5] - gravity * (curve[-1, 1] - (counters[2] + 0.5) * dt)
        # the errors start from the second row, the first step's own: the first row is
        # taken before any force exists, so its synchronised velocities lack the first
        # half kick of the weight (without gravity the two rows are the same)
        start = min(1, len(curve) - 1)
        momentum = curve[start:, 8:11]
        # gravity's impulse on the spheres is no error (the impact's solid has no weight)
        momentum = momentum - np.outer(curve[start:, 1] - curve[start, 1],
                                       float(spheres.mass.sum()) * gravity)
        reference = float(np.linalg.norm(momentum[0]))
        energy = curve[start:, 15]
        # relative to the initial energy, or under gravity to the most kinetic energy the
        # spheres had (a ball dropped from rest starts with none)
        scale = max(float(energy[0]), float(curve[start:, 11].max()))
        mass, block = float(spheres.mass[0]), float(state.solid.mass.sum())
        duration, rigid = rigid_rebound(zeta, scenario.contact.dashpot_pulls)
        result = {
            "restitution": float(-final @ initial / speed**2) if speed > 0 and touched
            else None,
            "contact_duration": float(counters[0] * simulation.time_step),
            "contact_steps": int(counters[0]),
            "rigid_contact_duration": duration * math.sqrt(
                float(spheres.mass[0]) / scenario.contact.normal_stiffness),
            "rigid_restitution": rigid,
            # a free block: two rigid bodies, v' = (e M - m) / (m + M) v (one sphere)
            "two_body_restitution": (
                (rigid * block - mass) / (mass + block) if scenario.solid.support == "free"
                and spheres.count == 1 else None),
            # a held base takes momentum through its reaction: no conservation to check
            "momentum_error": (float(np.abs(momentum - momentum[0]).max() / reference)
                               if reference > 0 and scenario.solid.support == "free"
                               else None),
            "energy_error": float(np.abs(energy - energy[0]).max() / scale)
            if scale > 0 else None,
            "rebound_kinetic_fraction": float(curve[-1, 11] / curve[0, 11])
            if curve[0, 11] > 0 else None,
            "solid_energy_fraction": float((curve[-1, 12] + curve[-1, 13]) / curve[0, 11])
            if curve[0, 11] > 0 else None,
        }
        return result
    table = scenario.solid
    area = table.length * table.width
    weight = float(spheres.mass.sum() * scenario.test.gravity)
    force = float(curve[-1, 3])
    self_weight = (0.5 * table.density * scenario.test.gravity * area * table.height
                   if scenario.test.solid_gravity else 0.0)
    expected = -(force + self_weight) / (table.young_modulus * area)
    return {"weight": weight, "contact_force": force, "wall_force": float(curve[-1, 4]),
            "force_ratio": force / weight,
            "balance_ratio": (force + float(curve[-1, 4])) / weight,
            "mid_strain": float(curve[-1, 5]), "expected_strain": expected,
            "strain_ratio": float(curve[-1, 5]) / expected,
            "final_kinetic_energy": float(curve[-1, 2]),
            "top_displacement": float(curve[-1, 6])}


def plot(path: Path, curve: np.ndarray, impact: bool, weight: float | None) -> None:
    """``curve.png``: two panels against time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, (upper, lower) = plt.subplots(2, 1, figsize=(6, 5.5), dpi=120, sharex=True)
    time_ms = curve[:, 1] * 1e3
    if impact:
        upper.plot(time_ms, np.linalg.norm(curve[:, 5:8], axis=1), color="tab:red")
        upper.set_ylabel("contact force [N]")
        for column, label in ((11, "spheres"), (12, "solid kinetic"), (13, "strain"),
                              (14, "contact"), (15, "total")):
            lower.plot(time_ms, curve[:, column], label=label)
        lower.set_ylabel("energy [J]")
        lower.legend(fontsize=8)
    else:
        upper.plot(time_ms, curve[:, 3], color="tab:red", label="column on spheres")
        upper.axhline(weight, color="k", lw=0.8, ls="--", label="weight")
        upper.set_ylabel("force [N]")
        upper.legend(fontsize=8)
        lower.plot(time_ms, curve[:, 5], color="tab:blue")
        lower.set_ylabel("mid-third strain [-]")
    lower.set_xlabel("time [ms]")
    for axes in (upper, lower):
        axes.grid(alpha=0.3)
    figure.tight_layout()
    figure.savefig(path)
    plt.close(figure)


def _csv_rows(rows):
    return [(int(row[0]), *(repr(float(value)) for value in row[1:])) for row in rows]


def run_prepared(prepared: Prepared, scenario: Scenario, out: Path, progress: bool = False,
                 resume: bool = False) -> dict:
    """Run (or continue from ``out/checkpoint.npz``) and write every output to ``out``."""
    simulation = prepared.simulation
    state = simulation.state
    header = prepared.header
    loop = {"wall": 0.0, "written": [], "largest_overlap": 0.0, "premises": None}
    law = next((engine.engine for engine in simulation.engines
                if isinstance(getattr(engine, "engine", None), ContactLaw)), None)
    rows = [_row(prepared, simulation, None)]

    def watch_overlaps():
        # the time-step bounds assume overlaps <= 5 % of r_min (spheres and surface)
        dem_timestep.track_observed(loop, state.spheres, law)  # the spheres' contacts
        surface = state.surface.overlap[state.surface.active]
        if surface.size:
            loop["largest_overlap"] = max(loop["largest_overlap"], float(surface.max())
                                          / float(state.spheres.radius.min()))

    def save():
        checkpoint.save_run(out, simulation, scenario, "couple", loop, rows, len(header))
        write_csv(out / "curve.csv", header, _csv_rows(rows))

    if resume:
        rows, saved = checkpoint.resume_run(out, simulation, scenario, "couple",
                                            "a coupled-run")
        loop.update(saved)
    elif 0 in prepared.snapshot_steps:
        loop["written"] += write_snapshots(out, state, 0)
    started = time.perf_counter()
    bar = tqdm(total=prepared.steps, initial=simulation.step, disable=not progress,
               unit="step", file=sys.stderr)
    every = prepared.record_every
    with checkpoint.Guard(scenario.run.checkpoint_seconds) as guard:
        try:
            while simulation.step < prepared.steps:
                step = simulation.step
                chunk = min(every - step % every, prepared.steps - step)
                upcoming = [s for s in prepared.snapshot_steps if s > step]
                if upcoming:
                    chunk = min(chunk, upcoming[0] - step)
                simulation.run(chunk)
                if simulation.step % every == 0:
                    rows.append(_row(prepared, simulation, prepared.probe.last))
                    watch_overlaps()
                elif simulation.step == prepared.steps:
                    rows.append(_row(prepared, simulation, None))
                if simulation.step in prepared.snapshot_steps:
                    loop["written"] += write_snapshots(out, state, simulation.step)
                bar.update(chunk)
                started = checkpoint.save_if_due(guard, loop, started, save)
        finally:
            bar.close()
    wall = loop["wall"] + time.perf_counter() - started
    curve = np.array(rows, np.float64).reshape(-1, len(header))
    write_csv(out / "curve.csv", header, _csv_rows(rows))
    results = summarise(scenario, prepared, curve)
    plot(out / "curve.png", curve, prepared.thirds is None, results.get("weight"))
    summary = {
        "scenario": scenario.model_dump(mode="json"),
        "test": scenario.test.type,
        "spheres": state.spheres.count,
        "nodes": state.solid.nodes,
        "elements": state.solid.elements,
        "boundary_faces": int(len(state.surface.face)),
        "steps": simulation.step,
        "time_step": simulation.time_step,
        "critical_time_step": simulation.critical_time_step(),
        "surface_rebuilds": prepared.contact.rebuilds,
        "largest_overlap": float(loop.get("largest_overlap", 0.0)),
        **results,
        "snapshots": loop["written"],
        "wall_time_s": wall,
    }
    # the bounds assumed overlaps of at most 5 % of r_min: recomputed for what was seen
    dem_timestep.report_observed(
        summary, simulation, {"overlap": summary["largest_overlap"],
                              "premises": loop.get("premises")},
        state.spheres.count, "couple")
    write_json(out / "summary.json", summary)
    checkpoint.remove(out)
    return summary


def run_scenario(scenario: Scenario, out: Path, progress: bool = False, resume: bool = False,
                 overwrite: bool = False) -> dict:
    """Prepare (validating everything), check ``out``, then run or resume and write."""
    prepared = prepare(scenario)
    out = Path(out)
    checkpoint.prepare_output(out, resume, overwrite, RESULT_FILES)
    return run_prepared(prepared, scenario, out, progress, resume)
