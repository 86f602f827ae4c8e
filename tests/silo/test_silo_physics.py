"""Physics of the void automaton (Sect. A.3): mass vs funnel flow by region, inserts,
constant discharge rate independent of fill height, kinematic-model spreading."""

from __future__ import annotations

import numpy as np
import pytest

from mesolab.silo import PRESETS, analysis, build_silo
from mesolab.silo.voids import VoidAutomaton

RULE_B = [0.3, 0.15, 0.1, 0.15, 0.3]


def fractions(preset, inserts=None, **geometry):
    silo = build_silo(**{**PRESETS[preset], **geometry}, cell=0.001, inserts=inserts)
    automaton = VoidAutomaton(silo, "B", RULE_B, seed=1)
    while automaton.discharged < automaton.initial / 3 and automaton.step < 20000:
        automaton.advance(50)
    return analysis.moved_fractions(automaton.flow, silo.region_masks())


@pytest.fixture(scope="module")
def plain():
    return {preset: fractions(preset) for preset in PRESETS}


def test_mass_flow_silo_flows_as_mass_flow_and_funnel_silo_as_funnel(plain):
    mass, funnel = plain["mass_flow"], plain["funnel_flow"]
    assert analysis.flow_type(mass) == "mass" and mass["wall"] > 0.95
    assert analysis.flow_type(funnel) == "funnel"
    assert funnel["core"] > 0.95          # the core moves ...
    assert funnel["hopper_wall"] < 0.5    # ... beside stagnant zones on the hopper walls


@pytest.mark.parametrize("insert", [
    {"type": "wedge", "height": 0.03, "width": 0.05, "angle": 45},
    {"type": "internal_hopper", "height": 0.01, "angle": 60, "width": 0.08},
])
def test_wedge_and_internal_hopper_push_funnel_flow_towards_mass_flow(plain, insert):
    assert fractions("funnel_flow", [insert])["wall"] > plain["funnel_flow"]["wall"] + 0.2


@pytest.mark.parametrize("insert", [
    {"type": "tubes", "angle": 80, "length": 0.12, "diameter": 0.01},
    {"type": "perforated_tube", "diameter": 0.012, "hole_spacing": 0.08, "hole_size": 0.002},
])
def test_tubes_push_mass_flow_towards_funnel_flow(plain, insert):
    changed = fractions("mass_flow", [insert])
    assert analysis.flow_type(changed) == "funnel"
    assert changed["hopper_wall"] < 0.5 * plain["mass_flow"]["hopper_wall"]


def discharge(height):
    silo = build_silo(**{**PRESETS["mass_flow"], "height": height}, cell=0.001)
    automaton = VoidAutomaton(silo, "B", RULE_B, seed=4)
    steps, out = [0], [0]
    while automaton.in_silo > 0 and automaton.step < 20000:
        automaton.advance(20)
        steps.append(automaton.step)
        out.append(automaton.discharged)
    return analysis.discharge_rate(np.array(steps), np.array(out), automaton.initial)


def test_discharge_rate_constant_and_independent_of_fill_height():
    tall, short = discharge(0.28), discharge(0.16)
    for rate in (tall, short):
        assert rate["linearity_r2"] > 0.999
        assert rate["relative_spread"] < 0.03
    assert tall["rate"] == pytest.approx(short["rate"], rel=0.03)


def test_kinematic_spreading_in_a_flat_bin():
    """Below-outlet mean velocity is Gaussian with variance 2 B z (width ~ sqrt(height))."""
    silo = build_silo(cell=0.001, width=0.2, height=0.12, outlet=0.001)
    automaton = VoidAutomaton(silo, "B", RULE_B, seed=1, outflow_interval=2)
    automaton.advance(2000)
    height, x = silo.coordinates()
    fit = analysis.kinematic_fit(automaton.flow, x, height, np.arange(20, 90, 5))
    assert fit["exponent"] == pytest.approx(0.5, abs=0.06)
    assert fit["diffusion_length"] == pytest.approx(automaton.rule.diffusion_length(), rel=0.1)


def test_a_region_without_cells_has_no_moved_fraction():
    """A flat bottom has no hopper wall: its moved fraction is None, not 0 (which would
    read as a stagnant hopper wall); a silo with no near-wall region has no flow type."""
    flat = build_silo(cell=0.004, width=0.09, height=0.1, outlet=0.012)
    automaton = VoidAutomaton(flat, "B", RULE_B, seed=1)
    automaton.advance(200)
    measured = analysis.moved_fractions(automaton.flow, flat.region_masks())
    assert measured["hopper_wall"] is None
    assert 0 < measured["wall"] <= 1 and analysis.flow_type(measured) in ("mass", "funnel")
    # an 89.9 degree hopper taller than the fill: a vertical tube of the outlet's width
    tube = build_silo(cell=0.004, width=0.09, height=0.1, outlet=0.012, hopper_angle=89.9)
    automaton = VoidAutomaton(tube, "B", RULE_B, seed=1)
    automaton.advance(200)
    measured = analysis.moved_fractions(automaton.flow, tube.region_masks())
    assert measured["wall"] is None and measured["core"] > 0.9
    assert analysis.flow_type(measured) == "undetermined"
