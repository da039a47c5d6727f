"""ROS 2 message types, their CDR encoding and their RIHS01 hashes, all from ``rosbags``.

rosbags (already peisplan's dependency for ``trace export --rosbag``) carries the message
definitions of the ROS 2 distributions, serializes and deserializes CDR, and computes the REP-2016
type hashes; peisplan keeps no type table of its own. The definitions are those of Jazzy (the hashes
of every type used here are the same from Iron to Rolling). :func:`message` builds a message from
plain data (missing fields take their zero value), :func:`plain` turns one back into plain data.
"""

from __future__ import annotations

import functools
import math

DISTRIBUTION = "ROS2_JAZZY"


@functools.cache
def store():
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(getattr(Stores, DISTRIBUTION))


def known(typename: str) -> bool:
    return typename in store().types


def check_type(typename: str) -> str:
    """A type rosbags knows (a ValueError names an unknown one)."""
    if not known(typename):
        raise ValueError(
            f"unknown ROS 2 message type {typename!r} (rosbags' {DISTRIBUTION.lower()} types: "
            "e.g. std_msgs/msg/String, geometry_msgs/msg/PointStamped)"
        )
    return typename


@functools.cache
def type_hash(typename: str) -> str:
    """``RIHS01_<sha256>`` of a type (REP-2016), as rosidl computes it."""
    return store().hash_rihs01(check_type(typename))


def serialize(msg, typename: str) -> bytes:
    """CDR (little-endian, with its encapsulation header), as rmw_zenoh puts it on the wire."""
    return bytes(store().serialize_cdr(msg, typename))


def deserialize(data: bytes, typename: str):
    return store().deserialize_cdr(data, typename)


_NUMPY = {
    "bool": "bool",
    "byte": "uint8",
    "char": "uint8",
    "int8": "int8",
    "uint8": "uint8",
    "int16": "int16",
    "uint16": "uint16",
    "int32": "int32",
    "uint32": "uint32",
    "int64": "int64",
    "uint64": "uint64",
    "float32": "float32",
    "float64": "float64",
}


def _default(node):
    kind, detail = node
    name = getattr(kind, "name", kind)
    if name == "BASE":
        base = detail[0]
        return "" if base in ("string", "wstring") else False if base == "bool" else 0.0 if "float" in base else 0
    if name == "NAME":
        return message(detail, {})
    if name == "ARRAY":
        return [_default(detail[0]) for _ in range(detail[1])]
    return []


def _value(node, data):
    import numpy as np

    kind, detail = node
    name = getattr(kind, "name", kind)
    if name == "BASE":
        base = detail[0]
        if base in ("string", "wstring"):
            return str(data)
        if base == "bool":
            return bool(data)
        return float(data) if "float" in base else int(data)
    if name == "NAME":
        return data if hasattr(data, "__msgtype__") else message(detail, data)
    element = detail[0]
    items = list(data)
    element_kind = getattr(element[0], "name", element[0])
    if element_kind == "BASE" and element[1][0] in _NUMPY:
        return np.asarray(items, dtype=_NUMPY[element[1][0]])
    return [_value(element, item) for item in items]


@functools.cache
def _fields(typename: str) -> tuple:
    _consts, fields = store().fielddefs[check_type(typename)]
    return tuple(fields), frozenset(name for name, _node in fields), store().types[typename]


def message(typename: str, data: dict | None = None):
    """A message of ``typename`` from plain data: nested dicts, lists for arrays and sequences;
    fields not given take their zero value (a Quaternion's ``w`` too: give it)."""
    data = data or {}
    fields, names, cls = _fields(typename)
    if not names.issuperset(data):
        raise ValueError(f"{typename} has no field(s) {', '.join(sorted(set(data) - names))}")
    return cls(
        **{name: _value(node, data[name]) if name in data else _value(node, _default(node)) for name, node in fields}
    )


def plain(msg):
    """A message as plain data (dicts, lists, numbers, strings), recursively."""
    if hasattr(msg, "__msgtype__"):
        return {name: plain(getattr(msg, name)) for name in msg.__dataclass_fields__ if name != "__msgtype__"}
    if hasattr(msg, "tolist"):
        return msg.tolist()
    if isinstance(msg, (list, tuple)):
        return [plain(m) for m in msg]
    return msg


def stamp(t: float) -> dict:
    """A ``builtin_interfaces/msg/Time`` of ``t`` seconds."""
    sec = math.floor(t)
    nanosec = min(int(round((t - sec) * 1e9)), 999_999_999)
    return {"sec": int(sec), "nanosec": nanosec}


def seconds(time: dict) -> float:
    return time["sec"] + time["nanosec"] * 1e-9


def yaw_quaternion(yaw: float) -> dict:
    return {"x": 0.0, "y": 0.0, "z": math.sin(yaw / 2.0), "w": math.cos(yaw / 2.0)}


def quaternion_yaw(q: dict) -> float:
    return math.atan2(2.0 * (q["w"] * q["z"] + q["x"] * q["y"]), 1.0 - 2.0 * (q["y"] * q["y"] + q["z"] * q["z"]))
