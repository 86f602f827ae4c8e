"""Sect. 5.5 of ``mesolab verify``: non-local strain in one-phase tension (Figs. 5.24-5.25).

:func:`nonlocal_scenario` builds a run, :func:`nonlocal_verdicts` judges the thesis's
three trends (strength, peak strain and ductility grow with l_c) over one lattice or the
medians of several, and :func:`case_nonlocal` is the report case.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mesolab.analysis.curves import ductility, energy_ductility
from mesolab.lattice.verify_runs import run_scenario, seeds_for
from mesolab.lattice.verify_statistics import sign_test


def nonlocal_scenario(size, cell: float, length: float, seed: int = 1) -> dict:
    """Scenario of the non-local case (Sect. 5.5, Figs. 5.24-5.25): one-phase material,
    p = 0.6, local eps_min = 0.0002 (Table 5.2 row 1), uniaxial tension.

    Parameters
    ----------
    size : sequence of 2 floats
        Sides of the specimen, m.
    cell : float
        Grid spacing g, m.
    length : float
        l_c of Eq. 4.21, m; 0 for the local model (no ``[nonlocal]`` table).
    seed : int
        Lattice seed.
    """
    data = {"specimen": {"dimension": 2, "size": list(size), "cell": cell, "seed": seed},
            "material": {"k_l": 1.0, "p": 0.6, "eps_min": 0.0002, "young": 20e9},
            # every 10 steps: the local specimen's drop takes ~200 steps
            "loading": {"test": "tension", "max_strain": 0.003,
                        "stop_at_fraction_of_peak": 0.2},
            "output": {"every": 10, "vtk_every": 0}}
    if length > 0:
        data["nonlocal"] = {"length": length}
    return data


def nonlocal_verdicts(factors: tuple[int, ...], strength: dict, strain: dict,
                      duct: dict) -> dict:
    """The non-local case's checks from its runs, over one lattice or several.

    Parameters
    ----------
    factors : l_c / g of the runs, ascending (the first is 0, the local model).
    strength, strain, duct : per factor, each lattice's peak stress (Pa), strain at the
        peak and post- over pre-peak energy (Sect. 5.1's ductility), in lattice order.

    Returns
    -------
    dict with ``checks`` (label, passed), each judged on the lattice medians of the
    largest l_c against the local model, and ``summary``: a report row with the medians,
    on how many lattices each measure grows, and a one-sided sign test for each (the
    per-lattice ductility of a snapping specimen jumps by decades, so a mean would
    mislead).
    """
    first, last = factors[0], factors[-1]
    n = len(strength[first])
    measures = (("strength", strength), ("peak strain", strain), ("ductility", duct))
    grows = {name: sum(b > a for a, b in zip(values[first], values[last], strict=True))
             for name, values in measures}
    over = "" if n == 1 else f"; medians over {n} lattices"
    checks = [(f"{name} grows with l_c (Sect. 5.5{over}"
               + ("" if n == 1 else f", {grows[name]} of {n} lattices") + ")",
               bool(np.median(values[last]) > np.median(values[first])))
              for name, values in measures]
    sign = {name: sign_test(grows[name], n) for name, _ in measures}
    median = {name: [float(np.median(values[f])) for f in factors] for name, values in measures}
    summary = (f"medians over {n} lattices, l_c = {' / '.join(f'{f} g' for f in factors)}: "
               f"peak {' / '.join(f'{v / 1e6:.2f}' for v in median['strength'])} MPa, strain "
               f"at peak {' / '.join(f'{v:.2e}' for v in median['peak strain'])}, ductility "
               f"{' / '.join(f'{v:.3f}' for v in median['ductility'])}; from l_c = 0 to "
               f"{last} g the "
               + ", the ".join(f"{name} grows on {grows[name]} of {n} lattices (one-sided "
                               f"sign test p = {sign[name]:.2f})" for name, _ in measures)
               + ("; above 0.05 these lattices do not resolve that trend (more: --seeds N)"
                  if max(sign.values()) > 0.05 else ""))
    return {"checks": checks, "summary": summary}


def case_nonlocal(out: Path, quick: bool) -> dict:
    """Sect. 5.5 (Figs. 5.24-5.25): one-phase tension at l_c = 0, g, 2 g (and 3 g in full).

    One lattice (seed 1) by default; ``--seeds N`` runs lattices 1..N and judges the
    lattice medians, with the number of lattices on which each measure grows.
    """
    # Sect. 5.5 is one-phase material: p = 0.6, local eps_min = 0.0002 (Table 5.2 row 1),
    # l_c = 0, g, 2g, 3g. In three-phase concrete the average mixes bond beams (eps_min
    # 0.0005) with stiff aggregate and matrix beams, which lifts the bond's threshold,
    # spreads the damage and turns the curve into a rising plateau cut off by
    # max_strain, with no softening branch to measure.
    size, cell = ((0.05, 0.05), 0.002) if quick else ((0.1, 0.1), 0.002)
    factors = (0, 1, 2) if quick else (0, 1, 2, 3)
    lengths = tuple(f * cell for f in factors)
    seeds = seeds_for((1,))
    strength, strain, duct = ({f: [] for f in factors} for _ in range(3))
    rows, plot = [], []
    for seed in seeds:
        # seed 1 keeps the folder names it had before --seeds (its runs are read back)
        tag = "" if seed == 1 else f"_seed{seed}"
        named = "" if len(seeds) == 1 else f", lattice {seed}"
        runs = [run_scenario(nonlocal_scenario(size, cell, lc, seed),
                             out / f"lc_{lc * 1e3:.1f}mm{tag}") for lc in lengths]
        for f, lc, r in zip(factors, lengths, runs, strict=True):
            strength[f].append(r["peak_stress"])
            strain[f].append(r["strain_at_peak"])
            duct[f].append(energy_ductility(r))
            rows.append(f"l_c = {f} g = {lc * 1e3:.1f} mm{named}: peak "
                        f"{r['peak_stress'] / 1e6:.2f} MPa, strain at peak "
                        f"{r['strain_at_peak']:.2e}, ductility (Sect. 5.1: post/pre-peak "
                        f"energy) {duct[f][-1]:.3f} (strain at half the peak after it / "
                        f"strain at peak {ductility(r):.3f}), stop: {r['stop_reason']}")
        if seed == seeds[0]:
            plot = [(f"l_c {lc * 1e3:.1f} mm{named}", r) for lc, r in zip(lengths, runs,
                                                                          strict=True)]
    verdict = nonlocal_verdicts(factors, strength, strain, duct)
    if len(seeds) > 1:
        rows.append(verdict["summary"])
    return {"title": "Non-local strain, one-phase material (Sect. 4.6, 5.5)",
            "thesis": "strength, peak strain and ductility grow with l_c (10 x 10 cm, "
                      "p = 0.6, local eps_min = 0.0002, l_c = 0, g, 2g, 3g)",
            "rows": rows, "checks": verdict["checks"], "plot": plot}
