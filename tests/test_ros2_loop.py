"""peisplan on ROS 2, seen and driven by an independent rmw_zenoh client (zenoh-ros2-sdk, tests/ros2_client.py):
discovery of peisplan's nodes and topics with their types, its events, configuration and cmd_vel; a
``[world] kind = "ros2"`` run driven by a robot that exists only on ROS 2 (the client publishes its
odometry), its odometry falling silent, the closed loop with ``peisplan ros2-sim``, and no router."""

import json
import math
import os
import signal
import subprocess
import sys
import time

import pytest
import ros2_client
from conftest import run_cli

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EXP3 = os.path.join(ROOT, "scenarios", "exp3-smell-fridge.toml")
EXP3_ROS2 = os.path.join(ROOT, "scenarios", "ros2", "exp3-smell-fridge.toml")
EXP5_ROS2 = os.path.join(ROOT, "scenarios", "ros2", "exp5-reconfigure.toml")
PIPPI = os.path.join(ROOT, "tests", "data", "ros2", "pippi-to-kitchen.toml")
STRING, TWIST, ODOM = "std_msgs/msg/String", "geometry_msgs/msg/Twist", "nav_msgs/msg/Odometry"
RUN_TIMEOUT = 240  # s: a bound on a subprocess, not a performance target


def _needs():
    pytest.importorskip("zenoh", reason="the ros2 fabric needs eclipse-zenoh (pip install 'peisplan[zenoh]')")
    pytest.importorskip("xxhash", reason="the ros2 fabric needs xxhash (pip install 'peisplan[zenoh]')")
    pytest.importorskip("zenoh_ros2_sdk", reason="the ROS 2 tests need zenoh-ros2-sdk (pip install 'peisplan[test]')")


@pytest.fixture(scope="module")
def router():
    """A Zenoh router for this module (the SDK's session is one per process), and the SDK's definitions."""
    _needs()
    session, endpoint, port = ros2_client.start_router()
    yield endpoint, port, ros2_client.definitions()
    from zenoh_ros2_sdk import ZenohSession

    if ZenohSession._instance is not None:
        ZenohSession._instance.close()
    session.close()


@pytest.fixture
def client(router):
    endpoint, port, directory = router
    ros = ros2_client.Client(directory, port)
    ros.endpoint = endpoint
    yield ros
    ros.close()


def _peisplan(*args, env=None):
    env = dict(os.environ if env is None else env, PYTHONFAULTHANDLER="1")
    return subprocess.Popen(
        [sys.executable, "-m", "peisplan.cli", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=ROOT,
        env=env,
    )


def _finish(proc, timeout=RUN_TIMEOUT):
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
        pytest.fail(f"peisplan did not finish in {timeout} s: {err[-2000:]}")
    return proc.returncode, out, err


def _stop(proc, timeout=30):
    """SIGTERM a long-running command and wait; if it does not end, SIGABRT makes faulthandler
    (PYTHONFAULTHANDLER, set by :func:`_peisplan` for it) print where every thread is, then fail."""
    proc.terminate()
    try:
        return proc.communicate(timeout=timeout)[1]
    except subprocess.TimeoutExpired:
        proc.send_signal(signal.SIGABRT)
        try:
            err = proc.communicate(timeout=10)[1]
        except subprocess.TimeoutExpired:
            proc.kill()
            err = proc.communicate()[1]
        pytest.fail(f"peisplan {proc.args[3]} did not stop within {timeout} s of SIGTERM: {err[-6000:]}")


def _trace_events(path):
    from peisplan.trace.reader import iter_messages

    return [m.data for m in iter_messages(path) if m.topic == "/peisplan/events"]


def test_peisplans_nodes_topics_events_and_commands_are_seen_on_ros2(client, tmp_path):
    events = client.subscribe("/peisplan/events", STRING)
    configurations = client.subscribe("/peisplan/configuration", STRING)
    commands = client.subscribe("/pippi/cmd_vel", TWIST)
    odometry = client.subscribe("/pippi/odom", ODOM)
    trace = str(tmp_path / "exp3.mcap")
    proc = _peisplan("execute", EXP3, "--fabric", "ros2", "--connect", client.endpoint, "--trace", trace)
    topics, nodes, late = {}, set(), None
    while proc.poll() is None:  # discovery, as `ros2 topic list -t` and `ros2 node list` do it
        topics.update(client.topics())
        nodes |= client.nodes()
        if late is None and len(events) >= 8:  # deployed and started: a late transient-local subscriber
            late = [json.loads(m.data) for m in client.history("/peisplan/configuration", STRING)]
    code, _out, err = _finish(proc)
    assert code == 0, err
    time.sleep(0.3)  # the last samples on their way
    for topic, typename in (
        ("/peisplan/events", STRING),
        ("/peisplan/configuration", STRING),
        ("/pippi/cmd_vel", TWIST),
        ("/pippi/odom", ODOM),
        ("/astrid/odom", ODOM),
        ("/astrid/scan", "sensor_msgs/msg/LaserScan"),
        ("/tf", "tf2_msgs/msg/TFMessage"),
        ("/clock", "rosgraph_msgs/msg/Clock"),
        ("/peisplan/tracker/pose_world_pippi", "geometry_msgs/msg/PoseStamped"),  # planar-pose
        ("/peisplan/pippi/target_vel_pippi", "geometry_msgs/msg/TwistStamped"),  # planar-vel
        ("/peisplan/tracker/ceiling_images_tracker", STRING),
    ):  # unmapped
        assert topics.get(topic) == (typename,), (topic, topics.get(topic))
    assert {"peisplan", "peisplan_pippi", "peisplan_astrid", "peisplan_tracker", "peisplan_fridge"} <= nodes
    # every trace event, in order, as the JSON the trace holds
    received = [json.loads(m.data) for m in events.snapshot()]
    assert received == _trace_events(trace)
    assert received[-1]["type"] == "task_end" and received[-1]["outcome"] == "success"
    deployed = [json.loads(m.data) for m in configurations.snapshot()]
    assert deployed and all({"t", "robots", "functionalities", "channels", "actions"} <= c.keys() for c in deployed)
    assert deployed[0]["actions"] == ["(goto pippi kitchen)", "(open fridge door)"]
    labels = {f["label"]: f["robot"] for f in deployed[0]["functionalities"]}
    assert any(labels[ch["from"]] == "tracker" and ch["desc"] == "(pose world pippi)" for ch in deployed[0]["channels"])
    assert late is not None and len(late) == 1 and late[0] in deployed  # the last one, kept for late joiners
    twists = commands.snapshot()
    assert any(t.linear.x > 0.05 for t in twists) and any(abs(t.angular.z) > 0.01 for t in twists)
    assert (twists[-1].linear.x, twists[-1].angular.z) == (0.0, 0.0)  # the run stops Pippi
    frames = {(o.header.frame_id, o.child_frame_id) for o in odometry.snapshot()}
    assert frames == {("pippi/odom", "pippi/base_link")}


def test_a_ros2_world_is_driven_by_a_robot_that_only_exists_on_ros2(client, tmp_path):
    from peisplan.execute.scenario import load_execution

    x, y, yaw = load_execution(PIPPI).world["robots"]["pippi"]["pose"]
    with ros2_client.UnicycleRobot(client, "pippi", (x, y, math.radians(yaw)), factor=3.0) as robot:
        proc = _peisplan(
            "execute",
            PIPPI,
            "--fabric",
            "ros2",
            "--connect",
            client.endpoint,
            "--json",
            "--trace",
            str(tmp_path / "pippi.mcap"),
        )
        code, out, err = _finish(proc)
    assert code == 0, err
    outcome = json.loads(out)
    assert outcome["outcome"] == "success"
    assert [(a["action"], a["status"]) for a in outcome["actions"]] == [("(goto pippi kitchen)", "done")]
    assert len(robot.commands) > 20 and any(t.linear.x > 0.05 for t in robot.commands.snapshot())
    rx, ry, _ = robot.pose()
    assert math.dist((rx, ry), (x, y)) > 2.0  # the robot on ROS 2 went, by its own odometry


def test_a_robot_whose_odometry_stops_leaves_and_its_instances_fail(client, tmp_path):
    from peisplan.execute.scenario import load_execution

    x, y, yaw = load_execution(PIPPI).world["robots"]["pippi"]["pose"]
    with ros2_client.UnicycleRobot(client, "pippi", (x, y, math.radians(yaw)), factor=3.0, silent_after=3.0) as robot:
        proc = _peisplan(
            "execute",
            PIPPI,
            "--fabric",
            "ros2",
            "--connect",
            client.endpoint,
            "--json",
            "--trace",
            str(tmp_path / "silent.mcap"),
        )
        code, out, err = _finish(proc)
    assert robot.silent
    assert code == 1, err
    outcome = json.loads(out)
    assert outcome["outcome"] == "failure"
    failures = [e for e in _trace_events(str(tmp_path / "silent.mcap")) if e["type"] == "functionality_failed"]
    assert failures and {f["device"] for f in failures} == {"pippi"}
    assert all(f["reason"] == "no odometry on /pippi/odom for 1 s" for f in failures)
    assert {f["functionality"] for f in failures} == {"odometer", "tc", "wheel-actuators"}


@pytest.mark.parametrize(
    "scenario, in_process",
    [
        (EXP3_ROS2, EXP3),
        pytest.param(EXP5_ROS2, os.path.join(ROOT, "scenarios", "exp5-reconfigure.toml"), marks=pytest.mark.slow),
    ],
)
def test_the_closed_loop_executor_ros2_simulator_tells_the_in_process_story(client, tmp_path, scenario, in_process):
    code, out, err = _finish(_peisplan("execute", in_process, "--json", "--trace", str(tmp_path / "in.mcap")))
    assert code == 0, err
    story = json.loads(out)
    sim = _peisplan("ros2-sim", scenario, "--connect", client.endpoint, "--real-time-factor", "4")
    try:
        deadline = time.monotonic() + 60
        while "peisplan_sim" not in client.nodes() and time.monotonic() < deadline:
            assert sim.poll() is None, sim.communicate()[1]
        scans = client.subscribe("/astrid/scan", "sensor_msgs/msg/LaserScan")
        code, out, err = _finish(
            _peisplan(
                "execute",
                scenario,
                "--fabric",
                "ros2",
                "--connect",
                client.endpoint,
                "--json",
                "--trace",
                str(tmp_path / "loop.mcap"),
            )
        )
    finally:
        sim_err = _stop(sim)
    assert code == 0, err
    outcome = json.loads(out)
    assert outcome["outcome"] == story["outcome"] == "success"
    assert [(a["action"], a["status"]) for a in outcome["actions"]] == [
        (a["action"], a["status"]) for a in story["actions"]
    ]
    assert [a["action"] for a in outcome["actions"]] == [
        "(goto pippi kitchen)",
        "(open fridge door)",
        "(dock-to pippi fridge)",
        "(smell pippi fridge)",
    ]
    assert [(r["action"], r["replaced"], r["by"]) for r in outcome["reconfigurations"]] == [
        (r["action"], r["replaced"], r["by"]) for r in story["reconfigurations"]
    ]
    assert "wheel commands taken" in sim_err and " 0 wheel commands" not in sim_err
    scan = scans.snapshot()[-1]
    assert scan.header.frame_id == "astrid/base_link" and len(scan.ranges) == 181 and scan.range_max == 8.0


def test_no_router_is_one_line_and_exit_2(capsys):
    _needs()
    endpoint, held = ros2_client.unanswered_endpoint()
    try:
        code, out, err = run_cli(capsys, "execute", EXP3, "--fabric", "ros2", "--connect", endpoint)
        assert code == 2 and out == ""
        assert err == (
            f"peisplan: error: no Zenoh router answers at {endpoint} after 5 s: start one "
            "(`ros2 run rmw_zenoh_cpp rmw_zenohd`), or give --spawn-router\n"
        )
        code, out, err = run_cli(capsys, "ros2-sim", EXP3_ROS2, "--connect", endpoint)
        assert code == 2 and err.startswith(f"peisplan: error: no Zenoh router answers at {endpoint}")
    finally:
        held.close()


def test_spawn_router_makes_a_single_machine_run(tmp_path, capsys):
    _needs()
    endpoint, held = ros2_client.unanswered_endpoint()
    held.close()  # free again: --spawn-router listens there
    code, out, err = run_cli(
        capsys,
        "execute",
        EXP3,
        "--fabric",
        "ros2",
        "--connect",
        endpoint,
        "--spawn-router",
        "--json",
        "--trace",
        str(tmp_path / "s.mcap"),
    )
    if code == 2 and "ddress already in use" in err:
        pytest.skip("another process took the port meanwhile")
    assert code == 0, err
    assert json.loads(out)["outcome"] == "success"


def test_a_ros2_world_needs_the_ros2_fabric(capsys, tmp_path):
    code, out, err = run_cli(capsys, "execute", EXP3_ROS2, "--trace", str(tmp_path / "x.mcap"))
    assert code == 2 and out == ""
    assert err == (
        f'peisplan: error: {EXP3_ROS2}:17:1: a [world] kind = "ros2" world runs on --fabric ros2 (its '
        "robots are reached through it), not on --fabric inprocess\n"
    )


def test_a_table_naming_a_domain_no_port_has_is_a_located_error(client, tmp_path, capsys):
    path = tmp_path / "types.toml"
    path.write_text('[domains]\ntag-info = "std_msgs/msg/String"\nvoltage = "std_msgs/msg/Float64"\n')
    code, out, err = run_cli(
        capsys,
        "execute",
        EXP3,
        "--fabric",
        "ros2",
        "--connect",
        client.endpoint,
        "--ros-types",
        str(path),
        "--trace",
        str(tmp_path / "t.mcap"),
    )
    assert code == 2 and out == ""
    assert err.startswith(f"peisplan: error: {path}:3:1: no port of the scenario's domain has the domain 'voltage'")
    assert err.count("\n") == 1


def test_another_ros_domain_is_another_graph(router, tmp_path):
    endpoint, port, directory = router
    seven, zero = ros2_client.Client(directory, port, domain_id=7), ros2_client.Client(directory, port, domain_id=0)
    try:
        on_seven, on_zero = seven.subscribe("/peisplan/events", STRING), zero.subscribe("/peisplan/events", STRING)
        env = dict(os.environ, ROS_DOMAIN_ID="7")  # the default of --ros-domain-id
        proc = _peisplan(
            "execute", EXP3, "--fabric", "ros2", "--connect", endpoint, "--trace", str(tmp_path / "d.mcap"), env=env
        )
        seen_on_seven = set()
        while proc.poll() is None:
            seen_on_seven |= seven.nodes()
        code, _out, err = _finish(proc)
        assert code == 0, err
        time.sleep(0.3)
        assert "peisplan_pippi" in seen_on_seven
        assert len(on_seven) == len(_trace_events(str(tmp_path / "d.mcap"))) and len(on_zero) == 0
    finally:
        seven.close()
        zero.close()


def test_robots_that_never_answer_stop_the_run_with_one_line(client, tmp_path):
    text = open(PIPPI, encoding="utf-8").read().replace('"../../../', f'"{ROOT}/').replace("wait = 20.0", "wait = 1.0")
    scenario = tmp_path / "nobody.toml"
    scenario.write_text(text)
    code, out, err = _finish(
        _peisplan(
            "execute",
            str(scenario),
            "--fabric",
            "ros2",
            "--connect",
            client.endpoint,
            "--trace",
            str(tmp_path / "n.mcap"),
        ),
        timeout=60,
    )
    assert code == 2 and out == ""
    assert err.splitlines()[-1] == (
        "peisplan: error: nothing arrives on /pippi/odom, /clock after 1 s "
        "(ROS 2 domain 0): start `peisplan ros2-sim SCENARIO` or the robots"
    )
