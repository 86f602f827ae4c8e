"""``mesolab verify [--quick] [--out DIR]``: the Chapter 5 cases beside the thesis.

Every case is a set of ordinary lattice scenarios; each one is written as
``DIR/<case>/<run>/scenario.toml`` and reproduced by ``mesolab run`` on that file. The
report ``DIR/report.md`` puts each measured quantity next to what the thesis reports
(section numbers), with PASS/FAIL where the thesis gives a number or a trend, and the
wall time of every case. Nothing here is tuned to the thesis's numbers.

mesolab's stress is normalised so that a one-phase specimen's elastic slope equals E
(``analysis/stress.py``); the thesis's stress normalisation differs, so its strengths
(0.7-1.7 MPa) are compared as trends, and strains are compared directly.
``--quick`` uses smaller specimens, coarser g and fewer seeds than the thesis (listed in
the report), so its numbers are indicative; the full suite uses larger ones.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

ONE_PHASE = {"eps_min": 0.0005, "p": 0.6, "p_compression": 0.2}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--quick", action="store_true",
                        help="smaller specimens, coarser g, fewer seeds (a few minutes)")
    parser.add_argument("--out", default="mesolab-verify", metavar="DIR",
                        help="output folder (default: mesolab-verify)")
    parser.add_argument("--only", default=None, metavar="CASES",
                        help="comma-separated case names to run (default: all)")


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return repr(value)


def dump_toml(data: dict) -> str:
    """TOML text of a scenario (tables of scalars and lists, as the cases use)."""
    lines = []
    for table, values in data.items():
        lines.append(f"[{table}]")
        lines += [f"{k} = {_toml_value(v)}" for k, v in values.items()]
        lines.append("")
    return "\n".join(lines)


def run_scenario(data: dict, out: Path) -> dict:
    """Write ``out/scenario.toml`` and run it there (the same as ``mesolab run``)."""
    from mesolab.lattice.runner import LatticeRun, prepare_output
    from mesolab.lattice.scenario import parse_scenario
    from mesolab.lattice.setup_from_scenario import materials_and_phases

    out.mkdir(parents=True, exist_ok=True)
    (out / "scenario.toml").write_text(dump_toml(data))
    scenario = parse_scenario(data)
    prepare_output(out, resume=False, overwrite=True)
    specimen, materials, phase = materials_and_phases(scenario)
    run = LatticeRun(scenario, out, quiet=True, materials=materials, phase=phase,
                     specimen=specimen)
    summary = run.run()
    curve = np.loadtxt(out / "curve.csv", delimiter=",", skiprows=1, ndmin=2)
    summary["_curve"] = curve
    summary["_out"] = str(out)
    return summary


def concrete(size, cell, fraction, seed, test="tension", d_range=(0.002, 0.008),
             max_strain=0.002, every=100, dimension=2, grading="fig5.17"):
    return {
        "specimen": {"dimension": dimension, "size": list(size), "cell": cell, "seed": seed},
        "phases": {"preset": "three-phase"},
        "aggregates": {"grading": grading, "fraction": fraction, "d_min": d_range[0],
                       "d_max": d_range[1], "seed": seed},
        "loading": {"test": test, "max_strain": max_strain,
                    "stop_at_fraction_of_peak": 0.2},
        "output": {"every": every, "vtk_every": 0},
    }


def ductility(summary: dict, fraction: float = 0.5) -> float:
    """Post-peak ductility: the strain at which the stress falls for good below
    ``fraction`` of its peak, over the strain at peak (1: perfectly brittle).

    "For good" is the last recorded point at or above ``fraction * peak`` (the lattice's
    stress oscillates as beams break, so a first crossing may be followed by a recovery),
    the crossing linearly interpolated to the next row. NaN when the stress never falls
    that far: the run stopped (max_strain, max_steps) before the softening branch did.
    """
    curve = summary["_curve"]
    strain, stress = np.abs(curve[:, 1]), np.abs(curve[:, 2])
    peak = int(np.argmax(stress))
    if not strain[peak] > 0:
        return float("nan")
    level = fraction * stress[peak]
    last = peak + int(np.flatnonzero(stress[peak:] >= level)[-1])
    if last == len(stress) - 1:
        return float("nan")
    s0, s1 = stress[last], stress[last + 1]
    t = (s0 - level) / (s0 - s1) if s0 > s1 else 0.0
    end = strain[last] + t * (strain[last + 1] - strain[last])
    return float(end / strain[peak])


def nonlinearity(summary: dict, detail: bool = False):
    """Pre-peak non-linearity of the specimen's own curve (Sect. 5.3): 1 - secant / E0.

    The thesis names no measure; it reads the curvature of the part of its
    stress-strain curves before the peak (Figs. 5.17-5.20) and ties it to the bond
    beams that break before the peak ("this micro-cracking is responsible for the
    non-linear behavior in the pre-peak part"; at high density "the pre-peak
    non-linearity does not appear"). Here::

        nonlinearity = 1 - sigma_peak / (E0 eps_peak)

    the secant to the peak over E0, the specimen's *own* initial tangent
    (``young_modulus``: the slope of its curve in the stress calibration's elastic
    window, intercept ~0; not the nominal E of the phases). 0 for a curve linear up to
    its peak. It is measured at the global maximum, as the thesis's "peak": on a coarse
    specimen the stress may drop at a first macro-crack and climb again past that first
    top (low density: diffuse de-bonding keeps the matrix loaded), and that whole part
    is pre-peak. Where two maxima nearly tie (5 x 5 cm, g = 2 mm, 50 %, seed 1: 7.82 MPa
    at 3.4e-4 and 7.88 MPa at 6.8e-4) the value jumps (0.01 or 0.50); see the mean over
    seeds in :func:`case_tension_density`.

    With ``detail`` a dict: ``nonlinearity`` and ``broken_before`` (beams removed up to
    the peak: the pre-peak micro-cracking itself).
    """
    e0 = summary["young_modulus"]
    eps = summary["strain_at_peak"]
    value = (float(1.0 - summary["peak_stress"] / (e0 * eps))
             if eps > 0 and e0 > 0 else float("nan"))
    if not detail:
        return value
    curve = summary["_curve"]
    peak = int(np.argmax(np.abs(curve[:, 2])))
    return {"nonlinearity": value, "broken_before": int(curve[peak, 4])}


def bond_share(summary: dict) -> float:
    broken = summary["broken_by_phase"]
    total = sum(broken.values())
    return broken.get("bond", 0) / total if total else float("nan")


# -- the cases ---------------------------------------------------------------------------
def case_tension_density(out: Path, quick: bool) -> dict:
    from mesolab.analysis.stress import thesis_stress_from_calibrated
    from mesolab.lattice.runner import LatticeRun
    from mesolab.lattice.scenario import parse_scenario
    from mesolab.lattice.setup_from_scenario import materials_and_phases

    # The thesis: 200 x 200 mm, g = 1 mm, 25 % and 50 %, five runs each. Quick: 5 x 5 cm,
    # g = 2 mm, three seeds (one coarse run is dominated by where its few cracks fall);
    # full: 10 x 10 cm, g = 1 mm (~3 min a run on one core), two seeds.
    size, cell, seeds = ((0.05, 0.05), 0.002, (1, 2, 3)) if quick else ((0.1, 0.1), 0.001, (1, 2))
    fractions = (0.25, 0.4, 0.5)  # 0.6 cannot be placed with the 1.1 (D1+D2)/2 rule

    def literal(data: dict, summary: dict) -> tuple[float, float, int]:
        # Eq. 4.24 as printed (F/A = sum k_l E eps |n.n_A| over the crossing beams) and
        # per crossing beam, at the peak; the section is rebuilt from the same scenario
        # (deterministic) because the run keeps its gauge to itself.
        scenario = parse_scenario(data)
        specimen, materials, phase = materials_and_phases(scenario)
        gauge = LatticeRun(scenario, out, quiet=True, materials=materials, phase=phase,
                           specimen=specimen).gauge
        factor, count = summary["stress_scale_lambda"], len(gauge.section)
        total = thesis_stress_from_calibrated(summary["peak_stress"], factor, gauge.k_sum)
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
                          total, per_beam, count))
            runs.setdefault(f, r)
    rows = [(f"fraction {f}, seed {seed}: peak stress {s / 1e6:.2f} MPa (Eq. 4.24 literal: "
             f"{t / 1e6:.1f} MPa over {c} beams, {p / 1e6:.2f} MPa per beam), strain at "
             f"peak {e:.2e}, pre-peak non-linearity {n:.2f} ({k} beams broken before the "
             f"peak), bond share of broken {b:.2f}")
            for f, seed, s, e, n, k, b, t, p, c in table]

    def mean(column: int) -> list[float]:
        return [float(np.mean([row[column] for row in table if row[0] == f]))
                for f in fractions]

    strength, strain, nonlin, bond = mean(2), mean(3), mean(4), mean(6)
    per_beam = mean(8)
    rows += [(f"mean of {len(seeds)} at fraction {f}: peak stress {s / 1e6:.2f} MPa "
              f"({p / 1e6:.2f} MPa per beam by Eq. 4.24), strain at peak {e:.2e}, "
              f"non-linearity {n:.2f}, bond share {b:.2f}")
             for f, s, p, e, n, b in zip(fractions, strength, per_beam, strain, nonlin,
                                         bond, strict=True)]
    if quick:
        rows.append("quick mode's 5 x 5 cm, g = 2 mm specimen overestimates the peak strain "
                    "at low density (the size and g both matter; 10 x 10 cm, g = 1 mm is "
                    "inside 0.0002-0.0006: docs/concrete.md, Sect. 5.3 part)")
    checks = [
        ("strength falls with aggregate density (Sect. 5.3, seed means)",
         strength[-1] < strength[0]),
        ("pre-peak non-linearity falls with density (Sect. 5.3, seed means)",
         nonlin[-1] < nonlin[0]),
        ("bond fracture dominates at high density (Sect. 5.3)", bond[-1] > 0.5),
        ("peak strain 0.0002-0.0006 (Sect. 5.3, seed means)",
         all(2e-4 <= e <= 6e-4 for e in strain)),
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


def case_size_effect(out: Path, quick: bool) -> dict:
    from mesolab.analysis.size_effect import fit_size_effect, plot_size_effect

    sizes = (0.03, 0.05, 0.08) if quick else (0.05, 0.1, 0.2)
    seeds = (1, 2) if quick else (1, 2, 3)
    cell = 0.002 if quick else 0.001
    results = []
    for d in sizes:
        for seed in seeds:
            r = run_scenario(concrete((d, d), cell, 0.4, seed), out / f"D{d}_seed{seed}")
            results.append((d, r["peak_stress"], ductility(r)))
    size = [r[0] for r in results]
    strength = [r[1] for r in results]
    mean = {d: np.mean([r[1] for r in results if r[0] == d]) for d in sizes}
    duct = {d: np.mean([r[2] for r in results if r[0] == d]) for d in sizes}
    rows = [f"D = {d * 1e3:.0f} mm: mean peak {mean[d] / 1e6:.2f} MPa, ductility "
            f"{duct[d]:.2f} ({len(seeds)} seeds)" for d in sizes]
    fit_ok = False
    try:
        fit = fit_size_effect(size, strength)
        plot_size_effect(size, strength, fit, out / "size_effect.png")
        rows.append(f"Eq. 3.6 fit: B f_t = {fit.b_ft / 1e6:.3g} MPa, D0 = "
                    f"{fit.d0 * 1e3:.3g} mm (+- {fit.d0_error * 1e3:.2g} mm)")
        fit_ok = True
    except Exception as error:  # e.g. strengths that do not fall with size
        rows.append(f"Eq. 3.6 fit not possible: {error}")
    checks = [("smaller specimens stronger (Sect. 5.4)", mean[sizes[0]] > mean[sizes[-1]]),
              ("smaller specimens more ductile (Sect. 5.4)", duct[sizes[0]] > duct[sizes[-1]]),
              ("size-effect law fitted", fit_ok)]
    return {"title": "Size effect in tension (Sect. 5.4, Eq. 3.6)",
            "thesis": "smaller specimens stronger and more ductile; experiments: D0 = "
                      "6.3 mm, B = 81.89 (sand concrete, Fig. 3.19a)",
            "rows": rows, "checks": checks, "image": "size_effect.png"}


def case_nonlocal(out: Path, quick: bool) -> dict:
    # Sect. 5.5 (Figs. 5.24-5.25) is one-phase material: p = 0.6, local eps_min = 0.0002
    # (Table 5.2 row 1), l_c = 0, g, 2g, 3g. In three-phase concrete the average mixes
    # bond beams (eps_min 0.0005) with stiff aggregate and matrix beams, which lifts the
    # bond's threshold, spreads the damage and turns the curve into a rising plateau cut
    # off by max_strain, with no softening branch to measure.
    size, cell = ((0.05, 0.05), 0.002) if quick else ((0.1, 0.1), 0.002)
    factors = (0, 1, 2) if quick else (0, 1, 2, 3)
    lengths = tuple(f * cell for f in factors)
    runs = []
    for lc in lengths:
        data = {"specimen": {"dimension": 2, "size": list(size), "cell": cell, "seed": 1},
                "material": {"k_l": 1.0, "p": 0.6, "eps_min": 0.0002, "young": 20e9},
                # every 10 steps: the local specimen's drop takes ~200 steps
                "loading": {"test": "tension", "max_strain": 0.003,
                            "stop_at_fraction_of_peak": 0.2},
                "output": {"every": 10, "vtk_every": 0}}
        if lc > 0:
            data["nonlocal"] = {"length": lc}
        runs.append(run_scenario(data, out / f"lc_{lc * 1e3:.1f}mm"))
    strength = [r["peak_stress"] for r in runs]
    strain = [r["strain_at_peak"] for r in runs]
    duct = [ductility(r) for r in runs]
    rows = [f"l_c = {f} g = {lc * 1e3:.1f} mm: peak {s / 1e6:.2f} MPa, strain at peak "
            f"{e:.2e}, ductility (strain at half the peak after it / strain at peak) "
            f"{d:.3f}, stop: {r['stop_reason']}"
            for f, lc, s, e, d, r in zip(factors, lengths, strength, strain, duct, runs,
                                         strict=True)]
    checks = [("strength grows with l_c (Sect. 5.5)", strength[-1] > strength[0]),
              ("peak strain grows with l_c (Sect. 5.5)", strain[-1] > strain[0]),
              ("ductility grows with l_c (Sect. 5.5)", duct[-1] > duct[0])]
    return {"title": "Non-local strain, one-phase material (Sect. 4.6, 5.5)",
            "thesis": "strength, peak strain and ductility grow with l_c (10 x 10 cm, "
                      "p = 0.6, local eps_min = 0.0002, l_c = 0, g, 2g, 3g)",
            "rows": rows, "checks": checks,
            "plot": [(f"l_c {lc * 1e3:.1f} mm", r) for lc, r in zip(lengths, runs,
                                                                    strict=True)]}


def bending(depth, cell, seed=1, d_range=(0.004, 0.008)):
    return {
        "specimen": {"dimension": 2, "cell": cell, "seed": seed},
        "phases": {"preset": "three-phase"},
        "aggregates": {"grading": "fig5.17", "fraction": 0.4, "d_min": d_range[0],
                       "d_max": d_range[1], "seed": seed},
        "loading": {"test": "three_point_bending", "depth": depth, "thickness": 0.04,
                    "max_deflection": depth / 250, "stop_at_fraction_of_peak": 0.4},
        "output": {"every": 200, "vtk_every": 0},
    }


def case_bending(out: Path, quick: bool) -> dict:
    cell = 0.004 if quick else 0.002
    # D = 40 mm at g = 4 mm is 10 cells deep with a one-cell notch: no peak by D/250,
    # sigma_N 4.5 f_t. Quick mode keeps the thesis's sizes on the coarser grid (3 min)
    depths = (0.08, 0.16)
    d_range = (0.004, 0.008) if quick else (0.002, 0.008)
    runs = [run_scenario(bending(d, cell, d_range=d_range), out / f"D{d * 1e3:.0f}mm")
            for d in depths]
    rows, brittleness = [], []
    for d, r in zip(depths, runs, strict=True):
        curve = r["_curve"]
        peak = int(np.argmax(curve[:, 2]))
        after = np.flatnonzero(curve[peak:, 2] < 0.7 * curve[peak, 2])
        drop = (curve[peak + after[0], 1] - curve[peak, 1]) / curve[peak, 1] if len(
            after) else float("inf")
        brittleness.append(drop)
        broken = np.loadtxt(Path(r["_out"]) / "broken.csv", delimiter=",", skiprows=1,
                            ndmin=2)
        first = broken[: max(3, len(broken) // 10)]
        from_notch = bool(np.all(np.abs(first[:, 2] - r["scenario"]["specimen"]["size"][0]
                                        / 2) < 0.25 * d))
        span = 3 * d  # bending(): the default span
        nominal = 1.5 * r["peak_force"] * span / (0.04 * d**2)
        rows.append(f"D = {d * 1e3:.0f} mm: peak force {r['peak_force'] / 1e3:.2f} kN "
                    f"(sigma_N = 1.5 F S / (b D^2) = {nominal / 1e6:.1f} MPa) at "
                    f"deflection {r['deflection_at_peak'] * 1e3:.3f} mm; post-peak "
                    f"deflection to 70 % of peak / deflection at peak {drop:.2f}; first "
                    f"broken beams at the notch: {from_notch}")
        r["_from_notch"] = from_notch
    checks = [("larger beam carries more force (Sect. 5.7)",
               runs[1]["peak_force"] > runs[0]["peak_force"]),
              ("nominal strength falls with size (Sect. 5.7)",
               runs[1]["peak_force"] / depths[1] < runs[0]["peak_force"] / depths[0]),
              ("crack starts at the notch (Figs. 5.30, 5.32)",
               all(r["_from_notch"] for r in runs))]
    if not quick:
        checks.append(("peak forces within 30 % of 2.5 kN / 4 kN (Sect. 5.7)",
                       abs(runs[0]["peak_force"] - 2.5e3) < 750
                       and abs(runs[1]["peak_force"] - 4e3) < 1200))
    return {"title": "Three-point bending (Sect. 5.7, Fig. 3.13)",
            "thesis": "peak force about 2.5 kN (D = 80 mm) and 4 kN (D = 160 mm), 40 mm "
                      "thick, the larger beam more brittle, crack from the notch",
            "rows": rows, "checks": checks,
            "plot_force": [(f"D = {d * 1e3:.0f} mm", r) for d, r in zip(depths, runs,
                                                                       strict=True)]}


#: broken beams whose centres are closer than this (in cells g) belong to one crack
NM_CRACK_LINK = 1.2
#: a crack starts at a notch when one of its beams lies this close (in g) to the tip
NM_TIP_REACH = 2.0


def crack_spread(out: Path, side: float, notch_depth: float, cell: float) -> dict:
    """Path of the two macro-cracks from the notch tips of a Nooru-Mohamed run (Fig. 5.11).

    Read from the run's last snapshot (``lattice_*.vtu``: initial node positions and the
    broken flags). Broken beams that share a node form a cluster (a crack through a
    triangle lattice cuts two edges of each triangle it crosses, and they share a node);
    the macro-cracks are the clusters that reach within 2 ``cell`` of a notch tip, so
    scattered damage and cracks that do not start at a notch (Fig. 5.11 d) are left out
    and counted. A macro-crack beam left of mid-width belongs to the left notch's crack,
    the others to the right's. For each crack the offset o of a beam centre from the
    notch line is signed positive in the sense shear opens it (the upper-left face is
    pushed in +x, the lower-right one held: principal tension along (1, 1), so the left
    crack runs down and the right one up), against the distance s >= 0 from its tip; the
    crack's inclination is atan(sum s o / sum s^2) (least squares through the tip).

    Parameters
    ----------
    out : Path
        Run folder.
    side, notch_depth, cell : float
        Specimen side, notch depth and mesh cell g, m.

    Returns
    -------
    dict
        ``angle_left``, ``angle_right`` (deg, positive in the shear sense; about 0 for a
        crack along the notch line), ``angle`` (of the mean slope of the two), ``offset``
        (RMS of o over both cracks / side), ``macro`` and ``broken`` (beam counts) and
        ``rms_all`` (RMS of (y - side/2)/side over every broken beam: the former
        measure, which mixes both cracks and scattered damage).
    """
    import meshio
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    mesh = meshio.read(sorted(Path(out).glob("lattice_*.vtu"))[-1])
    initial = (mesh.points - mesh.point_data["displacement"])[:, :2]
    ends = mesh.cells[0].data
    broken = np.flatnonzero(mesh.cell_data["broken"][0] != 0)
    nan = float("nan")
    result = {"angle_left": nan, "angle_right": nan, "angle": nan, "offset": nan,
              "macro": 0, "broken": len(broken), "rms_all": nan}
    if len(broken) == 0:
        return result
    centre = 0.5 * (initial[ends[broken, 0]] + initial[ends[broken, 1]])
    result["rms_all"] = float(np.sqrt(np.mean(((centre[:, 1] - side / 2) / side) ** 2)))
    # cracks: broken beams whose centres lie within LINK cells of each other (single
    # linkage); a truss-like lattice (p -> 0) breaks beams that need not share nodes
    from scipy.spatial import cKDTree

    pairs = cKDTree(centre).query_pairs(NM_CRACK_LINK * cell, output_type="ndarray")
    k = len(broken)
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(k, k))
    _, label = connected_components(graph, directed=False)
    tips = np.array([[notch_depth, side / 2], [side - notch_depth, side / 2]])
    reach = np.linalg.norm(centre[:, None, :] - tips[None], axis=2) <= NM_TIP_REACH * cell
    at_tip = [np.isin(label, np.unique(label[reach[:, j]])) for j in (0, 1)]
    macro = at_tip[0] | at_tip[1]
    result["macro"] = int(macro.sum())
    # a beam of a crack that reached one tip only belongs to that tip's crack; of a
    # crack joining both, to the nearer half
    left_part = at_tip[0] & (~at_tip[1] | (centre[:, 0] < side / 2))
    right_part = at_tip[1] & ~left_part
    x, y = centre[:, 0], centre[:, 1]
    slopes, offsets = [], []
    for name, part, distance, sense in (
            ("left", left_part, x - notch_depth, -1.0),
            ("right", right_part, side - notch_depth - x, 1.0)):
        s = np.maximum(distance[part], 0.0)
        o = sense * (y[part] - side / 2)
        offsets.append(o)
        if len(s) < 2 or not np.sum(s * s) > 0:
            continue
        slope = float(np.sum(s * o) / np.sum(s * s))
        result[f"angle_{name}"] = float(np.degrees(np.arctan(slope)))
        slopes.append(slope)
    if slopes:
        result["angle"] = float(np.degrees(np.arctan(np.mean(slopes))))
    every = np.concatenate(offsets)
    if len(every):
        result["offset"] = float(np.sqrt(np.mean(every**2)) / side)
    return result


#: Path 4c holds the shear at F_s,max, the largest shear force the specimen sustains
#: without tension (Sect. 5.1: 27.38 kN = F_s,max for the 200 x 50 mm concrete prism).
#: The model's own capacity is measured first: mesolab's strengths are 4-5x the
#: thesis's (docs/lattice.md), so 27.38 kN x side / 0.2 m held only 0.11-0.21 of the
#: model's first-failure shear (100 and 50 mm sides) and the cracks came out along the
#: notch line for both p. 0.6 of the first-failure shear (chosen before the bottom face
#: was freed horizontally: at 0.9 the glued-bottom p = 0.001 prism failed at its
#: bottom-left corner under the held shear, before any tension).
NM_4C_FRACTION = 0.6
#: shear target of the capacity run: far above any capacity (the ramp never ends)
NM_NO_TARGET = 1e12


def nooru_mohamed(side, cell, p, eps_min, seed=1, shear_force=None):
    """Scenario of the Nooru-Mohamed prism (one-phase material, Sect. 5.1).

    ``shear_force`` (N) is the held shear of path 4c; ``None`` gives the capacity run:
    the shear ramp (one increment per step) goes on until the shear force has fallen
    below 0.8 of its maximum (the runner's ``shear_failure_before_target``), and that
    maximum (``shear_force_max``) is F_s,max.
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

    Each p first runs shear alone (``nooru_mohamed(..., shear_force=None)``); the 4c run
    then holds NM_4C_FRACTION of that run's largest shear force. With the runner's stop
    rules the shear-only run ends at its first broken beam, so that force is the
    first-failure shear, a lower bound of F_s,max.
    """
    side, cell = (0.1, 0.0025) if quick else (0.2, 0.0025)
    notch = 0.125 * side
    rows, angles, offsets = [], {}, {}
    for p in (0.6, 0.001):
        capacity = run_scenario(nooru_mohamed(side, cell, p, 0.002), out / f"p{p}_shear")
        f_s = capacity["shear_force_max"]
        r = run_scenario(nooru_mohamed(side, cell, p, 0.002, shear_force=NM_4C_FRACTION * f_s),
                         out / f"p{p}")
        m = crack_spread(Path(r["_out"]), side, notch, cell)
        angles[p], offsets[p] = m["angle"], m["offset"]
        rows.append(f"p = {p}: shear alone fails at {f_s / 1e3:.1f} kN ({capacity['stop_reason']}"
                    f"); 4c holds {r['shear_force_held_mean'] / 1e3:.1f} kN (target "
                    f"{r['shear_force_target'] / 1e3:.1f} kN, {r['control_phase']}), peak "
                    f"tension {r['peak_force'] / 1e3:.1f} kN; macro-cracks {m['macro']} of "
                    f"{m['broken']} broken beams, inclination from the tips (shear sense) "
                    f"left {m['angle_left']:.0f} deg, right {m['angle_right']:.0f} deg, mean "
                    f"{m['angle']:.0f} deg, RMS offset {m['offset']:.3f} side (all broken "
                    f"beams: {m['rms_all']:.3f}); stop: {r['stop_reason']}")
    checks = [("p = 0.6 cracks incline more from the notch line than p = 0.001 (Fig. 5.11)",
               bool(angles[0.6] > angles[0.001]))]
    return {"title": "Nooru-Mohamed path 4c (Sect. 5.1, Fig. 5.11)",
            "thesis": "curved cracks with p = 0.6 and eps_min = 0.002, horizontal cracks "
                      "with p = 0.001 (there with eps_min = 0.0002; here 0.002 for both); "
                      "4c holds the shear at F_s,max (27.38 kN for the 200 x 50 mm prism)",
            "rows": rows, "checks": checks}


def case_compression(out: Path, quick: bool) -> dict:
    size, cell = ((0.05, 0.05), 0.002) if quick else ((0.1, 0.1), 0.001)
    r = run_scenario(concrete(size, cell, 0.4, 1, test="compression", max_strain=0.006),
                     out / "compression")
    t = run_scenario(concrete(size, cell, 0.4, 1), out / "tension")
    ratio = abs(r["peak_stress"]) / t["peak_stress"]
    rows = [f"compressive peak {abs(r['peak_stress']) / 1e6:.2f} MPa at strain "
            f"{r['strain_at_peak']:.2e}; tensile peak {t['peak_stress'] / 1e6:.2f} MPa; "
            f"ratio {ratio:.1f}"]
    checks = [("compressive strength well above tensile (Sect. 5.6)", ratio > 3)]
    return {"title": "Uniaxial compression, three-phase (Sect. 5.6)",
            "thesis": "compressive strength about 10x the tensile one, inclined cracks",
            "rows": rows, "checks": checks}


def case_tension_3d(out: Path, quick: bool) -> dict:
    cell = 0.005 if quick else 0.0033
    data = concrete((0.05, 0.05, 0.05), cell, 0.45, 1, dimension=3,
                    d_range=(0.006, 0.016) if quick else (0.004, 0.016), grading="fig5.18")
    # 45 % of 6-16 mm spheres does not fit a 5 cm cube if every sphere must keep 1.1 D/2
    # from the faces (0.36 reached); as in a specimen sawn from a larger block, centres
    # may lie anywhere inside and spheres are cut by the faces
    data["aggregates"]["margin"] = 0.0
    r = run_scenario(data, out / "cube_5cm")
    duct = ductility(r)
    rows = [f"5 cm cube, g = {cell * 1e3:.1f} mm: peak {r['peak_stress'] / 1e6:.2f} MPa at "
            f"strain {r['strain_at_peak']:.2e}, ductility {duct:.2f}, "
            f"{r['beams']} beams, {r['wall_time_s']:.0f} s"]
    checks = [("peak strain 0.0002-0.0006 (Sect. 5.8, as in 2D)",
               2e-4 <= r["strain_at_peak"] <= 6e-4)]
    return {"title": "3D uniaxial extension of a 5 cm cube (Sect. 5.8)",
            "thesis": "the smaller cube stronger and more ductile than the 10 cm one; 3D "
                      "more ductile than 2D",
            "rows": rows, "checks": checks}


CASES = {"tension_density": case_tension_density, "size_effect": case_size_effect,
         "nonlocal": case_nonlocal, "bending": case_bending,
         "nooru_mohamed": case_nooru_mohamed, "compression": case_compression,
         "tension_3d": case_tension_3d}


def _plot(out: Path, name: str, result: dict) -> str | None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if "plot" in result:
        figure, axes = plt.subplots(figsize=(6, 4), dpi=110)
        for label, r in result["plot"]:
            axes.plot(r["_curve"][:, 1], r["_curve"][:, 2] / 1e6, label=label)
        axes.set_xlabel("strain [-]")
        axes.set_ylabel("stress [MPa]")
    elif "plot_force" in result:
        figure, axes = plt.subplots(figsize=(6, 4), dpi=110)
        for label, r in result["plot_force"]:
            axes.plot(r["_curve"][:, 1] * 1e3, r["_curve"][:, 2] / 1e3, label=label)
        axes.set_xlabel("deflection [mm]")
        axes.set_ylabel("force [kN]")
    else:
        return result.get("image")
    axes.legend()
    axes.grid(alpha=0.3)
    axes.set_title(result["title"], fontsize=9)
    figure.tight_layout()
    path = out / name / f"{name}.png"
    figure.savefig(path)
    plt.close(figure)
    return f"{name}.png"


def run(args) -> int:
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    names = list(CASES) if not args.only else [n.strip() for n in args.only.split(",")]
    from mesolab.errors import InputError

    unknown = [n for n in names if n not in CASES]
    if unknown:
        raise InputError(f"--only {unknown[0]!r} is not a case (expected "
                         f"{', '.join(CASES)})")
    lines = ["# mesolab verify: Chapter 5 of the thesis", "",
             f"Mode: {'quick' if args.quick else 'full'}. Each run's scenario is "
             "`<case>/<run>/scenario.toml` (`mesolab run` reproduces it). Stresses use "
             "mesolab's normalisation (elastic slope = E); compare trends and strains "
             "with the thesis, not its MPa values.", ""]
    total = time.perf_counter()
    failures = 0
    for name in names:
        started = time.perf_counter()
        case_dir = out / name
        case_dir.mkdir(exist_ok=True)
        print(f"mesolab verify: {name} ...", flush=True)
        try:
            result = CASES[name](case_dir, args.quick)
            image = _plot(out, name, result)
        except Exception as error:  # one case failing must not hide the others
            result = {"title": name, "thesis": "", "rows": [f"ERROR: {error!r}"],
                      "checks": [("case ran", False)]}
            image = None
        wall = time.perf_counter() - started
        lines += [f"## {result['title']}", "", f"Thesis: {result['thesis']}.", "",
                  "Measured:", ""] + [f"- {row}" for row in result["rows"]] + [""]
        for label, ok in result["checks"]:
            lines.append(f"- **{'PASS' if ok else 'FAIL'}** {label}")
            failures += 0 if ok else 1
        if image:
            lines += ["", f"![{name}]({name}/{image})"]
        lines += ["", f"Wall time: {wall:.0f} s. Reproduce: `mesolab verify "
                  f"{'--quick ' if args.quick else ''}--only {name}`.", ""]
        print(f"mesolab verify: {name} done in {wall:.0f} s", flush=True)
    lines.append(f"Total wall time: {time.perf_counter() - total:.0f} s; "
                 f"{failures} check(s) failed.")
    (out / "report.md").write_text("\n".join(lines) + "\n")
    print(f"mesolab verify: report {out / 'report.md'} ({failures} check(s) failed)")
    return 0
