"""Slower physics studies of the silo automata (run with ``-m validation``)."""

from __future__ import annotations

import numpy as np
import pytest

from mesolab.silo import PRESETS, analysis, build_silo
from mesolab.silo.voids import VoidAutomaton

pytestmark = pytest.mark.validation


@pytest.mark.parametrize("rule, probabilities", [
    ("A", [0.45, 0.1, 0.45]), ("A", [0.15, 0.7, 0.15]),
    ("B", [0.3, 0.15, 0.1, 0.15, 0.3]), ("B", [0.05, 0.2, 0.5, 0.2, 0.05]),
    ("C", [0.15, 0.7, 0.15]), ("D", [0.05, 0.2, 0.5, 0.2, 0.05]),
])
def test_kinematic_diffusion_length_of_each_rule(rule, probabilities):
    silo = build_silo(cell=0.001, width=0.24, height=0.16, outlet=0.001)
    automaton = VoidAutomaton(silo, rule, probabilities, seed=1, outflow_interval=2)
    automaton.advance(4000)
    height, x = silo.coordinates()
    fit = analysis.kinematic_fit(automaton.flow, x, height, np.arange(22, 122, 5))
    print(rule, probabilities, fit["diffusion_length"], automaton.rule.diffusion_length(),
          fit["exponent"])
    assert fit["exponent"] == pytest.approx(0.5, abs=0.1)
    assert fit["diffusion_length"] == pytest.approx(automaton.rule.diffusion_length(), rel=0.25)


@pytest.mark.parametrize("preset, expected", [("mass_flow", "mass"), ("funnel_flow", "funnel")])
def test_3d_flow_type(preset, expected):
    silo = build_silo(dimension=3, **PRESETS[preset], cell=0.002)
    automaton = VoidAutomaton(silo, "B", seed=1)
    while automaton.discharged < automaton.initial / 3:
        automaton.advance(200)
    assert analysis.flow_type(analysis.moved_fractions(automaton.flow,
                                                       silo.region_masks())) == expected


@pytest.mark.xfail(reason="known gap: density waves do not yet emerge in our lattice gas "
                          "(density variance equal with and without dissipation)", strict=False)
def test_density_waves_need_dissipation_and_rough_walls(tmp_path):
    import json

    from mesolab.cli import main

    variance = {}
    for name in ("fig_a42_channel", "fig_a42_channel_smooth"):
        out = tmp_path / name
        assert main(["silo", f"examples/silo/{name}.toml", "--out", str(out), "--quiet"]) == 0
        variance[name] = json.loads((out / "summary.json").read_text())["density_variance"]
    assert variance["fig_a42_channel"] > 2 * variance["fig_a42_channel_smooth"]
