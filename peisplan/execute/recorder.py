"""The record of one execution: events kept in memory and, when a trace is written, the MCAP file.

Everything is stamped with simulated time, so two runs with the same scenario, seed and step
record the same events. The scene (walls, furniture, devices, persons, objects, robot bodies)
goes to ``/scene`` in Foxglove's schema, complete in every message so that a viewer that seeks
shows all of it; robot poses go to ``/tf``, progress lines to ``/log``.
"""

from __future__ import annotations

import math
from typing import Any

from ..trace import scene as fx

POSE_PERIOD = 0.2  # s between /tf samples
SCENE_PERIOD = 1.0  # s between complete scene snapshots (one in every period of simulated time)
SAMPLE_PERIOD = 1.0  # s between samples of one channel


def _rounded(value: Any, digits: int = 4) -> Any:
    """JSON data with floats rounded, so samples stay small and print stably."""
    if isinstance(value, float):
        return 0.0 if value == 0 else round(value, digits)
    if isinstance(value, dict):
        return {k: _rounded(v, digits) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_rounded(v, digits) for v in value]
    return value


class Recorder:
    """Events, activity, channel samples, poses, scene and log of one run (see docs/traces.md)."""

    def __init__(self, writer=None, *, progress=None) -> None:
        self.writer = writer
        self.progress = progress
        self.observers: list = []  # also told every event and world step: objects with event() and world()
        self.events: list[dict] = []
        self.messages = 0
        self._next_pose = 0.0
        self._next_scene = 0.0

    # -- events and activity ----------------------------------------------------------------

    def event(self, t: float, event_type: str, /, **fields: Any) -> None:
        fields = _rounded(fields)
        self.events.append({"t": t, "type": event_type, **fields})
        if self.writer is not None:
            self.writer.event(t, event_type, **fields)
            self.messages += 1
        if self.progress is not None:
            self.progress.event(t, event_type, fields)
        for observer in self.observers:
            observer.event(t, event_type, fields)

    def activity(self, t: float, *, device: str, ftype: str, fid: str, status: str, label: str, actions) -> None:
        if self.writer is not None:
            self.writer.functionality(
                t, device=device, type=ftype, id=fid, status=status, label=label, actions=list(actions)
            )
            self.messages += 1

    def channel_sample(self, t: float, *, source: str, target: str, desc: str, dom: str, value: Any) -> None:
        if self.writer is not None:
            self.writer.channel_sample(t, source=source, target=target, desc=desc, dom=dom, value=_rounded(value, 3))
            self.messages += 1

    def log(self, t: float, message: str, level: str = "info") -> None:
        if self.writer is not None:
            self.writer.log(t, message, level=level)
            self.messages += 1

    # -- the world ---------------------------------------------------------------------------

    def world(self, t: float, world) -> None:
        """Robot poses every POSE_PERIOD; the complete scene once in every SCENE_PERIOD of simulated time."""
        for observer in self.observers:
            observer.world(t, world)
        if self.writer is None:
            return
        if t + 1e-9 >= self._next_pose:
            self._next_pose = t + POSE_PERIOD
            for robot in world.robots():
                x, y, th = world.pose(robot)
                z = 0.0
                self.writer.pose(t, robot, (x, y, z), fx.yaw_quaternion(th))
                self.messages += 1
        if t + 1e-9 >= self._next_scene:
            self._next_scene = (math.floor(t / SCENE_PERIOD + 1e-9) + 1) * SCENE_PERIOD
            self.writer.scene_snapshot(t, scene_entities(world).values())
            self.messages += 1


def scene_entities(world) -> dict[str, dict]:
    """The world's primitives grouped into Foxglove scene entities by what they belong to."""
    groups: dict[str, dict[str, list]] = {}
    for body in world.scene():
        kind, name = body["kind"], body["name"]
        color = list(body["color"]) + [1.0] * (4 - len(body["color"]))
        size = body["size"]
        if kind == "robot":
            key = f"robot/{name}"
            x, y, z = 0.0, 0.0, size[2] / 2
            prims = groups.setdefault(key, {"cylinders": [], "texts": []})
            prims["cylinders"].append(fx.cylinder((x, y, z), size[0], size[2], color))
            prims["texts"].append(fx.text((0.0, 0.0, size[2] + 0.2), name))
            continue
        key = "walls" if kind == "wall" else f"{kind}/{name}"
        prims = groups.setdefault(key, {"cubes": [], "cylinders": [], "spheres": [], "texts": []})
        orientation = fx.yaw_quaternion(body["yaw"])
        if body["shape"] == "box":
            prims["cubes"].append(fx.cube(body["position"], size, color, orientation))
        elif body["shape"] == "cylinder":
            prims["cylinders"].append(fx.cylinder(body["position"], size[0], size[2], color, orientation))
        else:
            prims["spheres"].append(
                {"pose": fx.pose(body["position"], orientation), "size": fx.vector(size), "color": fx.color(color)}
            )
        if kind in ("device", "person", "furniture") and not prims["texts"]:
            x, y, z = body["position"]
            prims["texts"].append(fx.text((x, y, z + size[2] / 2 + 0.25), name, font_size=0.18))
    spec = world.spec
    for room, info in sorted(spec["rooms"].items()):
        x0, y0, x1, y1 = info["rect"]
        groups[f"room/{room}"] = {
            "texts": [fx.text(((x0 + x1) / 2, (y0 + y1) / 2, 0.05), room, (0.6, 0.6, 0.6, 1.0), 0.3)]
        }
    out = {}
    for key, prims in sorted(groups.items()):
        if key.startswith("robot/"):
            robot = key.split("/", 1)[1]
            out[key] = fx.entity(key, frame_id=robot, frame_locked=True, **prims)
        else:
            out[key] = fx.entity(key, **prims)
    return _rounded(out, 4)
