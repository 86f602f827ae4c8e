"""``mesolab sweep``: a scenario over a grid of key values, its table, statistics,
folder rules, failures, interruption and resume."""

import csv
import json
import math

import numpy as np
import pytest
from lattice_helpers import tiny_scenario

from mesolab.cli import main
from mesolab.errors import InputError
from mesolab.lattice import sweep as sweep_module
from mesolab.lattice.sweep import folder_name, group_statistics, plan_runs

# one-phase, 10 x 10 cells, to failure in about a second a run
SCENARIO = tiny_scenario()


@pytest.fixture
def scenario(tmp_path):
    path = tmp_path / "base.toml"
    path.write_text(SCENARIO)
    return path


def sweep(scenario, out, *extra):
    return main(["sweep", str(scenario), "--out", str(out), "--quiet",
                 "--vary", "material.p=0.3,0.6", "--vary", "specimen.seed=1..2", *extra])


def rows(path):
    with path.open() as handle:
        return list(csv.DictReader(handle))


def test_plan_is_the_product_in_order_with_readable_folders():
    base = {"specimen": {"dimension": 2, "size": [0.02, 0.02], "cell": 0.002}}
    runs = plan_runs(base, [("material.p", [0.3, 0.6]), ("specimen.seed", [1, 2, 3])])
    assert [r["values"] for r in runs][:4] == [
        {"material.p": 0.3, "specimen.seed": 1}, {"material.p": 0.3, "specimen.seed": 2},
        {"material.p": 0.3, "specimen.seed": 3}, {"material.p": 0.6, "specimen.seed": 1}]
    assert runs[0]["name"] == "p=0.3,seed=1"
    assert runs[0]["scenario"].material.p == 0.3 and runs[5]["scenario"].specimen.seed == 3
    # keys sharing their last part keep their whole name; lists read as AxB
    assert folder_name(["phases.bond.eps_min", "phases.matrix.eps_min"], (1e-4, 2e-3)) == \
        "phases.bond.eps_min=0.0001,phases.matrix.eps_min=0.002"
    assert folder_name(["specimen.size"], ([0.05, 0.05],)) == "size=0.05x0.05"
    # tables and long values are named by their place in the --vary list
    notches = [[{"x": 0.0, "y": 0.01, "width": 0.001, "depth": 0.003}], []]
    named = plan_runs(base, [("specimen.notches", notches)])
    assert [r["name"] for r in named] == ["notches=v1", "notches=v2"]
    assert named[0]["scenario"].specimen.notches[0].depth == 0.003
    # the text of a scenario does not depend on the order its keys were given in
    swapped = {"specimen": dict(reversed(list(base["specimen"].items())))}
    assert plan_runs(swapped, [("material.p", [0.3])])[0]["text"] == \
        plan_runs(base, [("material.p", [0.3])])[0]["text"]
    with pytest.raises(InputError, match=r"--vary material.p=-1: material.p"):
        plan_runs(base, [("material.p", [0.3, -1])])
    # tied keys: one value for both, the folder named by the first
    concrete = {**base, "phases": {"preset": "three-phase"}}
    tied = plan_runs(concrete, [("specimen.seed,aggregates.seed", [4, 5])])
    assert tied[1]["values"] == {"specimen.seed": 5, "aggregates.seed": 5}
    assert tied[1]["name"] == "seed=5" and tied[1]["data"]["aggregates"]["seed"] == 5


def test_group_statistics_over_the_seeds():
    runs = [{"name": f"r{i}", "values": {"material.p": p, "specimen.seed": s}}
            for i, (p, s) in enumerate([(0.3, 1), (0.3, 2), (0.3, 3), (0.6, 1), (0.6, 2)])]
    peaks = [1.0, 2.0, 4.0, 3.0, float("nan")]
    table = {f"r{i}": {"status": "finished", "peak_stress": v} for i, v in enumerate(peaks)}
    table.pop("r4")  # not run yet
    groups = group_statistics(runs, table, ["material.p", "specimen.seed"])
    assert [g["values"] for g in groups] == [{"material.p": "0.3"}, {"material.p": "0.6"}]
    first, second = groups
    assert (first["runs"], first["finished"], second["runs"], second["finished"]) == (3, 3, 2, 1)
    assert first["peak_stress"]["mean"] == pytest.approx(7.0 / 3.0)
    assert first["peak_stress"]["std"] == pytest.approx(np.std([1.0, 2.0, 4.0], ddof=1))
    assert first["peak_stress"]["sem"] == pytest.approx(first["peak_stress"]["std"] / math.sqrt(3))
    assert second["peak_stress"]["n"] == 1 and math.isnan(second["peak_stress"]["sem"])


def test_sweep_tabulates_runs_identical_to_single_runs(scenario, tmp_path):
    out = tmp_path / "study"
    assert sweep(scenario, out) == 0
    table = rows(out / "sweep.csv")
    assert [r["run"] for r in table] == ["p=0.3,seed=1", "p=0.3,seed=2", "p=0.6,seed=1",
                                         "p=0.6,seed=2"]
    assert {r["status"] for r in table} == {"finished"}
    for row in table:
        summary = json.loads((out / row["run"] / "summary.json").read_text())
        assert float(row["peak_stress"]) == pytest.approx(summary["peak_stress"], rel=1e-9)
        assert summary["scenario"]["material"]["p"] == float(row["material.p"])
        assert summary["scenario"]["specimen"]["seed"] == int(row["specimen.seed"])
    # a sweep's run is the run `mesolab run` gives with the same keys set
    single = tmp_path / "single"
    assert main(["run", str(scenario), "--out", str(single), "--quiet",
                 "--set", "material.p=0.6", "--set", "specimen.seed=2"]) == 0
    assert (single / "curve.csv").read_bytes() == (out / "p=0.6,seed=2" / "curve.csv").read_bytes()
    # the statistics are those of the table's rows, by p over the seeds
    stats = rows(out / "sweep_stats.csv")
    assert [s["material.p"] for s in stats] == ["0.3", "0.6"]
    for group in stats:
        values = [float(r["peak_stress"]) for r in table if r["material.p"] == group["material.p"]]
        assert float(group["peak_stress_mean"]) == pytest.approx(np.mean(values), rel=1e-8)
        assert float(group["peak_stress_sem"]) == pytest.approx(
            np.std(values, ddof=1) / math.sqrt(2), rel=1e-8)
    assert (out / "sweep.png").stat().st_size > 0
    plan = json.loads((out / "sweep.json").read_text())
    assert plan["vary"] == {"material.p": [0.3, 0.6], "specimen.seed": [1, 2]}


def test_sweep_folder_rules(scenario, tmp_path, capsys):
    out = tmp_path / "study"
    assert sweep(scenario, out) == 0
    before = (out / "sweep.csv").read_bytes()
    capsys.readouterr()
    # an earlier sweep is not overwritten without being asked
    assert sweep(scenario, out) == 2
    assert "already holds a sweep" in capsys.readouterr().err
    assert (out / "sweep.csv").read_bytes() == before
    # --resume reads the finished runs back and runs only the new seed
    calls = []
    original = sweep_module._run_one

    def counting(run, *args):
        row = original(run, *args)
        calls.append((run["name"], row["status"]))
        return row

    sweep_module._run_one = counting
    try:
        assert main(["sweep", str(scenario), "--out", str(out), "--quiet", "--resume",
                     "--vary", "material.p=0.3,0.6", "--vary", "specimen.seed=1..3"]) == 0
    finally:
        sweep_module._run_one = original
    assert sorted(status for _, status in calls) == ["finished"] * 2 + ["read back"] * 4
    assert {name for name, status in calls if status == "finished"} == {"p=0.3,seed=3",
                                                                       "p=0.6,seed=3"}
    # keys set at their defaults, in either order, are the same scenario: read back
    for sets in (["--set", "loading.max_steps=200000", "--set", "loading.fracture=true"],
                 ["--set", "loading.fracture=true", "--set", "loading.max_steps=200000"]):
        assert main(["sweep", str(scenario), "--out", str(out), "--quiet", "--resume",
                     "--vary", "material.p=0.3,0.6", "--vary", "specimen.seed=1..3",
                     *sets]) == 0
    assert {r["status"] for r in rows(out / "sweep.csv")} == {"read back"}
    # --resume adds runs, it does not drop them (nor rename them by another --vary order)
    for narrower in (["--vary", "material.p=0.3", "--vary", "specimen.seed=1..3"],
                     ["--vary", "specimen.seed=1..3", "--vary", "material.p=0.3,0.6"]):
        assert main(["sweep", str(scenario), "--out", str(out), "--quiet", "--resume",
                     *narrower]) == 2
        assert "is not in this plan" in capsys.readouterr().err
    # --resume with another scenario would replace its runs: refused, nothing changed
    table = (out / "sweep.csv").read_bytes()
    assert main(["sweep", str(scenario), "--out", str(out), "--quiet", "--resume",
                 "--vary", "material.p=0.3,0.6", "--vary", "specimen.seed=1..3",
                 "--set", "loading.max_strain=0.002"]) == 2
    assert "holds a run of another scenario" in capsys.readouterr().err
    assert (out / "sweep.csv").read_bytes() == table
    # --overwrite replaces the earlier sweep, its run folders included
    assert main(["sweep", str(scenario), "--out", str(out), "--quiet", "--overwrite",
                 "--vary", "specimen.seed=1"]) == 0
    assert sorted(p.name for p in out.iterdir() if p.is_dir()) == ["seed=1"]
    assert [r["run"] for r in rows(out / "sweep.csv")] == ["seed=1"]


def test_bad_sweep_input_is_refused_before_anything_is_written(scenario, tmp_path, capsys):
    out = tmp_path / "study"
    for extra in (["--vary", "material.p=0.3,-1"], ["--vary", "material.q=1"],
                  ["--vary", "material.p=0.3", "--vary", "material.p=0.6"],
                  ["--vary", "material.p=0.3", "--set", "material.p=0.6"],
                  ["--vary", "material.p=0.3", "--jobs", "0"], []):
        assert main(["sweep", str(scenario), "--out", str(out), "--quiet", *extra]) == 2
        error = capsys.readouterr().err.strip()
        assert len(error.splitlines()) == 1 and error.startswith("mesolab sweep: error:")
        assert not out.exists()


def test_dry_run_lists_the_runs_and_writes_nothing(scenario, tmp_path, capsys):
    out = tmp_path / "study"
    assert sweep(scenario, out, "--dry-run") == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[0] == f"{out / 'p=0.3,seed=1'}: material.p=0.3, specimen.seed=1"
    assert len(lines) == 5 and "4 run(s) planned" in lines[-1]
    assert not out.exists()
    # and judges the folder as the sweep would
    (out).mkdir()
    (out / "sweep.json").write_text("{}")
    assert sweep(scenario, out, "--dry-run") == 2
    assert "already holds a sweep" in capsys.readouterr().err


def test_a_fresh_run_in_a_folder_first_removes_the_earlier_summary(tmp_path, monkeypatch):
    """Interrupted before its own summary, a run of a changed scenario must not leave
    the earlier summary beside its scenario.toml: a resume would read it back as its."""
    import tomllib

    from mesolab.lattice import runner
    from mesolab.lattice.folder_run import run_in_folder
    from mesolab.lattice.scenario import parse_scenario

    data = tomllib.loads(SCENARIO)
    first, second = sweep_module.canonical_toml(data), None
    out = tmp_path / "run"
    run_in_folder(first, parse_scenario(data), out, resume=True)
    assert (out / "summary.json").exists()
    data["material"]["p"] = 0.3
    second = sweep_module.canonical_toml(data)

    def interrupted(self, resume=False):
        raise KeyboardInterrupt

    monkeypatch.setattr(runner.LatticeRun, "run", interrupted)
    with pytest.raises(KeyboardInterrupt):
        run_in_folder(second, parse_scenario(data), out, resume=True)
    assert (out / "scenario.toml").read_text() == second
    assert not (out / "summary.json").exists()


def test_a_run_that_cannot_be_built_is_recorded_and_the_others_go_on(tmp_path, capsys):
    path = tmp_path / "concrete.toml"
    path.write_text(SCENARIO.replace("[material]\neps_min = 0.0002\np = 0.6\n",
                                     '[phases]\npreset = "three-phase"\n'
                                     "[aggregates]\nd_min = 0.002\nd_max = 0.008\n")
                    .replace("size = [0.02, 0.02]", "size = [0.03, 0.03]"))
    out = tmp_path / "study"
    assert main(["sweep", str(path), "--out", str(out), "--quiet",
                 "--vary", "aggregates.fraction=0.3,0.74"]) == 2
    assert "1 of 2 run(s) failed, first fraction=0.74" in capsys.readouterr().err
    table = rows(out / "sweep.csv")
    assert [r["status"] for r in table] == ["finished", "failed"]
    assert "cannot be reached" in table[1]["error"] and table[1]["peak_stress"] == ""
    assert not (out / "fraction=0.74").exists()   # nothing half-made is left behind


def test_an_interrupted_sweep_keeps_its_finished_runs_and_resumes(scenario, tmp_path,
                                                                  monkeypatch, capsys):
    out = tmp_path / "study"
    original = sweep_module._run_one
    started = []

    def interrupted_at_the_third(run, *args):
        started.append(run["name"])
        if len(started) == 3:
            raise KeyboardInterrupt
        return original(run, *args)

    monkeypatch.setattr(sweep_module, "_run_one", interrupted_at_the_third)
    assert sweep(scenario, out) == 130
    assert "2 of 4 run(s) finished" in capsys.readouterr().err
    assert [r["status"] for r in rows(out / "sweep.csv")] == ["finished", "finished",
                                                             "not run", "not run"]
    monkeypatch.setattr(sweep_module, "_run_one", original)
    assert sweep(scenario, out, "--resume") == 0
    assert [r["status"] for r in rows(out / "sweep.csv")] == ["read back", "read back",
                                                             "finished", "finished"]


def test_the_table_shows_the_run_under_way_as_running(scenario, tmp_path, monkeypatch):
    # a run under way has a checkpoint, which alone would read as "interrupted"
    out = tmp_path / "study"
    original = sweep_module._run_one
    seen = []

    def looking(run, *args):
        seen.append([r["status"] for r in rows(out / "sweep.csv")])
        return original(run, *args)

    monkeypatch.setattr(sweep_module, "_run_one", looking)
    assert sweep(scenario, out) == 0
    assert seen == [["running", "not run", "not run", "not run"],
                    ["finished", "running", "not run", "not run"],
                    ["finished", "finished", "running", "not run"],
                    ["finished", "finished", "finished", "running"]]
    assert [r["status"] for r in rows(out / "sweep.csv")] == ["finished"] * 4


def test_jobs_do_not_change_the_results(scenario, tmp_path):
    serial, parallel = tmp_path / "serial", tmp_path / "parallel"
    assert sweep(scenario, serial) == 0
    assert sweep(scenario, parallel, "--jobs", "2") == 0
    for a, b in zip(rows(serial / "sweep.csv"), rows(parallel / "sweep.csv"), strict=True):
        assert a["run"] == b["run"]
        assert a["peak_stress"] == b["peak_stress"] and a["broken_beams"] == b["broken_beams"]
        assert (serial / a["run"] / "broken.csv").read_bytes() == \
            (parallel / b["run"] / "broken.csv").read_bytes()


def test_the_help_example_plans(monkeypatch):
    import argparse
    import shlex
    from pathlib import Path

    from mesolab.overrides import parse_vary, scenario_tables

    parser = argparse.ArgumentParser()
    sweep_module.add_arguments(parser)
    words = shlex.split(parser.epilog.removeprefix("example: "))[2:]   # after "mesolab sweep"
    args = parser.parse_args(words)
    monkeypatch.chdir(Path(__file__).resolve().parents[2])             # the repository
    runs = plan_runs(scenario_tables(args.scenario, args.assignments),
                     [parse_vary(text) for text in args.vary])
    assert len(runs) == 10 and runs[-1]["scenario"].specimen.size == [0.05, 0.05]
