"""Execution traces: same seed, same events (and bytes); a SIGKILLed run is recovered; all topics are written."""

import dataclasses
import os
import signal
import subprocess
import sys
import time

from test_execute_cli import copy_scenario

from peisplan.execute.run import execute
from peisplan.execute.scenario import load_execution
from peisplan.trace import read_trace, recover, summarize

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def scenario(name, step=0.2):
    return dataclasses.replace(load_execution(os.path.join(ROOT, "scenarios", name + ".toml")), step=step)


def test_same_seed_same_event_stream_and_same_file(tmp_path):
    x = scenario("exp5-reconfigure")
    a = execute(x, seed=7, trace=str(tmp_path / "a.mcap"))
    b = execute(x, seed=7, trace=str(tmp_path / "b.mcap"))
    execute(x, seed=8, trace=str(tmp_path / "c.mcap"))
    assert a["events"] == b["events"]
    assert (tmp_path / "a.mcap").read_bytes() == (tmp_path / "b.mcap").read_bytes()
    ta, tc = read_trace(str(tmp_path / "a.mcap")), read_trace(str(tmp_path / "c.mcap"))
    assert [p.position for p in ta.poses] != [p.position for p in tc.poses]  # the seed drives the noise
    assert ta.metadata == {"seed": 7, "step": 0.2, "mode": "parallel", "scenario": "exp5-reconfigure"}


def test_trace_has_every_topic_and_the_summary_agrees_with_the_result(tmp_path):
    r = execute(scenario("exp8-get-milk"), trace=str(tmp_path / "t.mcap"))
    trace = read_trace(str(tmp_path / "t.mcap"))
    assert set(trace.topic_counts) == {
        "/peisplan/events",
        "/peisplan/functionalities",
        "/peisplan/channels",
        "/tf",
        "/scene",
        "/log",
    }
    summary = summarize(trace)
    assert summary["outcome"] == r["outcome"] == "success"

    def intervals(actions):
        return sorted((a["start"], a["end"], a["action"], a["status"]) for a in actions)

    assert intervals(summary["actions"]) == intervals(r["actions"])
    assert summary["makespan"] == r["makespan"]
    started = [a for a in trace.activities if a.status == "started"]
    assert {("tracker", "id32"), ("fridge", "id21"), ("fridge", "id23"), ("astrid", "id45")} <= {
        (a.device, a.id) for a in started
    }
    tc = [s for s in trace.samples if s.source == "tracker/id32/out" and s.target == "astrid/id44/in"]
    assert tc and tc[0].desc == "(pose world astrid)" and len(tc[0].value) == 3
    entities = {e["id"] for s in trace.scenes for e in s.update["entities"]}
    assert {"walls", "robot/astrid", "device/fridge", "object/milk", "room/kitchen"} <= entities


def test_sigkilled_execute_leaves_a_trace_that_recover_rebuilds(tmp_path):
    path = copy_scenario("exp8-get-milk", tmp_path, replace=[("step = 0.1", "step = 0.005")])
    trace = tmp_path / "killed.mcap"
    proc = subprocess.Popen(
        [sys.executable, "-m", "peisplan.cli", "execute", path, "--trace", str(trace)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and (not trace.exists() or trace.stat().st_size < 120_000):
            assert proc.poll() is None, "the run ended before it could be killed"
            time.sleep(0.02)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait()
    assert proc.returncode == -signal.SIGKILL
    cut = read_trace(str(trace))
    assert not cut.complete and cut.events_of("plan")
    out = tmp_path / "recovered.mcap"
    done = subprocess.run(
        [sys.executable, "-m", "peisplan.cli", "trace", "recover", str(trace), "-o", str(out)],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr
    fixed = read_trace(str(out))
    assert fixed.complete and fixed.message_count >= cut.message_count > 100
    assert [e.type for e in fixed.events][:2] == ["state_acquired", "plan"]
    assert fixed.events_of("action_start")[0].get("action") == "(goto astrid kitchen)"
    report = recover(str(trace), str(tmp_path / "again.mcap"))
    assert not report.was_complete and report.messages == fixed.message_count
