"""The force-measured lattice tests: three-point bending and Nooru-Mohamed (Sect. 5.1, 5.7).

:class:`ForceTests` is what these two tests add to a lattice run
(:class:`mesolab.lattice.runner.LatticeRun` inherits it): the force meters and
controllers (a bending beam under CMOD control, the Nooru-Mohamed shear raised and held
under force control), their curve rows, their stop rules and their summary entries. It
works on the run's own attributes (``scenario``, ``setup``, ``state``, ``lattice``,
``increment``, ``initial_position``), set before the run calls ``_init_forces``; the
runner keeps the loop, the records of every test and the checkpoints.
"""

from __future__ import annotations

import numpy as np

from mesolab.errors import InputError

#: curve.csv of the force-measured tests (forces in N, displacements in m)
FORCE_HEADERS = {
    "three_point_bending": ("step", "deflection", "force", "cmod"),
    "nooru_mohamed": ("step", "tension_displacement", "tension_force",
                      "shear_displacement", "shear_force", "broken_beams"),
}
#: Nooru-Mohamed path shear forces for the 50 mm thick prism, N (Sect. 5.1, [111])
NM_PATH_FORCE = {"4a": 5.0e3, "4b": 10.0e3, "4c": 27.38e3}
#: Nooru-Mohamed stop rules judge the forces over this many steps per cell g across the
#: prism (rounded up to whole rows of output.every, at least NM_STOP_MIN_ROWS): when the
#: crack runs, the released strain crosses the prism as a wave and the measured forces
#: swing (100 mm, g = 2.5 mm, p = 0.6, seed 1: tension force -43 to +20 kN with a
#: period of about 170 steps after a 78 kN peak; a 400-step window spans 2.3 periods)
NM_STOP_WINDOW_STEPS_PER_CELL = 10.0
NM_STOP_MIN_ROWS = 3
#: bending under CMOD control (loading.control = "cmod", OpeningControl): the load
#: point's increment is reset every BENDING_CMOD_CHUNK steps, whatever output.every is,
#: with a per-step gain 1 / (BENDING_CMOD_TIME_STEPS_PER_CELL x cells of the span) (the
#: loop's time constant in steps; the CMOD's delay and the beam's swings, which it must
#: outlast, grow with the cells the deformation wave crosses), after
#: BENDING_CMOD_CALIBRATION_STEPS_PER_CELL steps per cell g of the span at the ordinary
#: increment that measure the elastic CMOD / deflection ratio. Measured on the 80 mm
#: beam of `mesolab verify` quick (g = 4 mm, three-phase, seed 1, 1.14 nm of CMOD per
#: step): the CMOD answers a load-point change within about 100 steps, the force of the
#: intact beam swings with a period of about 550 steps and the cracked beam's with about
#: 1 800; the secant ratio is 0.27-0.28 from 600 to 9 000 steps (0.284 after 2 400) and
#: rises to 0.5 at the peak. Pre-peak force ripple (RMS about a quadratic fit over steps
#: 20 000-38 000): gain 4e-3 per step 1.6 kN, 1e-3 1.3 kN (the loop cycles with a period
#: of about 4 200 steps and a growing amplitude), 2.5e-4 280 N, 1e-4 150 N, against
#: 200 N under displacement control; peak force at 1e-4 11.27 kN (displacement
#: control 11.34 kN). Hence 1e-4 at 60 cells of span: 160 steps per cell. The low gain
#: lets the CMOD run ahead of its target as micro-cracking raises the ratio (by up to
#: 8 um before the peak at 1e-4) and does not stop the crack's own run at the peak
#: (CMOD 77 -> 113 um in 2 400 steps, the target 3 um); the load point then goes back at
#: the clip, 155 -> 124 um.
BENDING_CMOD_CHUNK = 10
BENDING_CMOD_TIME_STEPS_PER_CELL = 160
BENDING_CMOD_CALIBRATION_STEPS_PER_CELL = 40
#: the controller low-passes the CMOD over this many steps per cell of the span (an
#: exponential mean; 2 400 steps on the 80 mm beam, more than one swing of the cracked
#: beam): unfiltered, the ringing after the crack's run drove the increment from clip to
#: clip and grew (80 mm, verify quick: force -6.9 to 14.5 kN, CMOD 66-279 um over 110 000
#: steps after the snap; with the load point held still instead it decays, 5.1-10.0 kN
#: over the first 4 000 steps, 6.9-8.8 kN 36 000 steps later)
BENDING_CMOD_FILTER_STEPS_PER_CELL = 40
#: under CMOD control the force-fall stop rule judges this many steps per cell g of the
#: span (whole rows, at least NM_STOP_MIN_ROWS): more than one swing of the cracked beam
#: (about 1 800 steps at 60 cells, see above)
BENDING_CMOD_STOP_STEPS_PER_CELL = 40
#: default loading.max_cmod under CMOD control, in units of the depth D: the same D/200
#: as max_deflection's default (the elastic CMOD is 0.28 of the deflection, 0.5 at the
#: peak on the 80 mm beam, so it is reached later than D/200 of deflection would be)
BENDING_MAX_CMOD_RATIO = 1.0 / 200
#: a snap-back: after the peak the load point went back up, its deflection falling
#: below the deflection at peak by more than this fraction of it (1 %: 1.5 um, about
#: 390 increments, on the 80 mm beam at g = 4 mm; a load point that only waits is none)
SNAP_BACK_TOLERANCE = 0.01


def deflection_limit(loading) -> float:
    """Deflection at which a deflection-controlled bending run stops, m: max_deflection,
    by default D/200."""
    from mesolab.loading.geometry import bending_dimensions

    return loading.max_deflection or bending_dimensions(loading)["depth"] / 200


class ForceTests:
    """The force meters, controllers, stop rules and summary of the bending and
    Nooru-Mohamed tests (a mixin of :class:`mesolab.lattice.runner.LatticeRun`)."""

    def _init_forces(self) -> None:
        from mesolab.analysis.forces import GroupForce, force_area
        from mesolab.loading.control import ForceControl

        self.force_rows: list[tuple] = []
        self.meters = {}
        self.controller = None
        self.opening = None
        loading = self.scenario.loading
        if loading.control == "cmod" and self.setup.kind != "three_point_bending":
            raise InputError(f"loading.control = 'cmod' needs test = 'three_point_bending' "
                             f"(got test {loading.test!r})")
        if not self.setup.force_groups:
            return
        point, normal, area = self.setup.force_section
        self.force_factor = force_area(self.state, self.lattice.table, point, normal, area)
        self.meters = {name: GroupForce(self.state, self.lattice.table, nodes, d,
                                        self.force_factor)
                       for name, (nodes, d) in self.setup.force_groups.items()}
        if self.setup.kind == "three_point_bending" and loading.control == "cmod":
            from mesolab.loading.control import OpeningControl
            from mesolab.loading.geometry import bending_dimensions

            cells = bending_dimensions(loading)["span"] / self.scenario.specimen.cell
            self.opening = OpeningControl(
                self.increment,
                int(np.ceil(BENDING_CMOD_CALIBRATION_STEPS_PER_CELL * cells)),
                gain=1.0 / (BENDING_CMOD_TIME_STEPS_PER_CELL * cells),
                filter_steps=BENDING_CMOD_FILTER_STEPS_PER_CELL * cells)
        if self.setup.kind == "nooru_mohamed":
            from mesolab.analysis.forces import mean_modulus
            from mesolab.loading.geometry import nooru_mohamed_dimensions

            loading = self.scenario.loading
            thickness = nooru_mohamed_dimensions(loading)["thickness"]
            target = (loading.shear_force if loading.shear_force is not None
                      else NM_PATH_FORCE[loading.path] * thickness / 0.05)
            self.controller = ForceControl(target, loading.shear_rate * self.increment)
            # F_T = 0 while the shear is raised (Sect. 5.1): the same feedback, on the top
            # group's normal displacement, scaled by the prism's affine normal stiffness
            # E_bar A / L (the notches and the lattice's own modulus, 0.9-1.2 E_bar, move
            # it by tens of per cent; the per-step gain of ForceControl.holding leaves a
            # margin of about 2 against the far larger local stiffness of a short chunk)
            stiffness = (mean_modulus(self.state, self.lattice.table) * area
                         / self.setup.gauge_length)
            self.normal_controller = ForceControl.holding(0.0, self.increment, stiffness)
            #: step at which the tension (displacement control) began; None: shear phase
            self.tension_start: int | None = None

    def group_displacement(self, name: str) -> float:
        nodes, d = self.setup.force_groups[name]
        s = self.state
        return float(np.mean((s.position[nodes] - self.initial_position[nodes]) @ d))

    def cmod(self) -> float:
        """Crack-mouth opening of a bending beam, m: the mean displacement of the gauge
        nodes right of the notch mouth minus that of those left of it, horizontally
        (the setup's ``gauges["cmod"]``); positive when the mouth opens."""
        left, right, d = self.setup.gauges["cmod"]
        u = self.state.position - self.initial_position
        return float(np.mean(u[right] @ d) - np.mean(u[left] @ d))

    def _record_forces(self) -> None:
        if not self.meters:
            return
        step = self.state.step
        if self.setup.kind == "three_point_bending":
            self.force_rows.append((step, self.group_displacement("load"),
                                    self.meters["load"].measure(), self.cmod()))
        else:
            self.force_rows.append((step, self.group_displacement("tension"),
                                    self.meters["tension"].measure(),
                                    self.group_displacement("shear"),
                                    self.meters["shear"].measure(),
                                    int(self.state.n_beams - np.count_nonzero(self.state.alive))))

    def _advance(self, steps: int) -> None:
        """Advance ``steps`` steps, resetting the controlled increments on the way.

        Under CMOD control the load point's increment is set every
        ``BENDING_CMOD_CHUNK`` steps within the chunk (the sub-chunks start where the
        chunk does, so a resumed run splits them alike); otherwise once per chunk.
        """
        if self.opening is None:
            self._control(steps)
            self.lattice.advance(steps)
            return
        done = 0
        while done < steps:
            n = min(BENDING_CMOD_CHUNK, steps - done)
            self._control(n)
            self.lattice.advance(n)
            done += n

    def _control(self, steps: int) -> None:
        """Controlled increments for the next ``steps`` steps.

        Bending under CMOD control: the load group's increment from the crack-mouth
        opening (:class:`mesolab.loading.control.OpeningControl`).

        Nooru-Mohamed 4a-4c (Sect. 5.1): shear phase: the shear group's increment by
        force control up to the target, and the top group's normal increment by force
        control at F_T = 0. Once the shear is held: the shear stays under force control
        and the top is pulled by one increment per step (displacement control).
        """
        if self.opening is not None:
            increment = self.opening.next_increment(self.cmod(),
                                                    self.group_displacement("load"),
                                                    self.state.step)
            group = self.setup.groups["load"]
            self.lattice.boundary.vector[group] = increment * self.setup.load_direction
            return
        if self.controller is None:
            return
        row = self.force_rows[-1]
        b, groups = self.lattice.boundary, self.setup.groups
        shear_dir = self.setup.force_groups["shear"][1]
        increment = self.controller.next_increment(row[4], row[3], steps)
        b.vector[groups["shear"]] = increment * shear_dir
        up = self.setup.load_direction
        if self.controller.phase == "hold":
            if self.tension_start is None:
                self.tension_start = self.state.step
            b.vector[groups["tension"]] = self.increment * up
        else:
            normal = self.normal_controller.next_increment(row[2], row[1], steps)
            b.vector[groups["tension"]] = normal * up

    def _should_stop_force(self) -> str | None:
        loading = self.scenario.loading
        rows = np.asarray(self.force_rows, dtype=float)
        broken = self.state.n_beams - np.count_nonzero(self.state.alive)
        if self.setup.kind == "three_point_bending":
            if loading.max_cmod is not None and rows[-1, 3] >= loading.max_cmod:
                return "max_cmod"
            if self.opening is not None:
                return self._should_stop_cmod(rows, broken)
            limit = deflection_limit(loading)
            displacement, force = rows[:, 1], rows[:, 2]
        else:
            return self._should_stop_nm(rows, broken)
        if displacement[-1] >= limit:
            return "max_deflection" if self.setup.kind == "three_point_bending" else "max_strain"
        peak = int(np.argmax(force))
        if (broken > 0 and peak < len(force) - 1 and force[peak] > 0
                and force[-1] < loading.stop_at_fraction_of_peak * force[peak]):
            return "force_below_fraction_of_peak"
        if np.count_nonzero(self.state.alive) == 0:
            return "no_beams_left"
        return None

    def _should_stop_cmod(self, rows: np.ndarray, broken: int) -> str | None:
        """Stop rules of bending under CMOD control.

        The run ends at ``max_cmod`` (default ``BENDING_MAX_CMOD_RATIO`` D), at an
        explicitly given ``max_deflection``, or when the force has fallen for good
        below ``stop_at_fraction_of_peak`` of its peak (:func:`fallen_below` over
        ``BENDING_CMOD_STOP_STEPS_PER_CELL`` steps per cell of the span: the forces
        swing in the explicit scheme, as in the Nooru-Mohamed test). The deflection alone is no stop rule: in a snap-back it
        goes back.
        """
        from mesolab.loading.control import fallen_below
        from mesolab.loading.geometry import bending_dimensions

        loading = self.scenario.loading
        dims = bending_dimensions(loading)
        limit = loading.max_cmod or BENDING_MAX_CMOD_RATIO * dims["depth"]
        if rows[-1, 3] >= limit:
            return "max_cmod"
        if loading.max_deflection is not None and rows[-1, 1] >= loading.max_deflection:
            return "max_deflection"
        cells = dims["span"] / self.scenario.specimen.cell
        window = self._window_rows(BENDING_CMOD_STOP_STEPS_PER_CELL * cells)
        if broken > 0 and fallen_below(rows[:, 2], loading.stop_at_fraction_of_peak,
                                       window):
            return "force_below_fraction_of_peak"
        if np.count_nonzero(self.state.alive) == 0:
            return "no_beams_left"
        return None

    @property
    def stop_window(self) -> int:
        """Rows over which the Nooru-Mohamed stop rules judge a force (see
        NM_STOP_WINDOW_STEPS_PER_CELL)."""
        cells = self.setup.gauge_length / self.scenario.specimen.cell
        return self._window_rows(NM_STOP_WINDOW_STEPS_PER_CELL * cells)

    def _window_rows(self, steps: float) -> int:
        """Whole recorded rows spanning ``steps`` steps, at least NM_STOP_MIN_ROWS."""
        return max(NM_STOP_MIN_ROWS, int(np.ceil(steps / self.scenario.output.every)))

    def _should_stop_nm(self, rows: np.ndarray, broken: int) -> str | None:
        """Stop rules of the Nooru-Mohamed test, robust to the explicit scheme's swings.

        Shear phase: the run ends when the shear force has stayed below 0.8 of its
        maximum over the last ``stop_window`` rows (the prism failed in shear before the
        target: ``shear_failure_before_target``; a capacity run's shear_force_max is then
        F_s,max). F_T is held at zero then, so no tension-force rule applies. Tension
        phase: the run goes on through the softening until the tension force has fallen
        for good below ``stop_at_fraction_of_peak`` of its peak
        (:func:`mesolab.loading.control.fallen_below`, over the tension rows only).
        """
        from mesolab.loading.control import fallen_below

        loading = self.scenario.loading
        window = self.stop_window
        if rows[-1, 1] >= loading.max_strain * self.setup.gauge_length:
            return "max_strain"
        if self.controller.phase == "ramp":
            if broken > 0 and self.controller.failed(rows[-window:, 4]):
                return "shear_failure_before_target"
        elif broken > 0 and self.tension_start is not None:
            tension = rows[rows[:, 0] > self.tension_start, 2]
            if fallen_below(tension, loading.stop_at_fraction_of_peak, window):
                return "force_below_fraction_of_peak"
        if np.count_nonzero(self.state.alive) == 0:
            return "no_beams_left"
        return None

    def nominal_stress_summary(self) -> dict:
        """The stress entries of summary.json for a force-measured test.

        The section gauge of the other tests (mean beam stress across mid-height,
        calibrated so that the elastic slope is E) means nothing here: across a bent
        beam's section tension and compression cancel, and the Nooru-Mohamed shear
        phase moves no tension face, so its fitted lambda and modulus came out negative
        and the reported stress was uncalibrated. The peak stress is therefore the
        nominal one from the peak force, as the thesis and the tests' literature state
        it: bending sigma_N = 1.5 F S / (b D^2) (S span, b thickness, D depth); Nooru-
        Mohamed F_T / (side x thickness), with the strain at the peak the tension
        displacement over the side. Entries with no meaning here are NaN.
        """
        if not self.meters:
            return {}
        from mesolab.loading.geometry import bending_dimensions, nooru_mohamed_dimensions

        rows = np.asarray(self.force_rows, dtype=float)
        peak = int(np.argmax(rows[:, 2]))
        loading = self.scenario.loading
        nan = float("nan")
        if self.setup.kind == "three_point_bending":
            dims = bending_dimensions(loading)
            stress = 1.5 * rows[peak, 2] * dims["span"] / (dims["thickness"]
                                                          * dims["depth"] ** 2)
            strain = nan
        else:
            dims = nooru_mohamed_dimensions(loading)
            stress = rows[peak, 2] / (dims["side"] * dims["thickness"])
            strain = rows[peak, 1] / self.setup.gauge_length
        return {"peak_stress": float(stress), "strain_at_peak": float(strain),
                "young_modulus": nan, "poisson_ratio": nan, "stress_scale_lambda": nan}

    def force_summary(self) -> dict:
        """peak_force (N) and its deflection (bending); tension and shear (NM).

        NM: ``shear_force_held_mean`` is the mean shear from the start of the tension
        (``tension_start_step``) to the tension peak; ``shear_phase_tension_force_*``
        are F_T's mean and RMS before the tension started (held at zero), and
        ``shear_phase_tension_displacement`` is where F_T = 0 had put the top then.
        """
        if not self.meters:
            return {}
        rows = np.asarray(self.force_rows, dtype=float)
        out = {"force_area_factor_m2": self.force_factor}
        if self.setup.kind == "three_point_bending":
            peak = int(np.argmax(rows[:, 2]))
            after = rows[peak:, 1]
            lowest = float(after.min())
            out.update(peak_force=float(rows[peak, 2]),
                       deflection_at_peak=float(rows[peak, 1]),
                       cmod_at_peak=float(rows[peak, 3]),
                       control=self.scenario.loading.control,
                       # the load point went back up after the peak (it can only under
                       # CMOD control): a snap-back, class-II softening
                       min_post_peak_deflection=lowest,
                       snap_back=bool(lowest < (1 - SNAP_BACK_TOLERANCE) * rows[peak, 1]))
            if self.opening is not None:
                out.update(cmod_elastic_ratio=self.opening.ratio,
                           cmod_rate_per_step=self.opening.rate,
                           cmod_calibration_steps=self.opening.calibration_steps)
        else:
            peak = int(np.argmax(rows[:, 2]))
            start = self.tension_start
            hold = rows[:, 0] > start if start is not None else np.zeros(len(rows), bool)
            shear_phase = ~hold
            # the held shear is judged up to the tension peak: after it the prism comes
            # apart and the shear it carries falls with it (the run goes on to the stop)
            hold &= rows[:, 0] <= rows[peak, 0]
            nan = float("nan")
            out.update(peak_force=float(rows[peak, 2]),
                       tension_displacement_at_peak=float(rows[peak, 1]),
                       shear_force_target=self.controller.target,
                       shear_force_held_mean=(float(np.mean(rows[hold, 4])) if hold.any()
                                              else nan),
                       shear_force_max=float(rows[:, 4].max()),
                       control_phase=self.controller.phase,
                       tension_start_step=start,
                       # F_T while the shear was raised (held at zero by force control)
                       shear_phase_tension_force_mean=float(np.mean(rows[shear_phase, 2])),
                       shear_phase_tension_force_rms=float(
                           np.sqrt(np.mean(rows[shear_phase, 2] ** 2))),
                       shear_phase_tension_displacement=float(
                           rows[shear_phase, 1][-1]))
        return out
