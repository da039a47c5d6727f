"""The world description: parsing, merging with a base apartment, validation and defaults.

A world spec is plain data (the ``[world]`` table of a scenario, see docs/world.md). Validation
returns a normalised copy with every default filled in, so the world, the planner-facing state
acquisition and a future world server all read the same fully explicit description. Every error is
a :class:`WorldSpecError` naming the offending key.
"""

from __future__ import annotations

import copy
import math
import re
from collections.abc import Callable
from typing import Any

import numpy as np

from .errors import WorldSpecError
from .geometry import (
    box_footprint,
    circle_footprint,
    door_frame,
    footprint_distance,
    fridge_door_pose,
    rect_center,
    rect_contains,
    room_at,
    wall_boxes,
)

NAME_RE = re.compile(r"^[a-z][a-z0-9_.-]*$")
KINDS = ("rooms", "doors", "places", "furniture", "devices", "objects", "persons", "robots")
DEVICE_KINDS = ("fridge", "lamp", "tracker", "charger", "peis")
CAMERA_SENSORS = ("camera", "stereocamera")

# Sensor parameters and defaults; ``height`` None means "derived from the carrier's height".
SENSOR_DEFAULTS: dict[str, dict[str, Any]] = {
    "laser": {"beams": 181, "fov": 180.0, "range": 8.0, "noise": 0.01, "height": None},
    "sonars": {"beams": 16, "range": 3.0, "noise": 0.02, "height": None},
    "bumpers": {"segments": 16, "margin": 0.01},
    "odometer": {"trans_noise": 0.02, "rot_noise": 0.02, "drift": 0.01},
    "compass": {"noise": 2.0, "bias": 0.0},
    "camera": {
        "fov": 60.0,
        "range": 5.0,
        "min_range": 0.0,
        "noise": 0.02,
        "bearing_noise": 1.0,
        "needs_light": True,
        "height": None,
    },
    "stereocamera": {
        "fov": 60.0,
        "range": 4.0,
        "min_range": 0.0,
        "noise": 0.03,
        "bearing_noise": 1.0,
        "needs_light": True,
        "height": None,
    },
    "nose": {"range": 0.8, "noise": 0.05},
    "rfid": {"range": 0.5},
    "light": {"noise": 0.0},
}
ACTUATOR_DEFAULTS: dict[str, dict[str, Any]] = {
    "wheels": {},
    "gripper": {"reach": 0.5},
    "manipulator": {"reach": 0.7},
}
WORLD_DEFAULTS: dict[str, Any] = {
    "name": "world",
    "wall_height": 2.4,
    "wall_thickness": 0.1,
    "at_tolerance": 0.4,
    "dock_tolerance": 0.1,
    "dock_heading_tolerance": 15.0,
    "light_threshold": 0.5,
    "at_room": False,
}
SIMULATION_DEFAULTS: dict[str, Any] = {"step": 0.05, "seed": 0, "max_time": 600.0}
MIN_STEP = 1e-4  # s: below it a run takes millions of steps per simulated minute
MAX_STEP = 1.0  # s: above it motion and sensing are meaningless
MAX_TIME = 86400.0  # s: one simulated day bounds every run
FRIDGE_WALL = 0.03  # cabinet wall and door thickness (m)


# --------------------------------------------------------------------------- scalar checks


def _fail(message: str, path: str) -> None:
    raise WorldSpecError(message, path)


def _table(value: Any, path: str) -> dict:
    """A table with None values dropped: TOML has no null, so None only marks a normalised default."""
    if not isinstance(value, dict):
        _fail(f"expected a table, got {type(value).__name__}", path)
    return {k: v for k, v in value.items() if v is not None}


def _known(table: dict, allowed: set[str] | dict, path: str) -> None:
    for key in table:
        if key not in allowed:
            _fail(f"unknown key (allowed: {', '.join(sorted(allowed))})", f"{path}.{key}")


def _number(value: Any, path: str, *, minimum: float | None = None, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        _fail(f"expected a number, got {value!r}", path)
    if not math.isfinite(value):
        _fail(f"numbers must be finite, got {value!r}", path)
    if positive and value <= 0:
        _fail(f"must be > 0, got {value!r}", path)
    if minimum is not None and value < minimum:
        _fail(f"must be >= {minimum}, got {value!r}", path)
    return float(value)


def _integer(value: Any, path: str, *, minimum: int = 0) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        _fail(f"expected an integer, got {value!r}", path)
    if value < minimum:
        _fail(f"must be >= {minimum}, got {value!r}", path)
    return int(value)


def _bool(value: Any, path: str) -> bool:
    if not isinstance(value, bool):
        _fail(f"expected true or false, got {value!r}", path)
    return value


def _string(value: Any, path: str) -> str:
    if not isinstance(value, str) or not value:
        _fail(f"expected a non-empty string, got {value!r}", path)
    return value


def _name(value: Any, path: str) -> str:
    if not isinstance(value, str) or not NAME_RE.match(value):
        _fail(f"expected a lower-case name (letters, digits, '-', '_', '.'), got {value!r}", path)
    return value


def _vector(value: Any, path: str, length: int) -> list[float]:
    if not isinstance(value, (list, tuple)) or len(value) != length:
        _fail(f"expected a list of {length} numbers, got {value!r}", path)
    return [_number(v, f"{path}[{i}]") for i, v in enumerate(value)]


def _rect(value: Any, path: str) -> list[float]:
    r = _vector(value, path, 4)
    if not (r[0] < r[2] and r[1] < r[3]):
        _fail("expected [xmin, ymin, xmax, ymax] with xmin < xmax and ymin < ymax", path)
    return r


def _color(value: Any, path: str) -> list[float]:
    if not isinstance(value, (list, tuple)) or len(value) not in (3, 4):
        _fail("expected [r, g, b] or [r, g, b, a] in 0..1", path)
    c = [_number(v, f"{path}[{i}]") for i, v in enumerate(value)]
    if any(not 0.0 <= v <= 1.0 for v in c):
        _fail("colour components must be in 0..1", path)
    return c + [1.0] * (4 - len(c))


def _names(value: Any, path: str) -> list[str]:
    if not isinstance(value, (list, tuple)):
        _fail("expected a list of names", path)
    return [_name(v, f"{path}[{i}]") for i, v in enumerate(value)]


# --------------------------------------------------------------------------- merging


def merge(base: dict, override: dict) -> dict:
    """Deep merge of plain tables: tables merge key by key, any other value replaces."""
    out = copy.deepcopy(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def load_world_spec(table: dict, *, path: str = "world") -> dict:
    """Resolve ``base`` and ``remove`` of a scenario's ``[world]`` table, then validate it."""
    table = _table(table, path)
    spec = {k: v for k, v in table.items() if k not in ("base", "remove")}
    if "base" in table:
        base = _string(table["base"], f"{path}.base")
        bases = _bases()
        if base not in bases:
            _fail(f"unknown base world {base!r} (known: {', '.join(sorted(bases))})", f"{path}.base")
        spec = merge(bases[base](), spec)
    if "remove" in table:
        removals = table["remove"]
        if not isinstance(removals, list):
            _fail("expected a list of 'kind.name' strings", f"{path}.remove")
        for i, item in enumerate(removals):
            where = f"{path}.remove[{i}]"
            kind, _, name = _string(item, where).partition(".")
            table_of_kind = spec.get(kind, {})
            if kind not in KINDS or not isinstance(table_of_kind, dict) or name not in table_of_kind:
                _fail(f"nothing to remove at {item!r}", where)
            del spec[kind][name]
    return validate_world(spec, path=path)


def _bases() -> dict[str, Callable[[], dict]]:
    from .peis_home import default_world

    return {"peis-home": default_world}


def parse_simulation(table: dict | None, *, path: str = "simulation") -> dict:
    """The ``[simulation]`` table: time step (s), noise seed and a cap on simulated time (s)."""
    table = _table(table if table is not None else {}, path)
    _known(table, SIMULATION_DEFAULTS, path)
    out = dict(SIMULATION_DEFAULTS)
    if "step" in table:
        out["step"] = _number(table["step"], f"{path}.step", positive=True)
        if out["step"] > MAX_STEP:
            _fail(f"a step above {MAX_STEP:g} s makes motion and sensing meaningless", f"{path}.step")
        if out["step"] < MIN_STEP:
            _fail(f"a step below {MIN_STEP:g} s is not simulated (at least {MIN_STEP:g} s)", f"{path}.step")
    if "seed" in table:
        out["seed"] = _integer(table["seed"], f"{path}.seed")
    if "max_time" in table:
        out["max_time"] = _number(table["max_time"], f"{path}.max_time", positive=True)
        if out["max_time"] > MAX_TIME:
            _fail(f"at most {MAX_TIME:g} s (one simulated day), got {out['max_time']:g}", f"{path}.max_time")
    return out


# --------------------------------------------------------------------------- validation


def validate_world(spec: dict, *, path: str = "world") -> dict:
    """Check a world spec and return a normalised deep copy with every default explicit."""
    spec = _table(spec, path)
    _known(spec, set(WORLD_DEFAULTS) | set(KINDS), path)
    out: dict[str, Any] = {}
    for key, default in WORLD_DEFAULTS.items():
        value = spec.get(key, default)
        where = f"{path}.{key}"
        if key == "name":
            out[key] = _string(value, where)
        elif key == "at_room":
            out[key] = _bool(value, where)
        else:
            out[key] = _number(value, where, positive=True)
    for kind in KINDS:
        table = _table(spec.get(kind, {}), f"{path}.{kind}")
        for name in table:
            _name(name, f"{path}.{kind}.{name}")
        out[kind] = {}
    if not spec.get("rooms"):
        _fail("a world needs at least one room", f"{path}.rooms")

    for name, room in spec.get("rooms", {}).items():
        out["rooms"][name] = _room(room, f"{path}.rooms.{name}")
    rects = {n: r["rect"] for n, r in out["rooms"].items()}
    _check_rooms_disjoint(rects, f"{path}.rooms")
    for name, door in spec.get("doors", {}).items():
        out["doors"][name] = _door(door, rects, f"{path}.doors.{name}")
    for name, place in spec.get("places", {}).items():
        out["places"][name] = _place(place, rects, f"{path}.places.{name}")
    for name, item in spec.get("furniture", {}).items():
        out["furniture"][name] = _furniture(item, rects, f"{path}.furniture.{name}")
    for name, device in spec.get("devices", {}).items():
        out["devices"][name] = _device(device, out, f"{path}.devices.{name}")
    for name, person in spec.get("persons", {}).items():
        out["persons"][name] = _person(person, out, f"{path}.persons.{name}")
    for name, robot in spec.get("robots", {}).items():
        out["robots"][name] = _robot(robot, rects, f"{path}.robots.{name}")
    for name, obj in spec.get("objects", {}).items():
        out["objects"][name] = _object(obj, out, f"{path}.objects.{name}")
    _check_names_and_references(out, path)
    _check_start_clear(out, path)
    return out


def _room(room: Any, path: str) -> dict:
    room = _table(room, path)
    _known(room, {"rect", "ambient"}, path)
    if "rect" not in room:
        _fail("missing key 'rect'", f"{path}.rect")
    return {
        "rect": _rect(room["rect"], f"{path}.rect"),
        "ambient": _number(room.get("ambient", 0.0), f"{path}.ambient", minimum=0.0),
    }


def _check_rooms_disjoint(rects: dict[str, list[float]], path: str) -> None:
    names = sorted(rects)
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            ra, rb = rects[a], rects[b]
            if min(ra[2], rb[2]) - max(ra[0], rb[0]) > 1e-6 and min(ra[3], rb[3]) - max(ra[1], rb[1]) > 1e-6:
                _fail(f"overlaps room {a!r}", f"{path}.{b}.rect")


def _door(door: Any, rects: dict, path: str) -> dict:
    door = _table(door, path)
    _known(door, {"between", "at", "width", "blocked"}, path)
    for key in ("between", "at"):
        if key not in door:
            _fail(f"missing key {key!r}", f"{path}.{key}")
    between = _names(door["between"], f"{path}.between")
    if len(between) != 2 or between[0] == between[1]:
        _fail("expected two different room names", f"{path}.between")
    for i, room in enumerate(between):
        if room not in rects:
            _fail(f"unknown room {room!r}", f"{path}.between[{i}]")
    out = {
        "between": between,
        "at": _vector(door["at"], f"{path}.at", 2),
        "width": _number(door.get("width", 0.8), f"{path}.width", positive=True),
        "blocked": _bool(door.get("blocked", False), f"{path}.blocked"),
    }
    if door_frame(out, rects) is None:
        _fail(
            f"not on a wall shared by {between[0]!r} and {between[1]!r} (or the gap does not fit on it)", f"{path}.at"
        )
    return out


def _pose(value: Any, path: str) -> list[float]:
    return _vector(value, path, 3)


def _room_of(point: list[float], rects: dict, path: str, given: Any = None, given_path: str = "") -> str:
    found = room_at(rects, point[0], point[1])
    if found is None:
        _fail(f"({point[0]}, {point[1]}) is in no room", path)
    if given is not None:
        name = _name(given, given_path)
        if name not in rects:
            _fail(f"unknown room {name!r}", given_path)
        if not rect_contains(rects[name], point[0], point[1]):
            _fail(f"position is not inside room {name!r}", path)
        return name
    return found


def _place(place: Any, rects: dict, path: str) -> dict:
    place = _table(place, path)
    _known(place, {"pose", "room", "dockable", "approach", "radius"}, path)
    if "pose" not in place:
        _fail("missing key 'pose'", f"{path}.pose")
    pose = _pose(place["pose"], f"{path}.pose")
    return {
        "pose": pose,
        "room": _room_of(pose, rects, f"{path}.pose", place.get("room"), f"{path}.room"),
        "dockable": _bool(place.get("dockable", False), f"{path}.dockable"),
        "approach": _number(place.get("approach", 0.6), f"{path}.approach", positive=True),
        "radius": (None if place.get("radius") is None else _number(place["radius"], f"{path}.radius", positive=True)),
    }


def _furniture(item: Any, rects: dict, path: str) -> dict:
    item = _table(item, path)
    _known(item, {"rect", "height", "color", "room"}, path)
    if "rect" not in item:
        _fail("missing key 'rect'", f"{path}.rect")
    rect = _rect(item["rect"], f"{path}.rect")
    cx, cy = rect_center(rect)
    return {
        "rect": rect,
        "room": _room_of([cx, cy], rects, f"{path}.rect", item.get("room"), f"{path}.room"),
        "height": _number(item.get("height", 0.5), f"{path}.height", positive=True),
        "color": _color(item.get("color", [0.55, 0.4, 0.25]), f"{path}.color"),
    }


def _sensors(value: Any, path: str) -> dict:
    value = _table(value, path)
    out = {}
    for name, params in value.items():
        where = f"{path}.{name}"
        if name not in SENSOR_DEFAULTS:
            _fail(f"unknown sensor (known: {', '.join(sorted(SENSOR_DEFAULTS))})", where)
        params = _table(params, where)
        defaults = SENSOR_DEFAULTS[name]
        _known(params, defaults, where)
        merged = dict(defaults)
        for key in defaults:
            if key not in params:
                continue
            p = f"{where}.{key}"
            if key in ("beams", "segments"):
                merged[key] = _integer(params[key], p, minimum=1)
            elif key == "needs_light":
                merged[key] = _bool(params[key], p)
            elif key in ("fov", "range", "height"):
                merged[key] = _number(params[key], p, positive=True)
            else:
                merged[key] = _number(params[key], p, minimum=0.0 if key != "bias" else None)
        if name in CAMERA_SENSORS or name == "laser":
            if merged["fov"] > 360.0:
                _fail("field of view is at most 360 degrees", f"{where}.fov")
        out[name] = merged
    return out


def _actuators(value: Any, path: str) -> dict:
    value = _table(value, path)
    out = {}
    for name, params in value.items():
        where = f"{path}.{name}"
        if name not in ACTUATOR_DEFAULTS:
            _fail(f"unknown actuator (known: {', '.join(sorted(ACTUATOR_DEFAULTS))})", where)
        params = _table(params, where)
        _known(params, ACTUATOR_DEFAULTS[name], where)
        merged = dict(ACTUATOR_DEFAULTS[name])
        for key in params:
            merged[key] = _number(params[key], f"{where}.{key}", positive=True)
        out[name] = merged
    return out


def _functionalities(value: Any, path: str) -> dict:
    value = _table(value, path)
    out = {}
    for fid, entry in value.items():
        where = f"{path}.{fid}"
        _name(fid, where)
        if isinstance(entry, str):
            entry = {"type": entry}
        entry = _table(entry, where)
        _known(entry, {"type", "cost", "active", "units", "free", "fail_rate"}, where)
        if "type" not in entry:
            _fail("missing key 'type'", f"{where}.type")
        units = _integer(entry.get("units", 1), f"{where}.units", minimum=1)
        free = _integer(entry.get("free", units), f"{where}.free")
        if free > units:
            _fail(f"more units free ({free}) than there are ({units})", f"{where}.free")
        out[fid] = {
            "type": _name(entry["type"], f"{where}.type"),
            "cost": None if "cost" not in entry else _number(entry["cost"], f"{where}.cost", minimum=0.0),
            "active": _bool(entry.get("active", True), f"{where}.active"),
            "units": units,
            "free": free,
            "fail_rate": _number(entry.get("fail_rate", 0.0), f"{where}.fail_rate", minimum=0.0),
        }
    return out


def _fill_heights(sensors: dict, carrier_height: float) -> None:
    """Mount sensors at a fraction of the carrier's height unless the spec says otherwise."""
    for name, params in sensors.items():
        if "height" in params and params["height"] is None:
            fraction = 0.9 if name in CAMERA_SENSORS else 0.6
            params["height"] = round(carrier_height * fraction, 6)


DEVICE_KEYS = {
    "common": {"kind", "place", "room", "sensors", "actuators", "functionalities", "color"},
    "fridge": {"at", "facing", "size", "door_speed", "open", "open_angle", "hinge"},
    "lamp": {"on", "intensity", "at"},
    "tracker": {"rooms", "needs_light", "noise", "heading_noise", "height"},
    "charger": {"rect", "height"},
    "peis": {"rect", "height"},
}


def _device(device: Any, world: dict, path: str) -> dict:
    device = _table(device, path)
    kind = _string(device.get("kind", "peis"), f"{path}.kind")
    if kind not in DEVICE_KINDS:
        _fail(f"unknown device kind (known: {', '.join(DEVICE_KINDS)})", f"{path}.kind")
    _known(device, DEVICE_KEYS["common"] | DEVICE_KEYS[kind], path)
    rects = {n: r["rect"] for n, r in world["rooms"].items()}
    out: dict[str, Any] = {
        "kind": kind,
        "place": None,
        "room": None,
        "sensors": _sensors(device.get("sensors", {}), f"{path}.sensors"),
        "actuators": _actuators(device.get("actuators", {}), f"{path}.actuators"),
        "functionalities": _functionalities(device.get("functionalities", {}), f"{path}.functionalities"),
        "color": _color(device.get("color", [0.85, 0.85, 0.9]), f"{path}.color"),
    }
    if "place" in device:
        place = _name(device["place"], f"{path}.place")
        if place not in world["places"]:
            _fail(f"unknown place {place!r}", f"{path}.place")
        out["place"] = place
        out["room"] = world["places"][place]["room"]
    if "room" in device:
        room = _name(device["room"], f"{path}.room")
        if room not in rects:
            _fail(f"unknown room {room!r}", f"{path}.room")
        if out["room"] not in (None, room):
            _fail(f"room disagrees with place {out['place']!r} (in {out['room']!r})", f"{path}.room")
        out["room"] = room
    if kind == "fridge":
        if "at" not in device:
            _fail("missing key 'at'", f"{path}.at")
        out["at"] = _vector(device["at"], f"{path}.at", 2)
        out["room"] = _room_of(out["at"], rects, f"{path}.at", out["room"], f"{path}.room")
        out["facing"] = _number(device.get("facing", 0.0), f"{path}.facing")
        out["size"] = _vector(device.get("size", [0.51, 0.53, 0.81]), f"{path}.size", 3)
        if min(out["size"]) <= 4 * FRIDGE_WALL:
            _fail(f"each side must exceed {4 * FRIDGE_WALL} m", f"{path}.size")
        out["door_speed"] = _number(device.get("door_speed", 45.0), f"{path}.door_speed", positive=True)
        out["open"] = _bool(device.get("open", False), f"{path}.open")
        out["open_angle"] = _number(device.get("open_angle", 110.0), f"{path}.open_angle", positive=True)
        if out["open_angle"] > 180.0:
            _fail("at most 180 degrees", f"{path}.open_angle")
        out["hinge"] = device.get("hinge", "right")
        if out["hinge"] not in ("left", "right"):
            _fail("expected 'left' or 'right'", f"{path}.hinge")
    elif kind == "lamp":
        if out["room"] is None:
            _fail("a lamp needs the room it lights", f"{path}.room")
        out["on"] = _bool(device.get("on", True), f"{path}.on")
        out["intensity"] = _number(device.get("intensity", 1.0), f"{path}.intensity", minimum=0.0)
        at = device.get("at", list(rect_center(rects[out["room"]])))
        out["at"] = _vector(at, f"{path}.at", 2)
        if not rect_contains(rects[out["room"]], *out["at"]):
            _fail(f"lamp is not inside room {out['room']!r}", f"{path}.at")
    elif kind == "tracker":
        if "rooms" not in device:
            _fail("missing key 'rooms' (the rooms the ceiling cameras cover)", f"{path}.rooms")
        out["rooms"] = _names(device["rooms"], f"{path}.rooms")
        for i, room in enumerate(out["rooms"]):
            if room not in rects:
                _fail(f"unknown room {room!r}", f"{path}.rooms[{i}]")
        out["needs_light"] = _bool(device.get("needs_light", True), f"{path}.needs_light")
        out["noise"] = _number(device.get("noise", 0.03), f"{path}.noise", minimum=0.0)
        out["heading_noise"] = _number(device.get("heading_noise", 3.0), f"{path}.heading_noise", minimum=0.0)
        out["height"] = _number(device.get("height", world["wall_height"] - 0.1), f"{path}.height", positive=True)
    else:
        out["rect"] = None if "rect" not in device else _rect(device["rect"], f"{path}.rect")
        out["height"] = _number(device.get("height", 0.3), f"{path}.height", positive=True)
        if out["rect"] is not None:
            out["room"] = _room_of(list(rect_center(out["rect"])), rects, f"{path}.rect", out["room"], f"{path}.room")
    if out["sensors"] and out["room"] is None:
        _fail("a device with sensors needs a location (place, room or rect)", f"{path}.sensors")
    _fill_heights(out["sensors"], out["size"][2] if kind == "fridge" else out.get("height", 1.0))
    return out


def _person(person: Any, world: dict, path: str) -> dict:
    person = _table(person, path)
    _known(person, {"at", "yaw", "radius", "height", "place", "color", "room"}, path)
    if "at" not in person:
        _fail("missing key 'at'", f"{path}.at")
    at = _vector(person["at"], f"{path}.at", 2)
    rects = {n: r["rect"] for n, r in world["rooms"].items()}
    out = {
        "at": at,
        "room": _room_of(at, rects, f"{path}.at", person.get("room"), f"{path}.room"),
        "yaw": _number(person.get("yaw", 0.0), f"{path}.yaw"),
        "radius": _number(person.get("radius", 0.25), f"{path}.radius", positive=True),
        "height": _number(person.get("height", 1.2), f"{path}.height", positive=True),
        "place": None,
        "color": _color(person.get("color", [0.9, 0.7, 0.55]), f"{path}.color"),
    }
    if "place" in person:
        place = _name(person["place"], f"{path}.place")
        if place not in world["places"]:
            _fail(f"unknown place {place!r}", f"{path}.place")
        out["place"] = place
    return out


def _robot(robot: Any, rects: dict, path: str) -> dict:
    robot = _table(robot, path)
    _known(
        robot,
        {"pose", "radius", "height", "max_speed", "max_turn", "color", "sensors", "actuators", "functionalities"},
        path,
    )
    if "pose" not in robot:
        _fail("missing key 'pose'", f"{path}.pose")
    pose = _pose(robot["pose"], f"{path}.pose")
    _room_of(pose, rects, f"{path}.pose")
    out = {
        "pose": pose,
        "radius": _number(robot.get("radius", 0.2), f"{path}.radius", positive=True),
        "height": _number(robot.get("height", 0.3), f"{path}.height", positive=True),
        "max_speed": _number(robot.get("max_speed", 0.3), f"{path}.max_speed", positive=True),
        "max_turn": _number(robot.get("max_turn", 90.0), f"{path}.max_turn", positive=True),
        "color": _color(robot.get("color", [0.2, 0.3, 0.8]), f"{path}.color"),
        "sensors": _sensors(robot.get("sensors", {}), f"{path}.sensors"),
        "actuators": _actuators(robot.get("actuators", {"wheels": {}}), f"{path}.actuators"),
        "functionalities": _functionalities(robot.get("functionalities", {}), f"{path}.functionalities"),
    }
    out["actuators"].setdefault("wheels", {})
    _fill_heights(out["sensors"], out["height"])
    return out


def _object(obj: Any, world: dict, path: str) -> dict:
    obj = _table(obj, path)
    _known(obj, {"at", "on", "inside", "held_by", "size", "odour", "tag", "color"}, path)
    where = [k for k in ("at", "inside", "held_by") if k in obj]
    if len(where) != 1:
        _fail("give exactly one of 'at' (with optional 'on'), 'inside' or 'held_by'", path)
    out: dict[str, Any] = {
        "at": None,
        "on": None,
        "inside": None,
        "held_by": None,
        "size": _vector(obj.get("size", [0.08, 0.08, 0.2]), f"{path}.size", 3),
        "odour": None if "odour" not in obj else _name(obj["odour"], f"{path}.odour"),
        "tag": {},
        "color": _color(obj.get("color", [0.95, 0.95, 0.95]), f"{path}.color"),
    }
    if min(out["size"]) <= 0:
        _fail("sizes must be > 0", f"{path}.size")
    for key, value in _table(obj.get("tag", {}), f"{path}.tag").items():
        if isinstance(value, bool) or not isinstance(value, (str, int, float)):
            _fail("tag values are strings or numbers", f"{path}.tag.{key}")
        out["tag"][key] = value
    rects = {n: r["rect"] for n, r in world["rooms"].items()}
    if "on" in obj and "at" not in obj:
        _fail("'on' needs 'at' (or omit 'on' and use 'at' alone)", f"{path}.on")
    if "at" in obj:
        at = obj["at"]
        if not isinstance(at, (list, tuple)) or len(at) not in (2, 3):
            _fail(f"expected [x, y] or [x, y, z], got {at!r}", f"{path}.at")
        at3 = _vector(at, f"{path}.at", len(at)) + ([0.0] if len(at) == 2 else [])
        _room_of(at3, rects, f"{path}.at")
        base = 0.0
        if "on" in obj:
            on = _name(obj["on"], f"{path}.on")
            if on not in world["furniture"]:
                _fail(f"unknown furniture {on!r}", f"{path}.on")
            if not rect_contains(world["furniture"][on]["rect"], at3[0], at3[1]):
                _fail(f"position is not above furniture {on!r}", f"{path}.at")
            out["on"] = on
            base = world["furniture"][on]["height"]
        if len(at) == 2:
            at3[2] = base + out["size"][2] / 2.0
        out["at"] = at3
    elif "inside" in obj:
        inside = _name(obj["inside"], f"{path}.inside")
        if world["devices"].get(inside, {}).get("kind") != "fridge":
            _fail(f"{inside!r} is not a fridge", f"{path}.inside")
        fridge = world["devices"][inside]
        if out["size"][2] > fridge["size"][2] - 2 * FRIDGE_WALL:
            _fail(f"too tall for fridge {inside!r}", f"{path}.size")
        out["inside"] = inside
    else:
        out["held_by"] = _name(obj["held_by"], f"{path}.held_by")
    return out


def _check_names_and_references(world: dict, path: str) -> None:
    """One namespace for rooms, doors, robots, devices, objects and persons (they share facts); holders exist."""
    seen: dict[str, str] = {}
    for kind in ("rooms", "doors", "robots", "devices", "objects", "persons"):
        for name in world[kind]:
            if name in seen:
                _fail(f"name already used by {seen[name]}", f"{path}.{kind}.{name}")
            seen[name] = kind
    holders = set(world["robots"]) | set(world["devices"]) | set(world["persons"])
    for name, obj in world["objects"].items():
        if obj["held_by"] is not None and obj["held_by"] not in holders:
            _fail(f"unknown holder {obj['held_by']!r}", f"{path}.objects.{name}.held_by")
    for name, person in world["persons"].items():
        if person["place"] is not None and world["places"][person["place"]]["room"] != person["room"]:
            _fail(f"place {person['place']!r} is not in the person's room", f"{path}.persons.{name}.place")


def static_footprints(world: dict, *, include_persons: bool = True) -> list[dict]:
    """2-D footprints of everything fixed: walls, furniture, device bodies and (optionally) persons."""
    rooms = {n: r["rect"] for n, r in world["rooms"].items()}
    fps = [box_footprint(w["center"], w["size"]) for w in wall_boxes(rooms, world["doors"], world["wall_thickness"])]
    for item in world["furniture"].values():
        x0, y0, x1, y1 = item["rect"]
        fps.append(box_footprint(((x0 + x1) / 2, (y0 + y1) / 2), (x1 - x0, y1 - y0)))
    for device in world["devices"].values():
        if device["kind"] == "fridge":
            # The cabinet, and the door where it rests when open: paths keep clear of it either way.
            fps.append(box_footprint(device["at"], device["size"][:2], math.radians(device["facing"])))
            x, y, yaw = fridge_door_pose(device, device["open_angle"], FRIDGE_WALL)
            fps.append(box_footprint((x, y), (FRIDGE_WALL, device["size"][0]), yaw))
        elif device.get("rect") is not None:
            x0, y0, x1, y1 = device["rect"]
            fps.append(box_footprint(((x0 + x1) / 2, (y0 + y1) / 2), (x1 - x0, y1 - y0)))
    if include_persons:
        for person in world["persons"].values():
            fps.append(circle_footprint(person["at"], person["radius"]))
    return fps


def _check_start_clear(world: dict, path: str) -> None:
    """Robots must start clear of walls, furniture, devices, persons and each other."""
    fps = static_footprints(world)
    names = sorted(world["robots"])
    for i, name in enumerate(names):
        robot = world["robots"][name]
        point = np.array([robot["pose"][:2]])
        for fp in fps:
            if footprint_distance(point, fp)[0] < robot["radius"] - 1e-6:
                _fail("robot starts overlapping a wall, furniture, device or person", f"{path}.robots.{name}.pose")
        for other in names[:i]:
            o = world["robots"][other]
            if math.dist(robot["pose"][:2], o["pose"][:2]) < robot["radius"] + o["radius"] - 1e-6:
                _fail(f"robot starts overlapping robot {other!r}", f"{path}.robots.{name}.pose")
