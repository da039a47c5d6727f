"""Execution traces: MCAP files recording what a peisplan run did, and tools to read them.

A trace has peisplan's events, functionality activity and channel samples as JSON channels, and
robot poses, the scene and log lines in Foxglove's well-known schemas so it opens in Foxglove's
3D panel. See ``docs/traces.md`` for the format.
"""

from .errors import TraceError
from .events import EVENT_TYPES, validate_event
from .reader import (
    Activity,
    ChannelSample,
    Event,
    LogEntry,
    PoseSample,
    SceneSample,
    Trace,
    TraceInfo,
    TraceMessage,
    iter_messages,
    read_info,
    read_trace,
)
from .recover import RecoveryReport, recover
from .summary import format_summary, summarize
from .writer import TraceWriter

__all__ = [
    "EVENT_TYPES",
    "Activity",
    "ChannelSample",
    "Event",
    "LogEntry",
    "PoseSample",
    "RecoveryReport",
    "SceneSample",
    "Trace",
    "TraceError",
    "TraceInfo",
    "TraceMessage",
    "TraceWriter",
    "format_summary",
    "iter_messages",
    "read_info",
    "read_trace",
    "recover",
    "summarize",
    "validate_event",
]
