"""Set-ups and run loop of the lattice gas (Sect. A.4-A.5): the silo (filled with the
outlet closed, then discharged), the sandpile of Fig. A.41 and the periodic vertical
channel of Fig. A.42. Writes the same outputs as the void automaton (see
:mod:`mesolab.silo.runner`), with density pictures instead of tracer layers."""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from mesolab.core import checkpoint
from mesolab.errors import InputError
from mesolab.silo import analysis, render
from mesolab.silo.geometry import PAD, SiloGrid, build_silo
from mesolab.silo.lattice_gas import LatticeGas

DENSITY_BLACK = 1.5  # particles per site drawn black in density pictures


class GasSetup:
    """A lattice gas with its geometry and set-up phase settings."""

    def __init__(self, gas: LatticeGas, silo: SiloGrid, setup: str, settle_steps: int,
                 feed: tuple | None, feed_rate: float, rest_steps: int = 0):
        self.gas, self.silo, self.setup = gas, silo, setup
        self.settle_steps = settle_steps
        self.feed, self.feed_rate = feed, feed_rate
        #: sandpile: the last steps of the run, without feed, in which the heap comes to rest
        self.rest_steps = rest_steps


def prepare_gas(scenario) -> GasSetup:
    """Build the site map and the gas for ``scenario.silo.setup`` (validates everything)."""
    table, automaton = scenario.silo, scenario.automaton
    arguments = automaton.gas_arguments()
    density = automaton.fill_density if automaton.fill_density is not None else 0.8
    if table.setup == "silo":
        silo = build_silo(**{**table.geometry(), "inserts": None})
        kind = np.where(silo.interior, 0, 1).astype(np.int8)
        columns = silo.outlet % kind.shape[1]
        for row in range(PAD):
            kind[row, columns] = 2
        gas = LatticeGas(kind, **arguments)
        gas.fill(silo.fill, density)
        settle = automaton.settle_steps if automaton.settle_steps is not None else 300
        return GasSetup(gas, silo, "silo", settle, None, 0.0)
    # sandpile and channel: a flat-bottomed box (no outlet)
    silo = build_silo(grid="hexagonal", cell=table.cell, width=table.width,
                      height=table.height, outlet=table.cell, headroom=0.0)
    kind = np.where(silo.interior, 0, 1).astype(np.int8)
    if table.setup == "sandpile":
        gas = LatticeGas(kind, **arguments)
        top = int(np.flatnonzero(silo.interior.any(axis=1)).max()) - 1
        feed = (top, kind.shape[1] // 2)
        # "slowly added at a fixed rate" (Sect. A.5): 0.1 particle per step by default;
        # faster feeds pile up steeper than the lattice angle before h relaxes them
        rate = automaton.feed_rate if automaton.feed_rate is not None else 0.1
        total = scenario.run.steps if scenario.run.steps is not None else scenario.run.max_steps
        resting = automaton.settle_steps if automaton.settle_steps is not None else 0
        if resting >= total:
            raise InputError(f"automaton.settle_steps of a sandpile must be below the run's "
                             f"steps ({total}): the feed runs before them (got {resting})")
        return GasSetup(gas, silo, "sandpile", 0, feed, rate, rest_steps=resting)
    rows = np.flatnonzero(silo.interior.any(axis=1))
    band = kind[rows[0]:rows[-1] + 1]
    if band.shape[0] % 2:
        band = band[:-1]
    gas = LatticeGas(band.copy(), periodic=True, **arguments)
    rng = np.random.default_rng(automaton.seed)
    fluid = band == 0
    gas.fill(fluid, density)
    # start with random velocities so the channel begins "overall non-homogeneous"
    gas.moving[fluid] = (rng.random(fluid.sum()) < 0.3) * (1 << 10)
    silo.interior = band == 0
    silo.fill = silo.interior
    return GasSetup(gas, silo, "channel", 0, None, 0.0)


def _density_frame(gas: LatticeGas) -> np.ndarray:
    return render.map_rgb(gas.particles(), gas.kind == 1, logarithmic=False, top=DENSITY_BLACK)


def run_gas(setup: GasSetup, scenario, out: Path, progress: bool, resume: bool = False) -> dict:
    """Run the set-up phases and the recorded run; write the outputs into ``out``.

    With ``resume`` the run continues from ``out/checkpoint.npz`` (settling or recording)
    to the same results as an uninterrupted run (:mod:`mesolab.core.checkpoint`).
    """
    gas, silo, run = setup.gas, setup.silo, scenario.run
    total = run.steps if run.steps is not None else run.max_steps
    record = run.record_every or max(1, min(20, total // 400))
    loop = {"settled": 0, "initial": None, "done": 0, "discharged": 0, "written": [],
            "wall": 0.0}
    rows = []
    density_sum = np.zeros(gas.kind.shape)
    profiles = []
    frames = []
    frame_every = max(record, (run.steps or 20000) // max(run.frames, 1))
    snapshots = sorted(set(run.snapshots))

    def snapshot(done):
        path = out / f"pattern_{done:08d}.png"
        render.save_map(path, gas.particles(), gas.kind == 1, hexagonal=True, logarithmic=False,
                        top=DENSITY_BLACK)
        loop["written"].append(path.name)

    def save():
        arrays = {"moving": gas.moving, "rest": gas.rest, "flow": gas.flow,
                  "rows": np.array(rows, np.int64).reshape(-1, 3), "density_sum": density_sum,
                  "profiles": np.array(profiles, np.float64).reshape(-1, gas.kind.shape[0]),
                  "frames": (np.stack(frames) if frames else np.zeros((0, 1, 1, 3), np.uint8))}
        meta = {"scenario": checkpoint.scenario_echo(scenario), "model": "lattice_gas",
                "gas": {"step": gas.step, "discharged": gas.discharged,
                        "outlet_open": gas.outlet_open}, "loop": loop}
        checkpoint.save(out, arrays, meta)

    if resume:
        arrays, meta = checkpoint.load(out, scenario)
        if meta.get("model") != "lattice_gas" or arrays["moving"].shape != gas.moving.shape:
            raise InputError(f"{str(out / checkpoint.CHECKPOINT)!r} is not a checkpoint of "
                             "this lattice-gas set-up")
        gas.moving[...] = arrays["moving"]
        gas.rest[...] = arrays["rest"]
        gas.flow[...] = arrays["flow"]
        gas.step, gas.discharged = int(meta["gas"]["step"]), int(meta["gas"]["discharged"])
        gas.open_outlet(bool(meta["gas"]["outlet_open"]))
        rows = [tuple(int(v) for v in row) for row in arrays["rows"]]
        density_sum[...] = arrays["density_sum"]
        profiles = list(arrays["profiles"])
        frames = list(arrays["frames"])
        loop.update(meta["loop"])
    started = time.perf_counter()

    def checkpoint_if_due(guard):
        nonlocal started
        started = checkpoint.save_if_due(guard, loop, started, save)

    bar = tqdm(total=total, initial=loop["done"], disable=not progress, unit="step",
               file=sys.stderr)
    with checkpoint.Guard(run.checkpoint_seconds) as guard:
        try:
            # filling: the fill settles with the outlet closed
            while loop["settled"] < setup.settle_steps:
                gas.open_outlet(False)
                chunk = min(50, setup.settle_steps - loop["settled"])
                gas.advance(chunk)
                loop["settled"] += chunk
                checkpoint_if_due(guard)
            if loop["initial"] is None:
                loop["initial"] = gas.total
                gas.open_outlet(setup.setup == "silo")
                rows = [(gas.step, 0, loop["initial"])]
                snapshot(0)
            while loop["done"] < total:
                done = loop["done"]
                chunk = min(record, total - done)
                upcoming = [s for s in snapshots if s > done]
                if upcoming:
                    chunk = min(chunk, upcoming[0] - done)
                feeding = done < total - setup.rest_steps
                if feeding:
                    chunk = min(chunk, total - setup.rest_steps - done)
                loop["discharged"] += gas.advance(chunk, setup.feed if feeding else None,
                                                  setup.feed_rate)
                done += chunk
                loop["done"] = done
                bar.update(chunk)
                occupancy = gas.particles()
                density_sum += occupancy
                inside = int(occupancy.sum())
                rows.append((gas.step, loop["discharged"], inside))
                if setup.setup == "channel":
                    fluid = gas.kind == 0
                    profiles.append(occupancy.sum(axis=1) / np.maximum(fluid.sum(axis=1), 1))
                if run.frames and done % frame_every < chunk:
                    frames.append(_density_frame(gas))
                if done in snapshots:
                    snapshot(done)
                if run.until_empty and inside == 0:
                    break
                checkpoint_if_due(guard)
        finally:
            bar.close()
    wall = loop["wall"] + time.perf_counter() - started
    done, discharged, initial = loop["done"], loop["discharged"], loop["initial"]
    written = loop["written"]
    snapshot(done)
    table = np.array(rows, dtype=np.int64)
    np.savetxt(out / "discharge.csv", table, fmt="%d", delimiter=",",
               header="step,discharged,in_silo", comments="")
    render.save_discharge_plot(out / "discharge.png", table[:, 0], table[:, 1], table[:, 2],
                               title=f"lattice gas ({setup.setup})")
    solid = gas.kind == 1
    render.save_map(out / "flow_rate.png", gas.flow, solid, hexagonal=True)
    render.save_map(out / "density.png", density_sum / max(len(rows) - 1, 1), solid,
                    hexagonal=True, logarithmic=False, top=DENSITY_BLACK)
    np.save(out / "flow_counts.npy", gas.flow)
    from mesolab.silo.runner import grid_description

    grid = grid_description(silo, {"shape": list(gas.kind.shape),
                                   "periodic_vertical": gas.periodic})
    (out / "grid.json").write_text(json.dumps(grid, indent=2))
    if frames:
        render.save_gif(out / "discharge.gif", frames, hexagonal=True)
    sites = int(np.count_nonzero(gas.kind == 0))
    summary = {
        "scenario": scenario.model_dump(), "model": "lattice_gas", "setup": setup.setup,
        "parameters": {name: getattr(gas, name) for name in ("p", "q", "b", "k", "g", "h")},
        "wall_model": "stop" if gas.stop_at_walls else "random",
        "cells": sites, "grid_shape": list(gas.kind.shape),
        "initial": initial, "discharged": int(discharged), "in_silo": gas.total,
        "mass_balance_ok": gas.total + int(discharged) == initial + _fed(setup, done, total),
        "steps": done, "settle_steps": setup.settle_steps, "patterns": written,
    }
    if setup.setup == "silo":
        rate = analysis.discharge_rate(table[:, 0] - table[0, 0], table[:, 1], max(initial, 1))
        summary["discharge_rate_per_step"] = rate["rate"]
        summary["mean_density_per_site"] = float(initial / max(np.count_nonzero(silo.fill), 1))
    if setup.setup == "sandpile":
        summary["repose_angle_deg"] = sandpile_angle(gas)
        summary["fed_particles"] = _fed(setup, done, total)
        summary["feed_rate_per_step"] = setup.feed_rate
        summary["rest_steps_after_feed"] = setup.rest_steps
    if setup.setup == "channel" and profiles:
        profiles = np.array(profiles)
        spacing = silo.cell * math.sqrt(3.0) / 2.0
        spectrum = analysis.density_spectrum(profiles[len(profiles) // 4:], spacing)
        summary["density_variance"] = spectrum["variance"]
        summary["density_spectrum_slope"] = spectrum["slope"]
        summary["density_low_wavenumber_power"] = float(np.mean(spectrum["power"][1:6]))
        series = analysis.density_spectrum(profiles[len(profiles) // 4:].T, record)
        summary["density_frequency_spectrum_slope"] = series["slope"]
        summary["density_low_frequency_power"] = float(np.mean(series["power"][1:6]))
        np.savetxt(out / "density_spectrum.csv",
                   np.column_stack([spectrum["wavenumber"], spectrum["power"]]),
                   delimiter=",", header="wavenumber_per_m,power", comments="")
        picture = render.map_rgb(profiles.T, np.zeros(profiles.T.shape, bool), False)
        render._to_image(picture, False).save(out / "density_waves.png")
    from mesolab.silo.runner import finish

    finish(out, summary, sites * (done + setup.settle_steps), wall)
    return summary


def _fed(setup: GasSetup, steps: int, total: int) -> int:
    if setup.feed is None or setup.feed_rate <= 0:
        return 0
    return int(min(steps, total - setup.rest_steps) * setup.feed_rate)


def sandpile_angle(gas: LatticeGas) -> float:
    """Angle of repose (degrees) of the heap (Fig. A.41).

    The surface height of a column is the number of its sites holding particles at rest
    (the bed packs at one particle per site), not its highest occupied site: particles
    in flight and the feed point would otherwise make the surface spiky and the angle
    depend on the seed. Measure it once the feed has stopped and the heap has come to
    rest (``settle_steps`` of a sandpile run): while particles are still being added the
    heap stands steeper than its angle of repose, the more so the faster the feed
    (with the thesis's straight-down g, ``lattice_gas.FALLING``: 50, 39, 32 degrees at
    0.5, 0.05, 0.02 particles per step, 29.4 degrees once at rest; with the library's
    rule 15 degrees at rest, Fig. A.27 parameters).
    """
    resting = (gas.kind == 0) & (gas.rest > 0)
    height = resting.sum(axis=0)
    return analysis.repose_angle(height, 1.0, math.sqrt(3.0) / 2.0)
