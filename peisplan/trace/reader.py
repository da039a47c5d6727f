"""Read a trace back into Python objects, also when the file was cut off mid-write.

Messages are read in file order from the complete records only (see ``mcapio.scan_records``), so
a trace from a killed run reads up to its last complete chunk and ``Trace.complete`` is False.
"""

from __future__ import annotations

import json
import os
from collections import Counter
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any

from mcap.records import Channel, Header, Message, Metadata, Schema

from . import schemas, values
from .errors import TraceError
from .mcapio import METADATA_NAME, measure, scan_records
from .simtime import from_stamp, to_seconds


@dataclass(frozen=True)
class TraceMessage:
    """One decoded message: its topic, schema name, log time and JSON body."""

    topic: str
    schema: str
    log_time: int
    publish_time: int
    sequence: int
    data: dict[str, Any]

    @property
    def t(self) -> float:
        return to_seconds(self.log_time)


@dataclass(frozen=True)
class Event:
    """A ``/peisplan/events`` message; ``fields`` are all keys except ``t`` and ``type``."""

    t: float
    type: str
    fields: Mapping[str, Any]

    def get(self, key: str, default: Any = None) -> Any:
        return self.fields.get(key, default)

    def as_dict(self) -> dict[str, Any]:
        return {"t": self.t, "type": self.type, **self.fields}


@dataclass(frozen=True)
class Activity:
    """A ``/peisplan/functionalities`` message."""

    t: float
    device: str
    type: str
    id: str
    label: str
    status: str
    actions: tuple[str, ...]


@dataclass(frozen=True)
class ChannelSample:
    """A ``/peisplan/channels`` message (``source``/``target`` are the ``from``/``to`` fields).

    ``value`` is the sampled value itself, whether the trace stores it typed (``values``) or, as
    traces written before typed values did, as plain JSON.
    """

    t: float
    source: str
    target: str
    desc: str
    dom: str
    value: Any


@dataclass(frozen=True)
class PoseSample:
    """A ``foxglove.FrameTransform`` on ``/tf``: the pose of ``child`` in ``parent``."""

    t: float
    stamp_ns: int
    parent: str
    child: str
    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float]


@dataclass(frozen=True)
class LogEntry:
    """A ``foxglove.Log`` on ``/log``."""

    t: float
    stamp_ns: int
    level: int
    message: str
    name: str
    file: str
    line: int


@dataclass(frozen=True)
class SceneSample:
    """A ``foxglove.SceneUpdate`` on ``/scene``, kept as the decoded JSON."""

    t: float
    update: dict[str, Any]


@dataclass
class Trace:
    """Everything in one trace file, each list ordered by time (file order among equal times)."""

    path: str
    scenario: str
    metadata: dict[str, Any]
    format: str
    library: str
    complete: bool
    events: list[Event] = field(default_factory=list)
    activities: list[Activity] = field(default_factory=list)
    samples: list[ChannelSample] = field(default_factory=list)
    poses: list[PoseSample] = field(default_factory=list)
    scenes: list[SceneSample] = field(default_factory=list)
    logs: list[LogEntry] = field(default_factory=list)
    topic_counts: dict[str, int] = field(default_factory=dict)
    start: float = 0.0
    end: float = 0.0

    @property
    def message_count(self) -> int:
        return sum(self.topic_counts.values())

    @property
    def duration(self) -> float:
        return self.end - self.start

    def events_of(self, *types: str) -> list[Event]:
        return [e for e in self.events if e.type in types]


@dataclass(frozen=True)
class TraceInfo:
    """What the file says about itself, before its messages."""

    scenario: str
    metadata: dict[str, Any]
    format: str
    library: str
    complete: bool


def _decode_metadata(path: str, record: Metadata) -> tuple[str, dict[str, Any], str]:
    entries = record.metadata
    try:
        extra = json.loads(entries.get("metadata", "{}"))
    except json.JSONDecodeError:
        raise TraceError(path, "corrupt peisplan metadata record") from None
    return entries.get("scenario", ""), extra, entries.get("format", "")


def read_info(path: str | os.PathLike[str]) -> TraceInfo:
    """The header and peisplan metadata of ``path`` (they precede every message)."""
    path = os.fspath(path)
    extent = measure(path)
    library, scenario, metadata, fmt = "", "", {}, ""
    for record in scan_records(path, extent):
        if isinstance(record, Header):
            library = record.library
        elif isinstance(record, Metadata) and record.name == METADATA_NAME:
            scenario, metadata, fmt = _decode_metadata(path, record)
            break
        elif isinstance(record, (Schema, Channel, Message)):
            break
    return TraceInfo(scenario, metadata, fmt, library, extent.complete)


def iter_messages(path: str | os.PathLike[str]) -> Iterator[TraceMessage]:
    """Decoded JSON messages of ``path`` in file order, up to a truncation point if any."""
    path = os.fspath(path)
    schema_names: dict[int, str] = {}
    channels: dict[int, Channel] = {}
    for record in scan_records(path):
        if isinstance(record, Schema):
            schema_names[record.id] = record.name
        elif isinstance(record, Channel):
            channels[record.id] = record
        elif isinstance(record, Message):
            channel = channels.get(record.channel_id)
            if channel is None:
                raise TraceError(path, f"message on unknown channel {record.channel_id}")
            if channel.message_encoding != "json":
                continue
            try:
                data = json.loads(record.data)
            except (json.JSONDecodeError, UnicodeDecodeError):
                raise TraceError(path, f"undecodable JSON message on {channel.topic}") from None
            yield TraceMessage(
                channel.topic,
                schema_names.get(channel.schema_id, ""),
                record.log_time,
                record.publish_time,
                record.sequence,
                data,
            )


def _event(m: TraceMessage) -> Event:
    fields = {k: v for k, v in m.data.items() if k not in ("t", "type")}
    return Event(m.t, str(m.data.get("type", "")), fields)


def _activity(m: TraceMessage) -> Activity:
    d = m.data
    return Activity(
        m.t, d["device"], d["type"], d["id"], d.get("label") or d["type"], d["status"], tuple(d.get("actions", ()))
    )


def _sample(m: TraceMessage) -> ChannelSample:
    d = m.data
    return ChannelSample(m.t, d["from"], d["to"], d["desc"], d["dom"], values.decode(d.get("value")))


def _xyz(v: Mapping[str, float]) -> tuple[float, float, float]:
    return (float(v.get("x", 0.0)), float(v.get("y", 0.0)), float(v.get("z", 0.0)))


def _pose(m: TraceMessage) -> PoseSample:
    d = m.data
    r = d.get("rotation", {})
    orientation = (float(r.get("x", 0.0)), float(r.get("y", 0.0)), float(r.get("z", 0.0)), float(r.get("w", 1.0)))
    return PoseSample(
        m.t,
        from_stamp(d.get("timestamp", {})),
        d.get("parent_frame_id", ""),
        d.get("child_frame_id", ""),
        _xyz(d.get("translation", {})),
        orientation,
    )


def _log(m: TraceMessage) -> LogEntry:
    d = m.data
    return LogEntry(
        m.t,
        from_stamp(d.get("timestamp", {})),
        int(d.get("level", 0)),
        d.get("message", ""),
        d.get("name", ""),
        d.get("file", ""),
        int(d.get("line", 0)),
    )


_DECODERS = {
    schemas.EVENTS_TOPIC: ("events", _event),
    schemas.FUNCTIONALITIES_TOPIC: ("activities", _activity),
    schemas.CHANNELS_TOPIC: ("samples", _sample),
    schemas.TF_TOPIC: ("poses", _pose),
    schemas.SCENE_TOPIC: ("scenes", lambda m: SceneSample(m.t, m.data)),
    schemas.LOG_TOPIC: ("logs", _log),
}


def read_trace(path: str | os.PathLike[str]) -> Trace:
    """Read a whole trace (complete or truncated) into a ``Trace``."""
    path = os.fspath(path)
    meta = read_info(path)
    lists: dict[str, list[Any]] = {name: [] for name, _ in _DECODERS.values()}
    counts: Counter[str] = Counter()
    times: list[int] = []
    for message in iter_messages(path):
        counts[message.topic] += 1
        times.append(message.log_time)
        decoder = _DECODERS.get(message.topic)
        if decoder is None:
            continue
        name, decode = decoder
        try:
            lists[name].append(decode(message))
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise TraceError(path, f"malformed message on {message.topic} at t={message.t:g}: {exc!r}") from None
    for items in lists.values():
        items.sort(key=lambda item: item.t)
    return Trace(
        path=path,
        scenario=meta.scenario,
        metadata=meta.metadata,
        format=meta.format,
        library=meta.library,
        complete=meta.complete,
        topic_counts=dict(sorted(counts.items())),
        start=to_seconds(min(times)) if times else 0.0,
        end=to_seconds(max(times)) if times else 0.0,
        **lists,
    )
