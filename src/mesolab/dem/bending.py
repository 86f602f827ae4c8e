"""Three-point bending of a bonded sphere beam (thesis App. B, Fig. B.4).

The beam (the box's long side along x) is consolidated and bonded as the tension
specimen is (:func:`mesolab.dem.tension.bond_specimen`: stress-free, at rest, walls
removed). The spheres whose centres lie within ``grip_layer`` of the bottom and within
``support_length`` of either end are the supports (held); those within ``grip_layer`` of
the top and ``support_length / 2`` of mid-span are the loading point, pushed down at
``strain_rate`` times the span. With ``supports = "contact"`` (the default) the bonds
between these gripped spheres and the rest of the beam are cut (:func:`detach`): the
beam rests on its supports and is pushed by the punch through contacts only, as a
simply supported beam. With ``supports = "bonded"`` they stay part of the bonded beam
(gripped zones, as the tension grips are) and hold it down as well as up, a partial
clamp.

Measures: the force is the mean of the loading point's push and the supports' reaction
[N] (:class:`mesolab.dem.tension.Grips` with direction -1), the deflection the loading
point's travel relative to the supports [m]; the nominal flexural strength is
``3 F_peak S / (2 b h^2)`` with span S, width b and depth h at bonding (beam theory).
"""

from __future__ import annotations

import numpy as np

from mesolab.dem.contacts import rebuild_contacts
from mesolab.dem.state import SphereState
from mesolab.dem.tension import Grips, bond_specimen
from mesolab.errors import InputError

CURVE_HEADER = ("step", "deflection", "force", "broken_bonds", "kinetic_energy")
TOP, BOTTOM = 5, 4


def supports(state: SphereState, layer: float, support_length: float, lower, upper):
    """Indices of the support spheres (both ends, bottom) and of the loading point's
    (mid-span, top); ``lower``/``upper`` (3,) are the beam's corners [m]."""
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    depth, length = upper[2] - lower[2], upper[0] - lower[0]
    if not 0 < layer < 0.5 * depth:
        raise InputError(f"test.grip_layer must be > 0 m and below half the beam depth "
                         f"{0.5 * depth:.6g} m (got {layer})")
    if not 0 < support_length < 0.25 * length:
        raise InputError(f"test.support_length must be > 0 m and below a quarter of the "
                         f"beam length {0.25 * length:.6g} m (got {support_length})")
    x, z = state.position[:, 0], state.position[:, 2]
    middle = 0.5 * (lower[0] + upper[0])
    held = np.flatnonzero((z < lower[2] + layer) & ((x < lower[0] + support_length) |
                                                    (x > upper[0] - support_length)))
    loading = np.flatnonzero((z > upper[2] - layer) &
                             (np.abs(x - middle) < 0.5 * support_length))
    left = held[x[held] < middle]
    if left.size == 0 or left.size == held.size or loading.size == 0:
        raise InputError(f"test.grip_layer {layer} m and test.support_length "
                         f"{support_length} m grip no sphere at a support or the loading "
                         "point; make them larger")
    return held, loading


def start(state: SphereState, law, controller, scenario, margin: float) -> tuple[Grips, int]:
    """End of consolidation: bond, release the walls, hold the supports and push.

    Returns the grips (``length`` the span between the supports' mean x [m]) and the
    bonds made.
    """
    law.friction_angle = scenario.material.friction_angle
    controller.release(range(6))
    lower = state.wall_position[0::2].copy()
    upper = state.wall_position[1::2].copy()
    bonds = bond_specimen(state, scenario.material.interaction_range, margin)
    if bonds == 0:
        raise InputError("material.interaction_range bonds no pair of the consolidated "
                         "packing (got no bond); raise it or the consolidation_pressure")
    test = scenario.test
    held, loading = supports(state, test.grip_layer, test.support_length, lower, upper)
    if test.supports == "contact":
        bonds -= detach(state, np.concatenate((held, loading)), margin)
    x = state.position[:, 0]
    middle = 0.5 * (lower[0] + upper[0])
    left, right = held[x[held] < middle], held[x[held] >= middle]
    span = float(np.mean(x[right]) - np.mean(x[left]))
    grips = Grips.hold(state, held, loading, area=1.0, length=span, direction=-1.0)
    grips.pull(state, test.strain_rate * span)
    return grips, bonds


def detach(state: SphereState, gripped, margin: float) -> int:
    """Cut the bonds between the ``gripped`` spheres and the rest of the beam; returns
    how many were cut.

    The supports and the loading point then touch the beam by contact only (normal
    force and Coulomb friction): the beam rests on its supports and can lift off them,
    and the punch can only push, as steel rollers do in a laboratory. Each gripped
    sphere is shrunk by its largest overlap with a beam sphere it was bonded to, so that
    no contact is compressed at the start (the consolidation left overlaps of a few
    thousandths of a radius) and the beam is still at rest; the bonds among the gripped
    spheres stay, so each support holds together.
    """
    gripped = np.asarray(gripped)
    mask = np.zeros(state.count, bool)
    mask[gripped] = True
    first, second = state.pair[:, 0], state.pair[:, 1]
    cut = state.bonded & (mask[first] != mask[second])
    distance = np.linalg.norm(state.position[second[cut]] - state.position[first[cut]],
                              axis=1)
    overlap = state.radius[first[cut]] + state.radius[second[cut]] - distance
    own = np.where(mask[first[cut]], first[cut], second[cut])
    shrink = np.zeros(state.count)
    np.maximum.at(shrink, own, overlap)
    state.radius -= np.clip(shrink, 0.0, 0.5 * state.radius)
    state.bonded[cut] = False
    rebuild_contacts(state, margin)           # the cut pairs' rest distance: r_i + r_j
    return int(cut.sum())


def curve_row(simulation, grips: Grips, bonds: int) -> list[float]:
    """A row of the bending ``curve.csv`` (:data:`CURVE_HEADER`)."""
    state = simulation.state
    return [simulation.step, grips.displacement(state), grips.force(state),
            bonds - int(state.bonded.sum()), state.kinetic_energy()]


def summarise(curve: np.ndarray, broken: np.ndarray, lower, upper, span: float) -> dict:
    """Peak force, flexural strength and where the crack starts.

    Parameters
    ----------
    curve : (rows, 5) float
        :data:`CURVE_HEADER` rows.
    broken : (k, 6) float
        :data:`mesolab.dem.tension.BROKEN_HEADER` rows.
    lower, upper : (3,) float, m
        The beam's corners at bonding.
    span : float, m

    Returns
    -------
    dict
        ``peak_force`` [N], ``deflection_at_peak`` [m], ``flexural_strength`` [Pa],
        ``stiffness`` [N/m] (force over deflection fitted before the first broken
        bond), ``first_break_height`` (mean height of the first 5 broken bonds over the
        depth, 0 at the bottom), ``first_break_offset`` (their mean ``|x - x_mid|`` over
        the span), and of the bonds broken up to the peak: ``crack_offset`` (median
        ``|x - x_mid|`` over the span) and ``crack_reach`` (90th percentile of their
        heights over the depth: how far the crack has grown up). Bonds broken after the
        peak include those between the supports and the turning beam halves.
    """
    if not len(curve):
        return {}
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    width, depth = upper[1] - lower[1], upper[2] - lower[2]
    middle = 0.5 * (lower[0] + upper[0])
    peak = int(np.argmax(curve[:, 2]))
    force = float(curve[peak, 2])
    elastic = curve[(curve[:, 3] == 0) & (curve[:, 1] > 0)]
    summary = {"peak_force": force, "deflection_at_peak": float(curve[peak, 1]),
               "flexural_strength": 3.0 * force * span / (2.0 * width * depth**2),
               "stiffness": float(np.dot(elastic[:, 1], elastic[:, 2]) /
                                  np.dot(elastic[:, 1], elastic[:, 1]))
               if len(elastic) > 1 else None,
               "span": span, "beam_width": float(width), "beam_depth": float(depth),
               "broken_at_peak": int(curve[peak, 3]),
               "final_force": float(curve[-1, 2]),
               "final_deflection": float(curve[-1, 1])}
    keys = ("first_break_height", "first_break_offset", "crack_offset", "crack_reach")
    summary.update(dict.fromkeys(keys))
    if len(broken):
        first = broken[np.argsort(broken[:, 0], kind="stable")[:5]]
        summary.update({
            "first_break_height": float(np.mean(first[:, 5]) - lower[2]) / depth,
            "first_break_offset": float(np.mean(np.abs(first[:, 3] - middle))) / span})
        early = broken[broken[:, 0] <= curve[peak, 0]]
        if len(early):
            summary.update({
                "crack_offset": float(np.median(np.abs(early[:, 3] - middle))) / span,
                "crack_reach": float(np.percentile(early[:, 5], 90.0) - lower[2]) / depth})
    return summary
