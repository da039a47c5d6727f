"""Sensing functionalities: they read the simulated sensors of their device and publish the readings.

A camera's "image" is the list of what a simple vision system extracts from it (thesis 7.2.2:
colour-marked door posts and robots, colour segmentation): the simulator's detections (name, kind,
bearing, range) plus, for things whose shape shows their orientation (door frames, the fridge's
edges, marked robots), that orientation relative to the camera, and the colour of objects.
"""

from __future__ import annotations

import math

from ...sim import sensors as sim
from ...sim.errors import WorldError
from ...sim.geometry import door_frame, wrap
from ..runtime import Functionality, implements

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


class _Sensor(Functionality):
    """Reads one sensor per step (through the world client: the world may be in another process);
    a device that has left the world makes it fail."""

    rate = 5.0

    def read(self):
        raise NotImplementedError

    def publish(self, reading) -> None:
        raise NotImplementedError

    def step(self) -> None:
        try:
            reading = self.read()
        except WorldError as exc:
            self.fail(f"cannot read the sensor: {exc}")
            return
        self.publish(reading)


@implements("odometer", "odometry")
class Odometer(_Sensor):
    """Wheel encoders: the dead-reckoned pose and velocity (noise grows with travel)."""

    rate = 10.0

    def read(self):
        return self.world.sense("odometry", self.device)

    def publish(self, r) -> None:
        pose = [r["x"], r["y"], r["theta"]]
        for port in self.outputs:
            head = port[0][0]
            self.put(port, [r["v"], r["omega"]] if head == "odometry-vel" else pose)


@implements("laser")
class Laser(_Sensor):
    """A laser range finder's scan (angles, ranges, maximum range)."""

    def read(self):
        return self.world.sense("laser", self.device)

    def publish(self, r) -> None:
        self.put_all("laser-ranges", {"angles": r["angles"], "ranges": r["ranges"], "max_range": r["max_range"]})


@implements("sonars")
class Sonars(_Sensor):
    """The sonar ring: one range per beam all around the robot."""

    def read(self):
        return self.world.sense("sonars", self.device)

    def publish(self, r) -> None:
        self.put_all("sonar-ranges", {"angles": r["angles"], "ranges": r["ranges"], "max_range": r["max_range"]})


@implements("camera", "door-camera", "ceiling-camera")
class Camera(_Sensor):
    """A robot's camera, the camera on a door frame (Figure 3.2 b), a ceiling camera (Figure 6.2)."""

    def read(self):
        return self.world.sense("vision", self.device)

    def publish(self, r) -> None:
        self.put_all("image", r["detections"])


@implements("cameras")
class CeilingCameras(_Sensor):
    """The Tracker's ceiling cameras: what its tracking system sees, room by room."""

    def read(self):
        return self.world.sense("tracker", self.device)

    def publish(self, r) -> None:
        self.put_all("ceiling-images", r["tracks"])


@implements("compass")
class Compass(_Sensor):
    """A flux-gate compass: the absolute heading, with bias and noise."""

    def read(self):
        return self.world.sense("compass", self.device)

    def publish(self, r) -> None:
        self.put_all("orient", r["heading"])


@implements("e-nose")
class ENose(_Sensor):
    """The electronic nose: odour readings of what is near the nose while docked."""

    def read(self):
        return self.world.sense("nose", self.device)

    def publish(self, r) -> None:
        self.put_all("smell", r["readings"])


@implements("rfid-reader")
class RfidReader(_Sensor):
    """Tags of ``?o``, or of what is inside ``?o`` when it is a container (the Fridge's own reader,
    or Pippi's docked at the open Fridge)."""

    rate = 2.0

    def read(self):
        return self.world.sense("rfid", self.device)

    def publish(self, r) -> None:
        target = self.params[0] if self.params else None
        tags = [t for t in r["tags"] if target in (None, self.device) or t["object"] == target
                or self.world.container_of(t["object"]) == target]
        self.put_all("tag-info", tags)
