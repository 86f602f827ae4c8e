"""Three-point bending of ``mesolab verify`` (Sect. 5.7, Fig. 3.13), beside the thesis.

The notched beams D = 80 and 160 mm, 40 mm thick, of three-phase concrete (Table 5.6),
and the 80 mm beam again with Table 5.5's phases (p = 0.6 in compression too, Fig.
5.29 c): :func:`bending` builds the scenario, :func:`bending_verdicts` judges the runs
(over one seed or the medians of several) and :func:`case_bending` is the report case.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mesolab.analysis.curves import energy_ductility
from mesolab.analysis.size_effect import transitional_size
from mesolab.lattice.verify_runs import run_scenario, seeds_for
from mesolab.lattice.verify_statistics import sign_test

#: Sect. 5.7: peak forces of the D = 80 and 160 mm notched beams, 40 mm thick, N
THESIS_BENDING_FORCE = (2.5e3, 4.0e3)
#: Sect. 5.7: the beams' thickness b (the 2D lattice's out-of-plane depth), m
BEAM_THICKNESS = 0.04


def nominal_strength(force: float, depth: float) -> float:
    """sigma_N = 1.5 F S / (b D^2) of a :func:`bending` beam (span S = 3 D), Pa."""
    return 1.5 * force * (3 * depth) / (BEAM_THICKNESS * depth**2)


def bending(depth, cell, seed=1, d_range=(0.004, 0.008)):
    return {
        "specimen": {"dimension": 2, "cell": cell, "seed": seed},
        "phases": {"preset": "three-phase"},
        "aggregates": {"grading": "fig5.17", "fraction": 0.4, "d_min": d_range[0],
                       "d_max": d_range[1], "seed": seed},
        # load-point (deflection) control, as the thesis's load-deflection curves. CMOD
        # control (loading.control = "cmod") was tried for the brittleness: both quick
        # beams snap back under it too (the crack runs at the peak, load point back by
        # 30 % / 18 % of the deflection at peak at D = 80 / 160 mm) and the D = 80 mm
        # run took 8x the steps; docs/verification.md
        "loading": {"test": "three_point_bending", "depth": depth, "thickness": BEAM_THICKNESS,
                    "max_deflection": depth / 250, "stop_at_fraction_of_peak": 0.4},
        "output": {"every": 200, "vtk_every": 0},
    }


def _bending_row(depth: float, named: str, r: dict) -> tuple[str, bool]:
    """One beam's report row, and whether its first broken beams lie above the notch
    (the first tenth of them, at least 3, within D/4 of mid-span)."""
    curve = r["_curve"]
    # the thesis's ductility (Sect. 5.1), on the force-deflection curve: the work of the
    # load after the peak (to the run's stop) over the work before it
    work = energy_ductility(r)
    peak = int(np.argmax(curve[:, 2]))
    after = np.flatnonzero(curve[peak:, 2] < 0.7 * curve[peak, 2])
    drop = (curve[peak + after[0], 1] - curve[peak, 1]) / curve[peak, 1] if len(
        after) else float("inf")
    broken = np.loadtxt(Path(r["_out"]) / "broken.csv", delimiter=",", skiprows=1,
                        ndmin=2)
    first = broken[: max(3, len(broken) // 10)]
    from_notch = bool(np.all(np.abs(first[:, 2] - r["scenario"]["specimen"]["size"][0] / 2)
                             < 0.25 * depth))
    nominal = nominal_strength(r["peak_force"], depth)
    row = (f"D = {depth * 1e3:.0f} mm{named} ({r['control']} control): peak force "
           f"{r['peak_force'] / 1e3:.2f} kN "
           f"(sigma_N = 1.5 F S / (b D^2) = {nominal / 1e6:.1f} MPa) at "
           f"deflection {r['deflection_at_peak'] * 1e3:.3f} mm, CMOD "
           f"{r['cmod_at_peak'] * 1e3:.3f} mm; post/pre-peak work {work:.3f}; post-peak "
           f"deflection to 70 % of peak / deflection at peak {drop:.3f}; "
           + (f"snap-back: {r['snap_back']} (lowest post-peak deflection "
              f"{r['min_post_peak_deflection'] * 1e3:.3f} mm); "
              if r["control"] == "cmod" else "")
           + f"stop: {r['stop_reason']} at deflection {curve[-1, 1] * 1e3:.3f} mm, "
           f"{curve[-1, 2] / 1e3:.2f} kN; first broken beams at the notch: {from_notch}")
    return row, from_notch


def bending_verdicts(depths: tuple[float, float], peaks: dict, work: dict,
                     stiff_work: list[float], from_notch: list[bool]) -> dict:
    """The bending case's checks from its runs, over one seed or several.

    Parameters
    ----------
    depths : (small, large) beam depths D, m.
    peaks, work : per depth, each seed's peak force (N) and post- over pre-peak work of
        the load (the thesis's ductility, Sect. 5.1), in seed order.
    stiff_work : per seed, the small beam's work ratio with p = 0.6 in compression too
        (Fig. 5.29 c).
    from_notch : per beam run, whether its crack started above the notch.

    Returns
    -------
    dict with ``checks`` (label, passed) judged on the seed medians, ``force`` (the
    median peak force per depth, N), ``summary`` (a report row with the medians and
    how many seeds rank each pair the thesis's way) and ``brittleness_number`` (a row
    with D0 of Eq. 3.6 through the two beams and D / D0 for each).
    """
    small, large = depths
    n = len(stiff_work)
    force = [float(np.median(peaks[d])) for d in depths]
    duct = {d: float(np.median(work[d])) for d in depths}
    stiff = float(np.median(stiff_work))
    # per seed: does this specimen rank the pair the thesis's way?
    larger_brittle = sum(b < a for a, b in zip(work[small], work[large], strict=True))
    same_p_brittle = sum(s < a for a, s in zip(work[small], stiff_work, strict=True))
    ratio = force[1] / force[0]
    thesis_ratio = THESIS_BENDING_FORCE[1] / THESIS_BENDING_FORCE[0]
    over = "" if n == 1 else f"; medians over {n} seeds"
    seeds_say = (lambda k: "") if n == 1 else (lambda k: f", {k} of {n} seeds")
    checks = [("larger beam carries more force (Sect. 5.7" + over + ")", force[1] > force[0]),
              ("nominal strength falls with size (Sect. 5.7" + over + ")",
               nominal_strength(force[1], large) < nominal_strength(force[0], small)),
              ("crack starts at the notch (Figs. 5.30, 5.32"
               + ("" if n == 1 else f"; {sum(from_notch)} of {len(from_notch)} beams") + ")",
               all(from_notch)),
              # the thesis's 4 / 2.5 kN: a ratio, free of the stress scale
              (f"peak force ratio D = 160 / 80 mm within 20 % of the thesis's "
               f"{thesis_ratio:.1f} (Sect. 5.7; {ratio:.2f}{over})",
               abs(ratio / thesis_ratio - 1.0) < 0.2),
              # brittle = the inverse of the thesis's ductility (Sect. 5.1); the former
              # measure here (post-peak deflection to 70 % of the peak over the
              # deflection at peak) is 0.02-0.03 for both snapping beams, below what
              # the record resolves, so it is shown but not judged
              (f"the larger beam more brittle: a smaller post- over pre-peak work of the "
               f"load (the thesis's ductility, Sect. 5.1, 5.7; {duct[large]:.3f} against "
               f"{duct[small]:.3f}{over}{seeds_say(larger_brittle)})",
               duct[large] < duct[small]),
              (f"with p = 0.6 in compression too the small beam is more brittle: a smaller "
               f"post- over pre-peak work of the load (Sect. 5.7, Fig. 5.29 a, c; "
               f"{stiff:.3f} against {duct[small]:.3f}{over}{seeds_say(same_p_brittle)})",
               stiff < duct[small])]
    # the checks read the medians' order only; a sign test says whether the seeds
    # resolve it (on the thesis's mesh a beam snaps on most seeds and arrests its crack
    # on a few, docs/verification.md)
    p_larger, p_same = sign_test(larger_brittle, n), sign_test(same_p_brittle, n)
    summary = (f"medians over {n} seeds: peak force {force[0] / 1e3:.2f} / "
               f"{force[1] / 1e3:.2f} kN at D = {small * 1e3:.0f} / {large * 1e3:.0f} mm "
               f"(ratio {ratio:.2f}); post/pre-peak work {duct[small]:.3f} / "
               f"{duct[large]:.3f}, {stiff:.3f} with p = 0.6 in compression; the larger "
               f"beam is the more brittle on {larger_brittle} of {n} seeds (one-sided "
               f"sign test p = {p_larger:.2f}), the p = 0.6 beam on {same_p_brittle} of "
               f"{n} (p = {p_same:.2f})"
               + ("; above 0.05 these seeds do not resolve that ranking (more: --seeds N)"
                  if max(p_larger, p_same) > 0.05 else ""))
    # Bazant's brittleness number D / D0 (Eq. 3.6 through the two beams): the size-effect
    # law's own measure of how brittle a structure is. It rises with D whenever sigma_N
    # falls with size, so it is reported, not judged: the thesis read brittleness from
    # the curves' post-peak branch (the check above)
    d0 = transitional_size(depths, (nominal_strength(force[0], small),
                                    nominal_strength(force[1], large)))
    if d0 == np.inf:
        d0_says = "infinite (no size effect in sigma_N)"
    elif d0 == 0.0:
        d0_says = "0 (sigma_N falls as fast as LEFM's D^-1/2 or faster)"
    else:
        d0_says = (f"{d0 * 1e3:.0f} mm, Bazant's brittleness number D / D0 = "
                   f"{small / d0:.2f} / {large / d0:.2f}")
    brittleness = (f"Eq. 3.6 through the two beams{' (medians)' if n > 1 else ''}: D0 = "
                   f"{d0_says}; this measure ranks the larger beam the more brittle "
                   f"whenever sigma_N falls with size, so it is shown, not checked")
    return {"checks": checks, "force": force, "summary": summary,
            "brittleness_number": brittleness}


def case_bending(out: Path, quick: bool) -> dict:
    """Sect. 5.7: the notched beams of Fig. 3.13, D = 80 and 160 mm, and the 80 mm beam
    again with p = 0.6 in compression too (Fig. 5.29 c).

    One specimen per beam (seed 1) by default; ``--seeds N`` runs specimens 1..N and
    judges the seed medians, with the number of seeds that rank each pair the thesis's
    way. On the thesis's mesh (``--mesh grid``, g = 2 mm) the 80 mm beam arrests its
    crack on some seeds and snaps on others, so one seed cannot rank the brittleness
    (docs/verification.md).
    """
    cell = 0.004 if quick else 0.002
    # D = 40 mm at g = 4 mm is 10 cells deep with a one-cell notch: no peak by D/250,
    # sigma_N 4.5 f_t. Quick mode keeps the thesis's sizes on the coarser grid (2-3 min)
    depths = (0.08, 0.16)
    d_range = (0.004, 0.008) if quick else (0.002, 0.008)
    seeds = seeds_for((1,))
    rows = []
    peaks = {d: [] for d in depths}
    work = {d: [] for d in depths}  # post- over pre-peak work of the load, per seed
    stiff_work, from_notch, plot = [], [], []
    for seed in seeds:
        # seed 1 keeps the folder names it had before --seeds (its runs are read back)
        tag = "" if seed == 1 else f"_seed{seed}"
        named = "" if len(seeds) == 1 else f", seed {seed}"
        runs = [run_scenario(bending(d, cell, seed=seed, d_range=d_range),
                             out / f"D{d * 1e3:.0f}mm{tag}") for d in depths]
        for d, r in zip(depths, runs, strict=True):
            row, notch = _bending_row(d, named, r)
            rows.append(row)
            peaks[d].append(r["peak_force"])
            work[d].append(energy_ductility(r))
            from_notch.append(notch)
        # Fig. 5.29 c: the small beam again with p = 0.6 in compression too, i.e. Table
        # 5.5's phases (Table 5.6 is Table 5.5 with p 0.2 in compression), the same
        # specimen
        same_p = bending(depths[0], cell, seed=seed, d_range=d_range)
        same_p["phases"]["preset"] = "three-phase-5.5"
        stiff = run_scenario(same_p, out / f"D{depths[0] * 1e3:.0f}mm{tag}_p0.6")
        stiff_work.append(energy_ductility(stiff))
        rows.append(f"D = {depths[0] * 1e3:.0f} mm{named} with p = 0.6 in compression too "
                    f"(Table 5.5's phases, Fig. 5.29 c): peak force "
                    f"{stiff['peak_force'] / 1e3:.2f} kN at deflection "
                    f"{stiff['deflection_at_peak'] * 1e3:.3f} mm; post/pre-peak work "
                    f"{stiff_work[-1]:.3f} against {work[depths[0]][-1]:.3f} with p = 0.2 "
                    f"in compression; stop: {stiff['stop_reason']}")
        if seed == seeds[0]:
            plot = [(f"D = {d * 1e3:.0f} mm{named}", r) for d, r in zip(depths, runs,
                                                                        strict=True)]
            plot.append((f"D = {depths[0] * 1e3:.0f} mm{named}, p = 0.6 in compression",
                         stiff))
    verdict = bending_verdicts(depths, peaks, work, stiff_work, from_notch)
    if len(seeds) > 1:
        rows.append(verdict["summary"])
    rows.append(verdict["brittleness_number"])
    checks = verdict["checks"]
    if not quick:
        checks.append(("peak forces within 30 % of 2.5 kN / 4 kN (Sect. 5.7"
                       + ("; seed medians" if len(seeds) > 1 else "") + ")",
                       all(abs(f - thesis) < 0.3 * thesis for f, thesis
                           in zip(verdict["force"], THESIS_BENDING_FORCE, strict=True))))
    return {"title": "Three-point bending (Sect. 5.7, Fig. 3.13)",
            "thesis": "peak force about 2.5 kN (D = 80 mm) and 4 kN (D = 160 mm), 40 mm "
                      "thick, the larger beam more brittle, crack from the notch; with the "
                      "same p = 0.6 in tension and compression the small beam is more "
                      "brittle (Fig. 5.29 a, c)",
            "rows": rows, "checks": checks,
            "plot_force": plot}
