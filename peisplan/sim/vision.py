"""The vision system of a camera (thesis 7.2.2): what it extracts from the simulator's camera image.

Colour-marked door posts and robots, colour segmentation: the simulator's detections (name, kind,
bearing, range) plus, for things whose shape shows their orientation (door frames, the fridge's
edges, marked robots), that orientation relative to the camera, and the colour of objects. It is
a reading of the world, computed where the world runs (in-process, or in the world server).
"""

from __future__ import annotations

import math

from . import sensors as sim
from .geometry import door_frame, wrap

VISION_ORIENTATION_NOISE = math.radians(2.0)


def camera_heading(world, carrier: str) -> float:
    """Where a camera looks: a robot's heading; a fridge's front; other devices east (the sim's rule)."""
    if carrier in world.robots():
        return world.pose(carrier)[2]
    device = world.carrier(carrier)
    return math.radians(device["facing"]) if device.get("kind") == "fridge" else 0.0


def door_normal(spec: dict, door: str) -> float:
    """World direction of a door's normal, from its first room to its second."""
    rects = {n: r["rect"] for n, r in spec["rooms"].items()}
    nx, ny = door_frame(spec["doors"][door], rects)["normal"]
    return math.atan2(ny, nx)


def camera_image(world, carrier: str) -> dict:
    """The vision system's reading of the carrier's camera (or stereo camera)."""
    spec = world.carrier(carrier)
    sensor = "camera" if "camera" in spec["sensors"] else "stereocamera"
    reading = sim.camera(world, carrier, sensor)
    heading = camera_heading(world, carrier)
    rng = world.rng(f"{carrier}/{sensor}-vision")
    detections = []
    for d in reading["detections"]:
        item = dict(d)
        kind, name = d["kind"], d["name"]
        orientation = None
        if kind == "door":
            orientation = door_normal(world.spec, name)
        elif kind == "device" and world.spec["devices"][name]["kind"] == "fridge":
            orientation = math.radians(world.spec["devices"][name]["facing"])
        elif kind == "robot":
            orientation = world.pose(name)[2]
        if orientation is not None:
            item["orientation"] = wrap(orientation - heading + rng.normal(0.0, VISION_ORIENTATION_NOISE))
        if kind in ("object", "robot"):
            table = world.spec["objects"] if kind == "object" else world.spec["robots"]
            item["color"] = list(table[name]["color"][:3])
        detections.append(item)
    return {"time": reading["time"], "detections": detections}
