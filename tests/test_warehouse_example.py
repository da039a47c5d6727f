"""examples/warehouse runs in the symbolic world and tells its story: who helps whom, which
configuration replaced which after the tracker failed, and the re-plan after the pallet fell into
aisle a2 — in the merged schedule, one action at a time, and with one process per device."""

import functools
import importlib.util
import json
import os

import pytest
from conftest import ROOT, run_cli

from peisplan.execute.run import execute
from peisplan.execute.scenario import load_execution
from peisplan.trace import read_trace

SCENARIO = os.path.join(ROOT, "examples", "warehouse", "warehouse.toml")
TRACES = {}


@functools.cache
def run(sequential=False):
    path = os.path.join(TRACES["dir"], f"warehouse-{'seq' if sequential else 'par'}.mcap")
    return execute(load_execution(SCENARIO), parallel=not sequential, trace=path)


@pytest.fixture(scope="module", autouse=True)
def trace_dir(tmp_path_factory):
    TRACES["dir"] = str(tmp_path_factory.mktemp("traces"))
    yield
    run.cache_clear()


def events(result, kind):
    return [e for e in result["events"] if e["type"] == kind]


def helps(result, action):
    """Who helps whom in each deployment that serves ``action``."""
    return [[(h["from"], h["to"]) for h in e["helps"]] for e in events(result, "deploy") if action in e["actions"]]


def test_the_ceiling_helps_the_rover_until_its_tracker_fails_then_the_lidar_takes_over():
    r = run()
    assert r["outcome"] == "success"
    goto = "(goto rover shelf-a)"
    assert helps(r, goto)[0] == [("ceiling:tracker/t1", "rover:drive/d1")]
    assert helps(r, goto)[1:] == [[]]  # the rover on its own afterwards
    [rec] = r["reconfigurations"]
    assert (rec["t"], rec["action"]) == (1.5, goto)
    assert (rec["replaced"], rec["by"]) == (["ceiling/t1"], ["rover/l1", "rover/m1"])
    assert rec["replaced_detail"] == [{"device": "ceiling", "type": "tracker", "id": "t1"}]
    assert rec["by_detail"] == [
        {"device": "rover", "type": "lidar", "id": "l1"},
        {"device": "rover", "type": "scan-matcher", "id": "m1"},
    ]
    [drive] = [e for e in events(r, "deploy") if goto in e["actions"]][1:]
    assert "rover/d1" in drive["instances"]  # the drive kept running


def test_the_pallet_forces_a_replan_the_long_way_round_and_the_ceiling_lends_the_arm_its_camera():
    r = run()
    [replan] = r["replans"]
    assert replan["t"] == 6.0 and "(not (blocked a2))" in replan["reason"]
    assert replan["actions"] == [
        "(goto rover dock)",
        "(goto rover packing)",
        "(put rover box1 packing)",
        "(goto rover dock)",
        "(pack arm box1)",
    ]
    assert [(a["action"], a["start"], a["end"]) for a in r["actions"]] == [
        ("(goto rover shelf-a)", 0.0, 4.0),
        ("(pick rover box1)", 4.0, 6.0),
        ("(goto rover dock)", 6.0, 10.0),
        ("(goto rover packing)", 10.0, 14.0),
        ("(put rover box1 packing)", 14.0, 16.0),
        ("(goto rover dock) #2", 16.0, 20.0),
        ("(pack arm box1)", 16.0, 19.0),
    ]
    assert helps(r, "(pack arm box1)")[0] == [("ceiling:camera/c2", "arm:box-finder/b2")]
    assert r["makespan"] == 20.0


def test_one_action_at_a_time_tells_the_same_story_in_more_time():
    seq, par = run(sequential=True), run()
    assert seq["outcome"] == "success" and seq["makespan"] == 23.0 > par["makespan"]
    assert [(x["replaced"], x["by"]) for x in seq["reconfigurations"]] == [
        (x["replaced"], x["by"]) for x in par["reconfigurations"]
    ]
    assert [p["actions"] for p in seq["replans"]] == [p["actions"] for p in par["replans"]]
    overlaps = [
        (a, b)
        for a in seq["actions"]
        for b in seq["actions"]
        if a is not b and a["start"] < b["end"] and b["start"] < a["end"]
    ]
    assert overlaps == []


def test_the_trace_is_the_same_file_every_time_and_names_the_world(tmp_path):
    again = execute(load_execution(SCENARIO), trace=str(tmp_path / "again.mcap"))
    first = run()
    assert open(first["trace"], "rb").read() == open(again["trace"], "rb").read()
    trace = read_trace(first["trace"])
    assert trace.complete and trace.metadata["world"] == "symbolic"
    assert not trace.poses  # no bodies in this world
    [rec] = trace.events_of("reconfigure")
    assert rec.get("by_detail")[1] == {"device": "rover", "type": "scan-matcher", "id": "m1"}


def test_the_command_line_tells_who_helps_whom(tmp_path, capsys):
    code, out, err = run_cli(capsys, "execute", SCENARIO, "--json", "--trace", str(tmp_path / "w.mcap"))
    assert code == 0
    lines = err.splitlines()
    assert "[     0.0 s] deploy  (goto rover shelf-a): ceiling:tracker/t1 → rover:drive/d1" in lines
    assert (
        "[     1.5 s] re-configure (goto rover shelf-a): ceiling:tracker/t1 → rover:lidar/l1, "
        "rover:scan-matcher/m1" in lines
    )
    assert "[     5.0 s] event   a pallet blocks aisle a2: set (blocked a2)" in lines
    result = json.loads(out)
    assert result["reconfigurations"][0]["by_detail"][0] == {"device": "rover", "type": "lidar", "id": "l1"}


@pytest.mark.skipif(importlib.util.find_spec("zenoh") is None, reason="the zenoh extra is not installed")
def test_one_process_per_device_gives_the_same_outcome(tmp_path):
    from peisplan.distributed.run import execute_distributed

    remote = execute_distributed(load_execution(SCENARIO), spawn=True, trace=str(tmp_path / "z.mcap"))
    local = run()
    keys = ("outcome", "reason", "makespan", "actions", "reconfigurations", "replans")
    assert {k: remote[k] for k in keys} == {k: local[k] for k in keys}
    assert sorted(child["device"] for child in remote["spawned"] if child["role"] == "agent") == [
        "arm",
        "ceiling",
        "rover",
    ]
    assert remote["events"] == local["events"]  # event for event
