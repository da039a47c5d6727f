"""Processing functionalities: what is computed from sensor data on the channels.

Trackers and measurers fail when what they must see stays out of view (a dark room, a robot that
left the Tracker's rooms): that is how the thesis's functionalities "detect their own failure"
(Section 4.9.4) — Experiment 6's object-tracker in the dark, Experiment 7's Tracker in the
bedroom.
"""

from __future__ import annotations

import math

from ...sim.geometry import wrap
from ...sim.vision import camera_heading, door_normal
from ..runtime import implements
from .poses import bearing_to, compose, distance_to, inverse, polar, relative
from .simulated import Simulated

COLORS = {
    "red": (0.8, 0.1, 0.1),
    "green": (0.1, 0.7, 0.2),
    "blue": (0.1, 0.2, 0.8),
    "yellow": (0.9, 0.85, 0.1),
    "orange": (0.95, 0.5, 0.1),
    "white": (0.95, 0.95, 0.95),
    "black": (0.05, 0.05, 0.05),
    "grey": (0.5, 0.5, 0.5),
    "brown": (0.5, 0.3, 0.15),
}


def color_name(rgb) -> str:
    """The nearest basic colour name (what a colour-segmenting vision system reports)."""
    return min(COLORS, key=lambda n: sum((a - b) ** 2 for a, b in zip(COLORS[n], rgb)))


def detection(image, name: str, *, need_range: bool = True):
    """The detection of ``name`` in an image (a list of detections), if any."""
    for d in image or ():
        if d["name"] == name and (d["range"] is not None or not need_range):
            return d
    return None


class _Watching(Simulated):
    """Fails when its target is not found within ``grace`` s of starting, or is lost for ``lost`` s."""

    grace = 6.0
    lost = 1.5
    not_found, gone = "cannot see {}", "lost sight of {}"

    def on_start(self) -> None:
        self.last_seen = None

    def seen(self, ok: bool, what: str) -> None:
        if ok:
            self.last_seen = self.now
        elif self.last_seen is None:
            if self.now - self.started_at > self.grace:
                self.fail(self.not_found.format(what) + f" ({self.grace:g} s)")
        elif self.now - self.last_seen > self.lost:
            self.fail(self.gone.format(what) + f" ({self.lost:g} s)")


@implements("object-tracker")
class ObjectTracker(_Watching):
    """Pose of ``?obj`` in the image: relative to the robot, or global when the robot is docked (its
    own pose is then the dock's, known from the map — Astrid at the charger, Experiment 5)."""

    def step(self) -> None:
        obj, frame = self.params[0], self.params[1]
        d = detection(self.get(self.port_in("image", self.device)), obj)
        self.seen(d is not None, obj)
        if d is None:
            return
        rel = polar(d["range"], d["bearing"], d.get("orientation"))
        if frame == self.device:
            self.put(self.port_out("pose", frame, obj), rel)
            return
        place = self.world.docked_at(self.device)
        if place is None:
            self.fail(f"{self.device} is not docked, so its own pose is unknown")
            return
        x, y, yaw = self.world.spec["places"][place]["pose"]
        self.put(self.port_out("pose", frame, obj), compose([x, y, math.radians(yaw)], rel))


@implements("tracking-system")
class TrackingSystem(_Watching):
    """The Tracker's tracking system: the global pose of ``?r`` while a ceiling camera sees it."""

    grace = 3.0
    lost = 1.0
    not_found, gone = "no track of {}", "lost track of {}"

    def step(self) -> None:
        target = self.params[0]
        tracks = self.get(self.inputs[0]) or ()
        track = next((t for t in tracks if t["name"] == target), None)
        self.seen(track is not None, target)
        if track is not None:
            self.put(self.port_out("pose", "world", target), [track["x"], track["y"], track["theta"]])


@implements("measure-door")
class MeasureDoor(_Watching):
    """Position and orientation of door ``?d`` relative to the robot, from the door posts in the image.
    A door does not move: while something passes through it and hides it (the robot being guided),
    the last measurement stands for up to ``lost`` seconds."""

    lost = 6.0

    def on_start(self) -> None:
        super().on_start()
        self.last = None

    def step(self) -> None:
        door = self.params[0]
        d = detection(self.get(self.inputs[0]), door)
        self.seen(d is not None, f"{door} at a measurable distance")
        if d is not None:
            self.last = (polar(d["range"], d["bearing"])[:2], d["orientation"])
        if self.last is not None and self.status == "running":
            self.put(self.port_out("pos", self.device, door), self.last[0])
            self.put(self.port_out("orient", self.device, door), self.last[1])


@implements("measure-robot-pos")
class MeasureRobotPos(_Watching):
    """Position of robot ``?tgt`` relative to the robot, from the image."""

    def step(self) -> None:
        target = self.params[0]
        d = detection(self.get(self.inputs[0]), target)
        self.seen(d is not None, f"{target} at a measurable distance")
        if d is not None:
            self.put(self.port_out("pos", self.device, target), polar(d["range"], d["bearing"])[:2])


@implements("measure-bearing")
class MeasureBearing(_Watching):
    """Bearing to robot ``?tgt`` in the image (no range needed: the robots face each other)."""

    def step(self) -> None:
        target = self.params[0]
        d = detection(self.get(self.inputs[0]), target, need_range=False)
        self.seen(d is not None, target)
        if d is not None:
            self.put(self.port_out("bearing", self.device, target), d["bearing"])


@implements("measure-robot-orient-compass")
class MeasureRobotOrientCompass(Simulated):
    """Orientation of ``?tgt`` relative to the robot: the difference of the two compass headings."""

    def step(self) -> None:
        target = self.params[0]
        mine, theirs = self.get(self.port_in("orient", self.device)), self.get(self.port_in("orient", target))
        if mine is not None and theirs is not None:
            self.put(self.port_out("orient", self.device, target), wrap(theirs - mine))


@implements("measure-robot-orient-camera")
class MeasureRobotOrientCamera(Simulated):
    """Orientation of ``?tgt`` from the mutual bearings of two robots facing each other:
    theta_tgt - theta_r = bearing(r -> tgt) + pi - bearing(tgt -> r)."""

    def step(self) -> None:
        target = self.params[0]
        b1 = self.get(self.port_in("bearing", self.device, target))
        b2 = self.get(self.port_in("bearing", target, self.device))
        if b1 is not None and b2 is not None:
            self.put(self.port_out("orient", self.device, target), wrap(b1 + math.pi - b2))


@implements("transform-info")
class TransformInfo(Simulated):
    """The door's pose relative to the helper, and the crossing robot's, give the door's pose
    relative to the crossing robot (Section 3.6, configuration c)."""

    def step(self) -> None:
        robot, door = self.params[0], self.params[1]
        values = [
            self.get(self.port_in(h, self.device, x))
            for h, x in (("pos", door), ("orient", door), ("pos", robot), ("orient", robot))
        ]
        if any(v is None for v in values):
            return
        door_pos, door_orient, robot_pos, robot_orient = values
        rel = relative([robot_pos[0], robot_pos[1], robot_orient], [door_pos[0], door_pos[1], door_orient])
        self.put(self.port_out("pos", robot, door), rel[:2])
        self.put(self.port_out("orient", robot, door), rel[2])


@implements("measure-robot-pose")
class MeasureRobotPose(_Watching):
    """The camera on a door frame (Figure 3.2 b): pose of robot ``?r`` relative to door ``?d``."""

    def step(self) -> None:
        robot, door = self.params[0], self.params[1]
        d = detection(self.get(self.inputs[0]), robot)
        self.seen(d is not None, robot)
        if d is None:
            return
        x, y, _ = self.world.position(self.device)
        seen = compose(
            [x, y, camera_heading(self.world, self.device)], polar(d["range"], d["bearing"], d.get("orientation", 0.0))
        )
        dx, dy = self.world.spec["doors"][door]["at"]
        rel = relative([dx, dy, door_normal(self.world.spec, door)], seen)
        self.put(self.port_out("pos", door, robot), rel[:2])
        self.put(self.port_out("orient", door, robot), rel[2])


@implements("invert-pose")
class InvertPose(Simulated):
    """Robot relative to the door -> door relative to the robot."""

    def step(self) -> None:
        robot, door = self.params[0], self.params[1]
        pos, orient = self.get(self.port_in("pos", door, robot)), self.get(self.port_in("orient", door, robot))
        if pos is None or orient is None:
            return
        inv = inverse([pos[0], pos[1], orient])
        self.put(self.port_out("pos", robot, door), inv[:2])
        self.put(self.port_out("orient", robot, door), inv[2])


@implements("measure-robot-laser")
class MeasureRobotLaser(_Watching):
    """Distance and angle to the robot ahead, from the laser scan: the closest echo within 60° of
    the heading, its neighbouring echoes averaged, plus the robot's radius."""

    radius = 0.2
    window = math.radians(60)

    def step(self) -> None:
        target = self.params[0]
        scan = self.get(self.inputs[0])
        if scan is None:
            return
        beams = [
            (r, a)
            for a, r in zip(scan["angles"], scan["ranges"])
            if abs(a) <= self.window and r < scan["max_range"] - 1e-6
        ]
        self.seen(bool(beams), f"{target} ahead in the scan")
        if not beams:
            return
        nearest = min(r for r, _ in beams)
        blob = [(r, a) for r, a in beams if r <= nearest + 0.15]
        angle = sum(a for _, a in blob) / len(blob)
        distance = sum(r for r, _ in blob) / len(blob) + self.radius
        self.put(self.port_out("distance", self.device, target), distance)
        self.put(self.port_out("angle", self.device, target), angle)


@implements("relative-pose")
class RelativePose(Simulated):
    """Distance and angle of ``?l`` in the robot's coordinates, from the two global poses."""

    def step(self) -> None:
        other = self.params[0]
        mine, theirs = self.get(self.port_in("global-pose", self.device)), self.get(self.port_in("global-pose", other))
        if mine is None or theirs is None:
            return
        rel = relative(mine, theirs)
        self.put(self.port_out("distance", self.device, other), distance_to(rel))
        self.put(self.port_out("angle", self.device, other), bearing_to(rel))


@implements("compute-speed")
class ComputeSpeed(Simulated):
    """Relative speed of ``?l``: the distance's rate of change, smoothed ("a memory and a clock")."""

    def on_start(self) -> None:
        self.previous = None
        self.speed = 0.0

    def step(self) -> None:
        other = self.params[0]
        distance = self.get(self.inputs[0])
        if distance is None:
            return
        if self.previous is not None and self.now > self.previous[0]:
            raw = (distance - self.previous[1]) / (self.now - self.previous[0])
            self.speed = 0.6 * self.speed + 0.4 * raw
        self.previous = (self.now, distance)
        self.put(self.port_out("speed", self.device, other), self.speed)


@implements("active-anchoring")
class ActiveAnchoring(_Watching):
    """Anchors ``?o`` (Experiment 7 f): finds it in the image and checks its appearance against the
    properties its RFID tag gives (the cover's colour); done once it was confirmed twice in a row."""

    grace = 8.0

    def on_start(self) -> None:
        super().on_start()
        self.confirmed = 0

    def step(self) -> None:
        obj = self.params[0]
        d = detection(self.get(self.port_in("image", self.device)), obj)
        tags = self.get(self.port_in("tag-info", obj)) or ()
        tag = next((t["tag"] for t in tags if t["object"] == obj), None)
        ok = (
            d is not None
            and tag is not None
            and ("color" not in tag or color_name(d.get("color", (0, 0, 0))) == str(tag["color"]))
        )
        self.seen(ok, f"{obj} as its tag describes it")
        self.confirmed = self.confirmed + 1 if ok else 0
        if ok:
            self.put(
                self.port_out("anchors", obj), {"object": obj, "bearing": d["bearing"], "range": d["range"], "tag": tag}
            )
        if self.confirmed >= 2:
            self.done(f"anchored {obj}")


@implements("odor-classifier")
class OdorClassifier(Simulated):
    """Classifies the smell of ``?o`` in the context of the items its tags name (Figure 7.1):
    sniffs for ``sniff`` seconds, then reports the item that smells off, or that all smell fresh."""

    sniff = 4.0
    rate = 2.0

    def on_start(self) -> None:
        self.samples: dict[str, list] = {}

    def step(self) -> None:
        obj = self.params[0]
        readings = self.get(self.port_in("smell", obj)) or ()
        tags = self.get(self.port_in("tag-info", obj)) or ()
        for r in readings:
            self.samples.setdefault(r["object"], []).append((r["odour"], r["strength"]))
        if self.now - self.started_at < self.sniff:
            return
        if not self.samples:
            self.fail(f"no odour readings from {obj}")
            return
        items = [t["object"] for t in tags] or sorted(self.samples)
        smells = {}
        for item in items:
            if self.samples.get(item):
                odours: dict[str, float] = {}
                for odour, strength in self.samples[item]:
                    odours[odour] = odours.get(odour, 0.0) + strength
                smells[item] = max(sorted(odours), key=odours.get)
        off = [f"{item} smells {odour}" for item, odour in sorted(smells.items()) if odour != "fresh"]
        verdict = "; ".join(off) if off else "everything in it smells fresh"
        self.put(self.port_out("odour", obj), verdict)
        self.done(verdict)


@implements("persontracker")
class PersonTracker(_Watching):
    """Figure 6.3: the position of ``?r`` from the ceiling cameras' images (the cameras' own poses are
    on the map), averaged over the cameras that see it."""

    def step(self) -> None:
        target = self.params[0]
        found = []
        for port in self.inputs:
            camera = str(port[0][1])
            d = detection(self.get(port), target)
            if d is not None:
                x, y, _ = self.world.position(camera)
                found.append(compose([x, y, camera_heading(self.world, camera)], polar(d["range"], d["bearing"])))
        self.seen(bool(found), target)
        if found:
            self.put(
                self.port_out("pos", target),
                [sum(p[0] for p in found) / len(found), sum(p[1] for p in found) / len(found)],
            )
