"""Sensing functionalities: they read the simulated sensors of their device and publish the readings.

A camera's "image" is the list of what a simple vision system extracts from it
(:func:`peisplan.sim.vision.camera_image`), read through the world client like every other sensor.
"""

from __future__ import annotations

from ...sim.errors import WorldError
from ..runtime import implements
from .simulated import Simulated


class _Sensor(Simulated):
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
        tags = [
            t
            for t in r["tags"]
            if target in (None, self.device) or t["object"] == target or self.world.container_of(t["object"]) == target
        ]
        self.put_all("tag-info", tags)
