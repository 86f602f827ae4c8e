"""Sect. 5.2 in ``mesolab verify``: aggregates without an interface zone.

Table 5.4's two-phase material (matrix and aggregate, no bond phase) in uniaxial
tension beside its matrix alone, on the same lattice. The thesis's statements:

* Sect. 5.2 (Figs. 5.15-5.16, 50 %, d50 = 3.5 mm): "the presence of only aggregates
  (without interfacial zone) does not significantly affect the load-displacement curve
  which remains still too brittle [...], and is very similar to results with one-phase
  material";
* Sect. 5.9: "If no bond phase is included, the material strength and material
  ductility do not depend on the particle density".

"Not significantly" is read as a seed-mean strength within :data:`SIMILAR_STRENGTH` of
the matrix's; "do not depend on the density" as 25 % and 50 % strength means that differ
by less than twice their combined standard error, the difference shown beside it, and
the three-phase contrast (the same densities with a bond phase, ``tension_density``)
is in that case's section.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mesolab.analysis.curves import energy_ductility
from mesolab.lattice.verify_runs import run_scenario, seeds_for
from mesolab.lattice.verify_statistics import difference, mean_error

#: Table 5.4's matrix, the one-phase material it is compared with (k_t: 2D, unused)
MATRIX = {"k_l": 0.1, "p": 0.6, "eps_min": 0.002, "young": 20e9}
FRACTIONS = (0.25, 0.5)
#: "does not significantly affect": seed-mean strengths within this fraction
SIMILAR_STRENGTH = 0.2


def two_phase(size: float, cell: float, fraction: float | None, seed: int) -> dict:
    """Table 5.4's two-phase specimen (Fig. 5.17's 2-8 mm grading), or with ``fraction``
    None its matrix alone, in uniaxial tension; the lattice is the same for one seed."""
    data = {"specimen": {"dimension": 2, "size": [size, size], "cell": cell, "seed": seed},
            "loading": {"test": "tension", "max_strain": 0.004,
                        "stop_at_fraction_of_peak": 0.2},
            "output": {"every": 100, "vtk_every": 0}}
    if fraction is None:
        data["material"] = dict(MATRIX)
    else:
        data["phases"] = {"preset": "two-phase"}
        data["aggregates"] = {"grading": "fig5.17", "fraction": fraction, "d_min": 0.002,
                              "d_max": 0.008, "seed": seed}
    return data


def case_two_phase(out: Path, quick: bool) -> dict:
    # quick: 5 cm, g = 2 mm, three seeds; full: 10 cm, g = 1 mm, two (the thesis: 200 mm)
    size, cell, seeds = (0.05, 0.002, (1, 2, 3)) if quick else (0.1, 0.001, (1, 2))
    seeds = seeds_for(seeds)
    sets = {"matrix": None, **{f"{f:.0%}": f for f in FRACTIONS}}
    runs = {name: [run_scenario(two_phase(size, cell, f, seed),
                                out / name.replace("%", "pct") / f"seed_{seed}")
                   for seed in seeds] for name, f in sets.items()}
    strength = {name: [r["peak_stress"] for r in rs] for name, rs in runs.items()}
    duct = {name: [energy_ductility(r) for r in rs] for name, rs in runs.items()}
    rows = []
    for name, rs in runs.items():
        mean, error = mean_error(strength[name])
        rows.append(f"{'matrix alone (Table 5.4)' if name == 'matrix' else name + ' aggregate'}"
                    f": peak {mean / 1e6:.2f} +- {error / 1e6:.2f} MPa over {len(rs)} seeds "
                    f"(strain at peak {np.mean([r['strain_at_peak'] for r in rs]):.2e}), "
                    f"median ductility (post/pre-peak energy) "
                    f"{np.nanmedian(duct[name]):.3f}")
    matrix_mean = mean_error(strength["matrix"])[0]
    dense = mean_error(strength["50%"])[0]
    low, high = strength["25%"], strength["50%"]
    (_, low_error), (_, high_error) = mean_error(low), mean_error(high)
    apart = abs(np.mean(low) - np.mean(high))
    checks = [
        (f"aggregates without an interface do not significantly affect the strength: 50 % "
         f"within {SIMILAR_STRENGTH:.0%} of the matrix alone (Sect. 5.2, Figs. 5.15-5.16; "
         f"{dense / matrix_mean:.2f} of it)",
         abs(dense / matrix_mean - 1.0) <= SIMILAR_STRENGTH),
        (f"without a bond phase the strength does not depend on the density: 25 % and 50 % "
         f"within twice their standard error (Sect. 5.9; 25 minus 50 %: "
         f"{difference(low, high, 1e6, 'MPa')})",
         bool(apart < 2.0 * np.hypot(low_error, high_error))),
    ]
    return {"title": "Tension without an interface zone, two-phase (Sect. 5.2)",
            "thesis": "aggregates alone (Table 5.4, 50 %) do not significantly affect the "
                      "load-displacement curve, which stays as brittle as the one-phase "
                      "material's; without a bond phase strength and ductility do not "
                      "depend on the particle density (Sect. 5.9)",
            "rows": rows, "checks": checks,
            "plot": [(("matrix alone" if name == "matrix" else f"{name} aggregate")
                      + f", seed {seeds[0]}", rs[0]) for name, rs in runs.items()]}
