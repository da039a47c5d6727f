"""ROS 2 bag export, read back with rosbags' own reader."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

from peisplan.trace import TraceError, read_trace
from peisplan.trace.rosbag import export_rosbag
from peisplan.trace.synthetic import write_synthetic_trace


@pytest.fixture(scope="module")
def exported(tmp_path_factory: pytest.TempPathFactory):
    base = tmp_path_factory.mktemp("rosbag")
    trace_path = base / "run.mcap"
    write_synthetic_trace(str(trace_path))
    report = export_rosbag(trace_path, base / "bag")
    return read_trace(trace_path), report, base / "bag"


def _read_bag(bag: Path) -> dict[str, list]:
    store = get_typestore(Stores.ROS2_HUMBLE)
    messages: dict[str, list] = {}
    with Reader(bag) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        for connection, timestamp, raw in reader.messages():
            msg = store.deserialize_cdr(raw, connection.msgtype)
            messages.setdefault(connection.topic, []).append((timestamp, msg))
    messages["__types__"] = types
    return messages


def test_topics_types_and_counts(exported) -> None:
    trace, report, bag = exported
    messages = _read_bag(bag)
    assert messages.pop("__types__") == {
        "/tf": "tf2_msgs/msg/TFMessage",
        "/peisplan/pose/pippi": "geometry_msgs/msg/PoseStamped",
        "/peisplan/pose/astrid": "geometry_msgs/msg/PoseStamped",
        "/rosout": "rcl_interfaces/msg/Log",
        "/peisplan/events": "std_msgs/msg/String",
        "/peisplan/functionalities": "std_msgs/msg/String",
        "/peisplan/channels": "std_msgs/msg/String",
    }
    counts = {topic: len(items) for topic, items in messages.items()}
    assert counts == report.topics
    pippi = sum(1 for p in trace.poses if p.child == "pippi")
    assert counts["/peisplan/pose/pippi"] == pippi and counts["/tf"] == len(trace.poses)
    assert counts["/peisplan/events"] == len(trace.events) and counts["/rosout"] == len(trace.logs)


def test_decoded_pose_matches_trace(exported) -> None:
    trace, _, bag = exported
    expected = [p for p in trace.poses if p.child == "pippi"][20]
    timestamp, msg = _read_bag(bag)["/peisplan/pose/pippi"][20]
    assert timestamp == expected.stamp_ns
    assert msg.header.frame_id == "world"
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == divmod(expected.stamp_ns, 10**9)
    p, q = msg.pose.position, msg.pose.orientation
    assert (p.x, p.y, p.z) == pytest.approx(expected.position)
    assert (q.x, q.y, q.z, q.w) == pytest.approx(expected.orientation)
    _, tf = _read_bag(bag)["/tf"][40]
    [transform] = tf.transforms
    assert transform.child_frame_id == "pippi" and transform.header.frame_id == "world"


def test_events_and_logs(exported) -> None:
    trace, _, bag = exported
    messages = _read_bag(bag)
    events = [json.loads(m.data) for _, m in messages["/peisplan/events"]]
    assert events == [e.as_dict() for e in trace.events]
    levels = [m.level for _, m in messages["/rosout"]]
    assert levels == [20, 30, 20], "info, warning, info in rcl_interfaces levels"
    assert messages["/rosout"][1][1].msg == "ceiling-tracker on tracker failed"


def test_export_refuses_existing_directory_and_bad_input(exported, tmp_path: Path) -> None:
    _, _, bag = exported
    with pytest.raises(TraceError, match="exists already"):
        export_rosbag(bag.parent / "run.mcap", bag)
    with pytest.raises(TraceError, match="no such file"):
        export_rosbag(tmp_path / "missing.mcap", tmp_path / "new-bag")
    assert not (tmp_path / "new-bag").exists()
