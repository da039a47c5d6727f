"""Larger PEIS-Homes for Experiment 7's fetch task: rooms chained behind the bedroom, more robots, more books.

``household_state(rooms, robots, objects)`` writes the state text (in the language of
LANGUAGE.md) for the domain ``domains/peis-home.dom``; ``household_task(objects)`` the task;
``write_household`` both as a scenario file that ``peisplan plan`` reads. With the defaults
(3 rooms, 1 robot, 1 book) the state has exactly the facts of ``scenarios/peis-home-static.state``
plus ``scenarios/exp7-fetch-book.state``, so the plan is Experiment 7's.

The house: the kitchen, the living-room and the bedroom of the PEIS-Home, then ``room4`` …
``roomN`` in a chain behind the bedroom (each lit, none covered by the Tracker's ceiling
cameras); the bed, with Alex in it, is in the last room. Astrid starts in the living-room; robots
2, 3, … (``robot2`` …) are copies of Astrid (same functionalities and costs, identifiers of their
own) that start there too. The books lie on the Table in the dark kitchen; the task is that Alex
has all of them.

The shortest action plan for one robot has ``rooms + 3 + 3 * objects`` actions (turn on the
kitchen lamp, go to the kitchen and the Table, anchor and grasp each book, walk ``rooms - 1``
doors to the last room, go to the bed, deliver each book); :func:`shortest_plan_length` says so.
"""

from __future__ import annotations

import os

from . import ROOT

DOMAIN = os.path.join(ROOT, "domains", "peis-home.dom")

#: Astrid's functionalities in Experiment 7: (type, identifier, cost, on|off).
ASTRID = (
    ("camera", "id41", 100, "on"),
    ("laser", "id42", 100, "off"),
    ("odometer", "id43", 10, "on"),
    ("tc", "id44", 20, "on"),
    ("object-tracker", "id45", 130, "on"),
    ("self-localization", "id46", 20, "on"),
    ("wheel-actuators", "id47", 55, "on"),
    ("gripper", "id48", 10, "on"),
    ("active-anchoring", "id55", 1, "on"),
)


def room_names(rooms: int) -> list[str]:
    """The rooms of the house in chain order after the kitchen: living-room, bedroom, room4, …"""
    _check(rooms=rooms, robots=1, objects=1)
    return ["kitchen", "living-room", "bedroom"] + [f"room{i}" for i in range(4, rooms + 1)]


def robot_names(robots: int) -> list[str]:
    return ["astrid"] + [f"robot{i}" for i in range(2, robots + 1)]


def object_names(objects: int) -> list[str]:
    return [f"book{i}" for i in range(1, objects + 1)]


def household_state(rooms: int = 3, robots: int = 1, objects: int = 1) -> str:
    """The state text of a household (see the module docstring)."""
    _check(rooms=rooms, robots=robots, objects=objects)
    names = room_names(rooms)
    last = names[-1]
    lines = [
        "; a PEIS-Home household for Experiment 7's fetch task (peisplan.cli.bench.households:",
        f"; {rooms} rooms, {robots} robot(s), {objects} book(s))",
        "(state",
    ]
    lines.append("  " + " ".join(f"(room {r})" for r in names))
    chain = [("living-room", "kitchen")] + list(zip(names[1:-1], names[2:]))
    lines += [f"  (conn {a} {b}) (conn {b} {a})" for a, b in chain]
    lines += [
        "  (place entrance living-room) (place charger living-room) (place sofa living-room)",
        "  (place fridge kitchen) (place table kitchen)",
        f"  (place bed {last})",
        "  (dockable charger) (dockable fridge)",
    ]
    robot_list = robot_names(robots)
    lines.append("  " + " ".join(f"(peis {r}) (robot {r})" for r in robot_list))
    lines.append("  (peis tracker) (peis table) (peis lamp) (peis hsm)")
    lines += [f"  (in {r} = living-room) (at {r} = living-room)" for r in robot_list]
    lines.append(f"  (person alex) (in alex = {last}) (at alex = bed)")
    lines += [f"  (object {b}) (in {b} = kitchen) (at {b} = table)" for b in object_names(objects)]
    lines += ["  (in table = kitchen) (at table = table)", "  (in lamp = kitchen)"]
    lines.append("  " + " ".join(f"(light {r})" for r in names[1:]))
    lines += [
        "  (covers tracker living-room) (covers tracker kitchen)",
        "  (funct tracker cameras id31) (cost tracker id31 20 on)",
        "  (funct tracker tracking-system id32) (cost tracker id32 20 on)",
        "  (funct table rfid-reader id61) (cost table id61 4 on)",
        "  (funct lamp lamp id51) (cost lamp id51 1 on)",
    ]
    for k, robot in enumerate(robot_list):
        for kind, ident, cost, power in ASTRID:
            ident = ident if k == 0 else f"{ident}-{k + 1}"
            lines.append(f"  (funct {robot} {kind} {ident}) (cost {robot} {ident} {cost} {power})")
    lines[-1] += ")"
    return "\n".join(lines) + "\n"


def household_task(objects: int = 1) -> str:
    """Alex has every book."""
    _check(rooms=3, robots=1, objects=objects)
    parts = [f"(have-object alex {b})" for b in object_names(objects)]
    return parts[0] if objects == 1 else "(and " + " ".join(parts) + ")"


def shortest_plan_length(rooms: int, objects: int = 1) -> int:
    """Actions in a shortest plan of one robot: lamp, kitchen, Table, anchor + grasp per book,
    ``rooms - 1`` doors, the bed, a delivery per book (more robots do not shorten it)."""
    return 3 + 2 * objects + (rooms - 1) + 1 + objects


def load_household(rooms: int = 3, robots: int = 1, objects: int = 1):
    """``(domain, state, task)`` of a household, parsed."""
    from ...lang.files import load_domain, read_task
    from ...lang.parser import parse_state

    return (
        load_domain([DOMAIN]),
        parse_state(household_state(rooms, robots, objects), f"<household-{rooms}>"),
        read_task(household_task(objects), "<household task>"),
    )


def write_household(directory: str, rooms: int = 3, robots: int = 1, objects: int = 1) -> str:
    """Write ``household-R-rooms.state`` and ``.toml`` into ``directory``; the scenario's path."""
    base = os.path.join(directory, f"household-{rooms}-rooms-{robots}-robots-{objects}-books")
    with open(base + ".state", "w", encoding="utf-8") as handle:
        handle.write(household_state(rooms, robots, objects))
    with open(base + ".toml", "w", encoding="utf-8") as handle:
        handle.write(
            f'name = "{os.path.basename(base)}"\n'
            f'description = "Experiment 7\'s fetch task over {rooms} rooms (peisplan.cli.bench.households)."\n'
            f"domain = [{_toml_string(DOMAIN)}]\n"
            f"state = [{_toml_string(os.path.basename(base) + '.state')}]\n"
            f"task = {_toml_string(household_task(objects))}\n"
        )
    return base + ".toml"


def _toml_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _check(*, rooms: int, robots: int, objects: int) -> None:
    for name, value, least in (("rooms", rooms, 3), ("robots", robots, 1), ("objects", objects, 1)):
        if not isinstance(value, int) or isinstance(value, bool) or value < least:
            raise ValueError(f"a household has at least {least} {name}, got {value!r}")
