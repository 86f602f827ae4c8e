"""Sect. 5.1's one-phase compression with eps_max and with rough edges in ``mesolab verify``.

Table 5.1's lattice (k_l = 1, eps_min = 0.0002, E = 20 GPa, a Delaunay mesh with s = 0.6
g), as in the ``calibration`` case, in two studies the calibration case does not run:

* **Figs. 5.3-5.4**, Table 5.1's cases (g)-(l): p = 0.6 to 0.001 with a critical
  compressive strain eps_max = 0.002 (Table 4.6: a beam is removed below -eps_max as
  well as above eps_min), smooth edges. The thesis: "The results are similar to those in
  previous case for p << 0.3. The strength increases with increasing p. The material is
  brittle for p <= 0.01 and p >= 0.3. For p << 0.3 the cracks are inclined (Fig. 5.4
  j,l). In turn, for p >= 0.3, the main crack is horizontal (perpendicular to the loading
  direction, Fig. 5.4 g)";
* **Fig. 5.5**, Table 5.1's cases (a) and (f) (p = 0.6 and 0.001, no eps_max) with very
  rough edges ("horizontal displacements along both edges were assumed to be zero"),
  each beside the same material with smooth edges on the same lattice: "The results
  with very rough edges [...] indicate the appearance of diagonal intersecting cracks
  and stiff wedges in the specimen". The caption's "eps_max = 0.0002" is read as Table
  5.1's eps_min: cases (a) and (f) have no eps_max.

Measures, per lattice (the checks compare lattice means):

* the crack's direction: the main axis of the removed beams' centres
  (:func:`mesolab.analysis.cracks.main_axis_angle`) folded to 0-90 deg from the
  horizontal, :func:`crack_axis`, and that of the crushed beams alone,
  :func:`crushed_axis` (with eps_max and p >= 0.3 they make the one band across the
  square; the check of the horizontal main crack reads it); and the removed beams' own
  mean angle from the horizontal, which is the cracks' angle from the vertical (a beam
  breaks across the crack it bridges;
  :func:`~mesolab.lattice.verify_calibration.broken_inclination`);
* the wedges: the two triangles with a loaded face as base and their apex on the
  vertical centre line half a side in (45 deg sides, half the square's area), and the
  damage density inside them over that outside (removed beams per beam,
  :func:`wedge_damage_ratio`): below 1 where the wedges stay stiff.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mesolab.analysis.cracks import main_axis_angle
from mesolab.analysis.curves import energy_ductility
from mesolab.lattice.verify_calibration import broken_inclination, one_phase, read_broken
from mesolab.lattice.verify_runs import run_scenario, seeds_for
from mesolab.lattice.verify_statistics import difference, finite_median, mean_error

#: Table 5.1 (g)-(l): p with eps_max, Figs. 5.3-5.4
CRUSHING_P = (0.001, 0.01, 0.025, 0.06, 0.3, 0.6)
#: Table 5.1 (g)-(l): the critical compressive strain, ten times eps_min
EPS_MAX = 0.002
#: Fig. 5.5: Table 5.1's cases (f) and (a)
EDGES_P = (0.001, 0.6)
#: "brittle for p <= 0.01 and p >= 0.3": the p of Table 5.1 between them
NOT_BRITTLE_P = (0.025, 0.06)
#: "the main crack is horizontal": the main axis within this of the horizontal, deg
HORIZONTAL_TOLERANCE = 20.0
#: "similar to those in previous case for p << 0.3": the p = 0.001 peaks with and
#: without eps_max within this fraction of each other
SIMILAR = 0.05
#: the runs with eps_max go on to this strain (they crush near eps_max), those of Fig.
#: 5.5 to the calibration case's 0.003; each stops at 0.2 of its peak before
CRUSHING_MAX_STRAIN = 0.004
EDGES_MAX_STRAIN = 0.003


def compression_scenario(size: float, cell: float, p: float, seed: int, edges: str,
                         eps_max: float | None, max_strain: float) -> dict:
    """Table 5.1's one-phase square in uniaxial compression (the calibration case's
    :func:`~mesolab.lattice.verify_calibration.one_phase`) on lattice ``seed``, with
    ``edges`` and, unless None, the critical compressive strain ``eps_max``."""
    data = one_phase("compression", size, cell, p, max_strain)
    data["specimen"]["seed"] = seed
    data["loading"]["edges"] = edges
    if eps_max is not None:
        data["material"]["eps_max"] = eps_max
    return data


def _folded_axis(points: np.ndarray) -> float:
    """:func:`~mesolab.analysis.cracks.main_axis_angle` folded to [0, 90] deg from the
    horizontal (NaN for fewer than two points)."""
    angle = main_axis_angle(points)
    return float(min(angle, 180.0 - angle)) if np.isfinite(angle) else float("nan")


def crack_axis(summary: dict) -> float:
    """Main axis of the removed beams' centres from the horizontal, degrees folded to
    [0, 90] (NaN with fewer than two removed): 0 for a horizontal band of removed
    beams, 90 for a vertical one."""
    return _folded_axis(read_broken(summary)[:, 2:4])


def crushed_axis(summary: dict) -> float:
    """Main axis of the crushed beams' centres (removed below -eps_max) from the
    horizontal, degrees folded to [0, 90]; NaN with fewer than two crushed.

    With eps_max and p >= 0.3 the crushed beams, a few percent of the removed, form one
    band across the square, while the beams removed in tension are spread over all of it
    (most of them in the snap after the peak): the band is the crack that the thesis
    calls the main one (Fig. 5.4 g), and the axis of all removed beams reads the square.
    """
    broken = read_broken(summary)
    return _folded_axis(broken[broken[:, 6] < 0, 2:4])


def crushed_share(summary: dict) -> float:
    """Fraction of the removed beams removed in compression (strain below 0 when
    removed; NaN: none removed)."""
    broken = read_broken(summary)
    return float(np.mean(broken[:, 6] < 0)) if len(broken) else float("nan")


def in_wedges(centres: np.ndarray, size: float) -> np.ndarray:
    """Whether points of a square of side ``size`` (m) lie in its two wedges: the
    triangles with the bottom or top face as base and their apex on the vertical centre
    line at half the side from that face (half the square's area)."""
    x, y = centres[:, 0] / size, centres[:, 1] / size
    depth = 0.5 - np.abs(x - 0.5)  # the wedge's height above its face at this x
    return (y < depth) | (1.0 - y < depth)


def wedge_damage_ratio(data: dict, summary: dict) -> float:
    """Damage density in the wedges (:func:`in_wedges`) over that in the rest of the
    square, each the removed beams per beam there (NaN: none removed); below 1 where
    the wedges stay stiff while the rest cracks."""
    from mesolab.lattice.scenario import parse_scenario
    from mesolab.specimen.build import build_specimen

    broken = read_broken(summary)
    if not len(broken):
        return float("nan")
    size = data["specimen"]["size"][0]
    specimen = build_specimen(parse_scenario(data).specimen)
    beams = specimen.beams
    centres = 0.5 * (specimen.position[beams[:, 0]] + specimen.position[beams[:, 1]])
    inside = in_wedges(centres, size)
    removed = np.zeros(len(beams), dtype=bool)
    removed[broken[:, 1].astype(int)] = True
    density_in = removed[inside].mean() if inside.any() else float("nan")
    density_out = removed[~inside].mean() if (~inside).any() else float("nan")
    return float(density_in / density_out) if density_out > 0 else float("inf")


def measures(data: dict, summary: dict) -> dict:
    """One run's measures, each computed once (two specimen rebuilds: the beam angle's
    and the wedges'): post/pre-peak energy, crushed beams, the removed and the crushed
    beams' main axes, the removed beams' mean angle, the wedge/rest damage density."""
    return {"ductility": energy_ductility(summary),
            "crushed": int(np.sum(read_broken(summary)[:, 6] < 0)),
            "crushed_share": crushed_share(summary),
            "axis": crack_axis(summary), "crushed_axis": crushed_axis(summary),
            "beam_angle": broken_inclination(data, summary),
            "wedge": wedge_damage_ratio(data, summary)}


def _row(label: str, data: dict, summary: dict, m: dict) -> str:
    """A run's report row from its :func:`measures` ``m``."""
    if m["crushed"] > 1:
        band = f" (the {m['crushed']} crushed ones' at {m['crushed_axis']:.0f} deg)"
    else:
        band = f" ({m['crushed']} crushed)" if "eps_max" in data["material"] else ""
    return (f"{label}: peak {abs(summary['peak_stress']) / 1e6:.1f} MPa at strain "
            f"{abs(summary['strain_at_peak']):.2e}, ductility {m['ductility']:.3f}"
            + (" (no softening to half the peak by the run's end)"
               if not np.isfinite(m["ductility"]) else "")
            + f", {summary['broken_beams']} beams removed, their centres' main axis at "
            f"{m['axis']:.0f} deg{band} and the beams at {m['beam_angle']:.0f} deg from "
            f"the horizontal, wedge/rest damage density {m['wedge']:.2f}"
            f"; stop: {summary['stop_reason']}")


def _means(values: dict) -> dict:
    return {key: mean_error(v)[0] for key, v in values.items()}


def planned_runs(size: float, cell: float, seeds) -> list[tuple[str, dict]]:
    """The case's runs in order: (folder relative to the case's, scenario): Table 5.1
    (g)-(l) with eps_max, then Fig. 5.5's two p with rough and with smooth edges, each on
    every lattice of ``seeds``."""
    runs = [(f"eps_max_p{p}/seed_{seed}",
             compression_scenario(size, cell, p, seed, "smooth", EPS_MAX,
                                  CRUSHING_MAX_STRAIN))
            for p in CRUSHING_P for seed in seeds]
    runs += [(f"{face}_p{p}/seed_{seed}",
              compression_scenario(size, cell, p, seed, face, None, EDGES_MAX_STRAIN))
             for p in EDGES_P for face in ("rough", "smooth") for seed in seeds]
    return runs


def case_compression_one_phase(out: Path, quick: bool) -> dict:
    """Figs. 5.3-5.5; quick: a 5 cm square on lattice 1 (about 4.5 min), full: the
    thesis's 10 cm on lattices 1-3 (``--seeds N``), both at g = 2 mm (the calibration
    case's compression cell)."""
    size, cell = (0.05 if quick else 0.1), 0.002
    seeds = seeds_for((1,) if quick else (1, 2, 3))
    # (scenario, summary, measures) of each run, by p with eps_max and by (p, edges)
    crushing: dict[float, list[tuple[dict, dict, dict]]] = {}
    edges: dict[tuple[float, str], list[tuple[dict, dict, dict]]] = {}
    rows = []
    for folder, data in planned_runs(size, cell, seeds):
        summary = run_scenario(data, out / folder)
        m = measures(data, summary)
        p, seed = data["material"]["p"], data["specimen"]["seed"]
        if "eps_max" in data["material"]:
            crushing.setdefault(p, []).append((data, summary, m))
            label = f"eps_max = {EPS_MAX}, p = {p}, lattice {seed}"
        else:
            face = data["loading"]["edges"]
            edges.setdefault((p, face), []).append((data, summary, m))
            label = f"no eps_max, {face} edges, p = {p}, lattice {seed}"
        rows.append(_row(label, data, summary, m))

    def of(runs_by_key: dict, key: str) -> dict:
        return {k: [m[key] for _, _, m in runs] for k, runs in runs_by_key.items()}

    strength = _means({p: [abs(s["peak_stress"]) for _, s, _ in runs]
                       for p, runs in crushing.items()})
    ductility = {p: finite_median(v) for p, v in of(crushing, "ductility").items()}
    axis_mean = _means(of(crushing, "crushed_axis"))
    beams_mean = _means(of(crushing, "beam_angle"))
    crushed = _means(of(crushing, "crushed_share"))
    rows.append("peak strain with eps_max, lattice means ('around 10x smaller' than "
                "concrete's, Sect. 5.1's conclusion 1; reported, not checked): "
                + ", ".join(f"p = {p}: "
                            f"{np.mean([abs(s['strain_at_peak']) for _, s, _ in runs]):.2e}"
                            for p, runs in crushing.items()))
    rows.append("share of the removed beams crushed (strain below -eps_max), lattice "
                "means: " + ", ".join(f"p = {p}: {v:.0%}" for p, v in crushed.items()))

    # a run that never softens to half its peak (NaN) is not brittle: the check fails
    # on it as on a ductile one
    brittle = [ductility[p] for p in CRUSHING_P if p not in NOT_BRITTLE_P]
    brittle_max = max(brittle) if np.all(np.isfinite(brittle)) else float("nan")
    # one of p = 0.025, 0.06 that never softens is the less brittle: +inf in the ranking
    other_min = min(ductility[p] if np.isfinite(ductility[p]) else np.inf
                    for p in NOT_BRITTLE_P)
    high_p = [p for p in CRUSHING_P if p >= 0.3]
    low_p = (0.001, 0.025)  # Fig. 5.4 (l) and (j)
    without = [abs(s["peak_stress"]) for _, s, _ in edges[(0.001, "smooth")]]
    with_eps_max = [abs(s["peak_stress"]) for _, s, _ in crushing[0.001]]
    gap = abs(np.mean(with_eps_max) / np.mean(without) - 1.0)

    edge_beams, edge_wedges = of(edges, "beam_angle"), of(edges, "wedge")
    edge_beams_mean, edge_wedges_mean = _means(edge_beams), _means(edge_wedges)
    n = len(seeds)
    checks = [
        ("eps_max: similar to the case without it for p << 0.3 (p = 0.001 peaks within "
         f"{SIMILAR:.0%}: {np.mean(with_eps_max) / 1e6:.2f} against "
         f"{np.mean(without) / 1e6:.2f} MPa, {gap:.1%}; Sect. 5.1, Fig. 5.3)",
         bool(gap <= SIMILAR)),
        ("eps_max: strength increases with p (lattice means "
         + " / ".join(f"{strength[p] / 1e6:.1f}" for p in CRUSHING_P)
         + " MPa for p = " + " / ".join(f"{p:g}" for p in CRUSHING_P) + "; Fig. 5.3)",
         bool(np.all(np.diff([strength[p] for p in CRUSHING_P]) > 0))),
        ("eps_max: brittle for p <= 0.01 and p >= 0.3, i.e. p = 0.025 and 0.06 less "
         "brittle than each of the others (median post/pre-peak energy "
         + ", ".join(f"{p:g}: {ductility[p]:.3f}" for p in CRUSHING_P) + "; Fig. 5.3)",
         bool(np.isfinite(brittle_max) and other_min > brittle_max)),
        (f"eps_max, p >= 0.3: the main crack horizontal (the crushed beams' main axis "
         f"within {HORIZONTAL_TOLERANCE:.0f} deg of the horizontal: "
         + ", ".join(f"p = {p:g}: {axis_mean[p]:.0f} deg" for p in high_p)
         + "; Fig. 5.4 g)",
         all(axis_mean[p] <= HORIZONTAL_TOLERANCE for p in high_p)),
        ("eps_max, p << 0.3: cracks inclined, the removed beams' mean angle from the "
         "horizontal larger for p = 0.001 and 0.025 than for each p >= 0.3 ("
         + ", ".join(f"{p:g}: {beams_mean[p]:.0f}" for p in (*low_p, *high_p))
         + " deg; Fig. 5.4 j, l)",
         min(beams_mean[p] for p in low_p) > max(beams_mean[p] for p in high_p)),
        ("rough edges: diagonal cracks, the removed beams more inclined than with smooth "
         "edges (mean angle from the horizontal, rough against smooth: "
         + ", ".join(f"p = {p:g}: {edge_beams_mean[(p, 'rough')]:.0f} against "
                     f"{edge_beams_mean[(p, 'smooth')]:.0f} deg ("
                     + difference(edge_beams[(p, 'rough')], edge_beams[(p, 'smooth')], 1.0,
                                  "deg", 1) + ")"
                     for p in EDGES_P) + "; Fig. 5.5)",
         all(edge_beams_mean[(p, "rough")] > edge_beams_mean[(p, "smooth")]
             for p in EDGES_P)),
        ("rough edges: stiff wedges, the damage density in the 45-degree triangles on the "
         "loaded faces below the rest's ("
         + ", ".join(f"p = {p:g}: {edge_wedges_mean[(p, 'rough')]:.2f}, smooth edges "
                     f"{edge_wedges_mean[(p, 'smooth')]:.2f}" for p in EDGES_P)
         + f"; lattice means of {n}; Fig. 5.5)",
         all(edge_wedges_mean[(p, "rough")] < 1.0 for p in EDGES_P)),
    ]
    # Fig. 5.3's curves; Fig. 5.5's p = 0.6 runs carry 60 MPa at 0.003 and would flatten
    # them (their peaks are in the rows)
    plot = [(f"eps_max, p = {p:g}, lattice {seeds[0]}", crushing[p][0][1])
            for p in CRUSHING_P]
    return {"title": "One-phase compression with eps_max and rough edges (Sect. 5.1, "
                     "Figs. 5.3-5.5)",
            "thesis": "with eps_max = 0.002: similar to the case without it for p << 0.3, "
                      "strength rising with p, brittle for p <= 0.01 and p >= 0.3, cracks "
                      "inclined for p << 0.3 and the main crack horizontal for p >= 0.3; "
                      "with very rough edges: diagonal intersecting cracks and stiff "
                      "wedges",
            "rows": rows, "checks": checks, "plot": plot}
