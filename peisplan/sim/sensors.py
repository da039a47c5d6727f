"""Sensor models: read-only queries of a world that return plain data with seeded noise.

Each function reads one sensor the spec says a robot or device carries (it raises WorldError
otherwise), draws noise from that carrier's own stream (``world.rng("<carrier>/<sensor>")``) and
returns a JSON-ready dict stamped with the simulated time. Detections are symbolic (line-of-sight
ray tests), not rendered images, which keeps sensing cheap enough for many queries per second.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import WorldError
from .geometry import rect_center, wrap
from .world import World

CAMERA_KINDS = ("camera", "stereocamera")


def _sensor(world: World, carrier: str, sensor: str) -> dict:
    spec = world.carrier(carrier)
    if sensor not in spec["sensors"]:
        raise WorldError(f"{carrier!r} carries no {sensor}")
    return spec["sensors"][sensor]


def _ranges(world: World, robot: str, params: dict, angles: np.ndarray, stream: str) -> list[float]:
    x, y, th = world.pose(robot)
    z, reach = params["height"], params["range"]
    headings = th + angles
    ends = np.stack([x + reach * np.cos(headings), y + reach * np.sin(headings), np.full(len(angles), z)], axis=1)
    hits = world.cast_rays([(x, y, z)] * len(angles), ends.tolist())
    fractions = np.array([h[2] for h in hits])
    hit = np.array([h[0] is not None for h in hits])
    noise = world.rng(stream).normal(0.0, params["noise"], len(angles)) if params["noise"] > 0 else 0.0
    ranges = np.where(hit, np.clip(fractions * reach + noise, 0.0, reach), reach)
    return [float(r) for r in ranges]


def laser(world: World, robot: str, *, stream: str | None = None) -> dict:
    """A planar scan over the field of view; beams that hit nothing read the maximum range. ``stream``
    names the noise stream (default ``<robot>/laser``): an observer that must not change what the
    run's own readings draw reads with a stream of its own."""
    params = _sensor(world, robot, "laser")
    fov = math.radians(params["fov"])
    full = params["fov"] >= 360.0
    angles = np.linspace(-fov / 2, fov / 2, params["beams"], endpoint=not full) if params["beams"] > 1 else np.zeros(1)
    return {
        "time": world.time,
        "angles": [float(a) for a in angles],
        "ranges": _ranges(world, robot, params, angles, stream or f"{robot}/laser"),
        "max_range": params["range"],
    }


def sonars(world: World, robot: str) -> dict:
    """A ring of single-beam range readings, beam 0 straight ahead, counter-clockwise."""
    params = _sensor(world, robot, "sonars")
    angles = np.arange(params["beams"]) * (2.0 * math.pi / params["beams"])
    angles = np.array([wrap(a) for a in angles])
    return {
        "time": world.time,
        "angles": [float(a) for a in angles],
        "ranges": _ranges(world, robot, params, angles, f"{robot}/sonars"),
        "max_range": params["range"],
    }


def bumpers(world: World, robot: str) -> dict:
    """Which bumper segments touch something (segment 0 ahead, counter-clockwise)."""
    params = _sensor(world, robot, "bumpers")
    n = params["segments"]
    x, y, th = world.pose(robot)
    contacts = [False] * n
    for bearing in world.contact_bearings(robot, params["margin"]):
        contacts[int(round(wrap(bearing - th) / (2.0 * math.pi / n))) % n] = True
    return {"time": world.time, "contacts": contacts, "angles": [float(wrap(i * 2.0 * math.pi / n)) for i in range(n)]}


def odometry(world: World, robot: str) -> dict:
    """Dead-reckoned pose (starting at the true start pose) and velocity; it drifts with travel."""
    _sensor(world, robot, "odometer")
    return {"time": world.time, **world.odometry_state(robot)}


def compass(world: World, robot: str) -> dict:
    """Heading in radians with a fixed bias and Gaussian noise (both given in degrees in the spec)."""
    params = _sensor(world, robot, "compass")
    _, _, th = world.pose(robot)
    noise = world.rng(f"{robot}/compass").normal(0.0, math.radians(params["noise"])) if params["noise"] > 0 else 0.0
    return {"time": world.time, "heading": wrap(th + math.radians(params["bias"]) + noise)}


def _eye(world: World, observer: str, params: dict) -> tuple[tuple[float, float, float], float]:
    if observer in world.robots():
        x, y, th = world.pose(observer)
        return (x, y, params["height"]), th
    device = world.carrier(observer)
    x, y, _ = world.position(observer)
    heading = math.radians(device["facing"]) if device["kind"] == "fridge" else 0.0
    return (x, y, params["height"]), heading


def _candidates(world: World, observer: str) -> list[tuple[str, str]]:
    """Everything a camera could report: robots, doors, objects, persons, devices with a body, places."""
    spec = world.spec
    out = [(r, "robot") for r in world.robots() if r != observer]
    out += [(d, "door") for d in sorted(spec["doors"])]
    out += [(o, "object") for o in world.objects() if world.holder_of(o) != observer]
    out += [(p, "person") for p in sorted(spec["persons"])]
    out += [
        (d, "device")
        for d, info in sorted(spec["devices"].items())
        if (info["kind"] == "fridge" or info.get("rect") is not None) and d != observer
    ]
    out += [(p, "place") for p in sorted(spec["places"]) if p not in spec["devices"]]
    return out


def _lit_for(world: World, name: str, kind: str) -> bool:
    if kind == "door":
        return any(world.is_lit(r) for r in world.spec["doors"][name]["between"])
    if kind == "place":
        return world.is_lit(world.spec["places"][name]["room"])
    return world.is_lit(world.room_of(name))


def camera(world: World, observer: str, sensor: str = "camera") -> dict:
    """Named things in the field of view and in line of sight, with bearing (rad) and range (m).

    Range is None below the sensor's ``min_range`` (the thesis's cameras measured distance only
    beyond 2 m). With ``needs_light`` nothing is seen unless both the observer's and the thing's
    room are lit. A stereo camera also gives the position in the observer's frame.
    """
    if sensor not in CAMERA_KINDS:
        raise WorldError(f"{sensor!r} is not a camera sensor")
    params = _sensor(world, observer, sensor)
    eye, heading = _eye(world, observer, params)
    rng = world.rng(f"{observer}/{sensor}")
    half_fov = math.radians(params["fov"]) / 2.0
    observer_room = world.room_at(eye[0], eye[1])
    seen = []
    if not params["needs_light"] or world.is_lit(observer_room):
        queries, meta = [], []
        for name, kind in _candidates(world, observer):
            tx, ty, _ = world.target_point(name, eye[2])
            dist = math.hypot(tx - eye[0], ty - eye[1])
            bearing = wrap(math.atan2(ty - eye[1], tx - eye[0]) - heading)
            if dist > params["range"] or (params["fov"] < 360.0 and abs(bearing) > half_fov):
                continue
            if params["needs_light"] and not _lit_for(world, name, kind):
                continue
            queries.append((observer, eye, name))
            meta.append((name, kind, dist, bearing))
        for (name, kind, dist, bearing), visible in zip(meta, world.lines_of_sight(queries)):
            if not visible:
                continue
            b = wrap(bearing + rng.normal(0.0, math.radians(params["bearing_noise"])))
            r = max(0.0, dist * (1.0 + rng.normal(0.0, params["noise"])))
            item = {"name": name, "kind": kind, "bearing": b, "range": None if dist < params["min_range"] else r}
            if sensor == "stereocamera":
                item["position"] = [r * math.cos(b), r * math.sin(b)]
            seen.append(item)
    return {"time": world.time, "sensor": sensor, "detections": seen}


def tracker(world: World, device: str) -> dict:
    """Ceiling tracker: poses of the robots and persons it sees in the rooms it covers.

    One ceiling camera per covered room, at the room's centre; with ``needs_light`` a dark room is
    not tracked. Anything outside those rooms, or hidden from the ceiling, is simply absent.
    """
    info = world.carrier(device)
    if info.get("kind") != "tracker":
        raise WorldError(f"{device!r} is not a tracker")
    rng = world.rng(f"{device}/tracker")
    tracks = []
    for room in info["rooms"]:
        if info["needs_light"] and not world.is_lit(room):
            continue
        cx, cy = rect_center(world.spec["rooms"][room]["rect"])
        eye = (cx, cy, info["height"])
        targets = [(r, "robot") for r in world.robots() if world.room_of(r) == room]
        targets += [(p, "person") for p in sorted(world.spec["persons"]) if world.spec["persons"][p]["room"] == room]
        visible = world.lines_of_sight([(device, eye, name) for name, _ in targets])
        for (name, kind), ok in zip(targets, visible):
            if not ok:
                continue
            if kind == "robot":
                x, y, th = world.pose(name)
            else:
                person = world.spec["persons"][name]
                x, y, th = person["at"][0], person["at"][1], math.radians(person["yaw"])
            tracks.append(
                {
                    "name": name,
                    "kind": kind,
                    "room": room,
                    "x": x + rng.normal(0.0, info["noise"]),
                    "y": y + rng.normal(0.0, info["noise"]),
                    "theta": wrap(th + rng.normal(0.0, math.radians(info["heading_noise"]))),
                }
            )
    return {"time": world.time, "tracks": tracks}


def nose(world: World, robot: str) -> dict:
    """Odour readings of objects near the nose while docked (inside a container only when it is open)."""
    params = _sensor(world, robot, "nose")
    readings = []
    if world.docked_at(robot) is not None:
        x, y, th = world.pose(robot)
        radius = world.spec["robots"][robot]["radius"]
        nx, ny = x + radius * math.cos(th), y + radius * math.sin(th)
        rng = world.rng(f"{robot}/nose")
        for obj in world.objects():
            odour = world.spec["objects"][obj]["odour"]
            container = world.container_of(obj)
            if odour is None or (container is not None and not world.is_open(container)):
                continue
            ox, oy, _ = world.position(obj)
            dist = math.hypot(ox - nx, oy - ny)
            if dist <= params["range"]:
                strength = max(0.0, 1.0 - dist / params["range"] + rng.normal(0.0, params["noise"]))
                readings.append({"object": obj, "odour": odour, "strength": strength})
    return {"time": world.time, "readings": readings}


def rfid(world: World, carrier: str) -> dict:
    """Tags in range: a fridge reads what is inside it; others read objects within range, outside closed containers."""
    params = _sensor(world, carrier, "rfid")
    x, y, _ = world.position(carrier)
    tags = []
    for obj in world.objects():
        container = world.container_of(obj)
        if carrier in world.spec["devices"] and world.spec["devices"][carrier]["kind"] == "fridge":
            found = container == carrier
        else:
            ox, oy, _ = world.position(obj)
            found = math.hypot(ox - x, oy - y) <= params["range"] and (container is None or world.is_open(container))
        if found:
            tags.append({"object": obj, "tag": dict(world.spec["objects"][obj]["tag"])})
    return {"time": world.time, "tags": tags}


def light(world: World, device: str) -> dict:
    """An ambient light sensor's reading of its own room."""
    params = _sensor(world, device, "light")
    room = world.room_of(device)
    if room is None:
        raise WorldError(f"{device!r} is in no room")
    noise = world.rng(f"{device}/light").normal(0.0, params["noise"]) if params["noise"] > 0 else 0.0
    level = max(0.0, world.light_level(room) + noise)
    return {"time": world.time, "room": room, "level": level, "lit": world.is_lit(room)}


READERS = {
    "laser": laser,
    "sonars": sonars,
    "bumpers": bumpers,
    "odometer": odometry,
    "compass": compass,
    "camera": camera,
    "stereocamera": lambda world, name: camera(world, name, "stereocamera"),
    "nose": nose,
    "rfid": rfid,
    "light": light,
}


def read(world: World, carrier: str, sensor: str) -> dict:
    """Read any carried sensor by name (the dispatch a world server exposes)."""
    if sensor == "tracker":
        return tracker(world, carrier)
    if sensor not in READERS:
        raise WorldError(f"unknown sensor {sensor!r}")
    return READERS[sensor](world, carrier)
