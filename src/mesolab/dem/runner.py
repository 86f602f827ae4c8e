"""Run a validated DEM scenario and write its results (the ``mesolab dem`` outputs).

Outputs in the result folder:

=======================  ====================================================
``summary.json``         scenario echo, spheres, contacts, steps, time step, wall time,
                         peak / final stress (oedometric), final height and energy
``curve.csv``            deposition: ``step,time,kinetic_energy,height,contacts``;
                         oedometric: ``step,strain,stress,kinetic_energy,contacts``
                         (the top wall's stress in Pa, strain from its travel);
                         triaxial: ``step,axial_strain,deviator_stress,
                         volumetric_strain,lateral_stress,kinetic_energy,contacts``
                         (Pa; :mod:`mesolab.dem.triaxial`);
                         tension: ``step,strain,stress,broken_bonds,kinetic_energy``
                         (grip stress in Pa; :mod:`mesolab.dem.tension`);
                         bending: ``step,deflection,force,broken_bonds,
                         kinetic_energy`` (m, N; :mod:`mesolab.dem.bending`)
``settling.csv``         every test but deposition: the settling phase
``consolidation.csv``    triaxial, tension, bending: ``step,lateral_stress,axial_stress,
                         largest_error,kinetic_energy,contacts`` of the isotropic
                         consolidation
``broken.csv``           tension, bending: ``step,sphere_i,sphere_j,x,y,z`` of each broken bond
                         (the record's step, the midpoint of its spheres in m)
``curve.png``            the curve above
``spheres_NNNNNN.vtu``   snapshots (radius, velocity, force magnitude per sphere)
``contacts_NNNNNN.vtu``  the contact network at the same steps: lines between sphere
                         centres with the normal force (+ compression, - tension), the
                         shear force and whether the pair is bonded
``forces_NNNNNN.png``    the same network seen along y: force chains (Figs. B.3 b, B.4 b)
``checkpoint.npz``       while unfinished: what ``--resume`` continues from
=======================  ====================================================

The run is deterministic: a resumed run writes the same ``curve.csv`` (every float to
17 digits) as an uninterrupted one.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mesolab.core import Every, Recorder, Simulation, checkpoint
from mesolab.dem import bending, output, tension, timestep, triaxial
from mesolab.dem.contacts import bond_pairs
from mesolab.dem.engines import ContactLaw, StressController, WallMotion, standard_engines
from mesolab.dem.packing import draw_radii, random_packing
from mesolab.dem.scenario import BONDED, Scenario
from mesolab.dem.state import SphereState
from mesolab.errors import InputError
from mesolab.record.files import write_json
from mesolab.record.plots import plot_curve

RESULT_FILES = ("summary.json", "curve.csv", checkpoint.CHECKPOINT)
SETTLING_HEADER = ("step", "time", "kinetic_energy", "height", "contacts")
CURVE_HEADER = ("step", "strain", "stress", "kinetic_energy", "contacts")
TOP = 5          # the z_max wall
BOTTOM = 4


@dataclass
class Prepared:
    """A built run: the simulation and its phase lengths (steps)."""

    simulation: Simulation
    settle_steps: int
    compression_steps: int
    margin: float
    law: ContactLaw
    controller: StressController | None = None
    grips: tension.Grips | None = None

    @property
    def total_steps(self) -> int:
        return self.settle_steps + self.compression_steps


def build_state(scenario: Scenario) -> SphereState:
    """The specimen of ``[packing]`` and ``[material]``: spheres in the box, at rest."""
    packing = scenario.packing
    rng = np.random.default_rng(packing.seed)
    if packing.radii is not None:
        radius = np.asarray(packing.radii, np.float64)
    elif packing.radius is not None:
        radius = np.full(packing.count, packing.radius)
    else:
        radius = draw_radii(packing.count, packing.radius_min, packing.radius_max, rng)
    box = np.asarray(packing.box, np.float64)
    position = random_packing(np.zeros(3), box, radius, seed=int(rng.integers(2**62)),
                              attempts=packing.attempts)
    return SphereState.from_spheres(position, radius, scenario.material.density,
                                    box=(np.zeros(3), box))


def prepare(scenario: Scenario) -> Prepared:
    """Build everything the run needs (input errors surface here, before writing)."""
    state = build_state(scenario)
    law = ContactLaw(**scenario.material.law_arguments())
    margin = scenario.run.margin * float(state.radius.min())
    test = scenario.test
    controller = None
    walls = WallMotion()
    if test.type in ("triaxial", *BONDED):
        height = float(state.box_extent()[2])
        speed = (test.servo_max_velocity if test.servo_max_velocity is not None
                 else 10.0 * test.strain_rate * height)
        controller = walls = StressController(law.normal_stiffness, test.servo_fraction,
                                              speed)
    if test.type in BONDED:
        # the packing is bonded after settling, with the time step chosen now: count the
        # bonds' reach (pairs up to interaction_range (r_i + r_j) apart, plus the stretch
        # that breaks them) in the time-step bound from the start
        law.bond_reach = ((scenario.material.interaction_range - 1.0) * 2.0
                          * float(state.radius.max())
                          + law.tensile_strength / law.normal_stiffness)
    engines = standard_engines(law, margin, gravity=(0.0, 0.0, -test.gravity),
                               local_damping=scenario.run.local_damping, walls=walls)
    simulation = Simulation(state, engines, time_step=scenario.run.time_step,
                            safety=scenario.run.safety)
    if test.type in BONDED:
        if not 2.0 * test.grip_layer < float(state.box_extent()[2]):
            raise InputError(f"test.grip_layer must be > 0 m and below half the specimen "
                             f"height {0.5 * float(state.box_extent()[2]):.6g} m (got "
                             f"{test.grip_layer})")
        controller.max_velocity = tension.servo_speed(scenario, float(state.radius.min()),
                                                      simulation.time_step)
    critical = simulation.critical_time_step()
    if simulation.time_step > critical:
        raise InputError(f"run.time_step {simulation.time_step} s exceeds the critical time "
                         f"step {critical:.6g} s of the contact law")
    compression = 0
    if scenario.test.type != "gravity_deposition":
        strain_per_step = scenario.test.strain_rate * simulation.time_step
        compression = int(math.ceil(scenario.test.final_strain / strain_per_step))
        if compression > 100_000_000:
            raise InputError(f"test.strain_rate {scenario.test.strain_rate} 1/s needs "
                             f"{compression} steps to reach final_strain; raise it")
    return Prepared(simulation, scenario.test.settle_steps, compression, margin, law,
                    controller)


def _settling_row(simulation: Simulation) -> list[float]:
    state = simulation.state
    return [simulation.step, simulation.time, state.kinetic_energy(), state.top(),
            state.active_contacts()]


def _curve_row(simulation: Simulation, height0: float) -> list[float]:
    state = simulation.state
    height = state.wall_position[TOP] - state.wall_position[BOTTOM]
    return [simulation.step, (height0 - height) / height0, state.wall_stress(TOP),
            state.kinetic_energy(), state.active_contacts()]


def start_compression(prepared: Prepared, scenario: Scenario) -> tuple[float, int]:
    """End of settling: bond the packing (cohesive material), put the top wall on the
    highest sphere and set it moving down at ``strain_rate``. Returns the initial
    height [m] and the number of bonds."""
    state = prepared.simulation.state
    bonds = 0
    if scenario.material.cohesive:
        bonds = bond_pairs(state, scenario.material.interaction_range, prepared.margin)
    state.wall_position[TOP] = state.top()
    height0 = float(state.wall_position[TOP] - state.wall_position[BOTTOM])
    state.wall_velocity[TOP] = -scenario.test.strain_rate * height0
    return height0, bonds


COLUMNS = {"settling": len(SETTLING_HEADER), "curve": len(CURVE_HEADER),
           "consolidation": len(triaxial.CONSOLIDATION_HEADER),
           "triaxial": len(triaxial.CURVE_HEADER), "tension": len(tension.CURVE_HEADER),
           "broken": len(tension.BROKEN_HEADER)}
CURVE_TABLE = {"triaxial": "triaxial", "tension": "tension", "three_point_bending": "tension"}
CURVE_HEADERS = {"tension": tension.CURVE_HEADER, "three_point_bending": bending.CURVE_HEADER}
START = {"tension": tension.start, "three_point_bending": bending.start}
ROW = {"tension": tension.curve_row, "three_point_bending": bending.curve_row}


def consolidation_pressure(test) -> float | None:
    """The isotropic pressure [Pa] of the consolidation phase (triaxial, tension)."""
    return test.confining_pressure if test.type == "triaxial" else test.consolidation_pressure


def run_scenario(scenario: Scenario, out: Path, progress: bool = False, resume: bool = False,
                 overwrite: bool = False) -> dict:
    """Prepare (validating everything), check ``out``, run or resume, write results."""
    out = Path(out)
    prepared = prepare(scenario)
    checkpoint.prepare_output(out, resume, overwrite, RESULT_FILES)
    simulation = prepared.simulation
    state = simulation.state
    test = scenario.test
    kind = test.type
    every = scenario.run.record_every
    total = prepared.total_steps
    pressure = consolidation_pressure(test)
    if kind in ("triaxial", *BONDED):    # loading starts when consolidation ends
        planned = [0, prepared.settle_steps]
    else:
        spacing = np.linspace(0, total, scenario.run.snapshots + 2)
        planned = sorted({int(round(step)) for step in spacing})
    loop = {"phase": "settle", "height0": None, "volume0": None, "bonds": 0, "written": [],
            "wall": 0.0, "snapshot_steps": planned, "end": total, "streak": 0, "gripped": None,
            "consolidation": None, "largest_overlap": 0.0, "premises": [0.0, 0.0]}
    rows = {name: [] for name in COLUMNS}
    curve_name = CURVE_TABLE.get(kind, "curve")

    def snapshot(sim: Simulation) -> None:
        name = f"spheres_{sim.step:06d}.vtu"
        if sim.step in loop["snapshot_steps"] and name not in loop["written"]:
            output.write_snapshot(out / name, sim.state)
            output.write_contacts(out / f"contacts_{sim.step:06d}.vtu", sim.state)
            output.plot_force_network(out / f"forces_{sim.step:06d}.png", sim.state,
                                      f"{kind.replace('_', ' ')}, step {sim.step}")
            loop["written"].append(name)

    def record(sim: Simulation) -> None:
        # the time-step bound assumes small overlaps, hence few contacts a sphere and
        # small geometric stiffness: watch all three at every record
        timestep.track_observed(loop, sim.state, prepared.law)
        if loop["phase"] == "settle":
            rows["settling"].append(_settling_row(sim))
        elif loop["phase"] == "consolidate":
            row = triaxial.consolidation_row(sim, pressure)
            rows["consolidation"].append(row)
            # counted here, inside the step, so a checkpoint holds it
            loop["streak"] = loop["streak"] + 1 if row[3] <= test.consolidation_tolerance \
                else 0
        elif kind == "triaxial":
            rows["triaxial"].append(triaxial.curve_row(sim, loop["height0"], loop["volume0"]))
        elif kind in BONDED:
            rows["tension"].append(ROW[kind](sim, prepared.grips, loop["bonds"]))
            rows["broken"].extend(prepared.grips.newly_broken(sim.state, sim.step).tolist())
        else:
            rows["curve"].append(_curve_row(sim, loop["height0"]))

    def table(name: str) -> np.ndarray:
        return np.array(rows[name], np.float64).reshape(-1, COLUMNS[name])

    def write_tables() -> None:
        if kind == "gravity_deposition":
            output.write_rows(out / "curve.csv", SETTLING_HEADER, table("settling"))
            return
        output.write_rows(out / "settling.csv", SETTLING_HEADER, table("settling"))
        if kind in ("triaxial", *BONDED):
            output.write_rows(out / "consolidation.csv", triaxial.CONSOLIDATION_HEADER,
                              table("consolidation"))
        if kind == "triaxial":
            output.write_rows(out / "curve.csv", triaxial.CURVE_HEADER, table("triaxial"))
        elif kind in BONDED:
            output.write_rows(out / "curve.csv", CURVE_HEADERS[kind], table("tension"))
            output.write_rows(out / "broken.csv", tension.BROKEN_HEADER, table("broken"))
        else:
            output.write_rows(out / "curve.csv", CURVE_HEADER, table("curve"))

    def save() -> None:
        arrays = {**{f"sim.{k}": v for k, v in simulation.arrays().items()},
                  **{f"rows.{name}": table(name) for name in COLUMNS}}
        if prepared.grips is not None:
            arrays.update({f"grips.{k}": v for k, v in prepared.grips.arrays().items()})
        checkpoint.save(out, arrays, {"scenario": checkpoint.scenario_echo(scenario),
                                      "model": "dem", "loop": loop})
        write_tables()

    simulation.recorders = [Recorder(Every(every), record), Recorder(Every(1), snapshot)]
    if resume:
        arrays, meta = checkpoint.load(out, scenario)
        if meta.get("model") != "dem":
            raise InputError(f"{str(out / checkpoint.CHECKPOINT)!r} is not a DEM checkpoint")
        simulation.restore({k[4:]: v for k, v in arrays.items() if k.startswith("sim.")})
        for name in COLUMNS:
            rows[name] = arrays[f"rows.{name}"].tolist()
        loop.update(meta["loop"])
        if kind in ("triaxial", *BONDED) and loop["phase"] != "settle":
            friction = triaxial.friction_angles(scenario)
            prepared.law.friction_angle = friction[0 if loop["phase"] == "consolidate" else 1]
        if kind in BONDED and loop["phase"] == "shear":
            prepared.grips = tension.Grips.from_arrays(
                {k[6:]: v for k, v in arrays.items() if k.startswith("grips.")})
    else:
        snapshot(simulation)
        rows["settling"].append(_settling_row(simulation))
    started = time.perf_counter()

    def between(sim: Simulation) -> None:
        nonlocal started
        started = checkpoint.save_if_due(guard, loop, started, save)

    def consolidated(sim: Simulation) -> bool:
        return loop["streak"] >= test.consolidation_checks

    with checkpoint.Guard(scenario.run.checkpoint_seconds) as guard:
        if loop["phase"] == "settle":
            simulation.run(prepared.settle_steps - simulation.step, progress=progress,
                           between=between, check_every=every)
            if kind == "oedometric_compression":
                loop["height0"], loop["bonds"] = start_compression(prepared, scenario)
                rows["curve"].append(_curve_row(simulation, loop["height0"]))
                loop["phase"] = "compress"
            elif kind in ("triaxial", *BONDED):
                triaxial.start_consolidation(state, prepared.law, prepared.controller,
                                             scenario, pressure)
                rows["consolidation"].append(triaxial.consolidation_row(simulation, pressure))
                loop["phase"] = "consolidate"
        if loop["phase"] == "consolidate":
            limit = prepared.settle_steps + test.consolidation_steps
            simulation.run(limit - simulation.step, stop=consolidated, progress=progress,
                           between=between, check_every=every)
            loop["consolidation"] = {
                "converged": consolidated(simulation), "end_step": simulation.step,
                "steps": simulation.step - prepared.settle_steps,
                "wall_stresses": triaxial.wall_stresses(state).tolist(),
                "solid_fraction": float(np.sum(4.0 / 3.0 * np.pi * state.radius**3))
                / triaxial.box_volume(state)}
            if kind in BONDED:
                prepared.grips, loop["bonds"] = START[kind](
                    state, prepared.law, prepared.controller, scenario, prepared.margin)
                loop["height0"] = prepared.grips.length
                loop["gripped"] = [int(prepared.grips.bottom.size),
                                   int(prepared.grips.top.size)]
            else:
                loop["height0"], loop["volume0"] = triaxial.start_shear(
                    state, prepared.law, prepared.controller, scenario)
            loop["end"] = simulation.step + prepared.compression_steps
            spacing = np.linspace(simulation.step, loop["end"], scenario.run.snapshots + 2)
            loop["snapshot_steps"] = sorted({*loop["snapshot_steps"],
                                             *(int(round(step)) for step in spacing)})
            snapshot(simulation)
            if kind in BONDED:
                rows["tension"].append(ROW[kind](simulation, prepared.grips, loop["bonds"]))
            else:
                rows["triaxial"].append(triaxial.curve_row(simulation, loop["height0"],
                                                           loop["volume0"]))
            loop["phase"] = "shear"
        simulation.run(loop["end"] - simulation.step, progress=progress, between=between,
                       check_every=every)
    loop["wall"] += time.perf_counter() - started
    if simulation.step % every:
        record(simulation)
    write_tables()
    summary = summarise(scenario, prepared, loop, table(curve_name), table("settling"))
    if kind in BONDED:
        summary.update({"bonds_broken": summary["bonds_made"] - summary["bonds_intact"],
                        "gripped_spheres": loop["gripped"]})
    if kind == "tension":
        summary.update({"cross_section": prepared.grips.area,
                        **tension.summarise(table("tension"), table("broken"),
                                            2.0 * float(np.mean(state.radius)))})
    elif kind == "three_point_bending":
        summary.update(bending.summarise(table("tension"), table("broken"),
                                         state.wall_position[0::2], state.wall_position[1::2],
                                         prepared.grips.length))
    if kind == "gravity_deposition":
        output.plot_deposition(out / "curve.png", table("settling"),
                               title=f"gravity deposition, {state.count} spheres")
    else:
        curve = table(curve_name)
        title, xlabel, ylabel, x_scale, y_scale = {
            "oedometric_compression": ("oedometric compression", "strain [-]",
                                       "top wall stress [kPa]", 1.0, 1e-3),
            "tension": ("tension of a bonded specimen", "strain [-]",
                        "tensile stress [kPa]", 1.0, 1e-3),
            "three_point_bending": ("three-point bending of a bonded beam",
                                    "deflection [mm]", "force [N]", 1e3, 1.0),
            "triaxial": ("triaxial compression", "strain [-]", "deviator stress [kPa]",
                         1.0, 1e-3),
        }[kind]
        if kind == "triaxial":       # only a triaxial test has a confining pressure
            title += f" at {test.confining_pressure:.4g} Pa"
        plot_curve(out / "curve.png", curve[:, 1] * x_scale, curve[:, 2],
                   title=f"{title}, {state.count} spheres", xlabel=xlabel, ylabel=ylabel,
                   scale=y_scale)
    # the bound assumed overlaps of at most 5 % of r_min: recomputed for what was seen
    summary.update({"largest_contact_ratio": loop["premises"][0],
                    "largest_geometric_stiffness": loop["premises"][1]})
    timestep.report_observed(summary, simulation, {"premises": loop["premises"]},
                             state.count, "dem")
    write_json(out / "summary.json", summary)
    checkpoint.remove(out)
    return summary


def summarise(scenario: Scenario, prepared: Prepared, loop: dict, curve: np.ndarray,
              settling: np.ndarray) -> dict:
    """The ``summary.json`` content."""
    simulation = prepared.simulation
    state = simulation.state
    footprint = float(np.prod(state.box_extent()[:2]))
    height = state.top() if loop["height0"] is None else float(
        state.wall_position[TOP] - state.wall_position[BOTTOM])
    volume = float(np.sum(4.0 / 3.0 * np.pi * state.radius**3))
    summary = {
        "scenario": scenario.model_dump(mode="json"),
        "test": scenario.test.type,
        "spheres": state.count,
        "contacts": state.active_contacts(),
        "listed_pairs": int(state.pair.shape[0]),
        "bonds_made": int(loop["bonds"]),
        "bonds_intact": int(state.bonded.sum()),
        "steps": simulation.step,
        "settle_steps": prepared.settle_steps,
        "time_step": simulation.time_step,
        "critical_time_step": simulation.critical_time_step(),
        # the largest overlap seen at the records, fraction of r_min (the bound's 5 %)
        "largest_overlap": float(loop.get("largest_overlap", 0.0)),
        "simulated_time_s": simulation.time,
        "wall_time_s": loop["wall"],
        "final_kinetic_energy": state.kinetic_energy(),
        "final_height": height,
        "solid_fraction": volume / (footprint * height) if height > 0 else None,
        "settled_height": float(settling[-1, 3]) if len(settling) else None,
        "snapshots": loop["written"],
    }
    if scenario.test.type == "triaxial":
        summary.update({"initial_height": loop["height0"],
                        "consolidation": loop["consolidation"],
                        **triaxial.summarise(curve)})
    elif scenario.test.type in BONDED:
        summary["consolidation"] = loop["consolidation"]
        if scenario.test.type == "tension":
            summary["initial_height"] = loop["height0"]
    elif len(curve):
        peak = int(np.argmax(curve[:, 2]))
        summary.update({"initial_height": loop["height0"],
                        "peak_stress": float(curve[peak, 2]),
                        "strain_at_peak": float(curve[peak, 1]),
                        "final_stress": float(curve[-1, 2]),
                        "final_strain": float(curve[-1, 1])})
    return summary
