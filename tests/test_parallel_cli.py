"""``peisplan plan --task F --parallel`` and several tasks at once (issue 4 through the command line)."""

import json
import os

from conftest import ROOT, run_cli

SCENARIOS = os.path.join(ROOT, "scenarios")


run = run_cli


def test_exp8_parallel_schedule(capsys):
    code, out, _ = run(capsys, "plan", os.path.join(SCENARIOS, "exp8-get-milk.toml"), "--parallel")
    assert code == 0
    result = json.loads(out)
    sched = result["schedule"]
    assert (sched["makespan"], sched["sequential_makespan"]) == (230, 270)
    first, last = sched["phases"][0], sched["phases"][-1]
    assert set(first["started"]) == {"(goto astrid kitchen)", "(open fridge door)", "(pick-up fridge milk)"}
    assert set(sched["phases"][-2]["running"]) == {"(close fridge door)", "(goto astrid living-room)"}
    assert last["end"] == 230
    for phase in sched["phases"]:
        assert phase["end"] > phase["start"]
        acts = {a for f in phase["configuration"]["functionalities"] for a in f["actions"]}
        assert acts <= set(phase["running"])
    assert len(result["steps"]) == 8


def test_text_gantt(capsys):
    code, out, _ = run(capsys, "plan", os.path.join(SCENARIOS, "exp8-get-milk.toml"), "--parallel", "--format", "text")
    assert code == 0 and "makespan 230 s, sequential 270 s" in out and "#" in out


def test_two_tasks_merge_into_one_schedule(capsys):
    code, out, _ = run(
        capsys,
        "plan",
        os.path.join(SCENARIOS, "sec6.2.3-vacuum.toml"),
        "--task",
        "(cleaned bedroom)",
        "--task",
        "(cleaned kitchen)",
    )
    assert code == 0
    result = json.loads(out)
    assert [t["task"] for t in result["tasks"]] == ["(cleaned bedroom)", "(cleaned kitchen)"]
    assert result["actions"] == ["(vacuum pippi bedroom)", "(vacuum astrid kitchen)"]
    sched = result["schedule"]
    [phase] = sched["phases"][:1]
    assert set(phase["running"]) == set(result["actions"])
    shared = [f for f in phase["configuration"]["functionalities"] if len(f["actions"]) == 2]
    assert any(f["type"] == "persontracker" for f in shared)
    assert sched["makespan"] < sched["sequential_makespan"]


def test_parallel_refuses_independent_mode(capsys):
    code, _, err = run(
        capsys, "plan", os.path.join(SCENARIOS, "exp8-get-milk.toml"), "--parallel", "--mode", "independent"
    )
    assert code == 2 and "independent" in err
