"""The parts of a scenario that only execution reads: ``[world]``, ``[simulation]``, ``[[events]]``.

``peisplan.lang.scenario`` keeps them in ``Scenario.extra``; here they are validated, every error an
``InputError`` at the line of the TOML key it is about (the world's own messages name the key
path, e.g. ``world.robots.pippi.pose``). ``[world] kind`` names the world kind
(:mod:`peisplan.worlds`, default ``pybullet``), which validates the rest of the table and the names
the events use. ``[simulation]`` takes, besides ``step``, ``seed`` and ``max_time``
(docs/world.md), the static state merged under the acquired one: ``static`` (state files, relative
to the scenario) and ``facts`` (inline facts).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from .. import worlds
from ..errors import InputError, PeisplanError, Pos
from ..lang.files import load_state
from ..lang.parser import parse_state
from ..lang.scenario import Scenario, check_finite, load_scenario, read_scenario_table, scenario_relative
from ..lang.terms import term_str
from ..sim import WorldSpecError, parse_simulation
from .events import event_pos, fact_problem, parse_events
from .planning import PlanningLimits

STATIC_KEYS = ("static", "facts")


@dataclass
class Execution:
    """A scenario ready to run: the planning problem, the world, the clock, the events."""

    scenario: Scenario
    world: dict  # validated world spec (of its kind)
    step: float
    seed: int
    max_time: float
    static: object  # State: facts the world does not report (merged under the acquired ones)
    events: list  # ScenarioEvent
    text: str
    world_kind: str = worlds.DEFAULT
    planning: PlanningLimits = field(default_factory=PlanningLimits)  # each planning call's limits (--timeout …)
    costs: tuple = ()  # Fact: (cost DEVICE ID V) of a costs file, over the announced costs
    incremental: bool = True  # planning calls reuse earlier ones (PlanningMemory); False: all from scratch

    @property
    def name(self) -> str:
        return self.scenario.name

    @property
    def kind(self):
        """The world kind (:class:`peisplan.worlds.base.WorldKind`) the scenario runs in."""
        return worlds.get(self.world_kind)

    def instances(self) -> list:
        """``(device, id)`` of every functionality instance the devices announce or the static state has."""
        out = [
            (device, fid)
            for carriers in (self.world["robots"], self.world["devices"])
            for device, carrier in carriers.items()
            for fid in carrier["functionalities"]
        ]
        out += [
            (term_str(f.key[1]), term_str(f.key[3]))
            for f in self.static.facts
            if f.key[0] == "funct" and len(f.key) == 4
        ]
        return list(dict.fromkeys(out))


def key_path_pos(path: str, text: str, key_path: str) -> Pos:
    """The line of a dotted key path (``world.robots.pippi.pose``) in TOML text: its table header
    or its ``key =`` line, else the nearest enclosing one written."""
    parts = [p for p in re.split(r"\.(?![^\[]*\])", re.sub(r"\[\d+\]", "", key_path)) if p]
    for k in range(len(parts), 0, -1):
        header = re.compile(rf"^[ \t]*\[{re.escape('.'.join(parts[:k]))}\][ \t]*$", re.M).search(text)
        if header:
            if k < len(parts):
                end = re.compile(r"^[ \t]*\[", re.M).search(text, header.end())
                stop = end.start() if end else len(text)
                key = re.compile(rf"^[ \t]*{re.escape(parts[k])}[ \t.=]", re.M).search(text, header.end(), stop)
                if key:
                    return _pos(path, text, key.start())
            return _pos(path, text, header.start())
        if k >= 2:
            dotted = re.compile(rf"^[ \t]*{re.escape('.'.join(parts[k - 1 :]))}[ \t]*=", re.M)
            parent = re.compile(rf"^[ \t]*\[{re.escape('.'.join(parts[: k - 1]))}\]", re.M).search(text)
            if parent:
                m = dotted.search(text, parent.end())
                if m:
                    return _pos(path, text, m.start())
    return Pos(path, 1, 1)


def _pos(path: str, text: str, offset: int) -> Pos:
    line = text.count("\n", 0, offset) + 1
    head = text.rfind("\n", 0, offset) + 1
    col = offset - head + 1 + len(text[offset:]) - len(text[offset:].lstrip(" \t"))
    return Pos(path, line, min(col, len(text[head:].split("\n", 1)[0]) + 1))


def load_execution(path: str) -> Execution:
    """Read a scenario for ``peisplan execute``: the core scenario plus world, simulation and events."""
    sc = load_scenario(path)
    table, text = read_scenario_table(path)
    if "world" not in table:
        raise InputError(
            "this scenario has no [world] table; peisplan execute needs one (docs/scenarios.md)", Pos(path, 1, 1)
        )
    kind, world = _world(table["world"], sc, path, text)
    simulation = table.get("simulation", {})
    if not isinstance(simulation, dict):
        raise InputError("'simulation' must be a table", key_path_pos(path, text, "simulation"))
    static = _static_state(simulation, path, text)
    try:
        sim = parse_simulation({k: v for k, v in simulation.items() if k not in STATIC_KEYS})
    except WorldSpecError as exc:
        raise InputError(
            f"{exc} (also allowed: {', '.join(STATIC_KEYS)})", key_path_pos(path, text, exc.key_path)
        ) from None
    events = parse_events(table.get("events"), path, text, sc.domain)
    for event in events:
        _check_event(event, kind, world, sc, path, text)
    check_finite(table, path, text)
    if sc.goal is None and not sc.tasks and not any(e.kind in ("goal", "task") for e in events):
        raise InputError("nothing to execute: give a goal or a task (or an event that assigns one)", Pos(path, 1, 1))
    return Execution(
        scenario=sc,
        world=world,
        step=sim["step"],
        seed=sim["seed"],
        max_time=sim["max_time"],
        static=static,
        events=events,
        text=text,
        world_kind=kind.name,
    )


def _world(table, scenario, path: str, text: str) -> tuple:
    """The world kind of a ``[world]`` table and the spec it validates the rest into."""
    if not isinstance(table, dict):
        raise InputError("'world' must be a table", key_path_pos(path, text, "world"))
    name = table.get("kind", worlds.DEFAULT)
    if not isinstance(name, str):
        raise InputError("'world.kind' must be the name of a world kind", key_path_pos(path, text, "world.kind"))
    try:
        kind = worlds.get(name)
    except PeisplanError as exc:
        raise InputError(str(exc), key_path_pos(path, text, "world.kind")) from None
    kind.require(f"[world] kind = {name!r}")
    try:
        return kind, kind.load({k: v for k, v in table.items() if k != "kind"}, scenario)
    except (worlds.WorldConfigError, WorldSpecError) as exc:
        raise InputError(str(exc), key_path_pos(path, text, exc.key_path)) from None


def _static_state(simulation: dict, path: str, text: str):
    files = simulation.get("static", [])
    if isinstance(files, str):
        files = [files]
    if not isinstance(files, list) or not all(isinstance(f, str) for f in files):
        raise InputError(
            "'simulation.static' must be a state file or a list of them", key_path_pos(path, text, "simulation.static")
        )
    facts = simulation.get("facts", [])
    if isinstance(facts, str):
        facts = [facts]
    if not isinstance(facts, list) or not all(isinstance(f, str) for f in facts):
        raise InputError(
            "'simulation.facts' must be a list of facts such as \"(object fridge)\"",
            key_path_pos(path, text, "simulation.facts"),
        )
    state = load_state([scenario_relative(path, f) for f in files]) if files else parse_state("(state)")
    if facts:
        where = key_path_pos(path, text, "simulation.facts")
        try:
            extra = parse_state("(state " + " ".join(facts) + ")", f"{path}:{where.line}")
        except InputError as exc:
            raise InputError(f"in simulation.facts: {exc.message}", where) from None
        state = state.updated([(f.key, f.value) for f in extra.facts])
    return state


def _check_event(event, kind, spec: dict, scenario, path: str, text: str) -> None:
    """An event must be one this kind of world runs, and name only what it has: devices, instance
    ids, and (``set``, ``unset``) facts of the domain's vocabulary."""
    runs = worlds.COMMON_EVENTS | kind.events
    if event.kind not in runs:
        able = [k.name for k in worlds.registry().values() if event.kind in k.events] or ["another"]
        also = f" (the {' and the '.join(able[1:])} world runs it too)" if len(able) > 1 else ""
        raise InputError(
            f"event {event.index + 1}: a '{event.kind}' event needs the {able[0]} world; "
            f"the {kind.name} world runs {', '.join(sorted(runs))}{also}",
            event_pos(path, text, event.index, "kind"),
        )
    if event.fact is not None:
        problem = fact_problem(event.fact, scenario, spec)
        if problem is not None:
            raise InputError(
                f"event {event.index + 1}: {problem}", event_pos(path, text, event.index, "fact", value=True)
            )
    found = kind.check_event(event, spec, scenario)
    if found is not None:
        key, message = found
        raise InputError(
            f"event {event.index + 1}: {message}", event_pos(path, text, event.index, key, value=key == "fact")
        )
