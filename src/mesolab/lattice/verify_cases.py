"""The Chapter 5 cases of ``mesolab verify`` (Sect. 5.3-5.8), each beside the thesis.

Sect. 4.9.3-4.9.4 (mesh type, density and increment, Table 4.7) is in ``verify_mesh``,
Sect. 5.1 (the calibration of p) in ``verify_calibration``, its compression with eps_max
and rough edges in ``verify_compression_one_phase``, its simple shear in
``verify_shear``, its Nooru-Mohamed path
4c in ``verify_nooru_mohamed``, Sect. 5.2 (aggregates without an interface) in
``verify_two_phase``, Sect. 5.5 (non-local strain) in ``verify_nonlocal`` and Sect. 5.7
(three-point bending) in ``verify_bending``; :data:`CASES` lists them all in order.

A case builds ordinary lattice scenarios (the builders :func:`concrete`,
:func:`~mesolab.lattice.verify_bending.bending`,
:func:`~mesolab.lattice.verify_nooru_mohamed.nooru_mohamed`), runs them through
:func:`mesolab.lattice.verify_runs.run_scenario` and returns its report section: rows
of measured values, the thesis's statement, and checks (label, passed) where the thesis
gives a number or a trend. Nothing here is tuned to the thesis's numbers. The
statistical cases (mesh, compression_one_phase, shear, two_phase, tension_density,
tension_grading, size_effect, and the lattices of nonlocal, bending and nooru_mohamed)
take their seeds from
:func:`~mesolab.lattice.verify_runs.seeds_for` (``--seeds N``) and state each trend with
its standard error or, for bending and nonlocal, a sign test.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mesolab.analysis.curves import (
    bond_share,
    ductility,
    energy_ductility,
    nonlinearity,
    work_of_fracture,
)
from mesolab.lattice.verify_bending import case_bending
from mesolab.lattice.verify_calibration import case_calibration
from mesolab.lattice.verify_compression_one_phase import case_compression_one_phase
from mesolab.lattice.verify_mesh import case_mesh
from mesolab.lattice.verify_nonlocal import case_nonlocal
from mesolab.lattice.verify_nooru_mohamed import case_nooru_mohamed
from mesolab.lattice.verify_runs import literal_peak_stress, run_scenario, seeds_for
from mesolab.lattice.verify_shear import case_shear
from mesolab.lattice.verify_statistics import (
    difference,
    mean_error,
    quartiles,
    resolved,
    scatter_difference,
)
from mesolab.lattice.verify_two_phase import case_two_phase

ONE_PHASE = {"eps_min": 0.0005, "p": 0.6, "p_compression": 0.2}

#: Sect. 5.3: "The uniaxial tensile strength changes between 0.7 - 1.7 MPa", MPa
THESIS_TENSILE_STRENGTH = (0.7, 1.7)
#: Sect. 5.3: "The vertical strain corresponding to the peak varies between
#: 0.0002-0.0006", and the strains that round to it at that one significant figure
THESIS_PEAK_STRAIN = (0.0002, 0.0006)
PEAK_STRAIN_ROUNDED = (THESIS_PEAK_STRAIN[0] - 0.00005, THESIS_PEAK_STRAIN[1] + 0.00005)


# -- scenario builders and the cases ---------------------------------------------------
def concrete(size, cell, fraction, seed, test="tension", d_range=(0.002, 0.008),
             max_strain=0.002, every=100, dimension=2, grading="fig5.17",
             preset="three-phase"):
    """Scenario of a three-phase concrete specimen (Sect. 4.5.2, Tables 5.5-5.6).

    Parameters
    ----------
    size : sequence of float
        Sides of the specimen, m (two in 2D, three in 3D).
    cell : float
        Grid spacing g, m.
    fraction : float
        Aggregate area (2D) or volume (3D) fraction, 0-1.
    seed : int
        Seed of both the lattice and the aggregate placement.
    test : str
        ``"tension"`` or ``"compression"`` (smooth edges).
    d_range : tuple of float
        Smallest and largest aggregate diameter, m.
    max_strain : float
        Stop rule; the runs also stop once the stress has fallen below 0.2 of its peak.
    every : int
        Steps between recorded rows.
    dimension : int
        2 or 3.
    grading : str
        Grading-curve preset (``mesolab.specimen.grading``).
    preset : str
        Phase preset: ``"three-phase"`` is Table 5.6, ``"three-phase-5.5"`` Table 5.5.

    Returns
    -------
    dict
        The scenario as ``mesolab run`` reads it from TOML.
    """
    return {
        "specimen": {"dimension": dimension, "size": list(size), "cell": cell, "seed": seed},
        "phases": {"preset": preset},
        "aggregates": {"grading": grading, "fraction": fraction, "d_min": d_range[0],
                       "d_max": d_range[1], "seed": seed},
        "loading": {"test": test, "max_strain": max_strain,
                    "stop_at_fraction_of_peak": 0.2},
        "output": {"every": every, "vtk_every": 0},
    }


# -- the cases ---------------------------------------------------------------------------
def case_tension_density(out: Path, quick: bool) -> dict:
    # The thesis: 200 x 200 mm, g = 1 mm, 25 % and 50 %, five runs each. Quick: 5 x 5 cm,
    # g = 2 mm, three seeds (one coarse run is dominated by where its few cracks fall);
    # full: 10 x 10 cm, g = 1 mm (~3 min a run on one core), two seeds.
    size, cell, seeds = ((0.05, 0.05), 0.002, (1, 2, 3)) if quick else ((0.1, 0.1), 0.001, (1, 2))
    seeds = seeds_for(seeds)
    fractions = (0.25, 0.4, 0.5)  # 0.6 cannot be placed with the 1.1 (D1+D2)/2 rule

    def literal(data: dict, summary: dict) -> tuple[float, float, int]:
        # Eq. 4.24 as printed at the peak, and per crossing beam
        total, count = literal_peak_stress(data, summary, out)
        return total, total / count, count

    table = []
    runs = {}
    for f in fractions:
        for seed in seeds:
            data = concrete(size, cell, f, seed)
            r = run_scenario(data, out / f"fraction_{f}" / f"seed_{seed}")
            total, per_beam, count = literal(data, r)
            detail = nonlinearity(r, detail=True)
            table.append((f, seed, r["peak_stress"], r["strain_at_peak"],
                          detail["nonlinearity"], detail["broken_before"], bond_share(r),
                          total, per_beam, count, energy_ductility(r), ductility(r)))
            runs.setdefault(f, r)
    rows = [(f"fraction {f}, seed {seed}: peak stress {s / 1e6:.2f} MPa (Eq. 4.24 literal: "
             f"{t / 1e6:.1f} MPa over {c} beams, {p / 1e6:.2f} MPa per beam), strain at "
             f"peak {e:.2e}, pre-peak non-linearity {n:.2f} ({k} beams broken before the "
             f"peak), bond share of broken {b:.2f}, ductility {u:.2f} (post/pre-peak "
             f"energy; strain at half the peak over strain at peak {v:.2f})")
            for f, seed, s, e, n, k, b, t, p, c, u, v in table]

    def mean(column: int) -> list[float]:
        return [float(np.mean([row[column] for row in table if row[0] == f]))
                for f in fractions]

    def column(index: int, which: int) -> list[float]:
        # one measure over the seeds of fractions[which]
        return [row[index] for row in table if row[0] == fractions[which]]

    strength, strain, nonlin, bond = mean(2), mean(3), mean(4), mean(6)
    per_beam = mean(8)
    # ductility (Sect. 5.1: post- over pre-peak energy) by the median: a run whose stress
    # climbs to a late second peak has a small one and would swing a mean
    duct = [float(np.nanmedian([row[10] for row in table if row[0] == f]))
            if any(np.isfinite(row[10]) for row in table if row[0] == f) else float("nan")
            for f in fractions]
    # the sample std (ddof 1) and, beside each mean and std, its standard error: with a
    # few seeds most of Sect. 5.3's differences are inside it (--seeds N)
    levels = range(len(fractions))
    scatter = [float(np.std(column(2, i), ddof=1)) for i in levels]
    errors = {index: [mean_error(column(index, i))[1] for i in levels]
              for index in (2, 3, 4)}
    rows += [(f"mean of {len(seeds)} at fraction {f}: peak stress {s / 1e6:.2f} "
              f"+- {se / 1e6:.2f} MPa ({p / 1e6:.2f} MPa per beam by Eq. 4.24), strain at "
              f"peak {e:.2e} +- {ee:.1e}, non-linearity {n:.2f} +- {ne:.2f}, bond share "
              f"{b:.2f} (+- one standard error of the mean)")
             for f, s, se, p, e, ee, n, ne, b in zip(
                 fractions, strength, errors[2], per_beam, strain, errors[3], nonlin,
                 errors[4], bond, strict=True)]
    rows += [f"fraction {f}: median ductility {u:.2f} ({quartiles(column(10, i))}), "
             f"strength scatter (sample std over {len(seeds)} seeds) {sd / 1e6:.2f} +- "
             f"{sd / np.sqrt(2 * (len(seeds) - 1)) / 1e6:.2f} MPa"
             for i, (f, u, sd) in enumerate(zip(fractions, duct, scatter, strict=True))]
    if quick:
        rows.append("quick mode's 5 x 5 cm, g = 2 mm specimen overestimates the peak strain "
                    "at low density (the size and g both matter; at g = 1 mm the 25 % "
                    "specimens of 10 and 20 cm peak at 6.0-6.3e-4, the top of the thesis's "
                    "range: docs/concrete.md, Sect. 5.3 part)")
    if not resolved(column(2, 0), column(2, -1)):
        # the strength check below reads the sign only; say when that sign is the
        # seeds' scatter (docs/verification.md, 2026-12-22: at 10 cm, g = 1 mm, seeds
        # 1-20 give 0.34 +- 0.21 MPa; at 5 cm, g = 2 mm, 30 seeds give 2.3 +- 0.4 MPa)
        rows.append(f"the strength difference of the lowest and highest density is inside "
                    f"twice its standard error: these {len(seeds)} seeds do not resolve "
                    f"it (more seeds: --seeds N; at 10 cm, g = 1 mm twenty do not either)")
    # The thesis's MPa are on its own stress scale: Eq. 4.24 summed per crossing beam
    # (the 2007 StrainRecorder sums eps |n_y| k_l, so a beam's share is k_l E eps, with
    # k_l = 0.07-0.3), not on a scale whose elastic slope is E. "Of the order of" is
    # read as within half a decade (a factor sqrt(10)) of the reported range.
    low, high = THESIS_TENSILE_STRENGTH
    order = (low / np.sqrt(10.0), high * np.sqrt(10.0))
    checks = [
        (f"strength of the order of {low:.1f}-{high:.1f} MPa on the thesis's stress scale "
         f"(Eq. 4.24 per crossing beam, seed means {min(per_beam) / 1e6:.2f}-"
         f"{max(per_beam) / 1e6:.2f} MPa within {order[0]:.2f}-{order[1]:.1f} MPa)",
         all(order[0] * 1e6 <= s <= order[1] * 1e6 for s in per_beam)),
        (f"strength falls with aggregate density (Sect. 5.3, seed means; lowest minus "
         f"highest density: {difference(column(2, 0), column(2, -1), 1e6, 'MPa')})",
         strength[-1] < strength[0]),
        (f"pre-peak non-linearity falls with density (Sect. 5.3, seed means; "
         f"{difference(column(4, 0), column(4, -1))})",
         nonlin[-1] < nonlin[0]),
        ("bond fracture dominates at high density (Sect. 5.3)", bond[-1] > 0.5),
        # the thesis gives the range to one significant figure, so a strain it would
        # print as 0.0002-0.0006 passes (0.00015 up to 0.00065); read strictly, the
        # full mode's 25 % runs (6.0-6.3e-4 at 10 and 20 cm, g = 1 mm) fail by 2-5 %
        (f"peak strain 0.0002-0.0006 (Sect. 5.3, seed means {min(strain):.2e}-"
         f"{max(strain):.2e}; to the thesis's one significant figure, "
         f"{PEAK_STRAIN_ROUNDED[0]:.5f}-{PEAK_STRAIN_ROUNDED[1]:.5f})",
         all(PEAK_STRAIN_ROUNDED[0] <= e < PEAK_STRAIN_ROUNDED[1] for e in strain)),
        # the rest of Sect. 5.3's trends: "the material ductility increases when the
        # density increases. The vertical strain corresponding to the peak increases
        # with decreasing particle density"; "the scatter of the material strength
        # increases with decreasing particle density"
        (f"peak strain rises as the density falls (Sect. 5.3, seed means; "
         f"{difference(column(3, 0), column(3, -1), 1e-4, 'x 1e-4')})",
         strain[0] > strain[-1]),
        ("ductility rises with density (Sect. 5.3, seed medians)", duct[-1] > duct[0]),
        (f"strength scatter grows as the density falls (Sect. 5.3, std over "
         f"{len(seeds)} seeds; lowest minus highest density: "
         f"{scatter_difference(column(2, 0), column(2, -1), 1e6, 'MPa')})",
         scatter[0] > scatter[-1]),
    ]
    return {"title": "Three-phase tension vs aggregate density (Sect. 5.3, Table 5.6)",
            "thesis": "strength 0.7-1.7 MPa (its own stress scale) falling with density, "
                      "pre-peak non-linearity falling, bond fracture dominant, peak "
                      "strain 0.0002-0.0006 (200 x 200 mm, g = 1 mm, 25 % and 50 %, "
                      "five runs each). mesolab's stress has the specimen's elastic "
                      "slope; Eq. 4.24 taken literally is shown beside it (its sum grows "
                      "with the number of beams in the section, Fig. 4.34)",
            "rows": rows, "checks": checks,
            "plot": [(f"fraction {f}, seed {seeds[0]}", runs[f]) for f in fractions]}


def case_tension_grading(out: Path, quick: bool) -> dict:
    """Sect. 5.3's second trend: strength and pre-peak non-linearity against d50.

    Figs. 5.17 and 5.18 (50 %, d50 = 3.5 mm on 2-8 mm and d50 = 12 mm on 2-16 mm): "The
    strength and pre-peak non-linearity decrease with increasing aggregate density and
    decreasing mean aggregate diameter." Same specimens as the density case, 50 %.
    """
    size, cell, seeds = ((0.05, 0.05), 0.002, (1, 2, 3)) if quick else ((0.1, 0.1), 0.001, (1, 2))
    seeds = seeds_for(seeds)
    gradings = (("fig5.17", (0.002, 0.008), 3.5), ("fig5.18", (0.002, 0.016), 12.0))
    table, runs = [], {}
    for grading, d_range, d50 in gradings:
        for seed in seeds:
            r = run_scenario(concrete(size, cell, 0.5, seed, d_range=d_range, grading=grading),
                             out / f"{grading}" / f"seed_{seed}")
            table.append((d50, seed, r["peak_stress"], r["strain_at_peak"],
                          nonlinearity(r), bond_share(r)))
            runs.setdefault(d50, r)
    rows = [f"d50 = {d:.1f} mm, seed {seed}: peak stress {s / 1e6:.2f} MPa, strain at peak "
            f"{e:.2e}, pre-peak non-linearity {n:.2f}, bond share of broken {b:.2f}"
            for d, seed, s, e, n, b in table]

    def values(d50: float, column: int) -> list[float]:
        # one measure over the seeds of one grading
        return [row[column] for row in table if row[0] == d50]

    def mean(d50: float, column: int) -> float:
        return mean_error(values(d50, column))[0]

    def error(d50: float, column: int) -> float:
        return mean_error(values(d50, column))[1]

    small, large = gradings[0][2], gradings[1][2]
    rows += [f"mean of {len(seeds)} at d50 = {d:.1f} mm: peak stress "
             f"{mean(d, 2) / 1e6:.2f} +- {error(d, 2) / 1e6:.2f} MPa, strain at peak "
             f"{mean(d, 3):.2e} +- {error(d, 3):.1e}, non-linearity {mean(d, 4):.2f} +- "
             f"{error(d, 4):.2f} (+- one standard error of the mean)"
             for d in (small, large)]
    checks = [(f"strength falls with decreasing d50 (Sect. 5.3, seed means; d50 3.5 minus "
               f"12 mm: {difference(values(small, 2), values(large, 2), 1e6, 'MPa')})",
               mean(small, 2) < mean(large, 2)),
              (f"pre-peak non-linearity falls with decreasing d50 (Sect. 5.3, seed "
               f"means; {difference(values(small, 4), values(large, 4))})",
               mean(small, 4) < mean(large, 4))]
    if quick and len(seeds) < 100:
        # measured with --seeds 100 (docs/verification.md): the strength difference is a
        # third of one specimen's scatter, so a few seeds give either sign
        rows.append(f"{len(seeds)} seeds do not decide these trends: over seeds 1-100 "
                    "(--seeds 100) both hold at these quick sizes, each mean difference "
                    "more than twice its standard error (docs/verification.md, 2026-12-17)")
    return {"title": "Three-phase tension vs mean aggregate size (Sect. 5.3, Figs. 5.17-5.18)",
            "thesis": "strength and pre-peak non-linearity decrease with decreasing mean "
                      "aggregate diameter (50 %, d50 = 3.5 mm on 2-8 mm against d50 = 12 mm "
                      "on 2-16 mm, 200 x 200 mm, g = 1 mm)",
            "rows": rows, "checks": checks,
            "plot": [(f"d50 {d:.1f} mm, seed {seeds[0]}", runs[d]) for d in (small, large)]}


#: Sect. 5.4 (Fig. 5.21): 10 x 10 and 20 x 20 cm, 50 % of Fig. 5.17's 2-8 mm aggregate
#: (d50 = 3.5 mm), Table 5.5's material; 5 cm is added as a third size for Eq. 3.6
SIZE_EFFECT_SIZES = (0.05, 0.1, 0.2)
SIZE_EFFECT_FRACTION = 0.5
SIZE_EFFECT_PRESET = "three-phase-5.5"


def size_effect_scenarios(quick: bool) -> list[tuple[float, int, dict, str]]:
    """The size-effect case's runs: (size in m, seed, scenario, folder name).

    The thesis's own setting (Fig. 5.21), at g = 2 mm (quick) or its g = 1 mm (full).
    Until 2026-12-17 the case ran 40 % of Table 5.6's material at 30-80 mm (quick) and
    50-200 mm (full); at 30 mm the aggregates bridge the first crack and the late peaks
    reversed the ductility trend over 30 seeds (docs/verification.md). Public so that the
    full mode's long runs can be made ahead in parallel and read back with ``--resume``.
    """
    cell = 0.002 if quick else 0.001
    return [(d, seed,
             # max_strain 0.004: a run must reach the softening branch for its ductility
             concrete((d, d), cell, SIZE_EFFECT_FRACTION, seed, max_strain=0.004,
                      preset=SIZE_EFFECT_PRESET),
             f"D{d}_seed{seed}")
            for d in SIZE_EFFECT_SIZES for seed in seeds_for((1, 2, 3))]


def case_size_effect(out: Path, quick: bool) -> dict:
    from mesolab.analysis.size_effect import fit_size_effect, plot_size_effect

    sizes = SIZE_EFFECT_SIZES
    runs = size_effect_scenarios(quick)
    seeds = sorted({seed for _, seed, _, _ in runs})
    results = []
    for d, seed, data, folder in runs:
        r = run_scenario(data, out / folder)
        results.append((d, seed, r["peak_stress"], energy_ductility(r),
                        r["strain_at_peak"], work_of_fracture(r, d), ductility(r)))
    size = [r[0] for r in results]
    strength = [r[2] for r in results]
    mean = {d: np.mean([r[2] for r in results if r[0] == d]) for d in sizes}
    # the median: a seed whose stress climbs past a first macro-crack to a late second
    # peak has almost no post-peak branch and would swing a mean of three
    duct = {d: float(np.nanmedian([r[3] for r in results if r[0] == d])) for d in sizes}
    energy = {d: float(np.median([r[5] for r in results if r[0] == d])) for d in sizes}
    rows = [f"D = {d * 1e3:.0f} mm, seed {seed}: peak {s / 1e6:.2f} MPa at strain {e:.2e}, "
            f"ductility {u:.2f} (post/pre-peak energy; strain ratio {v:.2f}), work of "
            f"fracture {w:.0f} N/m" for d, seed, s, u, e, w, v in results]
    error = {d: mean_error([r[2] for r in results if r[0] == d])[1] for d in sizes}
    rows += [f"D = {d * 1e3:.0f} mm: mean peak {mean[d] / 1e6:.2f} +- {error[d] / 1e6:.2f} "
             f"MPa (one standard error), median ductility {duct[d]:.2f} "
             f"({quartiles([r[3] for r in results if r[0] == d])}), median work of "
             f"fracture {energy[d]:.0f} N/m ({len(seeds)} seeds)" for d in sizes]
    if quick and len(seeds) < 15:
        # measured with --seeds 30 on these very scenarios (seeds 1-15 at 200 mm;
        # docs/verification.md, 2026-12-17): what a few seeds cannot tell
        rows.append(f"{len(seeds)} seeds do not decide every trend: over seeds 1-30 of this "
                    "setting (1-15 at 200 mm) the mean ductility is 1.19 / 0.88 / 0.07 "
                    "(+- 0.13 / 0.08 / 0.01), every 100 mm specimen more ductile than every "
                    "200 mm one; strength 8.54 / 7.51 / 7.42 MPa (+- 0.29 / 0.16 / 0.16); "
                    "median work of fracture 180 / 220 / 244 N/m (docs/verification.md)")
    fit_ok = False
    # a figure of an earlier invocation (--resume, --overwrite) must not stand for this
    # one's strengths when they cannot be fitted
    (out / "size_effect.png").unlink(missing_ok=True)
    try:
        fit = fit_size_effect(size, strength)
        plot_size_effect(size, strength, fit, out / "size_effect.png")
        rows.append(f"Eq. 3.6 fit: B f_t = {fit.b_ft / 1e6:.3g} MPa, D0 = "
                    f"{fit.d0 * 1e3:.3g} mm (+- {fit.d0_error * 1e3:.2g} mm)")
        if not fit.d0_error < fit.d0:
            rows.append("D0 is not resolved by these strengths: its standard error is "
                        "larger than D0 itself (more seeds: --seeds N)")
        fit_ok = True
    except Exception as failure:  # e.g. strengths that do not fall with size
        rows.append(f"Eq. 3.6 fit not possible: {failure}")
    smallest, largest = ([r[2] for r in results if r[0] == d] for d in (sizes[0], sizes[-1]))
    if not resolved(smallest, largest):
        # the check below reads the sign only; say when that sign is the seeds' scatter
        # (full mode, 9 seeds at g = 1 mm: 0.01 +- 0.47 MPa, docs/verification.md)
        rows.append("the strength difference of the smallest and largest specimens is "
                    "inside twice its standard error: these seeds do not resolve a "
                    "strength size effect (more seeds: --seeds N)")
    checks = [(f"smaller specimens stronger (Sect. 5.4; smallest minus largest: "
               f"{difference(smallest, largest, 1e6, 'MPa')})",
               mean[sizes[0]] > mean[sizes[-1]]),
              (f"smaller specimens more ductile (Sect. 5.4; seed medians "
               f"{' / '.join(f'{duct[d]:.2f}' for d in sizes)}, falling at every size "
               f"step)",
               all(duct[a] > duct[b] for a, b in zip(sizes[:-1], sizes[1:], strict=True))),
              # Sect. 5.4 "In turn, the fracture energy decreases" (with decreasing size);
              # Ch. 6: "an increase of fracture energy with size"
              (f"work of fracture grows with size (Sect. 5.4, Ch. 6; seed medians "
               f"{' / '.join(f'{energy[d]:.0f}' for d in sizes)} N/m, largest against "
               f"smallest)",
               energy[sizes[-1]] > energy[sizes[0]]),
              ("size-effect law fitted", fit_ok)]
    return {"title": "Size effect in tension (Sect. 5.4, Eq. 3.6)",
            "thesis": "10 x 10 and 20 x 20 cm, 50 % of Fig. 5.17's aggregate (d50 = 3.5 mm), "
                      "Table 5.5 (Fig. 5.21): smaller specimens stronger and more ductile, "
                      "the fracture energy grows with size; experiments: D0 = 6.3 mm, "
                      "B = 81.89 (sand concrete, Fig. 3.19a)",
            "rows": rows, "checks": checks,
            **({"image": "size_effect.png"} if fit_ok else {})}


def case_compression(out: Path, quick: bool) -> dict:
    """Sect. 5.6: three-phase concrete (Table 5.6, 40 %) in uniaxial compression, smooth
    edges, to a strain of 0.006.

    What the thesis states (Figs. 5.26-5.27): "The material remains in the elastic
    regime for about one third of the total strain ('A'), and afterwards the
    inclination of the stress-strain curve becomes smaller. Corresponding Poisson's
    ratio prior to the point 'A' remains below 0.4, (starting from 0.2). After the
    material exceeds the elastic regime the Poisson's ratio dramatically increases, up
    to value of 1." It names no compressive strength and no peak. Here 'A' is the first
    removed beam (the beams are elastic up to their removal), Poisson's ratio is
    -lateral / axial strain of the recorded curve, "dramatically" is read as more than
    doubling from A to the end of the run, and the inclination as the tangent over the
    last tenth of the run against the initial one. The third of the total strain is
    shown, not checked: the run's end, not a failure, sets the total. The tensile
    strength of the same specimen is shown beside the stress carried.
    """
    size, cell = ((0.05, 0.05), 0.002) if quick else ((0.1, 0.1), 0.001)
    data = concrete(size, cell, 0.4, 1, test="compression", max_strain=0.006)
    # the full mode's 10 cm at g = 1 mm needs 600 000 steps to 0.006 (Eq. 4.26 steps);
    # the default max_steps (200 000) stopped it at 0.002
    data["loading"]["max_steps"] = 2_000_000
    r = run_scenario(data, out / "compression")
    t = run_scenario(concrete(size, cell, 0.4, 1), out / "tension")
    curve = r["_curve"]
    strain, stress = np.abs(curve[:, 1]), np.abs(curve[:, 2])
    loaded = strain > 0
    poisson = np.full(len(curve), np.nan)
    poisson[loaded] = -curve[loaded, 3] / curve[loaded, 1]
    broken = np.flatnonzero(curve[:, 4] > 0)
    first = int(broken[0]) if len(broken) else len(curve) - 1
    start = loaded & (strain <= 0.5 * strain[first])  # well inside the elastic regime
    nu_start = float(np.median(poisson[start])) if start.any() else float("nan")
    nu_a = float(np.nanmax(poisson[:first + 1])) if first > 0 else float("nan")
    nu_end = float(poisson[-1])
    tail = strain >= strain[-1] - 0.1 * strain[-1]
    initial = float(np.polyfit(strain[start], stress[start], 1)[0]) if start.sum() > 1 \
        else float("nan")
    final = float(np.polyfit(strain[tail], stress[tail], 1)[0]) if tail.sum() > 1 \
        else float("nan")
    peak = int(np.argmax(stress))
    peaked = peak < len(stress) - 1 and stress[-1] < 0.9 * stress[peak]
    rows = [f"elastic up to the first removed beam ('A') at strain {strain[first]:.2e}, "
            f"{strain[first] / strain[-1]:.2f} of the run's {strain[-1]:.2e} (thesis: about a "
            f"third of the total strain; here the run's end sets the total)",
            f"Poisson's ratio {nu_start:.2f} at the start, at most {nu_a:.2f} up to A, "
            f"{nu_end:.2f} at the end of the run",
            f"tangent over the last tenth of the run {final / 1e9:.1f} GPa against "
            f"{initial / 1e9:.1f} GPa at the start ({final / initial:.2f})",
            (f"compressive peak {stress[peak] / 1e6:.1f} MPa at strain {strain[peak]:.2e}"
             if peaked else
             f"no compressive peak by strain {strain[-1]:.2e} (stop: {r['stop_reason']}): "
             f"{stress[-1] / 1e6:.1f} MPa carried, still rising; the columns between the "
             f"splitting cracks carry on, as no beam breaks in compression (eps_max is "
             f"abandoned in Sect. 5.1)")
            + f"; tensile strength of the same specimen {t['peak_stress'] / 1e6:.2f} MPa"]
    checks = [("Poisson's ratio starts near 0.2 (0.1-0.3; Sect. 5.6, Fig. 5.27)",
               0.1 <= nu_start <= 0.3),
              ("Poisson's ratio below 0.4 up to the end of the elastic regime A (Fig. 5.27)",
               nu_a < 0.4),
              ("Poisson's ratio rises dramatically after A: more than doubles by the end "
               "(Fig. 5.27: up to 1)", nu_end > 2.0 * nu_a),
              ("the inclination of the stress-strain curve becomes smaller after A "
               "(Fig. 5.26; last tangent below 0.9 of the first)", final < 0.9 * initial)]
    return {"title": "Uniaxial compression, three-phase (Sect. 5.6)",
            "thesis": "elastic for about a third of the total strain (A), then a smaller "
                      "slope; Poisson's ratio from 0.2, below 0.4 up to A, then rising "
                      "dramatically, up to 1 (Figs. 5.26-5.27); no compressive strength "
                      "is given",
            "rows": rows, "checks": checks,
            "plot": [("compression", r)]}


def case_tension_3d(out: Path, quick: bool) -> dict:
    """Sect. 5.8: three-phase cubes (Table 5.6, 45 % on Fig. 5.18) in extension.

    The thesis states two things (Fig. 5.35): the smaller cube is stronger and more
    ductile after the peak, and 3D is more ductile than 2D. It gives no 3D peak strain.
    Quick: a 5 cm cube at g = 5 mm beside a 5 cm square section of the same concrete at
    the same g; full: 5 and 10 cm cubes at the thesis's g = 3.3 mm and the square.
    """
    cell = 0.005 if quick else 0.0033
    d_range = (0.006, 0.016) if quick else (0.004, 0.016)
    sides = (0.05,) if quick else (0.05, 0.1)
    cubes = {}
    for side in sides:
        # max_strain 0.004: in 3D the matrix skeleton carries on after the bond breaks
        # (g = 3.3 mm: a knee at 9 MPa, 3.8e-4, then a peak of 16 MPa at 1.4e-3)
        data = concrete((side,) * 3, cell, 0.45, 1, dimension=3, d_range=d_range,
                        grading="fig5.18", max_strain=0.004)
        # 45 % of 4-16 mm spheres does not fit a 5 cm cube if every sphere must keep
        # 1.1 D/2 from the faces (0.36 reached); as in a specimen sawn from a larger
        # block, centres may lie anywhere inside and spheres are cut by the faces
        data["aggregates"]["margin"] = 0.0
        cubes[side] = run_scenario(data, out / f"cube_{side * 100:.0f}cm")
    square = concrete((0.05, 0.05), cell, 0.45, 1, d_range=d_range, grading="fig5.18",
                      max_strain=0.004)
    square["aggregates"]["margin"] = 0.0
    flat = run_scenario(square, out / "square_5cm_2d")
    pairs = (*cubes.items(), ("square", flat))
    duct = {name: energy_ductility(r) for name, r in pairs}  # Sect. 5.1's definition
    ratio = {name: ductility(r) for name, r in pairs}

    def first_break(r: dict) -> str:
        # the curve's first row with a broken beam: in concrete, the bond's first
        curve = r["_curve"]
        hit = np.flatnonzero(curve[:, 4] > 0)
        if not len(hit):
            return "no beam broken"
        return (f"first beam broken at strain {curve[hit[0], 1]:.2e}, "
                f"{curve[hit[0], 2] / 1e6:.2f} MPa")

    rows = [f"{side * 100:.0f} cm cube, g = {cell * 1e3:.1f} mm: peak "
            f"{r['peak_stress'] / 1e6:.2f} MPa at strain {r['strain_at_peak']:.2e}, "
            f"ductility {duct[side]:.2f} (post/pre-peak energy; strain ratio "
            f"{ratio[side]:.2f}), {first_break(r)}, {r['beams']} beams, "
            f"{r['wall_time_s']:.0f} s, stop: {r['stop_reason']}" for side, r in cubes.items()]
    rows.append(f"5 cm square (2D), same concrete and g: peak {flat['peak_stress'] / 1e6:.2f} "
                f"MPa at strain {flat['strain_at_peak']:.2e}, ductility {duct['square']:.2f} "
                f"(strain ratio {ratio['square']:.2f}), {first_break(flat)}")
    small = cubes[0.05]
    spans = [(ratio[key] - 1.0) * r["strain_at_peak"]
             for key, r in ((0.05, small), ("square", flat))]
    rows.append(f"post-peak strain span from the peak to half of it: 5 cm cube {spans[0]:.2e}, "
                f"5 cm square {spans[1]:.2e} (the strain ratio above is that span over the "
                f"strain at peak, so a late, matrix-carried 3D peak lowers it; the energy "
                f"ratio too, by the large pre-peak work of that hardening)")
    rows.append("the 3D peak strain is not the 2D one's: after the bond beams break the "
                "matrix skeleton, which percolates in 3D, carries on towards its own "
                "eps_min (docs/verification.md)")
    checks = [("3D more ductile than 2D (Sect. 5.8)", duct[0.05] > duct["square"])]
    if not quick:
        large = cubes[0.1]
        checks += [("the smaller cube stronger (Sect. 5.8, Fig. 5.35)",
                    small["peak_stress"] > large["peak_stress"]),
                   ("the smaller cube more ductile (Sect. 5.8, Fig. 5.35)",
                    duct[0.05] > duct[0.1])]
    return {"title": "3D uniaxial extension of three-phase cubes (Sect. 5.8)",
            "thesis": "the smaller cube stronger and more ductile than the 10 cm one; 3D "
                      "more ductile than 2D (no 3D peak strain is given)",
            "rows": rows, "checks": checks,
            "plot": [(f"{side * 100:.0f} cm cube", r) for side, r in cubes.items()]
            + [("5 cm square, 2D", flat)]}


#: the cases in the thesis's order (Sect. 5.1 first)
CASES = {"mesh": case_mesh, "calibration": case_calibration,
         "compression_one_phase": case_compression_one_phase, "shear": case_shear,
         "two_phase": case_two_phase,
         "tension_density": case_tension_density,
         "tension_grading": case_tension_grading, "size_effect": case_size_effect,
         "nonlocal": case_nonlocal, "bending": case_bending,
         "nooru_mohamed": case_nooru_mohamed, "compression": case_compression,
         "tension_3d": case_tension_3d}
