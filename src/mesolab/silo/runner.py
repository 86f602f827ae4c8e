"""Run a validated silo scenario and write its results (the ``mesolab silo`` outputs).

Outputs in the result folder:

================  ==========================================================
``pattern_NNNNNNNN.png``  tracer-layer flow pattern at the snapshot steps
``flow_rate.png``         particles that moved through each cell (darker = more)
``density.png``           time-averaged occupancy (darker = denser)
``discharge.csv``         ``step,discharged,in_silo``
``discharge.png``         discharge and flow rate against step (Fig. A.13)
``flow_counts.npy``       particle arrivals per cell (padded grid, axis 0 up)
``grid.json``             shape, cell size, origin, up axis of the arrays
``discharge.gif``         animation of the discharge
``summary.json``          scenario echo and the measured numbers (deterministic)
``timing.json``           wall time and cell updates per second of this run
``checkpoint.npz``        while the run is unfinished: the state ``--resume`` continues
================  ==========================================================

A silo run is deterministic given its scenario: every random draw of both automata is a
hash of (seed, step, cell, stream) (:func:`mesolab.silo._kernels.cell_hash`), so the
"random number generator state" is the step counter, and a checkpoint
(:mod:`mesolab.core.checkpoint`) that holds the automaton arrays, the step and the run
loop's records continues to the same ``discharge.csv``, ``flow_counts.npy`` and
``summary.json`` as an uninterrupted run. (The set-up draws of :meth:`LatticeGas.fill`
use a seeded NumPy generator once, before the first step; they are part of the saved
state, not redrawn.)
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from mesolab.core import checkpoint
from mesolab.errors import InputError
from mesolab.record.files import write_json
from mesolab.silo import analysis, render
from mesolab.silo._kernels import occupancy_add
from mesolab.silo.geometry import PAD, build_silo
from mesolab.silo.scenario import Scenario
from mesolab.silo.voids import VoidAutomaton

#: files whose presence means the folder holds (possibly partial) silo results
RESULT_FILES = ("summary.json", "discharge.csv", "flow_counts.npy", checkpoint.CHECKPOINT)


#: bytes per cell of a void-automaton run, roughly: the automaton's arrays (state,
#: travel, flow, mobility, void list, claims, choices, priorities), the geometry masks
#: and the run's occupancy sum; the build's coordinate arrays come on top for a moment
BYTES_PER_CELL = 100


def prepare(scenario: Scenario):
    """Build everything the run needs (all input errors surface here, before writing).

    A grid too large for the memory is an input error naming ``silo.cell``, not a
    traceback: a finer 3D grid is a plausible thing to try.
    """
    try:
        if scenario.automaton.model == "lattice_gas":
            from mesolab.silo.gas_runner import prepare_gas

            return prepare_gas(scenario)
        silo = build_silo(**scenario.silo.geometry())
        return VoidAutomaton(silo, layers=scenario.silo.layers,
                             **scenario.automaton.void_arguments())
    except MemoryError:
        raise InputError(_too_large(scenario)) from None


def _too_large(scenario: Scenario) -> str:
    """The one-line message for a grid that does not fit in memory."""
    table = scenario.silo
    headroom = 0.1 * table.height if table.headroom is None else table.headroom
    across = table.width / table.cell
    cells = (table.height + headroom) / table.cell * across ** (table.dimension - 1)
    return (f"silo.cell {table.cell!r} m gives about {cells:.3g} cells, which need about "
            f"{cells * BYTES_PER_CELL / 1e9:.3g} GB, more memory than this machine has "
            "free; use a larger cell")


def grid_description(silo, extra: dict | None = None) -> dict:
    """The ``grid.json`` content: how to read the saved arrays."""
    axes = ["height", "x"] if silo.dimension == 2 else ["height", "y", "x"]
    info = {"shape": list(silo.interior.shape), "axes": axes, "up_axis": 0,
            "cell": silo.cell, "spacing": list(silo.spacing), "origin": list(silo.origin),
            "grid": silo.grid, "padding_cells": PAD,
            "hexagonal_odd_rows_shifted": silo.grid == "hexagonal",
            "units": "m; origin is the centre of array element 0, x from the silo axis"}
    info.update(extra or {})
    return info


def _stalled(automaton: VoidAutomaton, discharged: np.ndarray) -> bool:
    """True when nothing more can leave: no void left to move, nothing discharged in the
    chunk and no particle on the outlet for the next emptying.

    The outlet check matters with ``outflow_interval`` > 1: a chunk shorter than the
    interval may hold no emptying step while the refilled outlet still waits for one
    (record_every = 1, interval 5: the run stopped with 14 of 832 particles inside).
    """
    waiting = np.count_nonzero(automaton.state.reshape(-1)[automaton.silo.outlet] > 0)
    return discharged.sum() == 0 and automaton._count == 0 and waiting == 0


def _record_interval(steps: int | None, initial: int, outlet_cells: int) -> int:
    """Steps between ``discharge.csv`` rows: about 500 rows, at most every 50 steps.

    A run ``until_empty`` has an unknown length, but an outlet cell passes at most one
    particle per step, so it lasts at least ``initial / outlet_cells`` steps; recording
    100 times in that bound keeps enough rows in the middle of the discharge for
    :func:`analysis.discharge_rate` (a fixed 40 left a 600-step coarse silo with 6 rows
    there, and its rate unmeasured).
    """
    if steps is not None:
        return max(1, min(50, steps // 500))
    return max(1, min(50, initial // (100 * max(outlet_cells, 1))))


class _Frames:
    """Keeps at most ``2 * wanted`` evenly spaced frames of a run of unknown length."""

    def __init__(self, wanted: int):
        self.wanted, self.every, self.frames = wanted, 1, []

    def arrays(self) -> dict:
        """The kept frames for a checkpoint."""
        if not self.frames:
            return {"frame_index": np.zeros(0, np.int64)}
        return {"frame_index": np.array([i for i, _ in self.frames], np.int64),
                "frame_rgb": np.stack([f for _, f in self.frames])}

    def restore(self, arrays: dict, every: int) -> None:
        self.every = int(every)
        self.frames = [(int(i), arrays["frame_rgb"][k])
                       for k, i in enumerate(arrays["frame_index"])]

    def offer(self, index: int, make) -> None:
        if self.wanted == 0 or index % self.every:
            return
        self.frames.append((index, make()))
        if len(self.frames) >= 2 * self.wanted:
            self.every *= 2
            self.frames = [f for f in self.frames if f[0] % self.every == 0]


def run_voids(automaton: VoidAutomaton, scenario: Scenario, out: Path, progress: bool,
              resume: bool = False) -> dict:
    """Discharge the silo with the void automaton and write all outputs to ``out``.

    With ``resume`` the run continues from ``out/checkpoint.npz``
    (:mod:`mesolab.core.checkpoint`) to the same results as an uninterrupted run.
    """
    run = scenario.run
    silo = automaton.silo
    total = run.steps if run.steps is not None else run.max_steps
    record = run.record_every or _record_interval(run.steps, automaton.initial,
                                                  silo.outlet.size)
    snapshots = sorted(set(run.snapshots))
    hexagonal = silo.grid == "hexagonal"
    loop = {"fractions": [0.25, 0.5, 0.75] if not snapshots else [], "samples": 0,
            "index": 0, "written": [], "measured": None, "wall": 0.0}
    occupancy = np.zeros(automaton.state.shape)
    rows = [(0, 0, automaton.in_silo)]
    frames = _Frames(run.frames)

    def snapshot():
        path = out / f"pattern_{automaton.step:08d}.png"
        render.save_pattern(path, automaton.state, hexagonal)
        loop["written"].append(path.name)

    def save():
        arrays = {**automaton.checkpoint_arrays(), "occupancy": occupancy,
                  "rows": np.array(rows, np.int64).reshape(-1, 3), **frames.arrays()}
        meta = {"scenario": checkpoint.scenario_echo(scenario), "model": "voids",
                "automaton": automaton.checkpoint_meta(), "loop": loop,
                "frames_every": frames.every}
        checkpoint.save(out, arrays, meta)

    if resume:
        arrays, meta = checkpoint.load(out, scenario)
        if meta.get("model") != "voids":
            raise InputError(f"{str(out / checkpoint.CHECKPOINT)!r} is not a void-automaton "
                             "checkpoint")
        automaton.restore(arrays, meta["automaton"])
        occupancy[...] = arrays["occupancy"]
        rows = [tuple(int(v) for v in row) for row in arrays["rows"]]
        frames.restore(arrays, meta["frames_every"])
        loop.update(meta["loop"])
    else:
        frames.offer(0, lambda: render.pattern_rgb(render.section(automaton.state)))
        snapshot()
    fractions = loop["fractions"]
    started = time.perf_counter()
    done = automaton.step if run.steps else automaton.discharged
    bar = tqdm(total=total if run.steps else automaton.initial, initial=done,
               disable=not progress, unit="step" if run.steps else "particle",
               file=sys.stderr)
    with checkpoint.Guard(run.checkpoint_seconds) as guard:
        try:
            while automaton.step < total:
                chunk = min(record, total - automaton.step)
                upcoming = [s for s in snapshots if s > automaton.step]
                if upcoming:
                    chunk = min(chunk, upcoming[0] - automaton.step)
                discharged = automaton.advance(chunk)
                rows.append((automaton.step, automaton.discharged, automaton.in_silo))
                occupancy_add(automaton.state.reshape(-1), occupancy.reshape(-1))
                loop["samples"] += 1
                loop["index"] += 1
                frames.offer(loop["index"],
                             lambda: render.pattern_rgb(render.section(automaton.state)))
                bar.update(chunk if run.steps else int(discharged.sum()))
                if automaton.step in snapshots:
                    snapshot()
                while fractions and automaton.discharged >= fractions[0] * automaton.initial:
                    fractions.pop(0)
                    snapshot()
                if (loop["measured"] is None
                        and automaton.discharged >= run.measure_at * automaton.initial):
                    measured = analysis.moved_fractions(automaton.flow, silo.region_masks())
                    measured["discharged_fraction"] = automaton.discharged / automaton.initial
                    loop["measured"] = measured
                if run.until_empty and (automaton.in_silo == 0 or _stalled(automaton, discharged)):
                    break
                started = checkpoint.save_if_due(guard, loop, started, save)
        finally:
            bar.close()
    wall = loop["wall"] + time.perf_counter() - started
    written = loop["written"]
    if automaton.step not in snapshots or not written[-1].endswith(f"{automaton.step:08d}.png"):
        snapshot()
    table = np.array(rows, dtype=np.int64)
    np.savetxt(out / "discharge.csv", table, fmt="%d", delimiter=",",
               header="step,discharged,in_silo", comments="")
    render.save_discharge_plot(out / "discharge.png", table[:, 0], table[:, 1], table[:, 2],
                               title=f"rule {automaton.rule.name}")
    solid = ~silo.interior
    render.save_map(out / "flow_rate.png", automaton.flow, solid, hexagonal)
    render.save_map(out / "density.png", occupancy / max(loop["samples"], 1), solid, hexagonal,
                    logarithmic=False)
    if silo.dimension == 3:
        middle = PAD + int(0.5 * silo.height / silo.cell)
        render.save_pattern(out / "pattern_horizontal_final.png", automaton.state,
                            plane="horizontal", height_index=middle)
        render.save_map(out / "flow_rate_horizontal.png", automaton.flow, solid,
                        plane="horizontal", height_index=middle)
        written.append("pattern_horizontal_final.png")
    np.save(out / "flow_counts.npy", automaton.flow)
    (out / "grid.json").write_text(json.dumps(grid_description(silo), indent=2))
    if run.frames:
        render.save_gif(out / "discharge.gif", [f for _, f in frames.frames], hexagonal)
    measured = loop["measured"]
    if measured is None:
        measured = analysis.moved_fractions(automaton.flow, silo.region_masks())
        measured["discharged_fraction"] = automaton.discharged / max(automaton.initial, 1)
    rate = analysis.discharge_rate(table[:, 0], table[:, 1], automaton.initial)
    cells = int(np.count_nonzero(silo.interior))
    summary = {
        "scenario": scenario.model_dump(),
        "model": "voids",
        "rule": automaton.rule.name,
        "probabilities": automaton.rule.weights.tolist(),
        "cells": cells,
        "grid_shape": list(silo.interior.shape),
        "initial": automaton.initial,
        "discharged": automaton.discharged,
        "in_silo": automaton.in_silo,
        "created_by_dilatancy": automaton.created,
        "mass_balance_ok": automaton.in_silo + automaton.discharged
        == automaton.initial + automaton.created,
        "steps": automaton.step,
        "discharge_rate_per_step": rate["rate"],
        "discharge_rate_relative_spread": rate["relative_spread"],
        "discharge_linearity_r2": rate["linearity_r2"],
        "moved_fraction": {k: v for k, v in measured.items() if k != "discharged_fraction"},
        "moved_fraction_at_discharged": measured["discharged_fraction"],
        "flow_type": analysis.flow_type(measured),
        "diffusion_length_m": automaton.rule.diffusion_length(),
        "diffusion_length_cells": automaton.rule.diffusion_length() / silo.cell,
        "patterns": written,
    }
    finish(out, summary, cells * automaton.step, wall)
    return summary


def finish(out: Path, summary: dict, updates: int, wall: float) -> None:
    """Write ``summary.json`` (deterministic: the same for a resumed run) and
    ``timing.json`` (wall time and cell updates per second), then drop the checkpoint."""
    write_json(out / "timing.json", {"wall_time_s": wall,
                                     "cell_updates_per_s": updates / wall if wall > 0 else None,
                                     "cell_updates": updates})
    # strict JSON (write_json): an unmeasurable number, such as the rate of a run too
    # short for the middle of the discharge, is null, not NaN
    write_json(out / "summary.json", summary)
    checkpoint.remove(out)


def run_scenario(scenario: Scenario, out: Path, progress: bool = False, resume: bool = False,
                 overwrite: bool = False) -> dict:
    """Prepare (validating everything), check ``out`` (:func:`checkpoint.prepare_output`),
    then run, or with ``resume`` continue from the checkpoint, and write results."""
    prepared = prepare(scenario)
    checkpoint.prepare_output(out, resume, overwrite, RESULT_FILES)
    try:
        if scenario.automaton.model == "lattice_gas":
            from mesolab.silo.gas_runner import run_gas

            return run_gas(prepared, scenario, out, progress, resume)
        return run_voids(prepared, scenario, out, progress, resume)
    except MemoryError:
        # the run's own arrays (occupancy sums, frames) come after the automaton's
        raise InputError(_too_large(scenario)) from None
