"""The report of ``mesolab verify``: interruption, resume, jobs, compute time (no lattice runs)."""

from __future__ import annotations

import argparse

import numpy as np
import pytest

from mesolab.lattice import verify, verify_bending, verify_runs, verify_statistics


def test_report_keeps_finished_cases_when_the_suite_is_interrupted(tmp_path, monkeypatch):
    """An interrupted (hours-long) full suite leaves a report of the cases it finished;
    a case that raises is reported as failed and does not stop the others."""
    def passing(out, quick):
        return {"title": "Case one", "thesis": "x", "rows": ["value 1"],
                "checks": [("one holds", True)]}

    def broken(out, quick):
        raise ValueError("bad specimen")

    def interrupted(out, quick):
        raise KeyboardInterrupt

    monkeypatch.setattr(verify, "CASES", {"one": passing, "two": broken,
                                          "three": interrupted})
    args = argparse.Namespace(out=str(tmp_path), quick=True, only=None)
    with pytest.raises(KeyboardInterrupt):
        verify.run(args)
    report = (tmp_path / "report.md").read_text()
    assert "## Case one" in report and "**PASS** one holds" in report
    assert "bad specimen" in report and "**FAIL** case ran" in report
    assert "Unfinished: 1 case(s)" in report
    assert not (tmp_path / "report.md.part").exists()


def _args(out, **flags):
    return argparse.Namespace(out=str(out), quick=True, only=None,
                              resume=flags.get("resume", False),
                              overwrite=flags.get("overwrite", False))


def test_an_existing_report_is_not_replaced_without_resume_or_overwrite(tmp_path,
                                                                         monkeypatch):
    from mesolab.errors import InputError

    calls = []

    def case(out, quick):
        calls.append(out)
        return {"title": "Case", "thesis": "x", "rows": [], "checks": []}

    monkeypatch.setattr(verify, "CASES", {"one": case})
    assert verify.run(_args(tmp_path)) == 0
    before = (tmp_path / "report.md").read_text()
    with pytest.raises(InputError, match="already holds a verify report"):
        verify.run(_args(tmp_path))
    assert (tmp_path / "report.md").read_text() == before and len(calls) == 1
    with pytest.raises(InputError, match="exclude each other"):
        verify.run(_args(tmp_path, resume=True, overwrite=True))
    assert verify.run(_args(tmp_path, overwrite=True)) == 0 and len(calls) == 2


def _small(max_strain=6e-5):  # elastic: ends at max_strain
    return {"specimen": {"dimension": 2, "size": [0.012, 0.012], "cell": 0.002, "seed": 1},
            "material": {"eps_min": 0.0002, "p": 0.6},
            "loading": {"test": "tension", "max_strain": max_strain},
            "output": {"every": 20, "vtk_every": 0}}


def test_resume_reads_finished_runs_back_and_reruns_changed_ones(tmp_path):
    out = tmp_path / "run"
    first = verify.run_scenario(_small(), out)
    stamp = (out / "curve.csv").stat().st_mtime_ns
    verify._RESUME.update(active=True, reused=0)
    try:
        again = verify.run_scenario(_small(), out)
        assert verify._RESUME["reused"] == 1
        assert (out / "curve.csv").stat().st_mtime_ns == stamp  # not run again
        assert again["peak_stress"] == first["peak_stress"]
        np.testing.assert_array_equal(again["_curve"], first["_curve"])
        # the case changed its scenario: the folder is run afresh
        changed = verify.run_scenario(_small(max_strain=4e-5), out)
        assert verify._RESUME["reused"] == 1
        assert changed["_curve"][-1, 1] < first["_curve"][-1, 1]
    finally:
        verify._RESUME.update(active=False, reused=0)


def test_compute_time_counts_each_run_once_read_back_runs_included(tmp_path, monkeypatch):
    """A suite assembled over several ``--resume`` invocations is timed by its runs' own
    compute times (summary.json), which a read-back run still contributes."""
    def case(out, quick):
        verify.run_scenario(_small(), out / "a")
        return {"title": "Case", "thesis": "x", "rows": [], "checks": []}

    monkeypatch.setattr(verify, "CASES", {"one": case})
    assert verify.run(_args(tmp_path)) == 0
    import json

    own = json.loads((tmp_path / "one" / "a" / "summary.json").read_text())["wall_time_s"]
    assert own > 0
    assert verify.run(_args(tmp_path, resume=True)) == 0
    report = (tmp_path / "report.md").read_text()
    assert "1 run(s) read back" in report
    assert f"compute time of its 1 run(s): {own:.0f} s" in report
    assert f"compute time of all runs: {own:.0f} s" in report


def _case_in_process(out, quick):
    # module level: a --jobs worker (spawned) imports it by name
    import os

    (out / "ran").write_text(str(os.getpid()))
    return {"title": f"Case {out.name}", "thesis": "x", "rows": [f"pid {os.getpid()}"],
            "checks": [("ran", True)]}


def _case_that_fails(out, quick):
    raise ValueError("bad specimen")


def test_jobs_run_cases_in_other_processes_and_keep_the_suite_order(tmp_path,
                                                                   monkeypatch):
    import os

    from mesolab.errors import InputError

    monkeypatch.setattr(verify, "CASES", {"first": _case_in_process,
                                          "second": _case_that_fails,
                                          "third": _case_in_process})
    with pytest.raises(InputError, match="--jobs must be an integer >= 1"):
        verify.run(argparse.Namespace(out=str(tmp_path), quick=True, only=None, jobs=0))
    assert not (tmp_path / "report.md").exists()
    args = argparse.Namespace(out=str(tmp_path), quick=True, only=None, jobs=2)
    assert verify.run(args) == 0
    report = (tmp_path / "report.md").read_text()
    assert report.index("## Case first") < report.index("## second") < report.index(
        "## Case third")
    assert "bad specimen" in report and "1 check(s) failed" in report
    pids = {int((tmp_path / n / "ran").read_text()) for n in ("first", "third")}
    assert os.getpid() not in pids


def test_resume_runs_afresh_a_checkpoint_another_version_wrote(tmp_path):
    import json

    out = tmp_path / "run"
    first = verify.run_scenario(_small(), out)
    (out / "summary.json").unlink()  # as if interrupted, by an older mesolab
    with np.load(out / "checkpoint.npz") as data:
        arrays = {k: data[k] for k in data.files}
    meta = json.loads(str(arrays["meta"]))
    echo = meta["scenario"]
    meta["scenario"] = echo.replace('"loading": {', '"loading": {"old": 1, ')
    assert meta["scenario"] != echo
    arrays["meta"] = np.array(json.dumps(meta))
    np.savez(out / "checkpoint.npz", **arrays)
    verify._RESUME.update(active=True, reused=0)
    try:
        again = verify.run_scenario(_small(), out)
    finally:
        verify._RESUME.update(active=False, reused=0)
    np.testing.assert_array_equal(again["_curve"], first["_curve"])


def test_a_case_reports_the_progress_of_its_runs_by_name(tmp_path, monkeypatch, capsys):
    """verify's runs are quiet, but an hours-long full case still says where it is: a
    line per interval naming the run relative to the suite folder, and a closing line
    for a run that lasted an interval or more."""
    monkeypatch.setattr(verify_runs, "PROGRESS_SECONDS", 0.0)
    monkeypatch.setitem(verify._SUITE, "root", tmp_path)
    verify.run_scenario(_small(), tmp_path / "case" / "run_1")
    lines = capsys.readouterr().out.splitlines()
    steps = [line for line in lines if line.startswith("mesolab verify: case/run_1 step ")]
    assert len(steps) >= 3
    assert lines[-1].startswith("mesolab verify: case/run_1 done: max_strain after ")


def test_the_report_of_an_unfinished_suite_says_where_its_runs_stand(tmp_path):
    """A suite run in pieces: finished runs, runs a checkpoint holds (step and the
    loading's measure from the last curve row) and runs with nothing saved yet."""
    case = tmp_path / "case"
    for name in ("done", "held", "new"):
        (case / name).mkdir(parents=True)
        (case / name / "scenario.toml").write_text("")
    (case / "done" / "summary.json").write_text("{}")
    (case / "held" / "checkpoint.npz").write_bytes(b"")
    (case / "held" / "curve.csv").write_text("step,deflection,force,cmod\n0,0,0,0\n"
                                             "12300,0.000156,1.1e4,7e-05\n")
    assert verify.runs_state(case) == ("done finished; held at step 12 300, deflection "
                                       "0.000156 m, checkpointed; new started, nothing "
                                       "saved yet")
    assert verify.runs_state(tmp_path / "not_started") == ""


def _case_recording_seeds(out, quick):
    # module level, so that a --jobs worker can import it
    seeds = verify_runs.seeds_for((1, 2, 3))
    (out / "seeds").write_text(",".join(map(str, seeds)))
    return {"title": f"Case {out.name}", "thesis": "x", "rows": [], "checks": []}


@pytest.mark.parametrize("jobs", [1, 2])
def test_seeds_option_sets_the_statistical_cases_seeds_in_every_process(tmp_path,
                                                                        monkeypatch, jobs):
    """``--seeds N`` gives the statistical cases seeds 1..N, in worker processes too; the
    report says so and its reproduce lines carry the option; without it a case keeps its
    own default. A count below 2 (no scatter can be measured) is refused before anything
    is written."""
    from mesolab.errors import InputError

    monkeypatch.setattr(verify, "CASES", {"a": _case_recording_seeds,
                                          "b": _case_recording_seeds})
    with pytest.raises(InputError, match="--seeds must be an integer >= 2"):
        verify.run(argparse.Namespace(out=str(tmp_path), quick=True, only=None, seeds=1))
    assert not (tmp_path / "report.md").exists()
    args = argparse.Namespace(out=str(tmp_path), quick=True, only=None, jobs=jobs, seeds=5)
    assert verify.run(args) == 0
    assert [(tmp_path / n / "seeds").read_text() for n in "ab"] == ["1,2,3,4,5"] * 2
    report = (tmp_path / "report.md").read_text()
    assert "seeds 1-5 in the statistical cases" in report
    assert "`mesolab verify --quick --seeds 5 --only a`" in report
    assert verify._SEEDS["count"] is None                      # reset after the run
    assert verify.run(argparse.Namespace(out=str(tmp_path), quick=True, only="a",
                                         overwrite=True)) == 0
    assert (tmp_path / "a" / "seeds").read_text() == "1,2,3"


def _case_recording_mesh(out, quick):
    # module level, for --jobs workers: runs one small lattice, records what it saw
    data = _small()
    summary = verify_runs.run_scenario(data, out / "run")
    (out / "mesh").write_text(f"{data['specimen'].get('mesh')},{summary['beams']}")
    return {"title": f"Case {out.name}", "thesis": "x", "rows": [], "checks": []}


@pytest.mark.parametrize("jobs", [1, 2])
def test_mesh_option_builds_every_lattice_of_the_suite_with_that_mesh(tmp_path,
                                                                      monkeypatch, jobs):
    """``--mesh grid`` builds the suite's lattices with the thesis's non-Delaunay method,
    in worker processes too: the scenario file says so, the case sees it, the lattice
    has the grid's beams (a third more than Delaunay's), and the report's header and
    reproduce lines carry the option. Without it a case keeps its own mesh; an unknown
    mesh is refused before anything is written."""
    from mesolab.errors import InputError
    from mesolab.lattice.scenario import parse_scenario
    from mesolab.lattice.setup_from_scenario import materials_and_phases

    def beams(mesh):
        data = _small()
        data["specimen"]["mesh"] = mesh
        return len(materials_and_phases(parse_scenario(data))[0].beams)

    monkeypatch.setattr(verify, "CASES", {"a": _case_recording_mesh,
                                          "b": _case_recording_mesh})
    with pytest.raises(InputError, match="--mesh must be one of delaunay, grid"):
        verify.run(argparse.Namespace(out=str(tmp_path), quick=True, only=None,
                                      mesh="voronoi"))
    assert not (tmp_path / "report.md").exists()
    args = argparse.Namespace(out=str(tmp_path), quick=True, only=None, jobs=jobs,
                              mesh="grid")
    assert verify.run(args) == 0
    grid, delaunay = beams("grid"), beams("delaunay")
    assert grid > 1.2 * delaunay
    assert [(tmp_path / n / "mesh").read_text() for n in "ab"] == [f"grid,{grid}"] * 2
    assert 'mesh = "grid"' in (tmp_path / "a" / "run" / "scenario.toml").read_text()
    report = (tmp_path / "report.md").read_text()
    assert "every lattice on the grid mesh" in report
    assert "`mesolab verify --quick --mesh grid --only a`" in report
    assert verify._MESH["kind"] is None                        # reset after the run
    assert verify.run(argparse.Namespace(out=str(tmp_path), quick=True, only="a",
                                         overwrite=True)) == 0
    assert (tmp_path / "a" / "mesh").read_text() == f"None,{delaunay}"
    assert "Delaunay lattices (the thesis's 2D runs used the non-Delaunay grid" in (
        tmp_path / "report.md").read_text()
    assert "mesh" not in (tmp_path / "a" / "run" / "scenario.toml").read_text()


def test_mean_error_is_the_standard_error_of_the_mean():
    mean, error = verify_statistics.mean_error([1.0, 2.0, 3.0, 4.0])
    assert mean == 2.5
    assert error == pytest.approx(np.std([1, 2, 3, 4], ddof=1) / 2.0)
    assert np.isnan(verify_statistics.mean_error([7.0])[1])


def test_difference_and_quartiles_state_a_trend_with_its_uncertainty():
    """A check's note: the difference of two seed sets' means with the combined standard
    error (sqrt(se1^2 + se2^2)), scaled to the unit shown; and the middle half of a set."""
    first, second = [9e6, 11e6, 10e6, 12e6], [8e6, 8e6, 9e6, 7e6]
    se = np.hypot(np.std(first, ddof=1) / 2, np.std(second, ddof=1) / 2) / 1e6
    assert verify_statistics.difference(first, second, 1e6, "MPa") == f"difference 2.50 +- {se:.2f} MPa"
    assert verify_statistics.difference([0.1, 0.3], [0.2, 0.2]) == "difference 0.00 +- 0.10"
    assert verify_statistics.quartiles([0.0, 1.0, 2.0, 3.0, 4.0]) == "quartiles 1.00-3.00"
    assert verify_statistics.quartiles([1.0, float("nan"), 3.0]) == "quartiles 1.50-2.50"


def test_scatter_difference_states_two_stds_with_their_uncertainty():
    """The scatter check's note: the difference of two sample stds with the combined
    standard error of each std (std / sqrt(2 (n - 1)))."""
    first, second = [9e6, 11e6, 10e6, 12e6], [8e6, 8e6, 9e6, 7e6]
    a, b = np.std(first, ddof=1), np.std(second, ddof=1)
    error = np.hypot(a, b) / np.sqrt(6) / 1e6
    assert verify_statistics.scatter_difference(first, second, 1e6, "MPa") == \
        f"difference {(a - b) / 1e6:.2f} +- {error:.2f} MPa"
    assert "nan" in verify_statistics.scatter_difference([1.0], [1.0, 2.0])


def test_bending_verdicts_judge_the_seed_medians_and_count_the_seeds():
    """Sect. 5.7 over several specimens: each check reads the seed medians, and the row
    says on how many seeds the pair is ranked the thesis's way (post- over pre-peak
    work: 80 mm 0.15 / 0.01 / 1.08, 160 mm 0.03 / 0.04 / 0.05, the grid study's seeds)."""
    depths = (0.08, 0.16)
    peaks = {0.08: [10.4e3, 12.4e3, 10.1e3], 0.16: [17.9e3, 18.3e3, 16.3e3]}
    work = {0.08: [0.149, 0.010, 1.08], 0.16: [0.033, 0.037, 0.049]}
    verdict = verify_bending.bending_verdicts(depths, peaks, work, [0.033, 0.032, 0.53],
                                            [True] * 5 + [False])
    checks = dict(verdict["checks"])
    assert verdict["force"] == [10.4e3, 17.9e3]  # medians, not means
    larger, = (label for label in checks if label.startswith("the larger beam"))
    assert checks[larger] and "0.037 against 0.149" in larger and "2 of 3 seeds" in larger
    same_p, = (label for label in checks if label.startswith("with p = 0.6"))
    assert checks[same_p] and "0.033 against 0.149" in same_p and "2 of 3 seeds" in same_p
    notch, = (label for label in checks if label.startswith("crack starts"))
    assert not checks[notch] and "5 of 6 beams" in notch
    ratio, = (label for label in checks if label.startswith("peak force ratio"))
    assert checks[ratio] and "1.72" in ratio
    assert "the larger beam is the more brittle on 2 of 3 seeds (one-sided sign test p = 0.50)" \
        in verdict["summary"] and "these seeds do not resolve that ranking" in verdict["summary"]
    # Eq. 3.6 through the medians: q = (130 / 111.875 kPa m)^2 = 1.350, D0 = (0.16 - q 0.08)
    # / (q - 1) = 148 mm
    assert "D0 = 148 mm, Bazant's brittleness number D / D0 = 0.54 / 1.08" \
        in verdict["brittleness_number"]
    flat = verify_bending.bending_verdicts(depths, {0.08: [10e3], 0.16: [20e3]},
                                           {0.08: [0.1], 0.16: [0.1]}, [0.1], [True] * 2)
    assert "infinite (no size effect in sigma_N)" in flat["brittleness_number"]
    resolved = verify_bending.bending_verdicts(depths, {d: v * 2 for d, v in peaks.items()},
                                             {0.08: [0.5] * 6, 0.16: [0.1] * 6}, [0.2] * 6,
                                             [True] * 12)
    assert "p = 0.02" in resolved["summary"] and "do not resolve" not in resolved["summary"]
    # one seed: the same checks on its own values, the labels without seed counts
    single = verify_bending.bending_verdicts(depths, {d: v[1:2] for d, v in peaks.items()},
                                           {d: v[1:2] for d, v in work.items()}, [0.032],
                                           [True, True])
    single_checks = dict(single["checks"])
    larger, = (label for label in single_checks if label.startswith("the larger beam"))
    assert not single_checks[larger] and "seeds" not in larger  # 0.037 > 0.010
    assert all(single_checks[label] for label in single_checks
               if not label.startswith(("the larger", "with p")))


def test_bending_case_runs_every_seed_in_its_own_folders(tmp_path, monkeypatch):
    """``--seeds N`` gives the bending case specimens 1..N; seed 1 keeps the folder names
    it had before (``--resume`` reads them back), the others are tagged."""
    ran = []

    def fake_run(data, out):
        ran.append((out.name, data["specimen"]["seed"], data["aggregates"]["seed"],
                    data["phases"]["preset"]))
        small = data["loading"]["depth"] < 0.1
        stiff = data["phases"]["preset"] == "three-phase-5.5"
        # the thesis's beams: 2.5 / 4 kN, the larger and the p = 0.6 beam more brittle
        return {"peak_force": 2.5e3 if small else 4e3, "deflection_at_peak": 1e-4,
                "stop_reason": "force_below_fraction_of_peak",
                "work": 0.02 if stiff else 0.1 if small else 0.05}

    monkeypatch.setattr(verify_bending, "run_scenario", fake_run)
    monkeypatch.setattr(verify_bending, "energy_ductility", lambda r: r["work"])
    monkeypatch.setattr(verify_bending, "_bending_row", lambda d, named, r: (named, True))
    monkeypatch.setitem(verify_runs._SEEDS, "count", 2)
    result = verify_bending.case_bending(tmp_path, quick=True)
    assert ran == [("D80mm", 1, 1, "three-phase"), ("D160mm", 1, 1, "three-phase"),
                   ("D80mm_p0.6", 1, 1, "three-phase-5.5"),
                   ("D80mm_seed2", 2, 2, "three-phase"), ("D160mm_seed2", 2, 2, "three-phase"),
                   ("D80mm_seed2_p0.6", 2, 2, "three-phase-5.5")]
    assert result["rows"][-2].startswith("medians over 2 seeds")
    # the thesis's 2.5 / 4 kN: sigma_N falls by 1.25, so D0 = 62 mm through Eq. 3.6
    assert "D0 = 62 mm, Bazant's brittleness number D / D0 = 1.29 / 2.57" in result["rows"][-1]
    assert [label for label, _ in result["plot_force"]] == [
        "D = 80 mm, seed 1", "D = 160 mm, seed 1", "D = 80 mm, seed 1, p = 0.6 in compression"]
    assert len(result["checks"]) == 6 and all(ok for _, ok in result["checks"])
    assert "on 2 of 2 seeds" in result["rows"][-2]


def test_sign_test_is_the_binomial_tail_of_fair_coins():
    """P(at least k of n heads) for a fair coin: all 7 of 7 is 1/128, 4 of 7 is half of
    the outcomes (35 + 21 + 7 + 1 of 128), none of n is certain."""
    assert verify_statistics.sign_test(7, 7) == pytest.approx(1 / 128)
    assert verify_statistics.sign_test(4, 7) == pytest.approx(64 / 128)
    assert verify_statistics.sign_test(0, 5) == pytest.approx(1.0)
    assert verify_statistics.sign_test(5, 5) < 0.05 < verify_statistics.sign_test(4, 5)


def test_a_case_named_twice_in_only_runs_and_is_reported_once(tmp_path, monkeypatch):
    """``--only a,a`` (or ``a, a``): the case runs once, its section appears once (it ran
    twice over its own folders, and under --jobs in two workers at once)."""
    calls = []

    def case(out, quick):
        calls.append(out)
        return {"title": "Case a", "thesis": "x", "rows": [], "checks": [("ok", True)]}

    monkeypatch.setattr(verify, "CASES", {"a": case, "b": case})
    assert verify.run(argparse.Namespace(out=str(tmp_path), quick=True,
                                         only="a, a,a")) == 0
    assert len(calls) == 1
    report = (tmp_path / "report.md").read_text()
    assert report.count("## Case a") == 1 and report.count("Reproduce:") == 1


def test_every_figure_the_report_links_is_a_file_in_the_folder(tmp_path, monkeypatch):
    """A case's curves are drawn and linked; a figure a case names but did not write
    (size_effect when Eq. 3.6 cannot be fitted) is not linked."""
    import re

    curve = np.column_stack([np.arange(3), [0.0, 1e-4, 2e-4], [0.0, 1e6, 0.5e6]])

    def drawn(out, quick):
        return {"title": "Drawn", "thesis": "x", "rows": [], "checks": [],
                "plot": [("run", {"_curve": curve})]}

    def missing(out, quick):
        return {"title": "Missing", "thesis": "x", "rows": [], "checks": [],
                "image": "missing.png"}

    monkeypatch.setattr(verify, "CASES", {"drawn": drawn, "missing": missing})
    assert verify.run(argparse.Namespace(out=str(tmp_path), quick=True, only=None)) == 0
    report = (tmp_path / "report.md").read_text()
    links = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", report)
    assert links == ["drawn/drawn.png"]
    assert all((tmp_path / link).is_file() for link in links)


def test_quiet_prints_no_progress_only_where_the_report_is(tmp_path, monkeypatch, capsys):
    """``--quiet`` ("no progress bar or chatter"): no case start/end lines and no run
    progress lines, even at a line per update; the closing line says where the report
    is. Without it the same suite chatters."""
    def case(out, quick):
        verify.run_scenario(_small(), out / "a")
        return {"title": "Case", "thesis": "x", "rows": [], "checks": []}

    monkeypatch.setattr(verify, "CASES", {"one": case})
    monkeypatch.setattr(verify_runs, "PROGRESS_SECONDS", 0.0)
    assert verify.run(argparse.Namespace(out=str(tmp_path / "loud"), quick=True,
                                         only=None)) == 0
    assert len(capsys.readouterr().out.splitlines()) > 3
    assert verify.run(argparse.Namespace(out=str(tmp_path / "quiet"), quick=True,
                                         only=None, quiet=True)) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 1 and lines[0].startswith("mesolab verify: report ")
    assert verify_runs._QUIET["active"] is False                 # reset after the run


def test_a_suite_interrupted_in_its_first_case_keeps_a_guarded_report(tmp_path,
                                                                      monkeypatch):
    """Ctrl-C during the first case: a report says where its runs stand (the
    checkpointed one), and the folder is guarded like any other: without --resume
    (or --overwrite) a second invocation is refused instead of running that case's
    runs afresh over their checkpoints; --resume then finishes the report."""
    from mesolab.errors import InputError

    def case(out, quick):
        verify.run_scenario(_small(), out / "a")
        if not verify._RESUME["active"]:
            (out / "a" / "summary.json").unlink()      # as if stopped in its run
            (out / "a" / "checkpoint.npz").write_bytes(b"")
            raise KeyboardInterrupt
        return {"title": "Case one", "thesis": "x", "rows": [], "checks": [("ok", True)]}

    monkeypatch.setattr(verify, "CASES", {"one": case, "two": case})
    with pytest.raises(KeyboardInterrupt):
        verify.run(_args(tmp_path))
    report = (tmp_path / "report.md").read_text()
    assert "Unfinished: 2 case(s) still to run (one, two)." in report
    assert "- one: a at step" in report and "checkpointed" in report
    with pytest.raises(InputError, match="already holds a verify report"):
        verify.run(_args(tmp_path))
    assert (tmp_path / "one" / "a" / "checkpoint.npz").exists()
    (tmp_path / "one" / "a" / "checkpoint.npz").unlink()  # the fake one: run afresh
    assert verify.run(_args(tmp_path, resume=True)) == 0
    report = (tmp_path / "report.md").read_text()
    assert "Unfinished" not in report and "0 check(s) failed" in report


def test_only_given_twice_runs_both(tmp_path, monkeypatch):
    """``--only a --only b`` kept only b (a plain option: the last one won)."""
    from mesolab.cli import build_parser

    argv = ["verify", "--only", "calibration", "--only", "bending,calibration"]
    assert build_parser(argv).parse_args(argv).only == ["calibration", "bending,calibration"]
    calls = []

    def case(out, quick):
        calls.append(out.name)
        return {"title": f"Case {out.name}", "thesis": "x", "rows": [], "checks": []}

    monkeypatch.setattr(verify, "CASES", {"a": case, "b": case, "c": case})
    assert verify.run(argparse.Namespace(out=str(tmp_path), quick=True,
                                         only=["a", "b,a"])) == 0
    assert calls == ["a", "b"]


def test_a_case_comparing_meshes_keeps_its_own_under_the_mesh_option(tmp_path, monkeypatch):
    """``run_scenario(..., own_mesh=True)`` (the mesh case, Table 4.7) is not rebuilt on
    the suite's ``--mesh``: its scenario file and lattice stay Delaunay."""
    monkeypatch.setitem(verify_runs._MESH, "kind", "grid")
    data = _small()
    data["specimen"]["mesh"] = "delaunay"
    kept = verify_runs.run_scenario(data, tmp_path / "kept", own_mesh=True)
    changed = verify_runs.run_scenario(_small(), tmp_path / "changed")
    assert 'mesh = "delaunay"' in (tmp_path / "kept" / "scenario.toml").read_text()
    assert 'mesh = "grid"' in (tmp_path / "changed" / "scenario.toml").read_text()
    assert changed["beams"] > 1.2 * kept["beams"]


def test_finite_median_skips_runs_without_a_value_and_is_nan_without_any():
    import warnings

    from mesolab.lattice.verify_statistics import finite_median

    assert finite_median([0.3, float("nan"), 0.1, 0.2]) == pytest.approx(0.2)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # numpy's nanmedian warned on an all-NaN set
        assert np.isnan(finite_median([float("nan")] * 3))
