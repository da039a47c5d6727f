"""Export a trace as a ROS 2 (Humble) bag, for rviz2, ``ros2 bag`` and other ROS tools.

rosbags cannot read our JSON-encoded MCAP, so messages are mapped from the trace reader:

- ``/tf`` FrameTransforms -> ``tf2_msgs/msg/TFMessage`` on ``/tf`` and, per robot,
  ``geometry_msgs/msg/PoseStamped`` on ``/peisplan/pose/<robot>``;
- ``/log`` -> ``rcl_interfaces/msg/Log`` on ``/rosout``;
- ``/peisplan/events``, ``/peisplan/functionalities``, ``/peisplan/channels`` ->
  ``std_msgs/msg/String`` holding the message's JSON text, on the same topic.

``/scene`` has no standard ROS 2 counterpart in the bag and is not exported.
"""

from __future__ import annotations

import inspect
import os
import shutil
from dataclasses import dataclass
from typing import Any

from . import schemas
from .errors import TraceError
from .reader import TraceMessage, iter_messages, read_info
from .simtime import NS_PER_S
from .writer import encode

POSE_TOPIC_PREFIX = "/peisplan/pose/"
ROSOUT_TOPIC = "/rosout"
STRING_TOPICS = (schemas.EVENTS_TOPIC, schemas.FUNCTIONALITIES_TOPIC, schemas.CHANNELS_TOPIC)

POSE_STAMPED = "geometry_msgs/msg/PoseStamped"
TF_MESSAGE = "tf2_msgs/msg/TFMessage"
LOG = "rcl_interfaces/msg/Log"
STRING = "std_msgs/msg/String"

# foxglove.Log levels (0..5) to rcl_interfaces/msg/Log levels.
_ROS_LEVELS = {0: 0, 1: 10, 2: 20, 3: 30, 4: 40, 5: 50}


@dataclass(frozen=True)
class ExportReport:
    """The bag written and how many messages went to each of its topics."""

    bag: str
    topics: dict[str, int]

    @property
    def messages(self) -> int:
        return sum(self.topics.values())


class _Mapper:
    """Builds ROS 2 messages from trace messages with a Humble typestore."""

    def __init__(self) -> None:
        from rosbags.typesys import Stores, get_typestore

        self.store = get_typestore(Stores.ROS2_HUMBLE)
        self.types = self.store.types

    def time(self, ns: int) -> Any:
        sec, nsec = divmod(ns, NS_PER_S)
        return self.types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nsec)

    def header(self, ns: int, frame_id: str) -> Any:
        return self.types["std_msgs/msg/Header"](stamp=self.time(ns), frame_id=frame_id)

    def _vector(self, name: str, v: dict[str, float]) -> Any:
        return self.types[name](x=float(v.get("x", 0.0)), y=float(v.get("y", 0.0)), z=float(v.get("z", 0.0)))

    def _quaternion(self, q: dict[str, float]) -> Any:
        return self.types["geometry_msgs/msg/Quaternion"](
            x=float(q.get("x", 0.0)), y=float(q.get("y", 0.0)), z=float(q.get("z", 0.0)), w=float(q.get("w", 1.0))
        )

    def stamp_of(self, m: TraceMessage) -> int:
        ts = m.data.get("timestamp")
        return int(ts["sec"]) * NS_PER_S + int(ts["nsec"]) if ts else m.log_time

    def pose_stamped(self, m: TraceMessage) -> Any:
        d = m.data
        pose = self.types["geometry_msgs/msg/Pose"](
            position=self._vector("geometry_msgs/msg/Point", d.get("translation", {})),
            orientation=self._quaternion(d.get("rotation", {})),
        )
        return self.types[POSE_STAMPED](
            header=self.header(self.stamp_of(m), d.get("parent_frame_id", "world")), pose=pose
        )

    def tf_message(self, m: TraceMessage) -> Any:
        d = m.data
        transform = self.types["geometry_msgs/msg/Transform"](
            translation=self._vector("geometry_msgs/msg/Vector3", d.get("translation", {})),
            rotation=self._quaternion(d.get("rotation", {})),
        )
        stamped = self.types["geometry_msgs/msg/TransformStamped"](
            header=self.header(self.stamp_of(m), d.get("parent_frame_id", "world")),
            child_frame_id=d.get("child_frame_id", ""),
            transform=transform,
        )
        return self.types[TF_MESSAGE](transforms=[stamped])

    def log(self, m: TraceMessage) -> Any:
        d = m.data
        return self.types[LOG](
            stamp=self.time(self.stamp_of(m)),
            level=_ROS_LEVELS.get(int(d.get("level", 0)), 0),
            name=d.get("name", ""),
            msg=d.get("message", ""),
            file=d.get("file", ""),
            function="",
            line=int(d.get("line", 0)),
        )

    def string(self, m: TraceMessage) -> Any:
        return self.types[STRING](data=encode(m.data).decode("utf-8"))

    def serialize(self, message: Any, msgtype: str) -> bytes:
        return bytes(self.store.serialize_cdr(message, msgtype))


def _open_writer(out_dir: str):
    from rosbags.rosbag2 import Writer

    # rosbags >= 0.11 requires the bag format version; 0.10 has no such parameter.
    if "version" in inspect.signature(Writer).parameters:
        return Writer(out_dir, version=Writer.VERSION_LATEST)
    return Writer(out_dir)


def _conversions(mapper: _Mapper, m: TraceMessage) -> list[tuple[str, str, Any]]:
    """(topic, ROS type, message) for every bag message one trace message becomes."""
    if m.topic == schemas.TF_TOPIC:
        robot = m.data.get("child_frame_id", "")
        return [
            (schemas.TF_TOPIC, TF_MESSAGE, mapper.tf_message(m)),
            (POSE_TOPIC_PREFIX + robot, POSE_STAMPED, mapper.pose_stamped(m)),
        ]
    if m.topic == schemas.LOG_TOPIC:
        return [(ROSOUT_TOPIC, LOG, mapper.log(m))]
    if m.topic in STRING_TOPICS:
        return [(m.topic, STRING, mapper.string(m))]
    return []


def export_rosbag(trace_path: str | os.PathLike[str], out_dir: str | os.PathLike[str]) -> ExportReport:
    """Write the trace at ``trace_path`` as a new ROS 2 bag directory ``out_dir``.

    A truncated trace exports up to its truncation point. On failure no partial bag is left.
    """
    from rosbags.rosbag2.errors import WriterError

    trace_path, out_dir = os.fspath(trace_path), os.fspath(out_dir)
    read_info(trace_path)  # fail on a missing or foreign file before creating the bag
    if os.path.exists(out_dir):
        raise TraceError(out_dir, "exists already; a bag is written to a new directory")
    mapper = _Mapper()
    counts: dict[str, int] = {}
    try:
        with _open_writer(out_dir) as writer:
            connections: dict[str, Any] = {}
            for m in iter_messages(trace_path):
                for topic, msgtype, message in _conversions(mapper, m):
                    if topic not in connections:
                        connections[topic] = writer.add_connection(topic, msgtype, typestore=mapper.store)
                    writer.write(connections[topic], m.log_time, mapper.serialize(message, msgtype))
                    counts[topic] = counts.get(topic, 0) + 1
    except BaseException as exc:
        shutil.rmtree(out_dir, ignore_errors=True)
        if isinstance(exc, WriterError):
            raise TraceError(out_dir, str(exc)) from None
        raise
    return ExportReport(out_dir, dict(sorted(counts.items())))
