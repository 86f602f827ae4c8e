"""Lattice throughput, memory and time to failure (a script, not a test).

    python benchmarks/bench_lattice.py            # everything below (about 15 minutes)
    python benchmarks/bench_lattice.py --quick    # throughput and memory only

Prints, for this machine:

1. beam + spring updates per second and bytes per beam (springs included) for the 2D
   10 x 10 cm specimen at g = 1 mm and the 3D 10 cm cube at g = 3.3 mm, 1 and 2 threads;
2. the 2D one-phase notched tension test (examples/tension_2d.toml) run to failure;
3. a 3D 5 cm cube at 3.3 mm in extension run to failure, and from its step count and the
   10 cm cube's step time the projected time of the thesis's 10 cm / 3.3 mm case
   (thesis: 14 h, 1.7 GB) and of its "impossible" 10 cm / 1 mm cube (40 GB, 27 days);
4. float32 against float64 on a 2D notched tension test: the effect on the results.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import numba

from mesolab.lattice.bench import _print, lattice_figures
from mesolab.lattice.runner import LatticeRun
from mesolab.lattice.scenario import load_scenario, parse_scenario

ROOT = Path(__file__).resolve().parents[1]


def run_to_failure(scenario, label: str) -> dict:
    with tempfile.TemporaryDirectory() as folder:
        run = LatticeRun(scenario, Path(folder), quiet=True)
        started = time.perf_counter()
        summary = run.run()
        summary["total_wall_s"] = time.perf_counter() - started
    print(f"{label}: {summary['steps']} steps to '{summary['stop_reason']}' in "
          f"{summary['wall_time_s']:.1f} s; peak {summary['peak_stress'] / 1e6:.3f} MPa at "
          f"strain {summary['strain_at_peak']:.3g}, {summary['broken_beams']} beams removed, "
          f"{summary['bytes_per_beam']:.0f} bytes/beam")
    return summary


def cube_scenario(size: float, cell: float, precision: str = "float64"):
    return parse_scenario({
        "specimen": {"dimension": 3, "size": [size] * 3, "cell": cell, "seed": 1,
                     "precision": precision},
        "material": {"k_l": 1.0, "p": 0.6, "p_compression": 0.2, "k_t": 0.6,
                     "eps_min": 0.0002, "young": 20e9},
        "loading": {"test": "tension", "edges": "smooth", "max_strain": 0.001,
                    "stop_at_fraction_of_peak": 0.2},
        "output": {"every": 100, "vtk_every": 0, "checkpoint_seconds": 600},
    })


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    print(f"threads available: {numba.config.NUMBA_NUM_THREADS}; python {sys.version.split()[0]}")
    results = {}
    results["2d"] = lattice_figures(2, (0.1, 0.1), 0.001, 500)
    _print(results["2d"])
    results["3d"] = lattice_figures(3, (0.1, 0.1, 0.1), 0.0033, 10)
    _print(results["3d"])
    if args.quick:
        return
    results["2d_run"] = run_to_failure(load_scenario(ROOT / "examples" / "tension_2d.toml"),
                                       "2D 10x10 cm, g 1 mm, notched tension to failure")
    small = run_to_failure(cube_scenario(0.05, 0.0033), "3D 5 cm cube, g 3.3 mm, to failure")
    results["3d_5cm_run"] = small
    # same strain path on a cube twice as large at the same g: twice the steps
    per_step = results["3d"]["seconds_per_step_2t"]
    projected = 2 * small["steps"] * per_step
    print(f"projected 10 cm cube at 3.3 mm ({results['3d']['beams']} beams): "
          f"{2 * small['steps']} steps x {per_step:.3f} s = {projected / 60:.1f} min, "
          f"{results['3d']['bytes_per_beam'] * results['3d']['beams'] / 1e6:.0f} MB of state "
          "(thesis: 14 h, 1.7 GB)")
    scale = (0.0033 / 0.001) ** 3
    beams_1mm = results["3d"]["beams"] * scale
    springs_1mm = results["3d"]["springs"] * scale
    spring_rate = results["3d"]["spring_updates_per_second_2t"]
    steps_1mm = 2 * small["steps"] * 0.0033 / 0.001  # t = g eps_min / 500: steps ~ L / g
    seconds_1mm = steps_1mm * springs_1mm * (1 + results["3d"]["beams"] / results["3d"]["springs"]) / spring_rate
    print(f"projected 10 cm cube at 1 mm: {beams_1mm / 1e6:.1f} M beams, "
          f"{results['3d']['bytes_per_beam'] * beams_1mm / 1e9:.1f} GB, {steps_1mm:.0f} steps, "
          f"{seconds_1mm / 86400:.1f} days on 2 cores (thesis: 40 GB, 27 days)")
    results["projection"] = {"minutes_10cm_3_3mm": projected / 60,
                             "gb_10cm_1mm": results["3d"]["bytes_per_beam"] * beams_1mm / 1e9,
                             "days_10cm_1mm": seconds_1mm / 86400}
    notched = load_scenario(ROOT / "examples" / "tension_2d.toml").model_dump(
        by_alias=True, exclude_none=True)
    notched["specimen"]["size"] = [0.05, 0.05]
    notched["specimen"]["notches"] = [{"x": 0.0, "y": 0.025, "width": 0.002, "depth": 0.003}]
    for precision in ("float64", "float32"):
        notched["specimen"]["precision"] = precision
        results[f"precision_{precision}"] = run_to_failure(
            parse_scenario(notched), f"2D 5x5 cm notched tension, {precision}")
    a, b = results["precision_float64"], results["precision_float32"]
    print(f"float32 vs float64: peak stress {100 * (b['peak_stress'] / a['peak_stress'] - 1):+.2f} %, "
          f"strain at peak {100 * (b['strain_at_peak'] / a['strain_at_peak'] - 1):+.2f} %, "
          f"broken beams {b['broken_beams']} vs {a['broken_beams']}, "
          f"memory {b['bytes_per_beam']:.0f} vs {a['bytes_per_beam']:.0f} bytes/beam")
    out = ROOT / "benchmarks" / "last_lattice_results.json"
    for value in results.values():
        value.pop("scenario", None)
    out.write_text(json.dumps(results, indent=1, default=float))
    print(f"written {out}")


if __name__ == "__main__":
    main()
