"""Points of interest per second of both DIC methods on a 2000x1000 px synthetic image.

Run: ``.venv/bin/python benchmarks/bench_dic.py [--threads N] [--step N] [--subset N]``.
Not a test: it prints figures for this machine. The deformed image is a rendered
(exact) uniform strain of 0.002 plus a translation of (3.3, -1.7) px on a 4 px speckle.
Compilation is done on a small image first and not counted.
"""

from __future__ import annotations

import argparse
import os
import time

import numba
import numpy as np

from mesolab.dic import synthetic
from mesolab.dic.correlate import correlate_thesis
from mesolab.dic.grid import make_grid
from mesolab.dic.icgn import PreparedReference, correlate_icgn


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--threads", type=int, default=None)
    parser.add_argument("--subset", type=int, default=31)
    parser.add_argument("--step", type=int, default=5, help="IC-GN grid step (px)")
    parser.add_argument("--thesis-step", type=int, default=20, help="thesis grid step (px)")
    args = parser.parse_args()
    if args.threads:
        numba.set_num_threads(args.threads)
    shape = (1000, 2000)
    start = time.perf_counter()
    pattern = synthetic.SpecklePattern(shape, size=4.0, seed=5)
    reference = synthetic.render(pattern, shape, supersample=2)
    field = synthetic.uniform_strain(0.002, -0.0006, 0.0, (1000.0, 500.0))
    deformed = synthetic.render(pattern, shape, lambda x, y: tuple(
        a + b for a, b in zip(field(x, y), (3.3, -1.7), strict=True)), supersample=2)
    print(f"images rendered in {time.perf_counter() - start:.1f} s "
          f"({shape[1]}x{shape[0]} px, 4 px speckle)")
    # Warm-up: compile every kernel on a small crop.
    small = make_grid((200, 200), args.subset, 10)
    correlate_icgn(reference[:200, :200], deformed[:200, :200], small)
    correlate_thesis(reference[:200, :200], deformed[:200, :200], small)

    print(f"machine: {os.cpu_count()} cores, numba threads {numba.get_num_threads()}")
    prepared = PreparedReference(reference)

    def icgn_sequence(ref, image, grid):
        # In a sequence the reference's gradients are prepared once, not per image.
        return correlate_icgn(prepared, image, grid)

    for name, step, run in (("icgn", args.step, correlate_icgn),
                            ("icgn (reference prepared once, as in a sequence)", args.step,
                             icgn_sequence),
                            ("thesis", args.thesis_step, correlate_thesis)):
        grid = make_grid(shape, args.subset, step)
        start = time.perf_counter()
        result = run(reference, deformed, grid)
        seconds = time.perf_counter() - start
        n = result.flags.size
        ok = result.valid()
        err = np.nanstd(result.u[ok] - (3.3 + 0.002 * (result.x[ok] - 1000.0)))
        print(f"{name:6s} subset {args.subset} px, step {step} px: {n} points in "
              f"{seconds:.2f} s = {n / seconds:,.0f} points/s; good {ok.mean():.1%}; "
              f"u error std {err:.4f} px")


if __name__ == "__main__":
    main()
