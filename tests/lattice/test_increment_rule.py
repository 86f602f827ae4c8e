"""Eq. 4.26's increment rule, S_critical = g eps_min / t > 500: every run records its
S_critical, and a ``loading.step`` that breaks the rule is run but said, in one line
(mesolab.lattice.scenario.increment_warning)."""

from __future__ import annotations

import json

import pytest
from lattice_helpers import tiny_scenario

from mesolab.cli import main
from mesolab.config import tomllib  # tomli before Python 3.11
from mesolab.lattice.scenario import (
    S_CRITICAL,
    critical_steps,
    increment_warning,
    parse_scenario,
    step_size,
)

THREE_PHASE = """
[specimen]
size = [0.05, 0.05]
cell = 0.001
[phases]
preset = "three-phase-5.5"
[aggregates]
grading = "fig5.17"
fraction = 0.3
[loading]
step = 2e-8
"""


def scenario(test="tension", step="'auto'"):
    return parse_scenario(tomllib.loads(tiny_scenario(test, step, 0.0006)))


def test_the_auto_increment_sits_on_the_rule_and_is_not_warned_about():
    for test in ("tension", "compression", "shear"):
        chosen = scenario(test)
        assert critical_steps(chosen, 0.0002, step_size(chosen, 0.0002)) == pytest.approx(
            S_CRITICAL)
        assert increment_warning(chosen) is None
    assert increment_warning(scenario(step=8e-10)) is None  # exactly 500
    assert increment_warning(scenario(step=8.01e-10)) is not None  # 499.4


def test_a_step_below_the_rule_is_warned_about_in_one_line_naming_the_key():
    warning = increment_warning(scenario(step=4e-9))
    assert warning.startswith("loading.step = 4e-09 gives S_critical")
    assert "= 100 " in warning and "bound 500" in warning
    assert "'auto' gives 8e-10" in warning and "\n" not in warning


def test_the_weakest_phase_sets_s_critical():
    # Table 5.5's bond, eps_min 0.0005: 0.001 m * 0.0005 / 2e-8 m = 25 (the matrix's
    # 0.002 would give 100)
    warning = increment_warning(parse_scenario(tomllib.loads(THREE_PHASE)))
    assert "= 25 " in warning and "weakest eps_min 0.0005" in warning


def test_compression_has_the_thesis_bound_of_500_nu():
    # S = 200: below 500, above 500 nu for any nu <= 1/3
    assert increment_warning(scenario("tension", 2e-9)) is not None
    assert increment_warning(scenario("compression", 2e-9)) is None
    assert "500 nu" in increment_warning(scenario("compression", 4e-9))  # S = 100


def test_torsion_counts_the_mid_edge_displacement():
    text = tiny_scenario("torsion", "'auto'", 0.0006).replace(
        "dimension = 2\nsize = [0.02, 0.02]", "dimension = 3\nsize = [0.02, 0.02, 0.04]")
    chosen = parse_scenario(tomllib.loads(text.replace("p = 0.6", "p = 0.6\nk_t = 0.6")))
    rotation = step_size(chosen, 0.0002)  # rad a step: 0.8 nm at 10 mm from the axis
    assert rotation == pytest.approx(0.002 * 0.0002 / 500 / 0.01)
    assert critical_steps(chosen, 0.0002, rotation) == pytest.approx(S_CRITICAL)
    assert critical_steps(chosen, 0.0002, 2 * rotation) == pytest.approx(S_CRITICAL / 2)


def test_run_records_s_critical_and_warns_even_when_quiet(tmp_path, capsys):
    path = tmp_path / "fast.toml"
    path.write_text(tiny_scenario("tension", 4e-9, 0.0006))
    assert main(["run", str(path), "--out", str(tmp_path / "fast"), "--quiet"]) == 0
    error = capsys.readouterr().err.strip().splitlines()
    assert len(error) == 1 and error[0].startswith("mesolab run: warning: loading.step")
    summary = json.loads((tmp_path / "fast" / "summary.json").read_text())
    assert summary["s_critical"] == pytest.approx(100)
    path.write_text(tiny_scenario("tension", "'auto'", 0.0006))
    assert main(["run", str(path), "--out", str(tmp_path / "auto"), "--quiet"]) == 0
    assert capsys.readouterr().err == ""
    summary = json.loads((tmp_path / "auto" / "summary.json").read_text())
    assert summary["s_critical"] == pytest.approx(S_CRITICAL)


def test_a_sweep_says_each_warning_once_before_it_runs(tmp_path, capsys):
    path = tmp_path / "base.toml"
    path.write_text(tiny_scenario("tension", 4e-9, 0.0006))
    assert main(["sweep", str(path), "--out", str(tmp_path / "study"), "--dry-run",
                 "--vary", "specimen.seed=1..3", "--vary", "loading.step=4e-9,8e-10"]) == 0
    error = capsys.readouterr().err.strip().splitlines()
    assert error == [f"mesolab sweep: warning: 3 of 6 run(s): "
                     f"{increment_warning(scenario(step=4e-9))}"]
