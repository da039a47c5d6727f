"""Runs owned over Zenoh (issue 13): every run has an id, recorded in its trace and nowhere else; a
second configurator is refused while the first runs on; a world call from outside the run is
recorded as an external change and refused (applied with --allow-external); agents refuse commands
from outside their run; the same processes serve runs in a row, and a dead owner is taken over;
spawned processes listen on the ports the system gave them."""

import os
import socket
import subprocess
import sys
import time

import pytest

pytest.importorskip("zenoh")

from mcap.reader import make_reader  # noqa: E402

from peisplan import fabrics  # noqa: E402
from peisplan.distributed.protocol import configurator_token, new_run_id, spec_digest  # noqa: E402
from peisplan.distributed.run import execute_distributed  # noqa: E402
from peisplan.distributed.session import devices_of  # noqa: E402
from peisplan.distributed.spawn import Spawner  # noqa: E402
from peisplan.errors import InputError  # noqa: E402
from peisplan.execute.run import execute  # noqa: E402
from peisplan.execute.scenario import load_execution  # noqa: E402
from peisplan.fabrics.base import NoReply, RemoteError  # noqa: E402
from peisplan.fabrics.zenoh.fabric import ZenohFabric  # noqa: E402
from peisplan.trace import read_trace  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ZENOH = fabrics.get("zenoh")


def scenario(name):
    return load_execution(os.path.join(ROOT, "scenarios", name + ".toml"))


def spawner(x, **options):
    return Spawner(x.scenario.path, devices_of(x.world), fabric=ZENOH, **options)


def messages(path):
    """Every message of a trace: topic, log time and the bytes of its data."""
    with open(path, "rb") as f:
        return [
            (channel.topic, message.log_time, message.data)
            for _schema, channel, message in make_reader(f).iter_messages(log_time_order=False)
        ]


def outsider(endpoint, *devices):
    """A Zenoh session that is no party of the run, connected to the world server's endpoint (and,
    through gossip, to the agents of ``devices``)."""
    fabric = ZenohFabric(connect=[endpoint], timeout=5.0)
    deadline = time.monotonic() + 10
    opening = [("world/call", {"method": "info"})] + [(f"kernel/{d}/cmd", {"op": "hello"}) for d in devices]
    for key, request in opening:  # open to anyone: the link is up once they answer
        while True:
            try:
                fabric.call(key, request, timeout=1.0)
                break
            except NoReply:
                assert time.monotonic() < deadline, f"nobody answers on {key}"
                time.sleep(0.05)
    return fabric


def ask(fabric, key, request):
    try:
        return "ok", fabric.call(key, request)
    except RemoteError as exc:
        return exc.kind, exc.message


class At:
    """A progress display that does ``act()`` once, when the event ``kind`` is first recorded."""

    def __init__(self, kind, act):
        self.kind, self.act, self.result = kind, act, None

    def event(self, t, kind, fields):
        if kind == self.kind and self.result is None:
            self.result = self.act()


def without_external(events):
    return [e for e in events if e["type"] != "external-change"]


def test_a_run_has_an_id_in_its_trace_metadata_and_two_runs_differ_only_there(tmp_path):
    x = scenario("exp1-cross-door")
    a = execute_distributed(x, spawn=True, trace=str(tmp_path / "a.mcap"))
    b = execute_distributed(x, spawn=True, trace=str(tmp_path / "b.mcap"))
    assert a["outcome"] == b["outcome"] == "success"
    assert a["run_id"] != b["run_id"] and len(a["run_id"]) == 16 and int(a["run_id"], 16) >= 0
    ta, tb = read_trace(a["trace"]), read_trace(b["trace"])
    assert ta.metadata["run_id"] == a["run_id"] and tb.metadata["run_id"] == b["run_id"]
    assert (
        {k: v for k, v in ta.metadata.items() if k != "run_id"}
        == {k: v for k, v in tb.metadata.items() if k != "run_id"}
        == {"seed": x.seed, "step": x.step, "mode": "parallel", "scenario": "exp1-cross-door", "fabric": "zenoh"}
    )
    assert messages(a["trace"]) == messages(b["trace"])  # every message, byte for byte
    assert a["events"] == execute(x)["events"]
    for child in a["spawned"] + b["spawned"]:  # the ports the system gave, reported back
        assert child["endpoint"].startswith("tcp/127.0.0.1:") and not child["endpoint"].endswith(":0")
    assert len({c["endpoint"] for c in a["spawned"]}) == len(a["spawned"])


def test_a_second_configurator_is_refused_and_the_running_one_goes_on(tmp_path):
    x = scenario("exp1-cross-door")
    with spawner(x) as sp:
        second = At(
            "action_start",
            lambda: subprocess.run(
                [
                    sys.executable,
                    "-m",
                    "peisplan.cli",
                    "execute",
                    x.scenario.path,
                    "--fabric",
                    "zenoh",
                    "--connect",
                    sp.world_endpoint,
                    "--trace",
                    str(tmp_path / "second.mcap"),
                ],
                capture_output=True,
                text=True,
                cwd=ROOT,
                timeout=120,
            ),
        )
        first = execute_distributed(x, connect=sp.connect, progress=second, trace=str(tmp_path / "first.mcap"))
        proc = second.result
        assert proc.returncode == 2, proc.stderr
        errors = [line for line in proc.stderr.splitlines() if line.startswith("peisplan: error:")]
        assert errors == [
            f"peisplan: error: the world server is in use by another run (its configurator is pid "
            f"{os.getpid()} on {socket.gethostname()}): wait until that run ends, or start another "
            "world server and agents"
        ]
        assert first["outcome"] == "success" and first["events"] == execute(x)["events"]
        again = execute_distributed(x, connect=sp.connect)  # released: the same processes, another run
        assert again["outcome"] == "success" and again["events"] == first["events"]


def test_the_world_of_a_configurator_that_is_gone_is_taken_over():
    x = scenario("exp1-cross-door")
    with spawner(x) as sp:
        ghost = outsider(sp.world_endpoint)
        run = new_run_id()
        ghost.declare_token(configurator_token(run))
        claim = {
            "method": "claim",
            "run": run,
            "kwargs": {"step": x.step, "seed": x.seed, "owner": {"pid": 1}, "digest": spec_digest(x.world)},
        }
        assert ask(ghost, "world/call", claim)[0] == "ok"
        with pytest.raises(InputError, match="in use by another run .*pid 1 on"):
            execute_distributed(x, connect=sp.connect)
        ghost.close()  # its configurator token goes with it
        taken = execute_distributed(x, connect=sp.connect)
        assert taken["outcome"] == "success" and taken["events"] == execute(x)["events"]


def test_a_world_call_from_outside_the_run_mid_run_is_refused_and_recorded(tmp_path):
    x = scenario("exp3-smell-fridge")

    def intrude():
        foreign = outsider(sp.world_endpoint, "pippi")
        try:
            return [
                ask(foreign, "world/call", {"method": "remove_robot", "args": ["pippi"]}),
                ask(foreign, "world/call", {"method": "step"}),
                ask(foreign, "kernel/pippi/cmd", {"op": "fail", "name": "(odometer pippi id11)", "reason": "x"}),
            ]
        finally:
            foreign.close()

    with spawner(x) as sp:
        at = At("action_done", intrude)
        remote = execute_distributed(x, connect=sp.connect, progress=at, trace=str(tmp_path / "refused.mcap"))
    removed, stepped, failed = at.result
    assert removed == (
        "ExternalRefused",
        "refused: the run takes no external changes (peisplan execute --allow-external)",
    )
    assert stepped[0] == "ExternalRefused" and failed[0] == "PeisplanError" and "refused" in failed[1]
    done = next(e for e in remote["events"] if e["type"] == "action_done")
    external = [e for e in remote["events"] if e["type"] == "external-change"]
    assert [(e["method"], e["args"], e["applied"]) for e in external] == [
        ("remove_robot", ["pippi"], False),
        ("step", [], False),
    ]
    assert all(e["t"] == done["t"] and "external changes" in e["reason"] for e in external)
    local = execute(x, trace=str(tmp_path / "local.mcap"))
    assert remote["outcome"] == "success" and without_external(remote["events"]) == local["events"]
    trace, mine = read_trace(remote["trace"]), read_trace(local["trace"])
    assert [(e.type, e.get("method")) for e in trace.events_of("external-change")] == [
        ("external-change", "remove_robot"),
        ("external-change", "step"),
    ]
    assert [(p.t, p.child, p.position) for p in trace.poses] == [(p.t, p.child, p.position) for p in mine.poses]
    logs = [m.message for m in trace.logs]
    assert any("external change remove_robot ['pippi']: refused" in m for m in logs)
    assert any("pippi's agent refused 1 command(s) from outside the run: fail" in m for m in logs)


def test_with_allow_external_a_world_call_from_outside_is_applied_and_recorded(tmp_path):
    x = scenario("exp3-smell-fridge")

    def intrude():
        foreign = outsider(sp.world_endpoint)
        try:
            return [
                ask(foreign, "world/call", {"method": "remove_robot", "args": ["astrid"]}),
                ask(foreign, "world/call", {"method": "robots"}),
                ask(foreign, "world/call", {"method": "step"}),
            ]
        finally:
            foreign.close()

    with spawner(x, allow_external=True) as sp:
        at = At("action_start", intrude)
        remote = execute_distributed(
            x, connect=sp.connect, progress=at, allow_external=True, trace=str(tmp_path / "applied.mcap")
        )
    removed, robots, stepped = at.result
    assert removed == ("ok", {"ok": True, "reason": ""}) and robots == ("ok", ["pippi"])  # Astrid is gone
    assert stepped[0] == "ExternalRefused"  # only the run's configurator steps the world
    external = [(e["method"], e["args"], e["applied"]) for e in remote["events"] if e["type"] == "external-change"]
    assert external == [("remove_robot", ["astrid"], True), ("robots", [], True), ("step", [], False)]
    assert read_trace(remote["trace"]).metadata["allow_external"] is True
    assert remote["outcome"] == "success"  # Astrid, docked at her charger, had no part in it


def test_a_run_that_allows_external_changes_needs_a_world_server_that_does(tmp_path):
    x = scenario("exp1-cross-door")
    with spawner(x) as sp:
        with pytest.raises(InputError, match=r"the world server does not \(start it with --allow-external\)"):
            execute_distributed(x, connect=sp.connect, allow_external=True)


def test_in_a_symbolic_world_an_outsider_may_call_that_world_s_methods_only(tmp_path):
    x = load_execution(os.path.join(ROOT, "examples", "warehouse", "warehouse.toml"))

    def intrude():
        foreign = outsider(sp.world_endpoint)
        try:
            return [
                ask(foreign, "world/call", {"method": "robots"}),  # a method of the symbolic world
                ask(foreign, "world/call", {"method": "pose", "args": ["rover"]}),
            ]  # one of the pybullet world
        finally:
            foreign.close()

    with spawner(x, allow_external=True) as sp:
        at = At("action_start", intrude)
        remote = execute_distributed(
            x, connect=sp.connect, progress=at, allow_external=True, trace=str(tmp_path / "symbolic.mcap")
        )
    robots, pose = at.result
    assert robots == ("ok", ["rover"])
    assert pose == ("ExternalRefused", "refused: 'pose' is not a world query or command an external call may make")
    external = [(e["method"], e["applied"]) for e in remote["events"] if e["type"] == "external-change"]
    assert external == [("robots", True), ("pose", False)]
    assert remote["outcome"] == "success" and without_external(remote["events"]) == execute(x)["events"]
