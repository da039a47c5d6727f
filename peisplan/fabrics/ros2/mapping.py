"""Which ROS 2 type a channel's port domain travels as, and how a peisplan value becomes that message.

A channel of a deployed configuration carries values of its port's domain (``radians``,
``real-coordinates``, …). :data:`DEFAULT_TABLE` maps the domains of peisplan's own domain files
whose values have a natural ROS 2 message; every other domain goes as ``std_msgs/msg/String``
holding the value's JSON. A table of one's own (``--ros-types FILE``, a TOML file with a
``[domains]`` table of ``DOMAIN = "package/msg/Type"``) adds to it or overrides it; its mistakes are
located errors: a type rosbags does not know, a type no encoder here writes, a domain no port of the
scenario's domain has.

An encoder turns ``(value, t, frame)`` into the plain data of a message (:func:`.types.message`):
``t`` is the sample's simulated time (the header stamp), ``frame`` the frame its descriptor names
(``(pose world pippi)`` is in ``map``, ``(pos pippi door1)`` in ``pippi/base_link``).
"""

from __future__ import annotations

import json
import math
import re
import tomllib

from ...errors import InputError, Pos
from . import types

DEFAULT_TABLE = {
    "radians": "std_msgs/msg/Float64",
    "meters": "std_msgs/msg/Float64",
    "meters-per-second": "std_msgs/msg/Float64",
    "real-coordinates": "geometry_msgs/msg/PointStamped",
    "planar-pose": "geometry_msgs/msg/PoseStamped",
    "planar-pose-a": "geometry_msgs/msg/PoseStamped",
    "planar-vel": "geometry_msgs/msg/TwistStamped",
    "distance": "sensor_msgs/msg/LaserScan",
    "string": "std_msgs/msg/String",
}
FALLBACK = "std_msgs/msg/String"


class NotEncodable(ValueError):
    """A value the domain's ROS 2 type cannot carry (it is not shown on ROS 2)."""


def _number(value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise NotEncodable(f"not a number: {value!r}")
    return float(value)


def _numbers(value, sizes: tuple) -> list:
    if not isinstance(value, (list, tuple)) or len(value) not in sizes:
        raise NotEncodable(f"not a list of {' or '.join(map(str, sizes))} numbers: {value!r}")
    return [_number(v) for v in value]


def _header(t: float, frame: str) -> dict:
    return {"stamp": types.stamp(t), "frame_id": frame}


def _string(value, t, frame) -> dict:
    return {"data": json.dumps(value, separators=(",", ":"), sort_keys=True)}


def _float(value, t, frame) -> dict:
    return {"data": _number(value)}


def _int(value, t, frame) -> dict:
    if isinstance(value, bool) or not isinstance(value, int):
        raise NotEncodable(f"not an integer: {value!r}")
    return {"data": value}


def _bool(value, t, frame) -> dict:
    if not isinstance(value, bool):
        raise NotEncodable(f"not true or false: {value!r}")
    return {"data": value}


def _point(value, t, frame) -> dict:
    xyz = _numbers(value, (2, 3)) + [0.0]
    return {"header": _header(t, frame), "point": {"x": xyz[0], "y": xyz[1], "z": xyz[2]}}


def _pose(value, t, frame) -> dict:
    x, y, theta = _numbers(value, (3,))
    return {
        "header": _header(t, frame),
        "pose": {"position": {"x": x, "y": y, "z": 0.0}, "orientation": types.yaw_quaternion(theta)},
    }


def _twist(value, t, frame) -> dict:
    v, omega = _numbers(value, (2,))
    return {"header": _header(t, frame), "twist": {"linear": {"x": v}, "angular": {"z": omega}}}


def _scan(value, t, frame) -> dict:
    if not isinstance(value, dict) or not {"angles", "ranges", "max_range"} <= value.keys():
        raise NotEncodable("not a scan ({angles, ranges, max_range})")
    return scan_message(value["angles"], value["ranges"], _number(value["max_range"]), t, frame)


def _image(value, t, frame) -> dict:
    if not isinstance(value, dict) or not {"height", "width", "encoding", "data"} <= value.keys():
        raise NotEncodable("not an image ({height, width, encoding, data})")
    height, width = int(value["height"]), int(value["width"])
    data = list(value["data"])
    step = int(value.get("step", len(data) // max(height, 1)))
    return {
        "header": _header(t, frame),
        "height": height,
        "width": width,
        "encoding": str(value["encoding"]),
        "is_bigendian": 0,
        "step": step,
        "data": data,
    }


ENCODERS = {
    "std_msgs/msg/String": _string,
    "std_msgs/msg/Float64": _float,
    "std_msgs/msg/Float32": _float,
    "std_msgs/msg/Int64": _int,
    "std_msgs/msg/Int32": _int,
    "std_msgs/msg/Bool": _bool,
    "geometry_msgs/msg/PointStamped": _point,
    "geometry_msgs/msg/PoseStamped": _pose,
    "geometry_msgs/msg/TwistStamped": _twist,
    "sensor_msgs/msg/LaserScan": _scan,
    "sensor_msgs/msg/Image": _image,
}


def scan_message(angles, ranges, max_range: float, t: float, frame: str) -> dict:
    """A ``sensor_msgs/msg/LaserScan`` of beams at evenly spaced ``angles`` (radians, counter-clockwise)."""
    n = len(angles)
    increment = (angles[-1] - angles[0]) / (n - 1) if n > 1 else 0.0
    return {
        "header": _header(t, frame),
        "angle_min": float(angles[0]) if n else 0.0,
        "angle_max": float(angles[-1]) if n else 0.0,
        "angle_increment": increment,
        "time_increment": 0.0,
        "scan_time": 0.0,
        "range_min": 0.0,
        "range_max": float(max_range),
        "ranges": [float(r) for r in ranges],
        "intensities": [],
    }


class Table:
    """Port domain -> ROS 2 type, with the encoder of each."""

    def __init__(self, entries: dict, *, origin: str = "the default table", where=None) -> None:
        self.entries = dict(entries)
        self.origin = origin
        self.where = where or {}  # domain -> Pos of its line (a table read from a file)

    def type_of(self, domain: str) -> str:
        return self.entries.get(domain, FALLBACK)

    def encode(self, domain: str, value, t: float, frame: str) -> dict:
        """The plain data of the message that carries ``value`` (NotEncodable when it cannot)."""
        return ENCODERS[self.type_of(domain)](value, t, frame)

    def check_domains(self, known) -> None:
        """Every domain of a table of one's own names a port domain of the scenario's domain."""
        known = set(known)
        for domain, pos in self.where.items():
            if domain not in known:
                listed = ", ".join(sorted(known)) or "none"
                raise InputError(
                    f"no port of the scenario's domain has the domain {domain!r} (its port domains: {listed})", pos
                )


def _line_of(path: str, text: str, section: str, key: str) -> Pos:
    """The line of ``key =`` in the ``[section]`` table of TOML text (its first line if not found)."""
    current = None
    pattern = re.compile(r'\s*("?)' + re.escape(key) + r"\1\s*=")
    for number, line in enumerate(text.splitlines(), start=1):
        header = re.match(r"\s*\[([^\]]+)\]", line)
        if header:
            current = header.group(1).strip()
        elif current == section and pattern.match(line):
            return Pos(path, number, len(line) - len(line.lstrip()) + 1)
    return Pos(path, 1, 1)


def load_table(path: str | None) -> Table:
    """The default table, or the default table with a file's ``[domains]`` over it."""
    if path is None:
        return Table(DEFAULT_TABLE)
    try:
        with open(path, encoding="utf-8") as handle:
            text = handle.read()
    except OSError as exc:
        raise InputError(f"cannot read the ROS 2 type table {path}: {exc.strerror or exc}") from None
    try:
        table = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        match = re.search(r"line (\d+), column (\d+)", str(exc))
        pos = Pos(path, int(match.group(1)), int(match.group(2))) if match else Pos(path, 1, 1)
        raise InputError(f"not TOML: {str(exc).split(' (at')[0]}", pos) from None
    for key in table:
        if key != "domains":
            raise InputError(
                f"unknown key '{key}' (a ROS 2 type table has one table, [domains])",
                _line_of(path, text, "", key) if not isinstance(table[key], dict) else _header_pos(path, text, key),
            )
    domains = table.get("domains")
    if not isinstance(domains, dict):
        raise InputError('a ROS 2 type table needs a [domains] table of DOMAIN = "package/msg/Type"', Pos(path, 1, 1))
    entries, where = dict(DEFAULT_TABLE), {}
    for domain, typename in domains.items():
        pos = _line_of(path, text, "domains", domain)
        if not isinstance(typename, str):
            raise InputError(f'domains.{domain} must be a ROS 2 type name such as "std_msgs/msg/Float64"', pos)
        if not types.known(typename):
            raise InputError(
                f"unknown ROS 2 message type {typename!r} for the domain {domain!r} (rosbags' "
                f"{types.DISTRIBUTION.lower()} types)",
                pos,
            )
        if typename not in ENCODERS:
            raise InputError(
                f"peisplan cannot write a port value as {typename} (domain {domain!r}); it writes "
                f"{', '.join(sorted(ENCODERS))}",
                pos,
            )
        entries[domain] = typename
        where[domain] = pos
    return Table(entries, origin=path, where=where)


def _header_pos(path: str, text: str, section: str) -> Pos:
    for number, line in enumerate(text.splitlines(), start=1):
        if re.match(r"\s*\[" + re.escape(section) + r"\]", line):
            return Pos(path, number, 1)
    return Pos(path, 1, 1)


def frame_of(args: list, devices) -> str:
    """The frame a port descriptor's first argument names: ``world`` is ``map``, ``odom`` the odometry
    frame of the descriptor's robot, a robot or device its ``base_link``; otherwise the name as it is."""
    if not args:
        return ""
    first = args[0]
    if first == "world":
        return "map"
    if first == "odom" and len(args) > 1:
        return f"{args[-1]}/odom"
    if first in devices:
        return f"{first}/base_link"
    return first
