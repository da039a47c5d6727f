"""A system of one's own, written from docs/language.md and docs/tutorial.md only (tests/data/hospital:
none of the bundled files): it lints clean, plans, and executes in the symbolic world with a
re-configuration and a re-plan in its story — and the same run gives the same trace twice."""

import os

from conftest import ROOT

import peisplan
from peisplan.execute.run import execute
from peisplan.execute.scenario import load_execution
from peisplan.lang.lint import check_domain, check_state
from peisplan.planning.config_plans import plan_task

HOSPITAL = os.path.join(ROOT, "tests", "data", "hospital")
SCENARIO = os.path.join(HOSPITAL, "hospital.toml")


def test_it_lints_clean_and_plans():
    sc = peisplan.load_scenario(SCENARIO)
    assert check_domain(sc.domain) == [] and check_state(sc.domain, sc.state) == []
    result = plan_task(sc.domain, sc.state, sc.tasks[0])
    assert result.ok and [str(a) for a in result.actions] == [
        "(move cart corridor)",
        "(open d1)",
        "(move cart room12)",
        "(deliver cart med1 ann)",
    ]


def test_it_executes_with_a_reconfiguration_and_a_replan_and_the_same_trace_twice(tmp_path):
    first = execute(load_execution(SCENARIO), trace=str(tmp_path / "first.mcap"))
    second = execute(load_execution(SCENARIO), trace=str(tmp_path / "second.mcap"))
    assert first["outcome"] == "success" and first["makespan"] == 13.0
    [rec] = first["reconfigurations"]
    assert (rec["replaced_detail"], rec["by_detail"]) == (
        [{"device": "cams", "type": "corridor-cam", "id": "k1"}],
        [{"device": "cams", "type": "corridor-cam", "id": "k2"}],
    )
    [replan] = first["replans"]
    assert replan["actions"] == ["(open d1)", "(move cart room12)", "(deliver cart med1 ann)"]
    assert "(open d1)" in replan["reason"]
    assert open(tmp_path / "first.mcap", "rb").read() == open(tmp_path / "second.mcap", "rb").read()
    assert second["events"] == first["events"]


def test_one_action_at_a_time_too(tmp_path):
    """Sequentially the door is opened only after the first move, and shut again while the cart
    passes it: that move goes on, so there is no re-plan (and the parallel run's gain is lost to its
    re-plan); the broken camera is replaced."""
    r = execute(load_execution(SCENARIO), parallel=False, trace=str(tmp_path / "seq.mcap"))
    assert r["outcome"] == "success" and r["makespan"] == 13.0 and r["replans"] == []
    assert [x["by"] for x in r["reconfigurations"]] == [["cams/k2"], ["cams/k2"]]
