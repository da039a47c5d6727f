"""The documented event types of ``/peisplan/events`` and the check every event passes.

The summary and the Gantt chart read events by type and by a few named fields; validating them
when they are written means a misspelt type or a missing ``action`` fails in the executor, at the
line that wrote it, rather than as a silently empty chart later.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class EventType:
    """One event type: the fields it must carry and what it records."""

    name: str
    required: tuple[str, ...]
    description: str


EVENT_TYPES: dict[str, EventType] = {
    e.name: e
    for e in (
        EventType("state_acquired", (), "the top-level process read the state of the world and the devices"),
        EventType("plan", (), "an action plan and its configuration plan were generated"),
        EventType("deploy", (), "a (possibly merged) configuration was deployed"),
        EventType("reduce", (), "a merged configuration was reduced after an action finished"),
        EventType("action_start", ("action",), "an action started executing"),
        EventType("action_done", ("action",), "an action finished successfully"),
        EventType("action_failed", ("action",), "an action could not be completed"),
        EventType("functionality_failed", ("device", "id"), "a functionality instance signalled failure"),
        EventType("reconfigure", (), "an alternative configuration replaced a failed one"),
        EventType("replan", (), "no configuration was left, so a new plan was generated"),
        EventType("task_end", ("outcome",), "the task ended with outcome success or failure"),
        EventType("scenario_event", ("label",), "the scenario changed the world (the experimenter's action)"),
        EventType(
            "external-change",
            ("method", "applied"),
            "a world call from outside the run reached the world server (applied only with --allow-external)",
        ),
    )
}

RESERVED_FIELDS = ("t", "type")


def validate_event(event_type: str, fields: dict[str, object]) -> None:
    """Raise ``ValueError`` unless ``event_type`` is documented and ``fields`` has what it needs."""
    spec = EVENT_TYPES.get(event_type)
    if spec is None:
        known = ", ".join(EVENT_TYPES)
        raise ValueError(f"unknown event type {event_type!r}; known types: {known}")
    clash = [name for name in RESERVED_FIELDS if name in fields]
    if clash:
        raise ValueError(f"event fields may not be named {', '.join(clash)}")
    missing = [name for name in spec.required if name not in fields]
    if missing:
        raise ValueError(f"{event_type} event needs field(s) {', '.join(missing)}")
    if event_type == "task_end" and fields["outcome"] not in ("success", "failure"):
        raise ValueError(f"task_end outcome must be 'success' or 'failure', got {fields['outcome']!r}")
