"""Measures of a run's recorded curve: ductility, non-linearity, work of fracture.

Each function takes a run's summary (the dict of its ``summary.json``) with the
recorded curve added as ``summary["_curve"]`` (the rows of ``curve.csv``: step, strain,
stress in Pa, ..., broken beams in column 4), as ``mesolab verify`` reads it back, and
returns one number. The thesis's own ductility (Sect. 5.1) is
:func:`energy_ductility`; :func:`ductility` is a strain ratio of ours shown beside it.
For a load-deflection curve (three-point bending: step, deflection, force) the same
functions read deflection for strain and force for stress.
"""

from __future__ import annotations

import numpy as np


def ductility(summary: dict, fraction: float = 0.5) -> float:
    """Post-peak strain ratio: the strain at which the stress falls for good below
    ``fraction`` of its peak, over the strain at peak (1: perfectly brittle).

    A measure of ours, shown beside the thesis's own ductility (:func:`energy_ductility`,
    Sect. 5.1), on which the checks are made.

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


def energy_ductility(summary: dict, fraction: float = 0.5) -> float:
    """Ductility as the thesis defines it (Sect. 5.1): "the ratio between the energy
    consumed during the fracture process after and before the peak".

    ``int_peak^end sigma d eps / int_0^peak sigma d eps`` over the recorded curve (to the
    run's stop). NaN when the run ended before its stress fell below ``fraction`` of
    the peak: the post-peak energy would be cut short (max_strain or max_steps reached
    on the softening branch, or no softening at all).
    """
    curve = summary["_curve"]
    strain, stress = np.abs(curve[:, 1]), np.abs(curve[:, 2])
    peak = int(np.argmax(stress))
    if not strain[peak] > 0 or stress[-1] >= fraction * stress[peak]:
        return float("nan")
    before = area(strain[:peak + 1], stress[:peak + 1])
    return area(strain[peak:], stress[peak:]) / before if before > 0 else float("nan")


def area(strain: np.ndarray, stress: np.ndarray) -> float:
    """Trapezoidal area under a recorded curve (Pa for a stress-strain curve)."""
    return float(np.sum(0.5 * (stress[1:] + stress[:-1]) * np.diff(strain)))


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
    seeds in ``mesolab.lattice.verify_cases.case_tension_density``.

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


def work_of_fracture(summary: dict, length: float) -> float:
    """Work of fracture per unit of cross-section, N/m (J/m^2): L times the area under
    the whole recorded stress-strain curve, i.e. the work of the boundary per unit of
    section, int F d(delta) / A (to the run's end: its stop rule or max_strain; the
    elastic energy still stored there is included, a few per cent once the stress has
    fallen to a fifth of its peak).

    Parameters
    ----------
    summary : dict
        A run's summary with ``_curve`` (columns step, strain, stress in Pa, ...).
    length : float
        Gauge length of the strain, m (the specimen's side along the load).
    """
    curve = summary["_curve"]
    return area(np.abs(curve[:, 1]), np.abs(curve[:, 2])) * float(length)


def bond_share(summary: dict) -> float:
    """Share of the removed beams that were bond (interface) beams (Sect. 5.3: "bond
    fracture dominates" at high aggregate density); NaN when none broke."""
    broken = summary["broken_by_phase"]
    total = sum(broken.values())
    return broken.get("bond", 0) / total if total else float("nan")
