"""The eight experiments of Chapter 7 run end to end in the simulated PEIS-Home and tell their story.

Each scenario runs once per mode at a coarse step (0.2 s), with its trace; the tests read the
result of ``peisplan.execute.run.execute`` (what ``--json`` prints, plus the event list) and the
trace: who helps whom, which configuration replaced which, where a re-plan happened.
"""

import dataclasses
import functools
import math
import os

import pytest

from peisplan.execute.run import execute
from peisplan.execute.scenario import load_execution
from peisplan.trace import read_trace
from tests.thesis_plans import EXPECTED_PLANS

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
STEP = 0.2
TRACES = {}


@functools.cache
def run(name, sequential=False):
    x = dataclasses.replace(load_execution(os.path.join(ROOT, "scenarios", name + ".toml")), step=STEP)
    path = os.path.join(TRACES["dir"], f"{name}-{'seq' if sequential else 'par'}.mcap")
    return execute(x, parallel=not sequential, trace=path)


@pytest.fixture(scope="module", autouse=True)
def trace_dir(tmp_path_factory):
    TRACES["dir"] = str(tmp_path_factory.mktemp("traces"))
    yield
    run.cache_clear()


def events(result, kind):
    return [e for e in result["events"] if e["type"] == kind]


def action_list(result):
    return [(a["action"], a["status"]) for a in result["actions"]]


def deployed(result, action):
    """The instances of every deploy event that names the action."""
    return [set(e["instances"]) for e in events(result, "deploy") if action in e["actions"]]


def last_pose(result, robot):
    poses = [p for p in read_trace(result["trace"]).poses if p.child == robot]
    return poses[-1].position


EXPERIMENTS = [
    "exp1-cross-door",
    "exp2-carry-bar",
    "exp3-smell-fridge",
    "exp4-smell-fridge-astrid",
    "exp5-reconfigure",
    "exp6-replan",
    "exp7-fetch-book",
    "exp8-get-milk",
]


@pytest.mark.parametrize("name", EXPERIMENTS)
def test_experiment_succeeds_with_a_complete_trace(name):
    r = run(name)
    assert r["outcome"] == "success", r["reason"]
    assert all(a["status"] == "done" for a in r["actions"][-1:])
    trace = read_trace(r["trace"])
    assert trace.complete and trace.scenario == name
    assert trace.events_of("task_end")[-1].get("outcome") == "success"


def test_exp1_emil_guides_pippi_then_pippi_guides_emil_then_bearings_replace_the_compass():
    r = run("exp1-cross-door")
    pippi, emil = "(do-cross-door pippi door1)", "(do-cross-door emil door1)"
    assert action_list(r) == [(pippi, "done"), (emil, "done")]
    first = deployed(r, pippi)[0]
    assert {"emil/id21", "emil/id23", "emil/id24", "emil/id28", "pippi/id19"} <= first  # Emil's camera, measures
    assert "pippi/id11" not in first  # Pippi's camera unused
    guided = deployed(r, emil)[0]
    assert {"pippi/id11", "pippi/id13", "pippi/id18", "emil/id29", "emil/id22", "pippi/id12"} <= guided
    (rec,) = r["reconfigurations"]
    assert rec["action"] == emil and "emil/id22" in rec["reason"]
    assert set(rec["replaced"]) == {"emil/id22", "pippi/id12", "pippi/id16"}  # both compasses out
    assert set(rec["by"]) == {"emil/id21", "emil/id25", "pippi/id15", "pippi/id17"}  # mutual bearings
    labels = [e["label"] for e in events(r, "scenario_event")]
    assert labels == ["Pippi to observe", "Emil to the door", "Emil's task", "Emil's compass fails"]
    assert last_pose(r, "pippi")[0] > 3.0 and last_pose(r, "emil")[0] > 3.0  # both reached Room2


def test_exp2_laser_fails_and_global_localization_keeps_emil_following_pippi():
    r = run("exp2-carry-bar")
    assert action_list(r) == [("(do-carry-bar pippi)", "done")]
    assert {"emil/id22", "emil/id28", "emil/id26", "pippi/id16"} <= deployed(r, "(do-carry-bar pippi)")[0]
    (rec,) = r["reconfigurations"]
    assert set(rec["replaced"]) == {"emil/id22", "emil/id28"}
    assert {"emil/id23", "pippi/id12", "emil/id24", "emil/id20", "pippi/id10"} <= set(rec["by"])
    assert "emil/id26" not in rec["replaced"]  # the follower kept running: Emil follows Pippi
    trace = read_trace(r["trace"])
    measured = [
        s.value for s in trace.samples if s.desc == "(distance emil pippi)" and s.target.startswith("emil/id26")
    ]
    assert measured and all(0.7 < d < 1.4 for d in measured)
    at = {}
    for p in trace.poses:
        at.setdefault(p.t, {})[p.child] = p.position
    true = [math.dist(a["emil"][:2], a["pippi"][:2]) for a in at.values() if len(a) == 2]
    assert true and all(0.7 < d < 1.4 for d in true)  # the bar (1 m) never fell
    assert last_pose(r, "pippi")[0] > 6.0  # at operator B, in the other room


def test_exp3_sequence_tracker_then_camera_docking_then_fridge_rfid():
    r = run("exp3-smell-fridge", sequential=True)
    assert action_list(r) == [
        ("(goto pippi kitchen)", "done"),
        ("(open fridge door)", "done"),
        ("(dock-to pippi fridge)", "done"),
        ("(smell pippi fridge)", "done"),
    ]
    assert {"tracker/id31", "tracker/id32", "pippi/id13"} <= deployed(r, "(goto pippi kitchen)")[0]
    assert deployed(r, "(open fridge door)")[0] == {"fridge/id21"}
    assert {"pippi/id10", "pippi/id11"} <= deployed(r, "(dock-to pippi fridge)")[0]
    assert {"fridge/id22", "pippi/id14", "pippi/id15"} <= deployed(r, "(smell pippi fridge)")[0]
    assert not r["reconfigurations"] and not r["replans"]
    starts = [a["start"] for a in r["actions"]]
    assert starts == sorted(starts) and all(a["end"] <= b["start"] for a, b in zip(r["actions"], r["actions"][1:]))


def test_exp3_parallel_opens_the_fridge_while_pippi_drives():
    r = run("exp3-smell-fridge")
    first = [e["actions"] for e in events(r, "deploy")][0]
    assert set(first) == {"(goto pippi kitchen)", "(open fridge door)"}
    assert r["makespan"] < run("exp3-smell-fridge", sequential=True)["makespan"]


def test_exp4_astrid_undocks_and_localizes_with_her_laser():
    r = run("exp4-smell-fridge-astrid")
    assert [a for a, _ in action_list(r)][0] == "(undock astrid charger)"
    assert {"astrid/id42", "astrid/id46"} <= deployed(r, "(goto astrid kitchen)")[0]
    assert not any("pippi" in i for d in deployed(r, "(goto astrid kitchen)") for i in d)
    assert ("(smell astrid fridge)", "done") in action_list(r)


def test_exp5_tracker_fails_during_goto_and_astrid_tracks_pippi():
    r = run("exp5-reconfigure", sequential=True)
    (fail,) = events(r, "functionality_failed")
    assert (fail["device"], fail["id"]) == ("tracker", "id32")
    (rec,) = r["reconfigurations"]
    assert rec["action"] == "(goto pippi kitchen)"
    assert set(rec["replaced"]) == {"tracker/id31", "tracker/id32"}
    assert set(rec["by"]) == {"astrid/id41", "astrid/id45"}  # Astrid's camera and object-tracker
    assert not r["replans"]
    assert [a for a, _ in action_list(r)] == [
        "(goto pippi kitchen)",
        "(open fridge door)",
        "(dock-to pippi fridge)",
        "(smell pippi fridge)",
    ]
    goto = r["actions"][0]
    assert goto["start"] < fail["t"] < goto["end"] and goto["status"] == "done"


def test_exp6_lamp_off_during_docking_then_replan_inserts_turn_on():
    r = run("exp6-replan", sequential=True)
    (fail,) = events(r, "functionality_failed")
    assert (fail["device"], fail["id"], fail["functionality"]) == ("pippi", "id11", "object-tracker")
    (replan,) = r["replans"]
    assert replan["actions"] == ["(turn-on lamp kitchen)", "(dock-to pippi fridge)", "(smell pippi fridge)"]
    assert "light kitchen" in replan["reason"]
    assert action_list(r) == [
        ("(goto pippi kitchen)", "done"),
        ("(open fridge door)", "done"),
        ("(dock-to pippi fridge)", "failed"),
        ("(turn-on lamp kitchen)", "done"),
        ("(dock-to pippi fridge)", "done"),
        ("(smell pippi fridge)", "done"),
    ]
    assert not r["reconfigurations"]
    # the object-tracker that failed in the dark is used again once the light is on
    assert "pippi/id11" in deployed(r, "(dock-to pippi fridge)")[-1]


def test_exp6_parallel_replans_the_same_way():
    r = run("exp6-replan")
    assert [p["actions"][0] for p in r["replans"]] == ["(turn-on lamp kitchen)"]
    assert r["outcome"] == "success"


def test_exp7_tracker_loses_astrid_in_the_bedroom_and_the_laser_takes_over():
    r = run("exp7-fetch-book", sequential=True)
    assert [a for a, _ in action_list(r)] == EXPECTED_PLANS["exp7-fetch-book"]
    (fail,) = events(r, "functionality_failed")
    assert (fail["device"], fail["id"]) == ("tracker", "id32") and "astrid" in fail["reason"]
    (rec,) = r["reconfigurations"]
    assert rec["action"] == "(goto astrid bedroom)"
    assert set(rec["replaced"]) == {"tracker/id31", "tracker/id32"} and set(rec["by"]) == {"astrid/id42", "astrid/id46"}
    assert {"table/id61", "astrid/id55"} <= deployed(r, "(anchor astrid book1)")[0]
    assert not r["replans"]


def test_exp8_merged_configurations_beat_sequential_execution():
    par, seq = run("exp8-get-milk"), run("exp8-get-milk", sequential=True)
    assert par["outcome"] == seq["outcome"] == "success"
    assert par["makespan"] < seq["makespan"]
    starts = {a["action"]: a["start"] for a in par["actions"]}
    ends = {a["action"]: a["end"] for a in par["actions"]}
    assert starts["(goto astrid kitchen)"] == starts["(open fridge door)"] == starts["(pick-up fridge milk)"] == 0
    assert ends["(open fridge door)"] < ends["(pick-up fridge milk)"] < ends["(goto astrid kitchen)"]  # 7.5.1 f-h
    assert starts["(close fridge door)"] == starts["(goto astrid living-room)"]
    first = events(par, "deploy")[0]
    assert set(first["actions"]) == {"(goto astrid kitchen)", "(open fridge door)", "(pick-up fridge milk)"}
    assert {"fridge/id21", "fridge/id23", "tracker/id32", "astrid/id44"} <= set(first["instances"])  # Figure 7.26
    reduced = [e["action"] for e in events(par, "reduce")]
    assert reduced[:3] == ["(open fridge door)", "(pick-up fridge milk)", "(goto astrid kitchen)"]
    assert len(events(seq, "reduce")) == 0 and max(len(e["actions"]) for e in events(seq, "deploy")) == 1
