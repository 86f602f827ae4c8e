"""Non-local strain (Eq. 4.20): cost per evaluation and per run, with and without the
block bounds that skip beams which cannot break (a script, not a test).

    python benchmarks/bench_nonlocal.py            # everything below (about 10 minutes)
    python benchmarks/bench_nonlocal.py --quick    # the kernel figures only

Prints, for this machine:

1. for the 2D 10 x 10 cm lattice at g = 1 mm and l_c = 1, 2, 4 mm: neighbour pairs per
   beam, bytes per beam of the lists, build time, and seconds per evaluation of every
   beam's Eq. 4.20 (``nonlocal_strain``), i.e. neighbour terms per second, on 1 and all
   threads; then ``removal_criterion`` with every beam's block bounds inside its limits
   (all skipped), with every beam on a limit (none skipped: the bounds' overhead), and
   with the blocks bounding nothing but each beam's memo everything;
2. the one-phase 5 x 5 cm tension of ``mesolab verify``'s non-local case (g = 2 mm,
   l_c = 2 g and 3 g, the thesis's 3 l_c cut-off) run to failure with the skipping on
   and off: steps, wall time and whether the two runs agree bit for bit.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from functools import partial
from pathlib import Path

import numba
import numpy as np

from mesolab.lattice import _kernels_nonlocal
from mesolab.lattice.bench import lattice_case
from mesolab.lattice.nonlocal_ import build_blocks, build_memo, build_neighbours, nonlocal_strain
from mesolab.lattice.runner import LatticeRun
from mesolab.lattice.scenario import parse_scenario

ROOT = Path(__file__).resolve().parents[1]


def _best(function, repeats: int) -> float:
    """Least wall time of ``repeats`` calls, s (after one untimed call that compiles)."""
    function()
    best = np.inf
    for _ in range(repeats):
        started = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - started)
    return best


def kernel_figures(length_scale: float) -> dict:
    lattice, _ = lattice_case(2, (0.1, 0.1), 0.001, np.float64)
    s = lattice.state
    centres = 0.5 * (s.position[s.node_a] + s.position[s.node_b])
    started = time.perf_counter()
    neighbours = build_neighbours(centres, s.initial_length, length_scale)
    blocks = build_blocks(centres, neighbours)
    build = time.perf_counter() - started
    pairs = len(neighbours.indices)
    rng = np.random.default_rng(1)
    strain = rng.normal(1e-4, 2e-5, s.n_beams)
    alive = np.ones(s.n_beams, bool)
    out = np.empty(s.n_beams)
    phase = np.zeros(s.n_beams, np.int64)
    result = {"length_scale_m": length_scale, "beams": s.n_beams,
              "pairs_per_beam": pairs / s.n_beams,
              "list_bytes_per_beam": (neighbours.indptr.nbytes + neighbours.indices.nbytes
                                      + neighbours.weight.nbytes) / s.n_beams,
              "build_s": build}
    previous = numba.get_num_threads()
    try:
        for threads in sorted({1, numba.config.NUMBA_NUM_THREADS}):
            numba.set_num_threads(threads)
            exact = _best(lambda: nonlocal_strain(strain, s.direction, alive, neighbours,
                                                  out), 5)
            result[f"exact_s_{threads}t"] = exact
            result[f"pair_terms_per_second_{threads}t"] = pairs / exact
            memo = build_memo(alive, 2, blocks)

            def criterion(values, eps_min, eps_max, snapshot, memo=memo):
                if snapshot:
                    # a snapshot call: the memo bounds nothing
                    memo.control[_kernels_nonlocal.CONTROL_REFRESH] = 1.0
                _kernels_nonlocal.removal_criterion(
                    values, s.direction, alive, s.initial_length, neighbours.indptr,
                    neighbours.indices, neighbours.weight, phase, eps_min, eps_max,
                    *blocks.kernel_args(), *memo.kernel_args(), out)

            unlimited = np.array([np.inf])
            result[f"all_skipped_s_{threads}t"] = _best(
                partial(criterion, strain, np.array([1e-3]), unlimited, True), 5)
            result[f"none_skipped_s_{threads}t"] = _best(
                partial(criterion, strain, np.array([-np.inf]), unlimited, True), 5)
            # the memo: the blocks bound (almost) nothing (strains 1e-4 +- 2e-5, the
            # limit 2.5 standard deviations up, reached in nearly every block ring), the
            # strains have moved by 1e-7 since the snapshot, which the memos allow for
            limit = np.array([1.5e-4])
            criterion(strain, limit, unlimited, True)
            result[f"blocks_summed_share_{threads}t"] = memo.summed_last / s.n_beams
            result[f"memo_skipped_s_{threads}t"] = _best(
                partial(criterion, strain + 1e-7, limit, unlimited, False), 5)
            result[f"memo_summed_share_{threads}t"] = memo.summed_last / s.n_beams
    finally:
        numba.set_num_threads(previous)
    return result


def run_figures(factor: float) -> dict:
    """verify's one-phase non-local tension (quick size) to failure, skipping on and off."""
    data = {"specimen": {"dimension": 2, "size": [0.05, 0.05], "cell": 0.002, "seed": 1},
            "material": {"k_l": 1.0, "p": 0.6, "eps_min": 0.0002, "young": 20e9},
            "loading": {"test": "tension", "max_strain": 0.003,
                        "stop_at_fraction_of_peak": 0.2},
            "nonlocal": {"length": factor * 0.002},
            "output": {"every": 50, "vtk_every": 0, "checkpoint_seconds": 3600}}
    result = {"length_scale_m": factor * 0.002}
    states = []
    for skip in (True, False):
        with tempfile.TemporaryDirectory() as folder:
            run = LatticeRun(parse_scenario(data), Path(folder), quiet=True)
            run.lattice.skip_nonlocal(skip)
            summary = run.run()
            states.append(run.state)
        key = "skip" if skip else "exact"
        result[f"{key}_steps"] = summary["steps"]
        result[f"{key}_wall_s"] = summary["wall_time_s"]
        result[f"{key}_peak_mpa"] = summary["peak_stress"] / 1e6
    result["bit_identical"] = bool(
        np.array_equal(states[0].broken_step, states[1].broken_step)
        and np.array_equal(states[0].position, states[1].position))
    result["speed_up"] = result["exact_wall_s"] / result["skip_wall_s"]
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    print(f"threads available: {numba.config.NUMBA_NUM_THREADS}; python {sys.version.split()[0]}")
    results = {"kernel": [], "runs": []}
    for length_scale in (0.001, 0.002, 0.004):
        r = kernel_figures(length_scale)
        results["kernel"].append(r)
        print(f"2D 10 x 10 cm, g = 1 mm, l_c = {length_scale * 1e3:g} mm: {r['beams']} beams, "
              f"{r['pairs_per_beam']:.0f} pairs/beam, {r['list_bytes_per_beam']:.0f} bytes/beam, "
              f"build {r['build_s']:.2f} s")
        for threads in sorted({1, numba.config.NUMBA_NUM_THREADS}):
            print(f"   {threads} thread(s): Eq. 4.20 {r[f'exact_s_{threads}t'] * 1e3:.1f} ms "
                  f"({r[f'pair_terms_per_second_{threads}t'] / 1e6:.0f} M terms/s); with "
                  f"bounds: all skipped {r[f'all_skipped_s_{threads}t'] * 1e3:.2f} ms, none "
                  f"skipped {r[f'none_skipped_s_{threads}t'] * 1e3:.1f} ms; bounded by the "
                  f"memo {r[f'memo_skipped_s_{threads}t'] * 1e3:.2f} ms "
                  f"({r[f'memo_summed_share_{threads}t']:.1%} summed; the blocks alone: "
                  f"{r[f'blocks_summed_share_{threads}t']:.1%})")
    if not args.quick:
        for factor in (2.0, 3.0):
            r = run_figures(factor)
            results["runs"].append(r)
            print(f"5 x 5 cm one-phase tension, g = 2 mm, l_c = {factor:g} g: skipping "
                  f"{r['skip_steps']} steps in {r['skip_wall_s']:.1f} s, every beam summed "
                  f"{r['exact_steps']} steps in {r['exact_wall_s']:.1f} s ({r['speed_up']:.2f}x); "
                  f"peak {r['skip_peak_mpa']:.3f} / {r['exact_peak_mpa']:.3f} MPa; "
                  f"bit-identical: {r['bit_identical']}")
    path = ROOT / "benchmarks" / "last_nonlocal_results.json"
    path.write_text(json.dumps(results, indent=1))
    print(f"written {path}")


if __name__ == "__main__":
    main()
