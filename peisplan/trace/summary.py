"""A trace in brief: what ran, for how long, what failed and how the system responded.

``summarize`` gives a JSON-ready dict (``peisplan trace summary --json``), ``format_summary`` the
same content as text for a terminal.
"""

from __future__ import annotations

from collections import Counter
from typing import Any

from .reader import Event, Trace
from .timeline import action_intervals, failures, outcome


def _event_record(event: Event) -> dict[str, Any]:
    return {"t": event.t, **event.fields}


def summarize(trace: Trace) -> dict[str, Any]:
    """The summary of ``trace`` as plain JSON types."""
    end = outcome(trace)
    return {
        "path": trace.path,
        "scenario": trace.scenario,
        "complete": trace.complete,
        "metadata": trace.metadata,
        "start": trace.start,
        "end": trace.end,
        "duration": trace.duration,
        "messages": trace.message_count,
        "topics": dict(trace.topic_counts),
        "events": dict(sorted(Counter(e.type for e in trace.events).items())),
        "outcome": end.get("outcome") if end else None,
        "reason": end.get("reason") if end else None,
        "makespan": end.get("makespan", end.t) if end else None,
        "actions": [
            {"action": a.action, "start": a.start, "end": a.end, "status": a.status} for a in action_intervals(trace)
        ],
        "reconfigurations": [_event_record(e) for e in trace.events_of("reconfigure")],
        "replans": [_event_record(e) for e in trace.events_of("replan")],
        "failures": [
            {"t": f.t, "device": f.device, "id": f.id, "functionality": f.functionality, "reason": f.reason}
            for f in failures(trace)
        ],
        "scenario_events": [_event_record(e) for e in trace.events_of("scenario_event")],
    }


def _detail(record: dict[str, Any]) -> str:
    """``key=value`` pairs of an event record other than its time; a re-configuration that names
    its instances' devices and types reads ``ACTION: replaced → by (reason)``."""
    if "replaced_detail" in record and "by_detail" in record:

        def labels(details: list) -> str:
            return ", ".join(f"{d['device']}:{d['type']}/{d['id']}" for d in details) or "nothing"

        return f"{record.get('action', '')}: {labels(record['replaced_detail'])} → {labels(record['by_detail'])}" + (
            f" ({record['reason']})" if record.get("reason") else ""
        )
    return ", ".join(f"{k}={v}" for k, v in record.items() if k != "t")


def _seconds(value: Any) -> str:
    return f"{value:.2f} s" if isinstance(value, (int, float)) else str(value)


def format_summary(summary: dict[str, Any]) -> str:
    """The summary as aligned text lines."""
    lines = [
        f"scenario:  {summary['scenario'] or '(unnamed)'}",
        f"file:      {summary['path']}"
        + ("" if summary["complete"] else "  (truncated; run `peisplan trace recover`)"),
        f"time:      {summary['start']:.2f} s to {summary['end']:.2f} s (duration {summary['duration']:.2f} s)",
    ]
    if summary["metadata"]:
        lines.append("metadata:  " + ", ".join(f"{k}={v}" for k, v in summary["metadata"].items()))
    if summary["outcome"] is not None:
        reason = f" ({summary['reason']})" if summary["reason"] else ""
        lines.append(f"outcome:   {summary['outcome']}{reason}, makespan {_seconds(summary['makespan'])}")
    else:
        lines.append("outcome:   none recorded (no task_end event)")
    lines.append(f"messages:  {summary['messages']}")
    lines += [f"  {topic:<28} {count:>8}" for topic, count in summary["topics"].items()]
    lines.append("events:")
    lines += [f"  {etype:<28} {count:>8}" for etype, count in summary["events"].items()]
    lines.append(f"actions ({len(summary['actions'])}):")
    width = max((len(a["action"]) for a in summary["actions"]), default=0)
    lines += [
        f"  {a['action']:<{width}}  {a['start']:8.2f} -> {a['end']:8.2f}  {a['status']}" for a in summary["actions"]
    ]
    for title, key in (
        ("failures", "failures"),
        ("reconfigurations", "reconfigurations"),
        ("replans", "replans"),
        ("scenario events", "scenario_events"),
    ):
        records = summary[key]
        lines.append(f"{title} ({len(records)}):")
        lines += [f"  {r['t']:8.2f}  {_detail(r)}" for r in records]
    return "\n".join(lines) + "\n"
