"""rmw_zenoh's names on the wire: data keys, liveliness tokens, QoS strings, attachments, GIDs.

Everything here follows ``docs/design.md`` of ros2/rmw_zenoh (and its ``liveliness_utils.cpp`` for
the QoS string and the GID), so that ROS 2 nodes running rmw_zenoh see peisplan as one of theirs:

* a topic's data key is ``<domain_id>/<fully qualified name without its leading />/<DDS type
  name>/<RIHS01 type hash>``, e.g. ``0/chatter/std_msgs::msg::dds_::String_/RIHS01_df66…``;
* a node announces itself with the liveliness token
  ``@ros2_lv/<domain>/<zid>/<nid>/<nid>/NN/<enclave>/<namespace>/<node>`` and each publisher (``MP``)
  or subscription (``MS``) with ``@ros2_lv/<domain>/<zid>/<nid>/<eid>/<kind>/<enclave>/<namespace>/
  <node>/<topic>/<type>/<hash>/<qos>``, every ``/`` inside a name mangled to ``%``;
* every sample carries an attachment: the sequence number and the source timestamp (ns since the
  UNIX epoch), both int64 little-endian, then the length of the GID (one byte, 16) and the GID;
* an entity's GID is the XXH3-128 hash of its liveliness token (low 64 bits first, little-endian).

Pure functions of strings and numbers: no Zenoh here.
"""

from __future__ import annotations

import re
import struct
from dataclasses import dataclass

ADMIN_SPACE = "@ros2_lv"
NODE, PUBLISHER, SUBSCRIPTION, SERVICE, CLIENT = "NN", "MP", "MS", "SS", "SC"
GID_SIZE = 16

_TYPE = re.compile(r"([A-Za-z][A-Za-z0-9_]*)/(msg|srv|action)/([A-Za-z][A-Za-z0-9_]*)\Z")
_DDS = re.compile(r"([A-Za-z][A-Za-z0-9_]*)::(msg|srv|action)::dds_::([A-Za-z][A-Za-z0-9_]*)_\Z")
_TOPIC = re.compile(r"(/[A-Za-z_][A-Za-z0-9_]*)+\Z")


def mangle(name: str) -> str:
    """A name as one key chunk: every ``/`` replaced by ``%`` (``/chatter`` -> ``%chatter``)."""
    return name.replace("/", "%")


def demangle(chunk: str) -> str:
    return chunk.replace("%", "/")


def dds_type_name(typename: str) -> str:
    """``std_msgs/msg/String`` -> ``std_msgs::msg::dds_::String_`` (the name CDR types have in DDS)."""
    match = _TYPE.match(typename)
    if match is None:
        raise ValueError(f"not a ROS 2 type name: {typename!r} (e.g. std_msgs/msg/String)")
    package, kind, name = match.groups()
    return f"{package}::{kind}::dds_::{name}_"


def ros_type_name(dds_name: str) -> str:
    """The inverse of :func:`dds_type_name`."""
    match = _DDS.match(dds_name)
    if match is None:
        raise ValueError(f"not a DDS type name of a ROS 2 type: {dds_name!r}")
    package, kind, name = match.groups()
    return f"{package}/{kind}/{name}"


def check_topic(topic: str) -> str:
    """A fully qualified topic name: ``/`` then tokens of letters, digits and ``_`` (not starting
    with a digit), separated by ``/``."""
    if not _TOPIC.match(topic):
        raise ValueError(f"not a fully qualified ROS 2 topic name: {topic!r}")
    return topic


def topic_token(text: str) -> str:
    """Any text as one valid token of a topic name: other characters become ``_``; a token may not
    start with a digit."""
    token = re.sub(r"[^A-Za-z0-9_]", "_", text) or "_"
    return "_" + token if token[0].isdigit() else token


def data_key(domain_id: int, topic: str, typename: str, type_hash: str) -> str:
    """The Zenoh key of a topic's samples: ``<domain_id>/<topic>/<DDS type name>/<type hash>``."""
    return f"{int(domain_id)}/{check_topic(topic).strip('/')}/{dds_type_name(typename)}/{type_hash}"


@dataclass(frozen=True)
class QoS:
    """The QoS policies rmw_zenoh writes into liveliness tokens (the rest stay at their defaults)."""

    reliability: str = "reliable"  # or "best_effort"
    durability: str = "volatile"  # or "transient_local"
    history: str = "keep_last"  # or "keep_all"
    depth: int = 10

    RELIABILITY = {"system_default": 0, "reliable": 1, "best_effort": 2}  # rmw_qos_*_policy_e
    DURABILITY = {"system_default": 0, "transient_local": 1, "volatile": 2}
    HISTORY = {"system_default": 0, "keep_last": 1, "keep_all": 2}
    DEFAULT = ("reliable", "volatile", "keep_last", 42)  # rmw_zenoh's default profile

    def keyexpr(self) -> str:
        """``qos_to_keyexpr``: ``<reliability>:<durability>:<history>,<depth>:<deadline s>,<ns>:
        <lifespan s>,<ns>:<liveliness>,<lease s>,<ns>`` with the rmw enum numbers, every value equal
        to rmw_zenoh's default left empty (``::,10:,:,:,,`` is reliable, volatile, keep-last 10)."""
        fields = (self.reliability, self.durability, self.history, self.depth)
        numbers = (
            self.RELIABILITY[self.reliability],
            self.DURABILITY[self.durability],
            self.HISTORY[self.history],
            self.depth,
        )
        out = ["" if value == default else str(number) for value, default, number in zip(fields, self.DEFAULT, numbers)]
        return f"{out[0]}:{out[1]}:{out[2]},{out[3]}:,:,:,,"


DEFAULT_QOS = QoS()  # rclcpp's default: reliable, volatile, keep-last 10
SENSOR_QOS = QoS(reliability="best_effort", depth=5)  # rclcpp's SensorDataQoS
LATCHED_QOS = QoS(durability="transient_local", depth=1)


def node_token(domain_id: int, zid: str, node_id: int, namespace: str, node: str, enclave: str = "/") -> str:
    """The liveliness token of a node (``NN``)."""
    return "/".join(
        (
            ADMIN_SPACE,
            str(int(domain_id)),
            zid,
            str(node_id),
            str(node_id),
            NODE,
            mangle(enclave),
            mangle(namespace),
            mangle(node),
        )
    )


def entity_token(
    domain_id: int,
    zid: str,
    node_id: int,
    entity_id: int,
    kind: str,
    namespace: str,
    node: str,
    topic: str,
    typename: str,
    type_hash: str,
    qos: QoS,
    enclave: str = "/",
) -> str:
    """The liveliness token of a publisher (``MP``), subscription (``MS``), service (``SS``) or client (``SC``)."""
    if kind not in (PUBLISHER, SUBSCRIPTION, SERVICE, CLIENT):
        raise ValueError(f"not an entity kind: {kind!r}")
    return "/".join(
        (
            ADMIN_SPACE,
            str(int(domain_id)),
            zid,
            str(node_id),
            str(entity_id),
            kind,
            mangle(enclave),
            mangle(namespace),
            mangle(node),
            mangle(check_topic(topic)),
            dds_type_name(typename),
            type_hash,
            qos.keyexpr(),
        )
    )


@dataclass(frozen=True)
class Entity:
    """What a liveliness token of the graph says."""

    domain_id: int
    zid: str
    node_id: int
    entity_id: int
    kind: str
    enclave: str
    namespace: str
    node: str
    topic: str | None = None
    typename: str | None = None
    type_hash: str | None = None
    qos: str | None = None


def parse_token(key: str) -> Entity | None:
    """The entity of a liveliness token of the ROS 2 graph, or None for any other key."""
    parts = key.split("/")
    if parts[0] != ADMIN_SPACE or len(parts) not in (9, 13):
        return None
    try:
        entity = Entity(
            int(parts[1]),
            parts[2],
            int(parts[3]),
            int(parts[4]),
            parts[5],
            demangle(parts[6]),
            demangle(parts[7]),
            demangle(parts[8]),
        )
        if len(parts) == 13:
            entity = Entity(
                *[
                    getattr(entity, f)
                    for f in ("domain_id", "zid", "node_id", "entity_id", "kind", "enclave", "namespace", "node")
                ],
                topic=demangle(parts[9]),
                typename=ros_type_name(parts[10]),
                type_hash=parts[11],
                qos=parts[12],
            )
    except ValueError:
        return None
    return entity


def gid(token: str) -> bytes:
    """An entity's GID: XXH3-128 of its liveliness token, the low 64 bits first, little-endian."""
    import xxhash

    value = xxhash.xxh3_128_intdigest(token.encode())
    return (value & 0xFFFFFFFFFFFFFFFF).to_bytes(8, "little") + (value >> 64).to_bytes(8, "little")


_ATTACHMENT = struct.Struct("<qqB")


def attachment(sequence: int, timestamp_ns: int, source_gid: bytes) -> bytes:
    """The attachment of a sample: sequence number, source timestamp (ns), GID length, GID."""
    if len(source_gid) != GID_SIZE:
        raise ValueError(f"a GID has {GID_SIZE} bytes, not {len(source_gid)}")
    return _ATTACHMENT.pack(sequence, timestamp_ns, GID_SIZE) + bytes(source_gid)


def parse_attachment(data: bytes) -> tuple[int, int, bytes]:
    """``(sequence, timestamp_ns, gid)`` of an attachment (a ValueError if it is not one)."""
    if len(data) < _ATTACHMENT.size:
        raise ValueError(f"an attachment has at least {_ATTACHMENT.size} bytes, not {len(data)}")
    sequence, timestamp, size = _ATTACHMENT.unpack_from(data)
    source = bytes(data[_ATTACHMENT.size : _ATTACHMENT.size + size])
    if len(source) != size:
        raise ValueError("the attachment's GID is cut short")
    return sequence, timestamp, source
