"""Sect. 5.1's simple shear (Fig. 5.7) in ``mesolab verify``.

Table 5.1's one-phase material (k_l = 1, eps_min = 0.0002, E = 20 GPa) in simple shear:
the bottom face held, the top face moved along x; with rough edges the top face is
imposed whole, with smooth edges only along x (it may rise). Fig. 5.7: (a) p = 0.6,
smooth edges; (b) p = 0.6, rough edges; (c) p = 0.01 (edges not given: taken rough, so
that (c) differs from (b) by p alone). The thesis: "The main cracks are created in the
direction perpendicular to the normal stress. The results show that the inclination
angle of fracture due to shearing becomes more steep with increasing p (decreasing
Poisson's ratio), and decreases in the case of smooth edges. In the case of smooth
edges, more pronounced cracks are created."

The inclination of the fracture is read as the main axis of the removed beams' centres
in the band 0.15-0.85 of the height (the beams at the loaded faces left out), degrees
from the horizontal folded to 0-90 (:func:`crack_inclination`); the checks compare
lattice means. Every run stops at 0.2 of its peak or at a shear strain of 2 eps_min
(rough edges do not soften), so the settings are compared at one imposed strain at
most. Reported beside it: the removed beams' own mean angle from the
horizontal, their number and Sect. 5.1's post- over pre-peak energy.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from mesolab.analysis.cracks import main_axis_angle
from mesolab.analysis.curves import energy_ductility
from mesolab.lattice.scenario import S_CRITICAL
from mesolab.lattice.verify_calibration import EPS_MIN, broken_inclination, read_broken
from mesolab.lattice.verify_runs import run_scenario, seeds_for
from mesolab.lattice.verify_statistics import difference, finite_median, mean_error

#: Fig. 5.7 (a)-(c): p and edges
SHEAR_CASES = {"a": (0.6, "smooth"), "b": (0.6, "rough"), "c": (0.01, "rough")}
#: the band of the height whose removed beams make the crack (the faces' rows left out)
INNER_BAND = (0.15, 0.85)
#: fewer removed beams than this in the band: no crack to read an inclination from
MIN_CRACK_BEAMS = 5
#: every run stops here if not at 0.2 of its peak before: with rough edges the specimen
#: does not soften (after its first cracks, at 2-2.4e-4 on a 5 cm square at p = 0.6,
#: the struts between them carry a rising load), so the settings are compared at one
#: imposed shear strain, 2 eps_min
MAX_SHEAR_STRAIN = 2 * EPS_MIN


def shear_scenario(size: float, cell: float, p: float, edges: str, seed: int) -> dict:
    """Table 5.1's one-phase square of side ``size`` (m) in simple shear, Eq. 4.26's
    increment, to 0.2 of the peak or a shear strain of :data:`MAX_SHEAR_STRAIN`."""
    # Eq. 4.26's auto step (S_critical = 500), to size max_steps by the strain limit
    steps = MAX_SHEAR_STRAIN * size / (cell * EPS_MIN / S_CRITICAL)
    return {"specimen": {"dimension": 2, "size": [size, size], "cell": cell, "seed": seed,
                         "mesh": "delaunay", "irregularity": 0.6},
            "material": {"k_l": 1.0, "p": p, "eps_min": EPS_MIN, "young": 20e9},
            "loading": {"test": "shear", "edges": edges, "max_strain": MAX_SHEAR_STRAIN,
                        "stop_at_fraction_of_peak": 0.2,
                        "max_steps": int(math.ceil(steps)) + 1_000},
            "output": {"every": 100, "vtk_every": 0}}


def crack_inclination(summary: dict, size: float) -> float:
    """Inclination of the removed beams' main axis from the horizontal, degrees in
    [0, 90], over the beams whose centres lie in :data:`INNER_BAND` of the height; NaN
    with fewer than :data:`MIN_CRACK_BEAMS` there."""
    broken = read_broken(summary)
    height = broken[:, 3] / size
    inner = broken[(height > INNER_BAND[0]) & (height < INNER_BAND[1])]
    if len(inner) < MIN_CRACK_BEAMS:
        return float("nan")
    angle = main_axis_angle(inner[:, 2:4])
    return float(min(angle, 180.0 - angle))


def face_share(summary: dict, size: float) -> float:
    """Fraction of the removed beams whose centres lie outside :data:`INNER_BAND`, i.e.
    within 0.15 of the height of a loaded face (NaN: none removed)."""
    broken = read_broken(summary)
    if not len(broken):
        return float("nan")
    height = broken[:, 3] / size
    return float(np.mean((height <= INNER_BAND[0]) | (height >= INNER_BAND[1])))


def _below(first: list[float], second: list[float]) -> int:
    """On how many lattices ``first`` < ``second`` (a NaN on either side counts as not)."""
    return sum(a < b for a, b in zip(first, second, strict=True))


def case_shear(out: Path, quick: bool) -> dict:
    """Fig. 5.7's three settings on several lattices (quick: 5 cm at g = 2 mm, about a
    minute; full: the thesis's 10 cm at g = 1 mm; lattices 1-3, ``--seeds N``)."""
    size, cell = (0.05, 0.002) if quick else (0.1, 0.001)
    seeds = seeds_for((1, 2, 3))
    runs: dict[str, list[tuple[dict, dict]]] = {}
    for name, (p, edges) in SHEAR_CASES.items():
        for seed in seeds:
            data = shear_scenario(size, cell, p, edges, seed)
            summary = run_scenario(data, out / f"{name}_p{p}_{edges}" / f"seed_{seed}")
            runs.setdefault(name, []).append((data, summary))
    inclination = {n: [crack_inclination(r, size) for _, r in rs] for n, rs in runs.items()}
    beam_angle = {n: [broken_inclination(d, r) for d, r in rs] for n, rs in runs.items()}
    broken = {n: [r["broken_beams"] for _, r in rs] for n, rs in runs.items()}
    at_faces = {n: [face_share(r, size) for _, r in rs] for n, rs in runs.items()}
    mean = {n: mean_error(v)[0] for n, v in inclination.items()}
    rows = []
    for name, (p, edges) in SHEAR_CASES.items():
        angle, error = mean_error(inclination[name])
        rs = [r for _, r in runs[name]]
        rows.append(f"({name}) p = {p:g}, {edges} edges: crack inclination {angle:.1f} +- "
                    f"{error:.1f} deg from the horizontal (lattices: "
                    f"{', '.join(f'{v:.0f}' for v in inclination[name])}), removed beams "
                    f"at {np.nanmean(beam_angle[name]):.1f} deg, "
                    f"{np.mean(broken[name]):.0f} removed, {np.nanmean(at_faces[name]):.0%} of "
                    f"them within 0.15 of the height of a loaded face; peak shear stress "
                    f"{mean_error([r['peak_stress'] for r in rs])[0] / 1e6:.2f} MPa at "
                    f"{np.mean([r['strain_at_peak'] for r in rs]):.2e}"
                    + (f" (still rising at the strain limit on "
                       f"{sum(r.get('stop_reason') == 'max_strain' for r in rs)} of "
                       f"{len(rs)})" if any(r.get("stop_reason") == "max_strain" for r in rs)
                       else "")
                    + f"; post/pre-peak "
                    f"energy, median {finite_median([energy_ductility(r) for r in rs]):.3f}")
    rows.append(f"removed beams with smooth against rough edges, p = 0.6 ('more "
                f"pronounced cracks' with smooth edges): {np.mean(broken['a']):.0f} against "
                f"{np.mean(broken['b']):.0f}: reported, not checked")
    n = len(seeds)
    unread = {name: sum(not np.isfinite(v) for v in values)
              for name, values in inclination.items()}
    if any(unread.values()):
        # the square with free sides carries the shear couple by normal stresses at the
        # loaded faces, and breaks there first (docs/verification.md)
        rows.append("no crack in the body (fewer than "
                    f"{MIN_CRACK_BEAMS} removed beams between 0.15 and 0.85 of the height) "
                    "on " + ", ".join(f"{unread[k]} of {n} lattices of ({k})"
                                      for k in SHEAR_CASES if unread[k])
                    + f" by a shear strain of {MAX_SHEAR_STRAIN:g}: those specimens "
                    "broke along their loaded faces, so the checks below cannot pass")
    checks = [
        (f"the shear crack steeper with increasing p (Sect. 5.1, Fig. 5.7 b, c): rough "
         f"edges, p = 0.6 more inclined than p = 0.01 ({mean['b']:.1f} against "
         f"{mean['c']:.1f} deg; {difference(inclination['b'], inclination['c'], 1.0, 'deg', 1)}"
         f"; {_below(inclination['c'], inclination['b'])} of {n} lattices)",
         mean["b"] > mean["c"]),
        (f"the shear crack less steep with smooth edges (Sect. 5.1, Fig. 5.7 a, b): p = 0.6, "
         f"smooth less inclined than rough ({mean['a']:.1f} against {mean['b']:.1f} deg; "
         f"{difference(inclination['a'], inclination['b'], 1.0, 'deg', 1)}; "
         f"{_below(inclination['a'], inclination['b'])} of {n} lattices)",
         mean["a"] < mean["b"]),
    ]
    return {"title": "Simple shear, one-phase (Sect. 5.1, Fig. 5.7)",
            "thesis": "the main cracks run perpendicular to the normal stress; their "
                      "inclination becomes steeper with increasing p (decreasing Poisson's "
                      "ratio) and smaller with smooth edges, where the cracks are more "
                      "pronounced",
            "rows": rows, "checks": checks,
            "plot": [(f"({name}) p = {SHEAR_CASES[name][0]:g}, {SHEAR_CASES[name][1]}, "
                      f"lattice {seeds[0]}", runs[name][0][1]) for name in SHEAR_CASES]}
