"""Intervals derived from a trace: when each action and each functionality instance was active.

The summary and the Gantt chart both need them; deriving them once, here, keeps the two
consistent (an action that the summary calls failed is drawn as failed).
"""

from __future__ import annotations

from dataclasses import dataclass

from .reader import Activity, Event, Trace

TERMINAL_ACTIVITY = ("stopped", "done", "failed")


@dataclass(frozen=True)
class ActionInterval:
    """An action from its ``action_start`` to its ``action_done``/``action_failed``.

    ``status`` is ``done``, ``failed`` or ``running`` (no end in the trace; ``end`` is then the
    trace's last time).
    """

    action: str
    start: float
    end: float
    status: str


@dataclass(frozen=True)
class ActivityInterval:
    """A functionality instance from ``started`` to its next ``stopped``/``done``/``failed``.

    ``status`` is that terminal status, or ``running`` when the trace ends first.
    """

    device: str
    id: str
    type: str
    label: str
    start: float
    end: float
    status: str
    actions: tuple[str, ...]


def action_intervals(trace: Trace) -> list[ActionInterval]:
    """Action intervals ordered by start time. A repeated ``action_start`` of an action that is
    still running continues the same interval; after it ended, it opens a new one (a re-plan may
    schedule the same action again)."""
    open_starts: dict[str, float] = {}
    result: list[ActionInterval] = []
    for event in trace.events:
        action = event.get("action")
        if event.type == "action_start":
            open_starts.setdefault(str(action), event.t)
        elif event.type in ("action_done", "action_failed"):
            start = open_starts.pop(str(action), event.t)
            result.append(
                ActionInterval(str(action), start, event.t, "done" if event.type == "action_done" else "failed")
            )
    for action, start in open_starts.items():
        result.append(ActionInterval(action, start, max(trace.end, start), "running"))
    result.sort(key=lambda a: (a.start, a.end))
    return result


def activity_intervals(trace: Trace) -> list[ActivityInterval]:
    """Activity intervals ordered by start time, keyed by (device, instance id)."""
    open_starts: dict[tuple[str, str], Activity] = {}
    result: list[ActivityInterval] = []

    def close(started: Activity, end: float, status: str) -> None:
        result.append(
            ActivityInterval(
                started.device, started.id, started.type, started.label, started.t, end, status, started.actions
            )
        )

    for activity in trace.activities:
        key = (activity.device, activity.id)
        if activity.status == "started":
            open_starts.setdefault(key, activity)
        elif key in open_starts:
            close(open_starts.pop(key), activity.t, activity.status)
    for started in open_starts.values():
        close(started, max(trace.end, started.t), "running")
    result.sort(key=lambda a: (a.start, a.end))
    return result


@dataclass(frozen=True)
class Failure:
    """A functionality instance that failed: from a ``functionality_failed`` event or a
    ``failed`` activity status (the two are merged when they agree on instance and time)."""

    t: float
    device: str
    id: str
    functionality: str
    reason: str


def failures(trace: Trace) -> list[Failure]:
    """Functionality failures ordered by time, without duplicates."""
    found: dict[tuple[str, str, float], Failure] = {}
    types = {(a.device, a.id): a.type for a in trace.activities}
    for event in trace.events_of("functionality_failed"):
        device, fid = str(event.get("device")), str(event.get("id"))
        functionality = str(event.get("functionality", types.get((device, fid), "")))
        found.setdefault(
            (device, fid, event.t), Failure(event.t, device, fid, functionality, str(event.get("reason", "")))
        )
    for activity in trace.activities:
        if activity.status == "failed":
            found.setdefault(
                (activity.device, activity.id, activity.t),
                Failure(activity.t, activity.device, activity.id, activity.type, ""),
            )
    return sorted(found.values(), key=lambda f: (f.t, f.device, f.id))


def outcome(trace: Trace) -> Event | None:
    """The last ``task_end`` event, if the run got that far."""
    ends = trace.events_of("task_end")
    return ends[-1] if ends else None
