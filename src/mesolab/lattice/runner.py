"""Running a lattice scenario to failure, with outputs, progress and checkpoints.

The loop advances the model in chunks of ``output.every`` steps inside compiled code;
between chunks it records a curve row, the newly broken beams, VTK snapshots and, every
``output.checkpoint_seconds``, a checkpoint from which ``resume=True`` continues exactly
(the same final files as an uninterrupted run). Ctrl-C or SIGTERM writes a checkpoint
before stopping.
"""

from __future__ import annotations

import contextlib
import json
import signal
import sys
import time
from functools import partial
from pathlib import Path

import numpy as np
from tqdm import tqdm

from mesolab.analysis.stress import Row, SpecimenGauge, StressCalibration
from mesolab.core import checkpoint
from mesolab.core.checkpoint import Interrupted
from mesolab.errors import InputError
from mesolab.lattice.force_tests import FORCE_HEADERS, ForceTests, deflection_limit
from mesolab.lattice.model import Lattice
from mesolab.lattice.progress import ProgressLines
from mesolab.lattice.scenario import Scenario, critical_steps, step_size
from mesolab.lattice.state import LatticeState, build_state
from mesolab.loading.setups import build_setup, rotate_setup, rotation_matrix
from mesolab.record import plots
from mesolab.record.files import create_output_folder, save_npz, write_csv, write_json
from mesolab.record.vtk import write_snapshot
from mesolab.specimen.build import build_specimen

#: wall time between the plain progress lines of a run with no bar (log files, nohup), s
PROGRESS_SECONDS = 60.0
CURVE_HEADER = ("step", "strain", "stress", "lateral_strain", "broken_beams")
BROKEN_HEADER = ("step", "beam", "x", "y", "z", "phase", "strain")
RESULT_FILES = ("summary.json", "curve.csv", "broken.csv", "checkpoint.npz")


@contextlib.contextmanager
def deferred_interrupts():
    """Hold Ctrl-C (SIGINT) and SIGTERM until the block ends, then raise them.

    One pass of the run loop advances the state, the step count, the curve and the
    broken-beam list together; an interrupt between two of them (Python raises it at
    the first bytecode after a compiled kernel returns) would save a checkpoint whose
    state is ahead of its records, and the resumed run would miss a curve row and the
    beams broken in that chunk. Deferred to the end of the pass, the interrupt costs at
    most one chunk of waiting. A signal the process ignores (a background job started by
    a script ignores SIGINT) stays ignored. Outside the main thread signals cannot be
    handled here and the block runs as it is.
    """
    received: list[int] = []

    def hold(signum, frame):
        received.append(signum)

    try:
        previous = {sig: signal.signal(sig, hold) for sig in (signal.SIGINT, signal.SIGTERM)
                    if signal.getsignal(sig) is not signal.SIG_IGN}
    except ValueError:  # not in the main thread
        yield
        return
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    if received:
        raise Interrupted() if received[0] == signal.SIGTERM else KeyboardInterrupt()


def prepare_output(out: Path, resume: bool, overwrite: bool = False) -> None:
    """Check the output folder before anything is written to it.

    The rules of every mesolab run (:func:`mesolab.core.checkpoint.prepare_output`):
    results already there are refused unless ``resume`` or ``overwrite``; ``resume``
    needs a checkpoint; ``overwrite`` removes a stale one, so that a later ``--resume``
    cannot continue the replaced run into the new run's files.
    """
    checkpoint.prepare_output(out, resume, overwrite, RESULT_FILES)


def check_output(out: Path, resume: bool, overwrite: bool = False) -> None:
    """:func:`prepare_output`'s refusals alone, before the lattice is built."""
    checkpoint.check_output(out, resume, overwrite, RESULT_FILES)


class LatticeRun(ForceTests):
    """One lattice scenario run into one output folder."""

    def __init__(self, scenario: Scenario, out: Path, quiet: bool = False,
                 materials=None, phase=None, specimen=None, progress=None):
        self.scenario = scenario
        self.out = Path(out)
        self.quiet = quiet
        # plain status lines (mesolab.lattice.progress.ProgressLines); None: every
        # PROGRESS_SECONDS on stderr when no bar can draw there and not quiet
        self.progress = progress
        spec = scenario.specimen
        self.specimen = specimen if specimen is not None else build_specimen(spec)
        self.materials = list(materials) if materials is not None else [scenario.material]
        self.eps_min = eps_min = min(m.eps_min for m in self.materials)
        self.increment = step_size(scenario, eps_min)
        dtype = np.float32 if spec.precision == "float32" else np.float64
        phase = phase if phase is not None else self.specimen.phase
        position = self.specimen.position
        axis = scenario.loading.resolved_axis(spec.dimension)
        self.setup = build_setup(scenario.loading.test, position, self.specimen.size, axis,
                                 scenario.loading.edges, self.increment, spec.cell,
                                 loading=scenario.loading)
        if spec.rotation is not None and spec.rotation.angle != 0.0:
            matrix = rotation_matrix(spec.dimension, spec.rotation.axis, spec.rotation.angle)
            position = position @ matrix.T
            self.setup = rotate_setup(self.setup, matrix)
        self.state = build_state(position, self.specimen.beams, phase, dtype=dtype)
        self.initial_position = self.state.position.copy()
        self.lattice = Lattice(self.state, self.materials, self.setup.boundary,
                               fracture=scenario.loading.fracture,
                               nonlocal_=scenario.nonlocal_)
        self._check_nonlocal_reach()
        self.gauge = SpecimenGauge(self.lattice, self.setup)
        self.calibration = StressCalibration(scenario.loading.test, eps_min / 8.0,
                                             self.gauge.shear_norm)
        self.rows: list[Row] = []
        self.broken_rows: list[tuple] = []
        self.wall_time = 0.0
        self.sign = -1.0 if scenario.loading.test == "compression" else 1.0
        self._init_forces()
        self._check_strain_map()

    def _check_nonlocal_reach(self) -> None:
        """Refuse a ``[nonlocal]`` radius that reaches no other beam's centre: every
        beam's mean would be its own strain, the local rule, silently."""
        nonlocal_ = self.scenario.nonlocal_
        if nonlocal_ is None:
            return
        neighbours = self.lattice.neighbours
        if neighbours.beams > 1 and neighbours.indices.size <= neighbours.beams:
            raise InputError(f"nonlocal.length {nonlocal_.length} m with radius_factor "
                             f"{nonlocal_.radius_factor} reaches no other beam's centre "
                             f"(cut-off {neighbours.radius:.3g} m, specimen.cell "
                             f"{self.scenario.specimen.cell} m): the strain would stay "
                             "local; give a longer nonlocal.length")

    # -- checkpoints ----------------------------------------------------------------
    def _echo(self) -> str:
        return json.dumps(self.scenario.model_dump(mode="json"), sort_keys=True)

    def save_checkpoint(self) -> None:
        arrays = self.state.arrays()
        arrays.update(self.lattice.boundary.arrays())
        arrays["rows"] = np.array([[r.step, r.strain, r.raw_stress, r.projected_strain,
                                    r.lateral_strain, r.broken_beams] for r in self.rows],
                                  dtype=np.float64).reshape(-1, 6)
        arrays["broken_rows"] = np.array(self.broken_rows, dtype=np.float64).reshape(-1, 7)
        width = len(FORCE_HEADERS.get(self.setup.kind, ())) or 1
        arrays["force_rows"] = np.array(self.force_rows, dtype=np.float64).reshape(-1, width)
        arrays["meta"] = np.array(json.dumps({
            "step": self.state.step, "wall_time": self.wall_time, "scenario": self._echo(),
            "calibration": self.calibration.state(), "dimension": self.state.dimension,
            "controller": self.controller.state() if self.controller else None,
            "normal_controller": (self.normal_controller.state() if self.controller
                                  else None),
            "tension_start": getattr(self, "tension_start", None),
            "opening": self.opening.state() if self.opening else None}))
        save_npz(self.out / "checkpoint.npz", arrays)

    def checkpoint_matches(self) -> bool:
        """Whether ``checkpoint.npz`` in the output folder can be resumed by this run:
        written for the same scenario (its echo) with the same record layout."""
        try:
            with np.load(self.out / "checkpoint.npz") as data:
                meta = json.loads(str(data["meta"]))
                width = data["force_rows"].shape[1] if "force_rows" in data.files else 1
        except (OSError, KeyError, ValueError):
            return False
        expected = len(FORCE_HEADERS.get(self.setup.kind, ())) or 1
        return meta.get("scenario") == self._echo() and (width == expected
                                                         or not self.meters)

    def load_checkpoint(self) -> None:
        with np.load(self.out / "checkpoint.npz") as data:
            arrays = {k: data[k] for k in data.files}
        meta = json.loads(str(arrays.pop("meta")))
        if meta["scenario"] != self._echo():
            raise InputError(f"{str(self.out / 'checkpoint.npz')!r} was written by a "
                             "different scenario; resume with the same file and the "
                             "same --set options")
        rows = arrays.pop("rows")
        broken = arrays.pop("broken_rows")
        forces = arrays.pop("force_rows", np.zeros((0, 0)))
        boundary = {k: arrays.pop(k) for k in list(arrays) if k.startswith("boundary_")}
        restored = LatticeState.from_arrays(arrays, meta["dimension"], meta["step"])
        for name, value in restored.arrays().items():
            target = self.state.arrays()[name]
            target[...] = value
        self.state.step = restored.step
        self.lattice.boundary.vector[...] = boundary["boundary_vector"]
        self.rows = [Row(int(r[0]), r[1], r[2], r[3], r[4], int(r[5])) for r in rows]
        self.broken_rows = [(int(r[0]), int(r[1]), r[2], r[3], r[4], int(r[5]), r[6])
                            for r in broken]
        self.calibration.restore(meta["calibration"])
        self.force_rows = [tuple(int(v) if k in (0, 5) else float(v) for k, v in enumerate(r))
                           for r in forces]
        if self.controller is not None and meta.get("controller"):
            self.controller.restore(meta["controller"])
            if meta.get("normal_controller"):
                self.normal_controller.restore(meta["normal_controller"])
            self.tension_start = meta.get("tension_start")
        if self.opening is not None and meta.get("opening"):
            self.opening.restore(meta["opening"])
        self.wall_time = float(meta["wall_time"])

    # -- recording ------------------------------------------------------------------
    def nominal_strain(self, step: int) -> float:
        """Imposed displacement of the moving face over the gauge length (exact); in
        torsion the imposed twist's gamma_max (the increment is then an angle)."""
        if self.setup.kind == "torsion":
            return step * self.increment * self.gauge.strain_per_twist
        return step * self.increment / self.setup.gauge_length

    def stresses(self) -> np.ndarray:
        return np.array([self.calibration.stress(r.raw_stress) for r in self.rows])

    def _record(self, previous_step: int) -> Row:
        row = self.gauge.measure()
        self.calibration.update(row, self.nominal_strain(row.step))
        self.rows.append(row)
        s = self.state
        newly = np.flatnonzero(s.broken_step >= previous_step)
        newly = newly[np.argsort(s.broken_step[newly], kind="stable")]
        if len(newly):
            centre = 0.5 * (s.position[s.node_a[newly]] + s.position[s.node_b[newly]])
            if centre.shape[1] == 2:
                centre = np.column_stack((centre, np.zeros(len(newly))))
            strain = (s.length[newly] - s.initial_length[newly]) / s.initial_length[newly]
            for k, beam in enumerate(newly):
                self.broken_rows.append((int(s.broken_step[beam]), int(beam),
                                         float(centre[k, 0]), float(centre[k, 1]),
                                         float(centre[k, 2]), int(s.phase[beam]),
                                         float(strain[k])))
        return row

    def write_tables(self) -> None:
        if self.meters:
            write_csv(self.out / "curve.csv", FORCE_HEADERS[self.setup.kind], self.force_rows)
            write_csv(self.out / "broken.csv", BROKEN_HEADER, self.broken_rows)
            return
        stress = self.stresses()
        write_csv(self.out / "curve.csv", CURVE_HEADER,
                  ((r.step, r.strain, float(stress[k]), r.lateral_strain, r.broken_beams)
                   for k, r in enumerate(self.rows)))
        write_csv(self.out / "broken.csv", BROKEN_HEADER, self.broken_rows)

    def write_vtk(self) -> None:
        s = self.state
        write_snapshot(self.out / f"lattice_{s.step:06d}.vtu", s.position,
                       self.initial_position, s.node_a, s.node_b, self.lattice.strain(),
                       s.phase, s.alive)

    # -- surface strain maps (output.strain_map_*; mesolab.analysis.surface_strain) ----
    def _strain_map(self, displacement: np.ndarray, index: int):
        from mesolab.analysis import surface_strain as ss

        output = self.scenario.output
        spacing = output.strain_map_spacing or 2.0 * self.scenario.specimen.cell
        return ss.surface_strain_map(
            self.initial_position, displacement, spacing, subset=output.strain_map_subset,
            face=(output.strain_map_face or ss.DEFAULT_FACE) if self.state.dimension == 3
            else None, index=index)

    def _check_strain_map(self) -> None:
        """Bad strain-map settings (e.g. a subset larger than the face) fail here, on the
        undeformed specimen, before any result is written, not at the first map."""
        if self.scenario.output.strain_map_every:
            self._strain_map(np.zeros_like(self.initial_position), 0)

    def write_strain_map(self, previous_step: int, final: bool = False) -> None:
        """``strain_map_NNNNNNNN.{csv,npz}`` in the DIC format whenever the step passes a
        multiple of ``output.strain_map_every``, and at the last step; records in
        ``strain_maps.json`` (the DIC ``summary.json`` layout)."""
        output, step = self.scenario.output, self.state.step
        every = output.strain_map_every
        if not every or not (step // every > previous_step // every or final):
            return
        from mesolab.analysis import surface_strain as ss

        stem = self.out / f"strain_map_{step:08d}"
        if final and stem.with_name(stem.name + ".npz").exists() and step % every == 0:
            return  # written by the periodic rule at this very step
        surface = self._strain_map(self.state.position - self.initial_position, step)
        files = ss.write_strain_map(stem, surface, maps=output.strain_map_png)
        ss.append_record(self.out / "strain_maps.json", ss.strain_map_record(surface, files,
                                                                             step))
    # -- end surface strain maps

    # -- the loop ---------------------------------------------------------------------
    def _should_stop(self) -> str | None:
        loading = self.scenario.loading
        if self.state.step >= loading.max_steps:
            return "max_steps"
        if self.meters:
            return self._should_stop_force()
        row = self.rows[-1]
        if abs(row.strain) >= loading.max_strain:
            return "max_strain"
        stress = self.sign * self.stresses()
        peak = int(np.argmax(stress))
        if (row.broken_beams > 0 and peak < len(stress) - 1 and stress[peak] > 0
                and stress[-1] < loading.stop_at_fraction_of_peak * stress[peak]):
            return "stress_below_fraction_of_peak"
        if np.count_nonzero(self.state.alive) == 0:
            return "no_beams_left"
        return None

    def _progress_measures(self, row: Row, stress: float) -> str:
        """The test's state for a progress line: strain and stress, or for the tests
        measured by forces the displacement and force of the loaded group."""
        if not self.force_rows:
            return f"strain {row.strain:.2e}, {stress / 1e6:.3g} MPa"
        names = FORCE_HEADERS[self.setup.kind]
        last = self.force_rows[-1]
        return (f"{names[1].replace('_', ' ')} {last[1] * 1e3:.3g} mm, "
                f"{names[2].replace('_', ' ')} {last[2] / 1e3:.3g} kN")

    def step_bound(self) -> int:
        """The most steps the run can take, for its progress bar and lines: to max_strain
        (torsion: its gamma_max), to the bending's max_deflection under deflection
        control, else max_steps (CMOD control, Nooru-Mohamed's force-controlled shear).
        Its stop rule (the stress or force falling below a fraction of its peak) usually
        ends it sooner."""
        loading = self.scenario.loading
        if loading.test == "nooru_mohamed" or self.opening is not None:
            return loading.max_steps
        if loading.test == "torsion":
            return min(loading.max_steps,
                       int(np.ceil(loading.max_strain / max(self.nominal_strain(1), 1e-300))))
        if loading.test == "three_point_bending":
            limit = deflection_limit(loading)
        else:
            limit = loading.max_strain * self.setup.gauge_length
        return min(loading.max_steps, int(np.ceil(limit / max(self.increment, 1e-300))))

    def run(self, resume: bool = False) -> dict:
        """Run to a stop rule; returns the summary (also written to summary.json).

        The output folder is made if it is missing (with its parents), so that the
        Python API runs without the command line's :func:`prepare_output`; results
        already in it are not checked here: that is :func:`prepare_output`'s rule.
        """
        if resume:
            self.load_checkpoint()
        else:
            create_output_folder(self.out)
            self.rows.append(self.gauge.measure())
            self._record_forces()
            self.write_vtk()
        every = self.scenario.output.every
        vtk_every = self.scenario.output.vtk_every
        loading = self.scenario.loading
        expected = self.step_bound()
        bar = tqdm(total=expected, initial=min(self.state.step, expected), unit="step",
                   disable=self.quiet or not sys.stderr.isatty(), dynamic_ncols=True,
                   desc="lattice")
        lines = self.progress
        if lines is None and bar.disable and not self.quiet:
            lines = ProgressLines(str(self.out), PROGRESS_SECONDS)
        if lines is not None:
            lines.start(self.state.step, expected)
        previous_handler = signal.getsignal(signal.SIGTERM)

        def on_term(signum, frame):
            raise Interrupted()

        with contextlib.suppress(ValueError):  # not in the main thread
            signal.signal(signal.SIGTERM, on_term)
        reason = self._should_stop() if len(self.rows) > 1 else None
        last_checkpoint = time.perf_counter()
        save_seconds = 0.0
        started = time.perf_counter()
        wall_before = self.wall_time
        try:
            while reason is None:
                chunk = every - self.state.step % every
                chunk = min(chunk, loading.max_steps - self.state.step)
                if vtk_every:
                    chunk = min(chunk, vtk_every - self.state.step % vtk_every)
                with deferred_interrupts():  # a pass is one consistent unit
                    before = self.state.step
                    self._advance(chunk)
                    row = self._record(before)
                    self._record_forces()
                    bar.update(min(chunk, max(0, expected - bar.n)))
                    stress = self.calibration.stress(row.raw_stress)
                    # a force test's section stress is not its measure (see
                    # nominal_stress_summary): show its loaded group's force
                    measure = ({"force": f"{self.force_rows[-1][2] / 1e3:.3g} kN"}
                               if self.force_rows else {"stress": f"{stress / 1e6:.3g} MPa"})
                    bar.set_postfix(**measure, broken=row.broken_beams, refresh=False)
                    if lines is not None:
                        lines.update(self.state.step,
                                     partial(self._progress_measures, row, stress),
                                     row.broken_beams)
                    if vtk_every and self.state.step % vtk_every == 0:
                        self.write_vtk()
                    self.wall_time = wall_before + time.perf_counter() - started
                    # a large 3D state takes seconds to save: keep saving under 5 % of
                    # the run
                    interval = max(self.scenario.output.checkpoint_seconds,
                                   20.0 * save_seconds)
                    if time.perf_counter() - last_checkpoint > interval:
                        saving = time.perf_counter()
                        self.write_tables()
                        self.save_checkpoint()
                        last_checkpoint = time.perf_counter()
                        save_seconds = last_checkpoint - saving
                    reason = self._should_stop()
                    self.write_strain_map(before, final=reason is not None)  # strain maps
        except KeyboardInterrupt:
            self.wall_time = wall_before + time.perf_counter() - started
            self.write_tables()
            self.save_checkpoint()
            raise
        finally:
            bar.close()
            with contextlib.suppress(ValueError, TypeError):
                signal.signal(signal.SIGTERM, previous_handler)
        self.wall_time = wall_before + time.perf_counter() - started
        if not (vtk_every and self.state.step % vtk_every == 0):
            self.write_vtk()
        self.write_tables()
        self.save_checkpoint()
        summary = self.summary(reason)
        write_json(self.out / "summary.json", summary)
        self.write_plots()
        return summary

    def elastic_rows(self) -> np.ndarray:
        """Rows used for elastic fits: the stress calibration's window (second half)."""
        limit = self.calibration.strain_limit
        before = [k for k, r in enumerate(self.rows)
                  if r.step > 0 and self.nominal_strain(r.step) <= limit]
        return np.asarray(before[len(before) // 2:], dtype=int)

    def summary(self, reason: str | None) -> dict:
        stress = self.stresses()
        strain = np.array([r.strain for r in self.rows])
        lateral = np.array([r.lateral_strain for r in self.rows])
        peak = int(np.argmax(self.sign * stress))
        elastic = self.elastic_rows()
        young = poisson = float("nan")
        if len(elastic) >= 2 and np.ptp(strain[elastic]) > 0:
            young = float(np.polyfit(strain[elastic], stress[elastic], 1)[0])
            if self.setup.lateral and np.all(np.isfinite(lateral[elastic])):
                poisson = float(-np.polyfit(strain[elastic], lateral[elastic], 1)[0])
        s = self.state
        steps = s.step
        from mesolab.lattice.material import PHASE_NAMES

        def by_phase(mask):
            counts = np.bincount(s.phase[mask], minlength=len(self.materials))
            names = PHASE_NAMES if len(self.materials) > 1 else ("material",)
            return {names[k] if k < len(names) else str(k): int(c)
                    for k, c in enumerate(counts)}

        aggregates = getattr(self.specimen, "aggregates", None)
        sheared = self.scenario.loading.test in ("shear", "torsion")
        extra = self.force_summary()
        if self.setup.kind == "torsion":  # the peak as the bar's own torque and twist
            extra |= {"peak_torque": float(stress[peak]) / self.gauge.stress_per_torque,
                      "twist_at_peak": float(strain[peak]) / self.gauge.strain_per_twist}
        return extra | {
            "scenario": self.scenario.model_dump(mode="json"),
            "test": self.scenario.loading.test,
            "peak_stress": float(stress[peak]),
            "strain_at_peak": float(strain[peak]),
            # in shear and torsion the elastic slope is tau / gamma (shear: the top's
            # shift over the height; torsion: Saint-Venant's tau_max and gamma_max), a
            # shear modulus, not E
            "young_modulus": young if not sheared else float("nan"),
            "shear_modulus": young if sheared else float("nan"),
            "poisson_ratio": poisson if not sheared else float("nan"),
            "nodes": s.n_nodes,
            "beams": s.n_beams,
            "springs": s.n_springs,
            "broken_beams": int(s.n_beams - np.count_nonzero(s.alive)),
            "steps": steps,
            "step_size": self.increment,
            "s_critical": critical_steps(self.scenario, self.eps_min, self.increment),
            "stop_reason": reason,
            "wall_time_s": self.wall_time,
            "element_updates_per_second": (steps * (s.n_beams + s.n_springs) / self.wall_time
                                           if self.wall_time > 0 else float("nan")),
            "state_bytes": s.nbytes(),
            "bytes_per_beam": s.nbytes() / s.n_beams,
            "stress_scale_lambda": self.calibration.factor,
            "dimension": s.dimension,
            "beams_by_phase": by_phase(np.ones(s.n_beams, dtype=bool)),
            "broken_by_phase": by_phase(~s.alive),
            "aggregate_fraction": (float(aggregates.fraction) if aggregates is not None
                                   else None),
            "aggregate_count": (int(len(aggregates.diameters)) if aggregates is not None
                                else None),
        } | self.nominal_stress_summary()

    def write_plots(self) -> None:
        if self.meters:
            rows = np.asarray(self.force_rows, dtype=float)
            title = f"{self.scenario.specimen.dimension}D {self.scenario.loading.test}"
            xlabel = ("deflection [mm]" if self.setup.kind == "three_point_bending"
                      else "tension displacement [mm]")
            plots.plot_curve(self.out / "curve.png", rows[:, 1] * 1e3, rows[:, 2], title,
                             xlabel=xlabel, ylabel="force [kN]", scale=1e-3)
            s = self.state
            plots.plot_cracks(self.out / "cracks.png", s.position, s.node_a, s.node_b,
                              s.phase, s.alive, s.broken_step, title)
            return
        strain = [r.strain for r in self.rows]
        title = f"{self.scenario.specimen.dimension}D {self.scenario.loading.test}"
        labels = {"shear": ("strain [-]", "shear stress [MPa]"),
                  "torsion": ("gamma_max (Saint-Venant) [-]", "tau_max [MPa]")}
        xlabel, ylabel = labels.get(self.scenario.loading.test, ("strain [-]", "stress [MPa]"))
        plots.plot_curve(self.out / "curve.png", strain, self.stresses(), title,
                         xlabel=xlabel, ylabel=ylabel)
        s = self.state
        plots.plot_cracks(self.out / "cracks.png", s.position, s.node_a, s.node_b, s.phase,
                          s.alive, s.broken_step, title)
