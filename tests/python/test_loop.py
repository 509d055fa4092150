"""Planning and whole runs from Python, and run records."""

import json

import pytest

import climbsim


@pytest.fixture(scope="module")
def truth_run(tmp_path_factory):
    """exp1 planned on its true truss and executed, its files kept."""
    out = tmp_path_factory.mktemp("runs") / "truth"
    stages = []
    record = climbsim.run("exp1", model="truth", out=str(out),
                          progress=lambda *a: stages.append(a))
    return out, record, stages


def test_a_run_returns_its_report(truth_run):
    out, record, _ = truth_run
    assert record["outcome"] == "success" and record["model_source"] == "truth"
    assert record == json.loads((out / "report.json").read_text())
    assert (out / "plan.json").exists()


def test_a_runs_dict_round_trips_through_report_json(truth_run, tmp_path):
    out, record, _ = truth_run
    path = climbsim.write_run_record(record, str(tmp_path))
    assert open(path).read() == (out / "report.json").read_text()
    assert climbsim.read_run_record(path) == record


def test_a_run_reports_its_stages(truth_run):
    _, _, stages = truth_run
    # the truth model needs no scan: the scene, then planning (execution)
    assert [s for s, _, _ in stages] == ["scene", "plan"]


def test_a_bad_record_is_refused_naming_the_field(truth_run, tmp_path):
    _, record, _ = truth_run
    bad = dict(record, seed="one")
    with pytest.raises(climbsim.RunRecordError, match="seed"):
        climbsim.write_run_record(bad, str(tmp_path))
    assert list(tmp_path.iterdir()) == []


def test_a_plan_is_the_clis_and_reproducible(cli, tmp_path):
    plan = climbsim.plan("exp1")
    assert plan["found"] is True and plan["model_source"] == "truth"
    cli("plan", "exp1", "--out", tmp_path)
    from_cli = json.loads((tmp_path / "plan.json").read_text())
    for key in ("grasps", "steps", "found", "seed", "scenario"):
        assert plan[key] == from_cli[key], key
    assert climbsim.plan("exp1")["steps"] == plan["steps"]


def test_a_truss_without_the_start_member_is_no_plan():
    truss = climbsim.load_scenario("exp1").truss.to_dict()
    truss["members"] = [m for m in truss["members"] if m["id"] != "m1"]
    plan = climbsim.plan("exp1", truss=truss)
    assert plan["found"] is False
    assert "start member 'm1' is not in the truss model" in plan["reason"]


def test_bad_run_options_are_named():
    with pytest.raises(ValueError, match="model_source = \"best\""):
        climbsim.run("exp1", model="best")
    with pytest.raises(ValueError, match="time_limit"):
        climbsim.run("exp1", model="truth", time_limit=0)


def test_a_scanned_run_models_and_reports_progress(tmp_path):
    calls = []
    # exp1's first four frames see its five members
    record = climbsim.run("exp1", model="tem", frames=4,
                          progress=lambda *a: calls.append(a))
    stages = [s for s, done, total in calls if total == 0]
    assert stages == ["scene", "scan", "map", "model", "plan"]
    assert [c for c in calls if c[0] == "scan" and c[2]] == [
        ("scan", i, 4) for i in range(1, 5)]
    assert [c for c in calls if c[0] == "map" and c[2]][-1] == ("map", 4, 4)
    assert record["stages"]["scan"]["frames"] == 4
    assert record["modelling"]["members"] == 5
    assert record["outcome"] in ("success", "failure")
