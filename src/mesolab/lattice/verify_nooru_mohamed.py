"""Nooru-Mohamed path 4c of ``mesolab verify`` (Sect. 5.1, Fig. 5.11), beside the thesis.

The double-notched one-phase prism with p = 0.6 and 0.001: each p first finds its shear
capacity F_s,max at F_T = 0, then path 4c holds :data:`NM_4C_FRACTION` of it while the
prism is pulled; :func:`mesolab.analysis.cracks.crack_spread` measures the cracks'
inclination and curvature.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mesolab.analysis.cracks import crack_spread
from mesolab.lattice.verify_runs import run_scenario, seeds_for
from mesolab.lattice.verify_statistics import difference

#: Path 4c holds the shear at F_s,max, the largest shear force the specimen sustains
#: without tension (Sect. 5.1: 27.38 kN = F_s,max for the 200 x 50 mm concrete prism).
#: The model's own capacity is measured first: mesolab's strengths are 4-5x the
#: thesis's (docs/lattice.md), so 27.38 kN x side / 0.2 m held only 0.11-0.21 of the
#: model's first-failure shear (100 and 50 mm sides) and the cracks came out along the
#: notch line for both p. 0.6 (chosen when the capacity run still stopped at its first
#: broken beam and the top was held, not at F_T = 0; at 0.9 the then glued-bottom p =
#: 0.001 prism failed at its bottom-left corner under the held shear). Since F_T = 0 and
#: the capacity run goes to the shear peak, F_s,max is 0.97-1.18 (p = 0.6) and 0.87-0.89
#: (p = 0.001) of the former first-failure value (100 mm, seeds 1-2); 0.6 is kept. At 0.9
#: (100 mm, seeds 1-2) the p = 0.6 cracks incline by 40-56 deg, and the p = 0.001
#: prism also cracks inclined, partly away from the tips: Fig. 5.11 a's horizontal
#: crack needs the lower fraction.
NM_4C_FRACTION = 0.6
#: shear target of the capacity run: far above any capacity (the ramp never ends)
NM_NO_TARGET = 1e12


def nooru_mohamed(side, cell, p, eps_min, seed=1, shear_force=None):
    """Scenario of the Nooru-Mohamed prism (one-phase material, Sect. 5.1).

    ``shear_force`` (N) is the held shear of path 4c; ``None`` gives the capacity run:
    the shear ramp (one increment per step, F_T = 0) goes on until the shear force has
    stayed below 0.8 of its maximum over the runner's stop window (its
    ``shear_failure_before_target``), and that maximum (``shear_force_max``) is F_s,max.
    """
    target = NM_NO_TARGET if shear_force is None else float(shear_force)
    return {
        "specimen": {"dimension": 2, "cell": cell, "seed": seed},
        "material": {"p": p, "eps_min": eps_min},
        "loading": {"test": "nooru_mohamed", "path": "4c", "depth": side,
                    "notch_depth": 0.125 * side, "thickness": 0.05,
                    "shear_force": target, "max_strain": 0.004,
                    "stop_at_fraction_of_peak": 0.1},
        "output": {"every": 20, "vtk_every": 0},
    }


def case_nooru_mohamed(out: Path, quick: bool) -> dict:
    """Path 4c for p = 0.6 and 0.001 (eps_min = 0.002 for both, so that only p changes).

    Each p first runs shear alone at F_T = 0 (``nooru_mohamed(..., shear_force=None)``)
    to its peak, F_s,max; the 4c run then raises the shear to NM_4C_FRACTION of it at
    F_T = 0, holds it and pulls under displacement control through the softening, to
    0.1 of the tension peak. The crack shape is measured by :func:`crack_spread`:
    inclination from the tips (checked: p = 0.6 more inclined than p = 0.001) and
    curvature (``turn``, ``bend``: reported, not checked, as the thesis gives no number
    and the measure scatters by +-10 deg between seeds at this size). One lattice (seed
    1) by default; ``--seeds N`` runs lattices 1..N and compares the mean inclinations.
    """
    side, cell = (0.1, 0.0025) if quick else (0.2, 0.0025)
    notch = 0.125 * side
    seeds = seeds_for((1,))
    rows, angles = [], {0.6: [], 0.001: []}
    for seed in seeds:
        # seed 1 keeps the folder names it had before --seeds (its runs are read back)
        tag = "" if seed == 1 else f"_seed{seed}"
        for p in (0.6, 0.001):
            capacity = run_scenario(nooru_mohamed(side, cell, p, 0.002, seed=seed),
                                    out / f"p{p}_shear{tag}")
            f_s = capacity["shear_force_max"]
            r = run_scenario(nooru_mohamed(side, cell, p, 0.002, seed=seed,
                                           shear_force=NM_4C_FRACTION * f_s),
                             out / f"p{p}{tag}")
            m = crack_spread(Path(r["_out"]), side, notch, cell)
            angles[p].append(m["angle"])
            rows.append(_nooru_mohamed_row(p, seed, f_s, capacity, r, m))
    if len(seeds) > 1:
        rows += [f"p = {p}: mean inclination over lattices 1-{len(seeds)} "
                 f"{np.mean(angles[p]):.0f} deg ({', '.join(f'{a:.0f}' for a in angles[p])})"
                 for p in (0.6, 0.001)]
    checks = [("p = 0.6 cracks incline more from the notch line than p = 0.001 (Fig. 5.11"
               + (f"; means over {len(seeds)} lattices, "
                  f"{difference(angles[0.6], angles[0.001], 1.0, 'deg', 0)}"
                  if len(seeds) > 1 else "") + ")",
               bool(np.mean(angles[0.6]) > np.mean(angles[0.001])))]
    return {"title": "Nooru-Mohamed path 4c (Sect. 5.1, Fig. 5.11)",
            "thesis": "curved cracks with p = 0.6 and eps_min = 0.002, horizontal cracks "
                      "with p = 0.001 (there with eps_min = 0.0002; here 0.002 for both); "
                      "4c: shear raised at F_T = 0 to F_s,max (27.38 kN for the 200 x 50 "
                      "mm prism), held while tension is applied under displacement "
                      "control; curvature reported, not checked",
            "rows": rows, "checks": checks}


def _nooru_mohamed_row(p: float, seed: int, f_s: float, capacity: dict, r: dict,
                       m: dict) -> str:
    """One 4c run's report row: the held shear, the tension peak and its cracks."""
    return (f"p = {p}{'' if seed == 1 else f', lattice {seed}'}: shear alone (F_T = 0) "
            f"peaks at F_s,max = {f_s / 1e3:.1f} kN "
                    f"({capacity['stop_reason']}); 4c holds "
            f"{r['shear_force_held_mean'] / 1e3:.1f} kN up to the tension peak "
            f"(target {r['shear_force_target'] / 1e3:.1f} kN, {r['control_phase']}; "
            f"F_T while shearing {r['shear_phase_tension_force_mean'] / 1e3:.2f} kN), "
            f"peak tension {r['peak_force'] / 1e3:.1f} kN; macro-cracks "
            f"{m['macro']} of {m['broken']} broken beams, inclination from the "
            f"tips (shear sense) left {m['angle_left']:.0f} deg, right "
            f"{m['angle_right']:.0f} deg, both {m['angle']:.0f} deg, RMS offset "
            f"{m['offset']:.3f} side (all broken beams: {m['rms_all']:.3f}); "
            f"curvature (far - near half) left {m['turn_left']:.0f} deg, right "
            f"{m['turn_right']:.0f} deg (quadratic: {m['bend_left']:.0f}, "
            f"{m['bend_right']:.0f}); stop: {r['stop_reason']}")
