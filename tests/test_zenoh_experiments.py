"""The experiments over Zenoh with --spawn (a world server and one agent process per device, on
loopback): the same outcome and the same events as in-process; the Tracker's agent killed for
real; every spawned process gone afterwards."""

import os
import re

import pytest

pytest.importorskip("zenoh")

from peisplan.distributed.run import execute_distributed as execute_zenoh  # noqa: E402
from peisplan.execute.run import execute  # noqa: E402
from peisplan.execute.scenario import load_execution  # noqa: E402
from peisplan.trace import read_trace  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def scenario(name):
    return load_execution(os.path.join(ROOT, "scenarios", name + ".toml"))


def both(name, tmp_path, *, parallel=True):
    x = scenario(name)
    mode = "par" if parallel else "seq"
    local = execute(x, parallel=parallel, trace=str(tmp_path / f"{name}-{mode}-inprocess.mcap"))
    remote = execute_zenoh(x, parallel=parallel, spawn=True, trace=str(tmp_path / f"{name}-{mode}-zenoh.mcap"))
    return local, remote


def assert_all_stopped(result):
    assert result["spawned"] and result["spawned"][0]["role"] == "world-server"
    for child in result["spawned"]:
        assert child["returncode"] is not None, child
        with pytest.raises(ProcessLookupError):
            os.kill(child["pid"], 0)


def assert_same_run(local, remote):
    assert remote["outcome"] == local["outcome"] == "success", remote["reason"]
    assert remote["events"] == local["events"]  # types, order, simulated times and fields
    assert remote["actions"] == local["actions"] and remote["makespan"] == local["makespan"]
    a, b = read_trace(local["trace"]), read_trace(remote["trace"])
    assert [(s.t, s.source, s.target, s.value) for s in a.samples] == [
        (s.t, s.source, s.target, s.value) for s in b.samples
    ]
    assert [(p.t, p.child, p.position) for p in a.poses] == [(p.t, p.child, p.position) for p in b.poses]
    assert b.metadata["fabric"] == "zenoh" and "fabric" not in a.metadata
    assert_all_stopped(remote)


def test_exp3_over_zenoh_is_the_in_process_run(tmp_path):
    local, remote = both("exp3-smell-fridge", tmp_path)
    assert_same_run(local, remote)
    devices = {c["device"] for c in remote["spawned"] if c["role"] == "agent"}
    assert {"pippi", "astrid", "tracker", "fridge"} <= devices and "charger" not in devices  # no functionalities


def test_exp5_failure_tuple_and_reconfiguration_over_zenoh(tmp_path):
    local, remote = both("exp5-reconfigure", tmp_path)
    assert_same_run(local, remote)
    (rec,) = remote["reconfigurations"]
    assert rec["replaced"] == ["tracker/id31", "tracker/id32"] and rec["by"] == ["astrid/id41", "astrid/id45"]


def _collapsed(events):
    """Event types in order, a run of equal types counted once."""
    out = []
    for e in events:
        if not out or out[-1] != e["type"]:
            out.append(e["type"])
    return out


def test_killing_the_trackers_agent_is_noticed_by_liveliness_and_astrids_camera_takes_over(tmp_path):
    remote = execute_zenoh(scenario("exp5-kill-tracker"), spawn=True, trace=str(tmp_path / "kill.mcap"))
    assert remote["outcome"] == "success", remote["reason"]
    tracker = next(c for c in remote["spawned"] if c["device"] == "tracker")
    assert tracker["returncode"] == -9  # SIGKILL, not a polite exit
    assert all(c["returncode"] == 0 for c in remote["spawned"] if c is not tracker)
    assert_all_stopped(remote)
    failed = [e for e in remote["events"] if e["type"] == "functionality_failed"]
    assert [(e["device"], e["id"]) for e in failed] == [("tracker", "id31"), ("tracker", "id32")]
    assert all(e["t"] == 6.0 and "left the ecology" in e["reason"] for e in failed)
    (rec,) = remote["reconfigurations"]
    assert rec["action"] == "(goto pippi kitchen)" and rec["t"] == 6.0
    assert rec["replaced"] == ["tracker/id31", "tracker/id32"] and rec["by"] == ["astrid/id41", "astrid/id45"]
    acquired = [e["instances"] for e in remote["events"] if e["type"] == "state_acquired"]
    assert acquired[0] == 30 and acquired[-1] == 28  # the Tracker no longer answers
    logs = [m.message for m in read_trace(remote["trace"]).logs]
    assert any("killed tracker's agent" in m and "liveliness tokens disappeared" in m for m in logs)
    # the same story as Experiment 5's failure tuple, in-process: same actions, times, re-configuration
    exp5 = execute(scenario("exp5-reconfigure"), trace=str(tmp_path / "exp5.mcap"))
    assert remote["actions"] == exp5["actions"] and remote["makespan"] == exp5["makespan"]
    assert _collapsed(remote["events"]) == _collapsed(exp5["events"])
    assert [(r["replaced"], r["by"]) for r in remote["reconfigurations"]] == [
        (r["replaced"], r["by"]) for r in exp5["reconfigurations"]
    ]


def test_a_robot_switched_off_withdraws_from_the_ecology_as_in_process(tmp_path):
    """remove-robot: Astrid's agent withdraws its tokens while her camera localizes Pippi; her
    instances fail through liveliness and Pippi's own odometry takes over, as in-process."""
    x = scenario("exp5-reconfigure")
    text = (
        x.text
        + """
[[events]]
label = "Astrid switched off"
kind = "remove-robot"
robot = "astrid"
when = { started = "(goto pippi kitchen)" }
delay = 9.0
"""
    )
    text = text.replace('"../domains/', f'"{ROOT}/domains/')
    text = re.sub(r'"([a-z0-9.-]+\.state)"', lambda m: f'"{ROOT}/scenarios/{m.group(1)}"', text)
    path = tmp_path / "exp5-astrid-off.toml"
    path.write_text(text)
    x = load_execution(str(path))
    local = execute(x, trace=str(tmp_path / "off-inprocess.mcap"))
    remote = execute_zenoh(x, spawn=True, trace=str(tmp_path / "off-zenoh.mcap"))
    assert_same_run(local, remote)
    last = remote["reconfigurations"][-1]
    assert last["t"] == 9.0 and last["replaced"] == ["astrid/id41", "astrid/id45"] and last["by"] == ["pippi/id17"]


@pytest.mark.slow
@pytest.mark.parametrize(
    "name,parallel",
    [
        ("exp1-cross-door", True),
        ("exp2-carry-bar", True),
        ("exp4-smell-fridge-astrid", True),
        ("exp6-replan", True),
        ("exp7-fetch-book", True),
        ("exp8-get-milk", True),
        ("exp8-get-milk", False),
    ],
)
def test_every_other_experiment_over_zenoh_is_the_in_process_run(name, parallel, tmp_path):
    local, remote = both(name, tmp_path, parallel=parallel)
    assert_same_run(local, remote)


@pytest.mark.slow
def test_the_kill_run_is_reproducible(tmp_path):
    runs = [
        execute_zenoh(scenario("exp5-kill-tracker"), spawn=True, trace=str(tmp_path / f"kill{i}.mcap"))
        for i in range(2)
    ]
    assert runs[0]["events"] == runs[1]["events"]
