"""Sect. 4.9.3-4.9.4 in ``mesolab verify``: the effect of mesh type, randomness, density
and load increment (Table 4.7, Figs. 4.30-4.35).

Eight one-phase 10 x 10 cm specimens with "a small imperfection in the middle" in
uniaxial extension with smooth edges, at the thesis's t = 2e-8 m a step (Table 4.7:
k_l = 1, k_b = 0.6, eps_min = 0.002):

* (a)-(c) Delaunay, g = 5 mm, s = 0, 0.6 g, 1.2 g (Fig. 4.31);
* (d)-(f) the non-Delaunay grid mesh (r_max 1.9 g, alpha 20 deg), the same g and s
  (Fig. 4.32);
* (g), (h) the grid mesh at g = 2 mm and 12 mm, s = 0.6 g (Fig. 4.33);
* Fig. 4.35: specimen (g) at t = 2e-7, 2e-8 and 2e-9 m;
* reported beside them: (g) and (h) at Eq. 4.26's auto step, so that the three cell
  sizes are compared at one S_critical (at the fixed t it is 200 / 500 / 1200).

The thesis's statements, each checked as an order of seed medians (brittleness: the
inverse of Sect. 5.1's post- over pre-peak energy), with a sign test over the seeds
beside it: the regular Delaunay mesh the most brittle and s = 1.2 g the least; the
irregularity's effect smaller on the grid mesh, though present; smaller cells more
brittle; Delaunay more brittle than the grid mesh and with a smaller peak strain; the
two smaller increments close. The thesis gives no size for the imperfection; here it
is a horizontal slit 10 mm x 1 mm at the centre (``specimen.flaws``), the same for
every g. A regular mesh (s = 0) has one lattice whatever the seed, so (a) and (d) run
once. The thesis ran one specimen of each; the case runs several (``--seeds N``).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from mesolab.analysis.curves import energy_ductility
from mesolab.lattice.scenario import S_CRITICAL
from mesolab.lattice.verify_runs import literal_peak_stress, run_scenario, seeds_for
from mesolab.lattice.verify_statistics import finite_median, mean_error, quartiles, sign_test

#: Table 4.7: mesh generation, g (m), s / g
SPECIMENS = {"a": ("delaunay", 0.005, 0.0), "b": ("delaunay", 0.005, 0.6),
             "c": ("delaunay", 0.005, 1.2), "d": ("grid", 0.005, 0.0),
             "e": ("grid", 0.005, 0.6), "f": ("grid", 0.005, 1.2),
             "g": ("grid", 0.002, 0.6), "h": ("grid", 0.012, 0.6)}
#: Table 4.7's material (k_b = p k_l); the thesis gives no E (its stresses are
#: normalised), mesolab's default 20 GPa is used
MATERIAL = {"k_l": 1.0, "p": 0.6, "eps_min": 0.002, "young": 20e9}
SIDE = 0.1  # m
#: Sect. 4.9.3: "displacement in each calculation step was t = 2e-8 m"
STEP = 2e-8
#: Fig. 4.35 (a)-(c), on specimen (g)
INCREMENTS = (2e-7, 2e-8, 2e-9)
#: the "small imperfection in the middle" (its size is not given): a horizontal slit
FLAW = {"centre": [SIDE / 2, SIDE / 2], "size": [0.01, 0.001]}
#: curve rows at this strain spacing whatever the increment (20 rows of t = 2e-8)
ROW_STRAIN = 20 * STEP / SIDE


def mesh_scenario(name: str, seed: int, step: float | str = STEP) -> dict:
    """The scenario of Table 4.7's specimen ``name`` on lattice ``seed`` at ``step`` m
    (``"auto"``: Eq. 4.26's S_critical = 500 for its g, ``mesolab``'s default)."""
    mesh, cell, irregularity = SPECIMENS[name]
    specimen = {"dimension": 2, "size": [SIDE, SIDE], "cell": cell,
                "irregularity": irregularity, "mesh": mesh, "flaws": [dict(FLAW)]}
    if irregularity > 0:  # a regular mesh is the same for every seed (the key is refused)
        specimen["seed"] = seed
    length = cell * MATERIAL["eps_min"] / S_CRITICAL if step == "auto" else step
    every = max(1, round(ROW_STRAIN * SIDE / length))
    return {"specimen": specimen, "material": dict(MATERIAL),
            "loading": {"test": "tension", "edges": "smooth", "step": step,
                        "max_strain": 0.004, "stop_at_fraction_of_peak": 0.2,
                        "max_steps": int(math.ceil(0.004 * SIDE / length)) + 10_000},
            "output": {"every": every, "vtk_every": 0}}


def _label(name: str) -> str:
    mesh, cell, irregularity = SPECIMENS[name]
    kind = "Delaunay" if mesh == "delaunay" else "grid (non-Delaunay)"
    return f"({name}) {kind}, g = {cell * 1e3:g} mm, s = {irregularity:g} g"


def _literal_peak(data: dict, summary: dict, out: Path) -> tuple[float, int]:
    """Fig. 4.34's un-normalised stress at the peak: Eq. 4.24's sum over the crossing
    beams with E = 1 Pa, as the thesis plots it, and the number of those beams."""
    total, count = literal_peak_stress(data, summary, out)
    return total / MATERIAL["young"], count


def _ranks(first: list[float], second: list[float]) -> int:
    """On how many seeds ``first`` < ``second`` (a single run stands for every seed)."""
    n = max(len(first), len(second))
    first = first * n if len(first) == 1 else first
    second = second * n if len(second) == 1 else second
    return sum(a < b for a, b in zip(first, second, strict=True))


def case_mesh(out: Path, quick: bool) -> dict:
    """Table 4.7's eight specimens and Fig. 4.35's three increments (module docstring).

    Quick and full run the thesis's specimens (they are small: 8 to 50 cells a side);
    quick on lattices 1-3 and Fig. 4.35 on lattice 1, full on lattices 1-10 and Fig.
    4.35 on lattices 1-3. ``--seeds N`` sets the lattices of both.
    """
    seeds = seeds_for((1, 2, 3) if quick else tuple(range(1, 11)))
    increment_seeds = seeds_for((1,) if quick else (1, 2, 3))
    runs: dict[str, list[dict]] = {}
    scenarios: dict[str, list[dict]] = {}
    for name, (_, _, irregularity) in SPECIMENS.items():
        lattices = seeds if irregularity > 0 else (seeds[0],)
        for seed in lattices:
            data = mesh_scenario(name, seed)
            folder = out / name / (f"seed_{seed}" if irregularity > 0 else "regular")
            # the case compares meshes: a suite-wide --mesh must not replace them
            runs.setdefault(name, []).append(run_scenario(data, folder, own_mesh=True))
            scenarios.setdefault(name, []).append(data)
    duct = {n: [energy_ductility(r) for r in rs] for n, rs in runs.items()}
    median = {n: finite_median(v) for n, v in duct.items()}
    rows = []
    for name, rs in runs.items():
        mean, error = mean_error([r["peak_stress"] for r in rs])
        strain, strain_error = mean_error([r["strain_at_peak"] for r in rs])
        unfinished = int(np.sum(~np.isfinite(duct[name])))
        spread = (f" ({quartiles(duct[name])})" if len(rs) > 2
                  and np.isfinite(duct[name]).sum() > 1 else "")
        rows.append(f"{_label(name)}: {rs[0]['beams']} beams"
                    + (f" (lattice {seeds[0]})" if len(rs) > 1 else ", one lattice")
                    + f"; peak {mean / 1e6:.2f}"
                    + (f" +- {error / 1e6:.2f}" if len(rs) > 1 else "")
                    + f" MPa at {strain:.2e}"
                    + (f" +- {strain_error:.1e}" if len(rs) > 1 else "")
                    + f"; post/pre-peak energy, median of {len(rs)}: {median[name]:.3f}"
                    + spread
                    + (f"; {unfinished} run(s) did not soften to half the peak"
                       if unfinished else ""))
    # Fig. 4.34: the un-normalised stress of (d) and (e), "a more dense mesh can carry a
    # higher load": reported, not checked (mesolab's stress is calibrated per specimen)
    literal = {n: np.median([_literal_peak(data, r, out / n)
                             for data, r in zip(scenarios[n], runs[n], strict=True)], axis=0)
               for n in ("d", "e")}
    rows.append(f"Fig. 4.34, Eq. 4.24's stress with E = 1 Pa at the peak (un-normalised; "
                f"medians): (d) {literal['d'][0]:.3g} over {literal['d'][1]:.0f} crossing "
                f"beams, (e) {literal['e'][0]:.3g} over {literal['e'][1]:.0f}: reported, "
                "not checked")
    # Fig. 4.35: specimen (g) at three increments (2e-8 is the runs above)
    by_step: dict[float, list[dict]] = {}
    for step in INCREMENTS:
        for seed in increment_seeds:
            if step == STEP and seed in seeds:
                by_step.setdefault(step, []).append(runs["g"][seeds.index(seed)])
                continue
            folder = out / "increment" / f"t_{step:g}" / f"seed_{seed}"
            by_step.setdefault(step, []).append(
                run_scenario(mesh_scenario("g", seed, step), folder, own_mesh=True))
    peak = {step: mean_error([r["peak_stress"] for r in rs])[0] for step, rs in by_step.items()}
    for step, rs in by_step.items():
        cell = SPECIMENS["g"][1]
        rows.append(f"Fig. 4.35, (g) at t = {step:g} m (S_critical = g eps_min / t = "
                    f"{cell * MATERIAL['eps_min'] / step:.0f}), lattice(s) "
                    f"{', '.join(str(s) for s in increment_seeds)}: peak "
                    f"{peak[step] / 1e6:.3f} MPa at "
                    f"{np.mean([r['strain_at_peak'] for r in rs]):.3e}, post/pre-peak "
                    f"energy {finite_median([energy_ductility(r) for r in rs]):.3f}")
    n = len(seeds)
    counted = (lambda k: "") if n == 1 else (lambda k: f", {k} of {n} lattices")
    # At the fixed t of Sect. 4.9.3, S_critical = g eps_min / t is 200 / 500 / 1200 for
    # g = 2 / 5 / 12 mm, and a snapping specimen's post-peak energy is the increment's
    # (Fig. 4.35's rows): Fig. 4.33's cell sizes again at one S_critical, Eq. 4.26's 500
    # ((e) is already there: 2e-8 m is its auto step). Reported, not checked: the
    # thesis's statement is for its fixed t.
    auto = {name: [run_scenario(mesh_scenario(name, seed, "auto"),
                                out / f"{name}_auto_step" / f"seed_{seed}", own_mesh=True)
                   for seed in seeds] for name in ("g", "h")}
    auto_duct = {name: [energy_ductility(r) for r in rs] for name, rs in auto.items()}
    auto_duct["e"] = duct["e"]
    auto_median = {k: finite_median(v) for k, v in auto_duct.items()}
    rows.append(f"Fig. 4.33's cell sizes at one S_critical (500, the auto step: t = "
                f"{auto['g'][0]['step_size']:.2g} / 2e-08 / {auto['h'][0]['step_size']:.2g}"
                f" m): post/pre-peak energy, medians, g = 2 / 5 / 12 mm "
                f"{auto_median['g']:.3f} / {auto_median['e']:.3f} / {auto_median['h']:.3f}"
                f" (2 < 5 mm{counted(_ranks(auto_duct['g'], auto_duct['e']))}, 5 < 12 mm"
                f"{counted(_ranks(auto_duct['e'], auto_duct['h']))}); peak "
                f"{mean_error([r['peak_stress'] for r in auto['g']])[0] / 1e6:.2f} / "
                f"{mean_error([r['peak_stress'] for r in runs['e']])[0] / 1e6:.2f} / "
                f"{mean_error([r['peak_stress'] for r in auto['h']])[0] / 1e6:.2f} MPa: "
                "reported, not checked")
    a_c, b_c = _ranks(duct["a"], duct["c"]), _ranks(duct["b"], duct["c"])
    d_f = _ranks(duct["d"], duct["f"])
    e_h, g_e = _ranks(duct["e"], duct["h"]), _ranks(duct["g"], duct["e"])
    b_e = _ranks(duct["b"], duct["e"])
    strain_b_e = _ranks([r["strain_at_peak"] for r in runs["b"]],
                        [r["strain_at_peak"] for r in runs["e"]])
    with np.errstate(divide="ignore", invalid="ignore"):
        # a zero or NaN median (no post-peak branch) gives inf / NaN and fails the check
        delaunay_effect = abs(float(np.log(np.divide(median["c"], median["a"]))))
        grid_effect = abs(float(np.log(np.divide(median["f"], median["d"]))))
    strain_b = mean_error([r["strain_at_peak"] for r in runs["b"]])[0]
    strain_e = mean_error([r["strain_at_peak"] for r in runs["e"]])[0]
    close, far = abs(peak[2e-8] - peak[2e-9]), abs(peak[2e-7] - peak[2e-9])
    checks = [
        (f"Delaunay: the regular mesh (s = 0) the most brittle, s = 1.2 g the least "
         f"(Sect. 4.9.3, Fig. 4.31): post/pre-peak energy a < b < c ({median['a']:.3f} / "
         f"{median['b']:.3f} / {median['c']:.3f}; a < c{counted(a_c)}, b < c"
         f"{counted(b_c)})", median["a"] < median["b"] < median["c"]),
        (f"grid mesh: the irregularity's effect smaller than with Delaunay, though "
         f"present (Fig. 4.32): |ln(f/d)| < |ln(c/a)| ({grid_effect:.2f} against "
         f"{delaunay_effect:.2f}) and d < f ({median['d']:.3f} against {median['f']:.3f}"
         f"{counted(d_f)})", grid_effect < delaunay_effect and median["d"] < median["f"]),
        (f"smaller cells more brittle, g = 12 mm ductile (Fig. 4.33): post/pre-peak "
         f"energy g = 2 < 5 < 12 mm ({median['g']:.3f} / {median['e']:.3f} / "
         f"{median['h']:.3f}; 5 < 12 mm{counted(e_h)}, 2 < 5 mm{counted(g_e)})",
         median["g"] < median["e"] < median["h"]),
        (f"Delaunay instead of the grid mesh increases the brittleness (Sect. 4.9.3): "
         f"post/pre-peak energy b < e ({median['b']:.3f} against {median['e']:.3f}"
         f"{counted(b_e)})", median["b"] < median["e"]),
        (f"Delaunay instead of the grid mesh decreases the peak strain (Sect. 4.9.3): "
         f"b < e ({strain_b:.3e} against {strain_e:.3e}{counted(strain_b_e)})",
         strain_b < strain_e),
        (f"the two smaller increments give close curves (Sect. 4.9.4, Fig. 4.35): the "
         f"peaks at t = 2e-8 and 2e-9 closer than those at 2e-7 and 2e-9 "
         f"({close / 1e6:.3f} against {far / 1e6:.3f} MPa apart)", close < far),
    ]
    if n > 1:
        tests = {"a < c": sign_test(a_c, n), "d < f": sign_test(d_f, n),
                 "e < h": sign_test(e_h, n), "g < e": sign_test(g_e, n),
                 "b < e": sign_test(b_e, n), "peak strain b < e": sign_test(strain_b_e, n)}
        rows.append("one-sided sign tests over the lattices (the chance of that many or "
                    "more if each were a fair coin): "
                    + ", ".join(f"{k} p = {v:.3f}" for k, v in tests.items())
                    + "; above 0.05 these lattices do not resolve that ranking")
    return {"title": "Mesh type, randomness, density and increment (Sect. 4.9.3-4.9.4, "
                     "Table 4.7)",
            "thesis": "the regular Delaunay mesh is the most brittle, s = 1.2 g the "
                      "least; with the non-Delaunay mesh the irregularity matters less; "
                      "smaller cells are more brittle (g = 12 mm is ductile, each jump one "
                      "beam); Delaunay, a larger alpha or a smaller r_max increase the "
                      "brittleness and decrease the peak strain; t = 2e-8 and 2e-9 m give "
                      "close curves, 2e-7 does not (Figs. 4.31-4.35)",
            "rows": rows, "checks": checks,
            "plot": [(f"{_label(name)}, lattice {seeds[0]}", runs[name][0])
                     for name in ("a", "c", "d", "f", "g", "h")]}
