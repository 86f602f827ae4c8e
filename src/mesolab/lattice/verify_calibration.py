"""Sect. 5.1 in ``mesolab verify``: the calibration of p = k_b / k_l in one-phase material.

Table 5.1's lattice (k_l = 1, eps_min = 0.0002, E = 20 GPa, a Delaunay mesh with s = 0.6 g)
in uniaxial tension with a small side notch and smooth edges (Fig. 5.6: cases (b), (d),
(f), p = 0.3, 0.025, 0.001) and in uniaxial compression with smooth edges (Figs. 5.1-5.2:
cases (a)-(f), p = 0.6 to 0.001, beams removed in tension only: eps_max is abandoned in
Sect. 5.1). The thesis's statements, each checked as it is worded:

* tension: "The material behaves in the elastic-purely brittle way for all values of p.
  The strength increases with increasing p, and the brittleness increases with
  decreasing p. The overall vertical strain corresponding to the peak stress values is
  about 0.00007-0.00009 (thus it is smaller than the local eps_min). [...] The main
  crack is always initiated at the notch and then propagates almost horizontally";
* compression: "The strength and ductility [...] increase with increasing stiffness
  parameter p. [...] brittle for p = 0.001. In the last case, the vertical global strain
  corresponding to the material strength in compression is about 0.0003 [...]. The
  cracks are predominantly vertical (parallel to the loading direction) if p > 0.2 [...].
  In the case of p < 0.1, the predominant cracks are more inclined".
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from mesolab.analysis.curves import energy_ductility, nonlinearity
from mesolab.lattice.verify_runs import run_scenario

#: Fig. 5.6's cases (b), (d), (f) of Table 5.1
TENSION_P = (0.001, 0.025, 0.3)
#: Figs. 5.1-5.2: Table 5.1's cases (a)-(f)
COMPRESSION_P = (0.001, 0.01, 0.025, 0.06, 0.3, 0.6)
#: Sect. 5.1, tension: "about 0.00007-0.00009"
THESIS_TENSION_PEAK_STRAIN = (0.00007, 0.00009)
#: Sect. 5.1, compression with p = 0.001: "about 0.0003"
THESIS_BRITTLE_COMPRESSION_PEAK_STRAIN = 0.0003
#: half a unit of the last digit the thesis gives (1e-5 and 1e-4): "about" read at the
#: thesis's own precision
TENSION_STRAIN_READING = 0.5e-5
COMPRESSION_STRAIN_READING = 0.5e-4
#: "elastic-purely brittle": linear up to the peak, read as a pre-peak non-linearity
#: (1 - secant / E0, ``curves.nonlinearity``) below this
PURELY_BRITTLE_NONLINEARITY = 0.05
#: Table 5.1: local eps_min of every case
EPS_MIN = 0.0002


def one_phase(test: str, size: float, cell: float, p: float, max_strain: float,
              notch: bool = False) -> dict:
    """Table 5.1's one-phase scenario: a square of side ``size`` (m), smooth edges."""
    specimen = {"dimension": 2, "size": [size, size], "cell": cell, "seed": 1,
                "mesh": "delaunay", "irregularity": 0.6}
    if notch:
        # "a small notch at mid-height of the left side" (as examples/tension_2d.toml)
        specimen["notches"] = [{"x": 0.0, "y": size / 2, "width": 2 * cell,
                                "depth": 0.05 * size}]
    data = {"specimen": specimen,
            "material": {"k_l": 1.0, "p": p, "eps_min": EPS_MIN, "young": 20e9},
            "loading": {"test": test, "edges": "smooth", "max_strain": max_strain,
                        "stop_at_fraction_of_peak": 0.2},
            "output": {"every": 20 if test == "tension" else 100, "vtk_every": 0}}
    if test == "compression":
        # to 0.003 a 10 cm square at g = 2 mm takes 375 000 steps (Eq. 4.26 increments);
        # the default max_steps (200 000) stopped the full mode's runs at 0.0016
        data["loading"]["max_steps"] = 2_000_000
    return data


def read_broken(r: dict) -> np.ndarray:
    """broken.csv of a run: step, beam, x, y, z, phase, strain (one row a beam)."""
    with warnings.catch_warnings():
        # a run that removed no beam has the header only
        warnings.simplefilter("ignore", UserWarning)
        table = np.loadtxt(Path(r["_out"]) / "broken.csv", delimiter=",", skiprows=1, ndmin=2)
    return table.reshape(-1, 7)


def broken_inclination(data: dict, r: dict) -> float:
    """Mean angle of the removed beams from the horizontal, degrees (NaN: none removed).

    A beam breaks across the crack that it bridges, so this is the cracks' mean angle
    from the vertical: 0 for cracks along a vertical load. The beams' directions come
    from the specimen rebuilt from the same scenario (deterministic).
    """
    from mesolab.lattice.scenario import parse_scenario
    from mesolab.specimen.build import build_specimen

    broken = read_broken(r)
    if not len(broken):
        return float("nan")
    specimen = build_specimen(parse_scenario(data).specimen)
    beams = specimen.beams[broken[:, 1].astype(int)]
    vector = specimen.position[beams[:, 1]] - specimen.position[beams[:, 0]]
    return float(np.degrees(np.mean(np.arctan2(np.abs(vector[:, 1]), np.abs(vector[:, 0])))))


def _rising(values) -> bool:
    return bool(np.all(np.diff(np.asarray(values, dtype=float)) > 0))


def case_calibration(out: Path, quick: bool) -> dict:
    # quick: 5 cm squares (g = 1 mm in tension, 2 mm in compression); full: the
    # thesis's 10 cm, at g = 1 mm in tension and 2 mm in compression (at 1 mm each
    # compression run to 0.003 takes 750 000 steps)
    size = 0.05 if quick else 0.1
    tension_data = [one_phase("tension", size, 0.001, p, 0.001, notch=True)
                    for p in TENSION_P]
    tension = [run_scenario(data, out / f"tension_p{p}")
               for p, data in zip(TENSION_P, tension_data, strict=True)]
    compression_data = [one_phase("compression", size, 0.002, p, 0.003)
                        for p in COMPRESSION_P]
    compression = [run_scenario(data, out / f"compression_p{p}")
                   for p, data in zip(COMPRESSION_P, compression_data, strict=True)]

    rows, linear = [], []
    t_strength = [r["peak_stress"] for r in tension]
    t_strain = [r["strain_at_peak"] for r in tension]
    t_duct = [energy_ductility(r) for r in tension]
    starts, spread = [], []
    # the notch's tip, from the scenario that cut it (the same for every p)
    notch = tension_data[0]["specimen"]["notches"][0]
    tip = np.array([notch["x"] + notch["depth"], notch["y"]])
    for p, r, duct in zip(TENSION_P, tension, t_duct, strict=True):
        broken = read_broken(r)
        first = broken[np.argsort(broken[:, 0], kind="stable")[:5], 2:4] if len(broken) \
            else np.full((1, 2), np.nan)
        starts.append(float(np.max(np.linalg.norm(first - tip, axis=1))))
        spread.append(float(np.std(broken[:, 3])) if len(broken) else float("nan"))
        linear.append(nonlinearity(r))
        rows.append(f"tension, p = {p}: peak {r['peak_stress'] / 1e6:.2f} MPa at strain "
                    f"{r['strain_at_peak']:.2e}, pre-peak non-linearity {linear[-1]:.3f}, "
                    f"ductility (post/pre-peak energy) {duct:.3f}; first 5 removed "
                    f"beams within {starts[-1] * 1e3:.1f} mm of the notch tip, removed beams' "
                    f"height spread (std) {spread[-1] * 1e3:.1f} mm; stop: {r['stop_reason']}")
    c_strength = [abs(r["peak_stress"]) for r in compression]
    c_duct = [energy_ductility(r) for r in compression]
    angle = [broken_inclination(d, r) for d, r in zip(compression_data, compression,
                                                        strict=True)]
    for p, r, duct, a in zip(COMPRESSION_P, compression, c_duct, angle, strict=True):
        rows.append(f"compression, p = {p}: peak {abs(r['peak_stress']) / 1e6:.1f} MPa at "
                    f"strain {abs(r['strain_at_peak']):.2e}, ductility {duct:.3f}"
                    + (" (no softening to half the peak by the run's end)"
                       if not np.isfinite(duct) else "")
                    + f", {r['broken_beams']} beams removed, at {a:.0f} deg from the "
                    f"horizontal on average; stop: {r['stop_reason']}")

    low, high = THESIS_TENSION_PEAK_STRAIN
    t_range = (low - TENSION_STRAIN_READING, high + TENSION_STRAIN_READING)
    brittle = abs(compression[0]["strain_at_peak"])
    c_range = (THESIS_BRITTLE_COMPRESSION_PEAK_STRAIN - COMPRESSION_STRAIN_READING,
               THESIS_BRITTLE_COMPRESSION_PEAK_STRAIN + COMPRESSION_STRAIN_READING)
    measured = [d for d in c_duct if np.isfinite(d)]  # in the order of p
    steep = [a for p, a in zip(COMPRESSION_P, angle, strict=True) if p > 0.2]
    inclined = [a for p, a in zip(COMPRESSION_P, angle, strict=True) if p < 0.1]
    checks = [
        ("tension: elastic-purely brittle for all p (pre-peak non-linearity below "
         f"{PURELY_BRITTLE_NONLINEARITY}; Sect. 5.1, Fig. 5.6)",
         all(v < PURELY_BRITTLE_NONLINEARITY for v in linear)),
        ("tension: strength increases with p (Fig. 5.6)", _rising(t_strength)),
        ("tension: brittleness increases with decreasing p (post/pre-peak energy rises "
         "with p; Fig. 5.6)", _rising(t_duct)),
        (f"tension: peak strain about {low:.5f}-{high:.5f}, read as "
         f"{t_range[0]:.6f}-{t_range[1]:.6f} ({', '.join(f'{e:.2e}' for e in t_strain)})",
         all(t_range[0] <= e <= t_range[1] for e in t_strain)),
        (f"tension: peak strain smaller than the local eps_min = {EPS_MIN}",
         all(e < EPS_MIN for e in t_strain)),
        ("tension: the crack starts at the notch (first 5 removed beams within 0.1 of "
         "the side of its tip) and runs almost horizontally (their height spread below "
         "0.1 of the side)",
         all(s < 0.1 * size for s in starts) and all(s < 0.1 * size for s in spread)),
        ("compression: strength increases with p (Fig. 5.1)", _rising(c_strength)),
        ("compression: ductility increases with p, over the runs that soften to half "
         f"their peak (Fig. 5.1; {len(measured)} of {len(COMPRESSION_P)} do"
         + (f": {', '.join(f'{d:.3f}' for d in measured)}" if measured else "")
         + (", fewer than two to rank" if len(measured) < 2 else "") + ")",
         len(measured) > 1 and _rising(measured)),
        (f"compression, p = 0.001: peak strain about {THESIS_BRITTLE_COMPRESSION_PEAK_STRAIN}"
         f", read as {c_range[0]:.5f}-{c_range[1]:.5f} ({brittle:.2e})",
         c_range[0] <= brittle <= c_range[1]),
        ("compression: cracks more inclined for p < 0.1 than for p > 0.2 (removed beams' "
         "mean angle from the horizontal; Fig. 5.2)",
         bool(steep) and bool(inclined) and np.nanmax(steep) < np.nanmin(inclined)),
    ]
    return {"title": "Calibration of p in one-phase material (Sect. 5.1, Figs. 5.1-5.6)",
            "thesis": "tension: elastic-purely brittle for all p, strength rising and "
                      "brittleness falling with p, peak strain about 0.00007-0.00009, the "
                      "crack from the notch, almost horizontal; compression: strength and "
                      "ductility rising with p, brittle at p = 0.001 with a peak strain of "
                      "about 0.0003, cracks vertical for p > 0.2 and more inclined for "
                      "p < 0.1",
            "rows": rows, "checks": checks,
            # the compression curves (Fig. 5.1); the tension ones are a hundredth as long
            "plot": [(f"compression, p = {p}", r) for p, r in zip(COMPRESSION_P, compression,
                                                                strict=True)]}
