"""State acquisition (the PEIS-init role, thesis 7.2.1): the world and its devices as planner facts.

Facts are canonical s-expression strings of LANGUAGE.md (lower case, single spaces,
``(P a1 … an = V)`` for valued variables). The order is deterministic: by predicate in
:data:`PREDICATE_ORDER` (structure, then functionalities, then the changing state), then by the
fact's text. Functionality failures are not the world's business; the executor adds ``failed``.
"""

from __future__ import annotations

import math

from .geometry import rect_center
from .sensors import CAMERA_KINDS
from .world import World

PREDICATE_ORDER = (
    "robot",
    "peis",
    "room",
    "door",
    "connects",
    "conn",
    "place",
    "dockable",
    "object",
    "person",
    "has-door",
    "covers",
    "funct",
    "cost",
    "re",
    "in",
    "at",
    "docked",
    "open",
    "light",
    "blocked",
    "have-object",
    "visible",
)
_RANK = {p: i for i, p in enumerate(PREDICATE_ORDER)}


def _num(value: float) -> str:
    return str(int(value)) if float(value).is_integer() else repr(float(value))


def fact_key(fact: str) -> tuple[int, str]:
    """Sort key of a fact string: (rank of its predicate, its text)."""
    predicate = fact[1:].split(" ", 1)[0].rstrip(")")
    return (_RANK.get(predicate, len(_RANK)), fact)


def structure_facts(world: World) -> list[str]:
    """What the spec declares: robots, devices, rooms, doors and their connections, places (and which are
    docking places), objects, persons, which devices have a motorised door and which rooms a ceiling
    tracker covers."""
    spec = world.spec
    facts = [f"(robot {r})" for r in world.robots()]
    facts += [f"(peis {d})" for d in world.robots() + sorted(spec["devices"])]
    facts += [f"(room {r})" for r in spec["rooms"]]
    blocked = set(world.blocked_doors())
    for door, info in spec["doors"].items():
        a, b = info["between"]
        facts += [f"(door {door})", f"(connects {door} {a} {b})"]
        if door not in blocked:
            facts += [f"(conn {a} {b})", f"(conn {b} {a})"]
    facts += [f"(place {p} {info['room']})" for p, info in spec["places"].items()]
    facts += [f"(dockable {p})" for p, info in spec["places"].items() if info["dockable"]]
    facts += [f"(object {o})" for o in world.objects()]
    facts += [f"(person {p})" for p in spec["persons"]]
    for device, info in sorted(spec["devices"].items()):
        if info["kind"] == "fridge":
            facts.append(f"(has-door {device} door)")  # its motorised door: (open fridge door)
        elif info["kind"] == "tracker":
            facts += [f"(covers {device} {room})" for room in info["rooms"]]
    return facts


def functionality_facts(world: World) -> list[str]:
    """``funct``, ``cost`` (when the spec gives one) and ``re`` (when not the default 1 of 1) per instance."""
    facts = []
    carriers = [(r, world.spec["robots"][r]) for r in world.robots()] + sorted(world.spec["devices"].items())
    for name, carrier in carriers:
        for fid, f in carrier["functionalities"].items():
            facts.append(f"(funct {name} {f['type']} {fid})")
            if f["cost"] is not None:
                facts.append(f"(cost {name} {fid} {_num(f['cost'])} {'on' if f['active'] else 'off'})")
            if (f["free"], f["units"]) != (1, 1):
                facts.append(f"(re {f['type']} {name} {fid} {f['free']} {f['units']})")
    return facts


def situation_facts(world: World) -> list[str]:
    """Where things are and what state the devices are in: in, at, docked, open, light, blocked, have-object."""
    spec = world.spec
    facts = []
    located = world.robots() + world.objects() + sorted(spec["persons"])
    for name in located:
        room = world.room_of(name)
        if room is not None:
            facts.append(f"(in {name} = {room})")
        place = world.place_of(name)
        if place is None and spec["at_room"] and name in world.robots() and room is not None:
            place = room
        if place is not None:
            facts.append(f"(at {name} = {place})")
    for device, info in spec["devices"].items():
        if info["room"] is not None:
            facts.append(f"(in {device} = {info['room']})")
        if info["place"] is not None:
            facts.append(f"(at {device} = {info['place']})")
        if info["kind"] == "fridge" and world.is_open(device):
            facts.append(f"(open {device})")
    for robot in world.robots():
        place = world.docked_at(robot)
        if place is not None:
            facts.append(f"(docked {robot} {place})")
    facts += [f"(light {room})" for room in spec["rooms"] if world.is_lit(room)]
    facts += [f"(blocked {door})" for door in world.blocked_doors()]
    for obj in world.objects():
        holder = world.holder_of(obj)
        if holder is not None:
            facts.append(f"(have-object {holder} {obj})")
    return facts


def _observers(world: World) -> list[tuple[str, tuple[float, float, float], float, float]]:
    """Robots and devices carrying a camera: eye point of the longest-ranged one, its range and its
    minimum range (the thesis's cameras measured nothing closer than 2 m)."""
    out = []
    carriers = [(r, world.spec["robots"][r]) for r in world.robots()] + sorted(world.spec["devices"].items())
    for name, carrier in carriers:
        cams = [carrier["sensors"][k] for k in CAMERA_KINDS if k in carrier["sensors"]]
        if not cams:
            continue
        best = max(cams, key=lambda c: c["range"])
        x, y, _ = world.position(name)
        out.append((name, (x, y, best["height"]), best["range"], best["min_range"]))
    return out


def visibility_facts(world: World) -> list[str]:
    """``(visible A B)``: B is within range of A's camera (and not closer than its ``min_range``) with a
    clear line of sight (any bearing, any light).

    Observers are camera carriers (what B is: a door, robot, object, person or a device with a
    body) and ceiling trackers (robots, persons and objects in the rooms they cover).
    """
    spec = world.spec
    bodied = [
        d for d, info in sorted(spec["devices"].items()) if info["kind"] == "fridge" or info.get("rect") is not None
    ]
    queries = []
    for observer, eye, reach, nearest in _observers(world):
        targets = sorted(spec["doors"]) + [r for r in world.robots() if r != observer]
        targets += [o for o in world.objects() if world.holder_of(o) != observer]
        targets += sorted(spec["persons"]) + [d for d in bodied if d != observer]
        for target in targets:
            tx, ty, _ = world.target_point(target, eye[2])
            if nearest <= math.hypot(tx - eye[0], ty - eye[1]) <= reach:
                queries.append((observer, eye, target))
    for tracker, info in sorted(spec["devices"].items()):
        if info["kind"] != "tracker":
            continue
        for room in info["rooms"]:
            cx, cy = rect_center(spec["rooms"][room]["rect"])
            eye = (cx, cy, info["height"])
            for target in world.robots() + world.objects() + sorted(spec["persons"]):
                if world.room_of(target) == room:
                    queries.append((tracker, eye, target))
    seen = {
        f"(visible {obs} {target})" for (obs, _eye, target), ok in zip(queries, world.lines_of_sight(queries)) if ok
    }
    return sorted(seen)


def acquire_facts(world: World, *, visibility: bool = True) -> list[str]:
    """The whole acquired state, sorted by :func:`fact_key` (``visibility=False`` skips the ray tests)."""
    facts = structure_facts(world) + functionality_facts(world) + situation_facts(world)
    if visibility:
        facts += visibility_facts(world)
    return sorted(set(facts), key=fact_key)
