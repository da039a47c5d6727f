"""Scenario events: what the experimenter does to the running ecology (the top row of Figures 7.13,
7.19, 7.22, 7.27), at a simulated time or when an action has started, finished or failed.

``[[events]]`` entries are parsed here with located errors; :class:`EventQueue` says which are due.
What an event does to the world is the session's business (it owns the world and the deployment).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

from .. import fabrics
from ..errors import InputError, Pos, quote
from ..lang.files import read_goal, read_task
from ..lang.formulas import Eq, Lit, precondition_steps, walk
from ..lang.model import Fact
from ..lang.parser import parse_fact
from ..lang.reader import read_one
from ..lang.terms import Str, Var, term_str
from ..planning.config_planner import check_goal

KINDS = {
    "fail": ("device", "id"),  # set the failure tuple of a functionality instance
    "light-off": ("lamp",),  # switch a lamp off
    "light-on": ("lamp",),  # switch it on again
    "remove-robot": ("robot",),  # take a robot out of the ecology (switched off)
    "block-door": ("door",),  # put an obstacle in a door
    "unblock-door": ("door",),
    "place-robot": ("robot", "pose"),  # the experimenter carries a robot to a pose [x, y, heading°]
    "kill-agent": ("device",),  # SIGKILL the device's agent process (a fabric with kill_agent)
    "goal": ("goal",),  # assign a configuration goal (Chapter 4)
    "task": ("task",),  # assign a task (Chapter 5)
    "set": ("fact",),  # the environment changes: a fact becomes true (or takes a value)
    "unset": ("fact",),  # a fact no longer holds
}
CONDITIONS = ("started", "done", "failed")
NEEDS = {"kill-agent": "kill_agent"}  # events only some fabrics can run -> the FabricSpec capability
KEYS = {"label", "kind", "at", "when", "delay", "reason"} | {k for ks in KINDS.values() for k in ks}


@dataclass(frozen=True)
class ScenarioEvent:
    """One ``[[events]]`` entry, validated."""

    index: int
    label: str
    kind: str
    at: float | None = None  # absolute simulated time
    when: tuple | None = None  # (condition, action text)
    delay: float = 0.0
    fields: dict = field(default_factory=dict)  # kind-specific: device, id, lamp, robot, door, pose, reason
    goal: tuple | None = None
    task: tuple | None = None
    text: str = ""  # the goal or task as written; the fact of set and unset, canonical
    fact: tuple | None = None  # set, unset: (key, value)

    def record(self) -> dict:
        """The fields of its ``scenario_event`` trace record."""
        out = {"label": self.label, "kind": self.kind, **self.fields}
        if self.text:
            out["fact" if self.fact is not None else self.kind] = self.text
        return out


def _event_block(text: str, index: int) -> tuple:
    """Start and end offsets of the ``index``-th ``[[events]]`` table in the TOML text."""
    headers = [m.start() for m in re.finditer(r"^[ \t]*\[\[events\]\]", text, re.M)]
    if index >= len(headers):
        return 0, len(text)
    start = headers[index]
    body = text.find("\n", start)
    body = len(text) if body < 0 else body
    nxt = re.compile(r"^[ \t]*\[", re.M).search(text, body)
    return start, nxt.start() if nxt else len(text)


def event_pos(path: str, text: str, index: int, key: str | None = None, *, value: bool = False) -> Pos:
    """Where an event, one of its keys, or (``value``) the inside of the first string after that
    key is written."""
    start, end = _event_block(text, index)
    offset = start + len(text[start:end]) - len(text[start:end].lstrip(" \t"))
    if key is not None:
        m = re.compile(rf"^([ \t]*){re.escape(key)}[ \t]*=", re.M).search(text, start, end)
        if m:
            offset = m.start() + len(m.group(1))
            if value:
                q = re.compile(r"[\"']").search(text, m.end(), end)
                offset = q.end() if q and "\n" not in text[m.end() : q.start()] else m.end()
    line = text.count("\n", 0, offset) + 1
    col = offset - (text.rfind("\n", 0, offset) + 1) + 1
    return Pos(path, line, col)


def check_fabric(execution, fabric) -> None:
    """Refuse, at the event, what the fabric (a :class:`~peisplan.fabrics.base.FabricSpec`) cannot do:
    there is no agent process to kill in-process."""
    for event in execution.events:
        capability = NEEDS.get(event.kind)
        if capability is not None and not getattr(fabric, capability):
            able = [spec.name for spec in fabrics.registry().values() if getattr(spec, capability)]
            raise InputError(
                f"event {event.index + 1}: a '{event.kind}' event needs device agents in processes "
                f"of their own: run it with --fabric {' or '.join(able)}",
                event_pos(execution.scenario.path, execution.text, event.index, "kind"),
            )


def parse_events(raw, path: str, text: str, domain) -> list:
    """The validated ``[[events]]`` of a scenario (an empty list if there are none)."""
    if raw is None:
        return []
    if not isinstance(raw, list) or not all(isinstance(e, dict) for e in raw):
        raise InputError("'events' must be an array of tables: [[events]]", Pos(path, 1, 1))
    return [_parse_event(i, e, path, text, domain) for i, e in enumerate(raw)]


def _parse_event(i: int, e: dict, path: str, text: str, domain) -> ScenarioEvent:
    def bad(message, key=None):
        raise InputError(f"event {i + 1}: {message}", event_pos(path, text, i, key))

    for key in e:
        if key not in KEYS:
            bad(f"unknown key '{key}' (known: {', '.join(sorted(KEYS))})", key)
    kind = e.get("kind")
    if not isinstance(kind, str) or kind not in KINDS:
        bad(f"'kind' must be one of {', '.join(KINDS)}", "kind" if "kind" in e else None)
    label = e.get("label", kind)
    if not isinstance(label, str) or not label:
        bad("'label' must be a non-empty string", "label")
    at, when = e.get("at"), e.get("when")
    if (at is None) == (when is None):
        bad("give exactly one of 'at' (simulated seconds) and 'when' ({started|done|failed = ACTION})")
    if at is not None and not _seconds(at):
        bad("'at' must be a number of seconds >= 0, and finite", "at")
    cond = None
    if when is not None:
        if (
            not isinstance(when, dict)
            or len(when) != 1
            or next(iter(when)) not in CONDITIONS
            or not isinstance(next(iter(when.values())), str)
        ):
            bad("'when' must be one of {started = ACTION}, {done = ACTION}, {failed = ACTION}", "when")
        ((c, action),) = when.items()
        watched = read_goal(action, path, _value_start(path, text, i, "when"))
        if domain.kind_of(watched[0]) is None:
            raise InputError(
                f"event {i + 1}: 'when' watches {quote(term_str(watched))}, but the domain has no action, "
                "method or functionality of that name",
                event_pos(path, text, i, "when", value=True),
            )
        cond = (c, term_str(watched))
    delay = e.get("delay", 0.0)
    if not _seconds(delay):
        bad("'delay' must be a number of seconds >= 0, and finite", "delay")
    fields = {}
    for key in KINDS[kind]:
        if key not in e:
            bad(f"a '{kind}' event needs '{key}'")
        value = e[key]
        if key == "pose":
            if not (
                isinstance(value, list)
                and len(value) == 3
                and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value)
            ):
                bad("'pose' must be [x, y, heading in degrees], three finite numbers", key)
            fields[key] = [float(v) for v in value]
        elif key == "fact":
            if not isinstance(value, str):
                bad("'fact' must be a string such as \"(light kitchen)\"", key)
        elif key not in ("goal", "task"):
            if not isinstance(value, str) or not value:
                bad(f"'{key}' must be a name", key)
            fields[key] = value.lower()
    if "reason" in e:
        if not isinstance(e["reason"], str):
            bad("'reason' must be a string", "reason")
        fields["reason"] = e["reason"]
    goal = task = fact = None
    written = ""
    if kind in ("set", "unset"):
        parsed = parse_fact(read_one(e["fact"], path, _value_start(path, text, i, "fact")), path)
        fact = (parsed.key, parsed.value)
        written = str(Fact(*fact))
    elif kind == "goal":
        if not isinstance(e["goal"], str):
            bad("'goal' must be a string such as \"(do-cross-door emil door1)\"", "goal")
        goal = read_goal(e["goal"], path, _value_start(path, text, i, "goal"))
        if domain.kind_of(goal[0]) not in ("method", "functionality"):
            raise InputError(
                f"goal {quote(term_str(goal))} names no method or functionality of the domain",
                event_pos(path, text, i, "goal"),
            )
        try:
            check_goal(goal, domain)
        except InputError as exc:
            raise InputError(exc.message, event_pos(path, text, i, "goal")) from None
        written = term_str(goal)
    elif kind == "task":
        if not isinstance(e["task"], str):
            bad("'task' must be a formula string", "task")
        task = read_task(e["task"], path, _value_start(path, text, i, "task"))
        written = e["task"]
    return ScenarioEvent(
        index=i,
        label=label,
        kind=kind,
        at=None if at is None else float(at),
        when=cond,
        delay=float(delay),
        fields=fields,
        goal=goal,
        task=task,
        text=written,
        fact=fact,
    )


# --------------------------------------------------------------------------- the facts set and unset

DEVICE_FACTS = ("funct", "cost", "re", "failed")  # the devices announce these; failures are 'fail' events


def fact_problem(fact: tuple, scenario, spec: dict) -> str | None:
    """Why a ``set``/``unset`` fact names something unknown (None if it does not): a predicate that
    no operator of the domain reads or writes, no task reads and the state has no fact of, or
    with another number of arguments; a name that appears nowhere in the state, the domain, the
    tasks or the world's robots and devices; or a fact of the devices' own (``funct``, ``cost``,
    ``re``, ``failed``)."""
    key, value = fact
    text = str(Fact(key, value))
    predicate = key[0]
    if predicate in DEVICE_FACTS:
        return (
            f"{text}: {predicate} facts are the devices' (what they announce, what failed): "
            "use a 'fail' event for a failure"
        )
    arities: dict = {}
    names: set = set()
    _vocabulary(scenario, arities, names)
    if predicate not in arities:
        return (
            f"{text}: no operator reads or writes {predicate}, no task reads it and the state has no {predicate} fact"
        )
    if len(key) - 1 not in arities[predicate]:
        counts = " or ".join(str(n) for n in sorted(arities[predicate]))
        return f"{text}: {predicate} takes {counts} argument(s) in the domain and the state, not {len(key) - 1}"
    names |= set(spec.get("robots", ())) | set(spec.get("devices", ()))
    for kind in ("rooms", "doors", "places", "objects", "persons"):
        names |= set(spec.get(kind, ()))
    names |= {"t", "f", "nil"}
    for term in key[1:] + (value,):
        for atom in _atoms(term):
            if atom not in names:
                return f"{text}: {term_str(atom)} appears nowhere in the state, the domain or the world"
    return None


def _atoms(term):
    if isinstance(term, tuple):
        for t in term:
            yield from _atoms(t)
    elif isinstance(term, str) and not isinstance(term, Var):
        yield term


def _names(obj, acc: set) -> None:
    """The symbols a domain structure mentions (variables, numbers and strings left out)."""
    if isinstance(obj, Var):
        return
    if isinstance(obj, str):
        acc.add(obj)
    elif isinstance(obj, tuple):
        for item in obj:
            _names(item, acc)
    elif hasattr(obj, "__dataclass_fields__"):
        for name in obj.__dataclass_fields__:
            if name != "pos":
                _names(getattr(obj, name), acc)


def _read(formula, arities: dict) -> None:
    for node, _bound in walk(formula):
        if type(node) is Lit:
            arities.setdefault(node[1][0], set()).add(len(node[1]) - 1)
        elif type(node) is Eq:
            for t in (node[1], node[2]):
                if isinstance(t, tuple) and t and isinstance(t[0], str) and not isinstance(t[0], Var):
                    arities.setdefault(t[0], set()).add(len(t) - 1)


def _vocabulary(scenario, arities: dict, names: set) -> None:
    """Predicate -> the numbers of arguments it is used with, and the names mentioned, in the
    domain's preconditions and effects, the tasks and the state."""
    domain = scenario.domain
    ops = list(domain.functionalities.values())
    ops += [m for alts in domain.methods.values() for m in alts]
    ops += [a for alts in domain.actions.values() for a in alts]
    for op in ops:
        for gen, test in precondition_steps(op.precond):
            for f in (gen, test):
                if f is not None:
                    _read(f, arities)
        for key, _value in getattr(op, "postcond", ()) + getattr(op, "results", ()):
            arities.setdefault(key[0], set()).add(len(key) - 1)
        _names(op, names)
    for task in scenario.tasks:
        _read(task, arities)
        _names(task, names)
    if scenario.goal is not None:
        _names(scenario.goal, names)
    for f in scenario.state.facts:
        arities.setdefault(f.key[0], set()).add(len(f.key) - 1)
    for t in scenario.state.universe:
        if isinstance(t, str) and not isinstance(t, Str):
            names.add(t)


def _seconds(value) -> bool:
    """A finite number of seconds >= 0 (TOML also has inf and nan)."""
    return not isinstance(value, bool) and isinstance(value, (int, float)) and math.isfinite(value) and value >= 0


def _value_start(path: str, text: str, index: int, key: str) -> tuple:
    p = event_pos(path, text, index, key, value=True)
    return (p.line, p.col)


class EventQueue:
    """Which scenario events are due: each fires once, at its time or ``delay`` after its condition
    first held; events due at the same time fire in file order."""

    def __init__(self, events) -> None:
        self.pending = list(events)
        self.fired: list = []
        self._seen: dict[tuple, float] = {}

    def notice(self, condition: str, action: str, t: float) -> None:
        """An action started, finished or failed (the first occurrence counts)."""
        self._seen.setdefault((condition, action), t)

    def fire_time(self, event: ScenarioEvent) -> float | None:
        if event.at is not None:
            return event.at + event.delay
        t = self._seen.get(event.when)
        return None if t is None else t + event.delay

    def due(self, t: float) -> list:
        ready = [(self.fire_time(e), e.index, e) for e in self.pending]
        ready = sorted((x for x in ready if x[0] is not None and x[0] <= t + 1e-9), key=lambda x: (x[0], x[1]))
        for _, _, e in ready:
            self.pending.remove(e)
            self.fired.append(e)
        return [e for _, _, e in ready]

    def next_time(self) -> float | None:
        """The earliest time a pending event is scheduled for (None if none is, yet)."""
        times = [x for x in (self.fire_time(e) for e in self.pending) if x is not None]
        return min(times) if times else None
