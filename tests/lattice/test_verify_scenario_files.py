"""Every run folder of ``mesolab verify`` holds a ``scenario.toml`` that ``mesolab run``
reproduces: the text written for each case's scenarios must read back as TOML to the
same scenario. (Until 2026-12-24 a notch or flaw, an inline table, was written as a
Python dict, so the calibration case's notched runs had unreadable scenario files.)"""

from __future__ import annotations

import pytest

from mesolab.config import tomllib  # tomli before Python 3.11
from mesolab.lattice.scenario import parse_scenario
from mesolab.lattice.verify_bending import bending
from mesolab.lattice.verify_calibration import one_phase
from mesolab.lattice.verify_cases import concrete, size_effect_scenarios
from mesolab.lattice.verify_compression_one_phase import EPS_MAX, compression_scenario
from mesolab.lattice.verify_mesh import mesh_scenario
from mesolab.lattice.verify_nonlocal import nonlocal_scenario
from mesolab.lattice.verify_nooru_mohamed import nooru_mohamed
from mesolab.lattice.verify_runs import dump_toml
from mesolab.lattice.verify_shear import shear_scenario
from mesolab.lattice.verify_two_phase import two_phase

SCENARIOS = {
    "calibration, notched tension": lambda: one_phase("tension", 0.1, 0.001, 0.025, 0.001,
                                                      notch=True),
    "compression_one_phase, eps_max": lambda: compression_scenario(
        0.1, 0.002, 0.3, 2, "smooth", EPS_MAX, 0.004),
    "compression_one_phase, rough": lambda: compression_scenario(
        0.05, 0.002, 0.001, 1, "rough", None, 0.003),
    "mesh, flawed": lambda: mesh_scenario("b", 3),
    "mesh, regular": lambda: mesh_scenario("a", 1, step=2e-9),
    "shear": lambda: shear_scenario(0.05, 0.002, 0.01, "rough", 3),
    "two_phase": lambda: two_phase(0.05, 0.002, 0.25, 2),
    "tension_density": lambda: concrete((0.05, 0.05), 0.002, 0.4, 1),
    "size_effect": lambda: size_effect_scenarios(True)[0][2],
    "nonlocal": lambda: nonlocal_scenario((0.05, 0.05), 0.001, 0.002),
    "bending": lambda: bending(0.08, 0.004),
    "nooru_mohamed": lambda: nooru_mohamed(0.1, 0.0025, 0.6, 0.002, shear_force=1e4),
}


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_written_scenario_reads_back_to_the_same_scenario(name):
    data = SCENARIOS[name]()
    text = dump_toml(data)
    back = tomllib.loads(text)
    assert back == data
    assert parse_scenario(back) == parse_scenario(data)


def test_inline_tables_are_written_as_toml():
    text = dump_toml({"specimen": {"notches": [{"x": 0.0, "y": 0.05, "width": 0.002}]}})
    assert "notches = [{ x = 0.0, y = 0.05, width = 0.002 }]" in text
