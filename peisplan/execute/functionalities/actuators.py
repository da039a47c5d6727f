"""Functionalities that act on devices and objects: the fridge door, lamps, the fridge's manipulator,
a robot's gripper, speech. Each is terminating: it signals done when the world shows the result.
"""

from __future__ import annotations

from ...sim.errors import WorldError
from ..runtime import implements
from .poses import distance_to
from .simulated import Simulated

STALL = 20.0  # s a door may stand still before it counts as stuck


@implements("door")
class Door(Simulated):
    """A device's motorised door (Figure 7.17 ``door``): ``open`` or ``closed``."""

    def on_start(self) -> None:
        self.requested = self.params[0] if self.params else "open"
        self.commanded = False
        self.angle = None
        self.moved_at = self.now

    def step(self) -> None:
        world = self.world
        if not self.commanded:
            result = world.fridge_door(self.device, "open" if self.requested == "open" else "close")
            if not result["ok"]:
                self.fail(result["reason"])
                return
            self.commanded = True
        angle = world.door_angle(self.device)
        if self.requested == "open" and world.is_open(self.device) or self.requested != "open" and angle <= 1e-9:
            self.done(f"door {self.requested}")
            return
        if angle != self.angle:
            self.angle, self.moved_at = angle, self.now
        elif self.now - self.moved_at > STALL:
            self.fail(f"the door is stuck at {angle:.0f} degrees")


@implements("lamp")
class Lamp(Simulated):
    """A lamp switched to ``on`` or ``off`` through its T-Mote; done once the switch has had
    ``settle`` seconds (the ZigBee round trip of Section 7.2.2)."""

    settle = 1.0

    def step(self) -> None:
        value = self.params[0] if self.params else "on"
        if self.world.lamp_on(self.device) != (value == "on"):
            self.world.set_lamp(self.device, value == "on")
        if self.now - self.started_at >= self.settle:
            self.done(f"lamp {value}")


@implements("manipulator")
class Manipulator(Simulated):
    """The Fridge's manipulator (Experiment 8): ``pickup-inside`` grips an object inside the fridge,
    ``leave-outside`` hands the held object to the robot docked at the fridge. The arm's motion
    takes ``seconds[request]``."""

    seconds = {"pickup-inside": 12.0, "leave-outside": 8.0}

    def step(self) -> None:
        request, obj = self.params[0], self.params[1]
        if self.now - self.started_at < self.seconds.get(request, 10.0):
            return
        world = self.world
        if request == "pickup-inside":
            result = world.pick(self.device, obj)
        else:
            place = world.spec["devices"][self.device]["place"]
            docked = [r for r in world.robots() if world.docked_at(r) == place]
            if not docked:
                self.fail(f"no robot is docked at {place} to take {obj}")
                return
            result = world.give(self.device, docked[0], obj)
        if result["ok"]:
            self.done(f"{request} {obj}")
        else:
            self.fail(result["reason"])


@implements("gripper")
class Gripper(Simulated):
    """A robot's gripper: ``close`` on the tracked object, or ``open`` towards the tracked receiver
    to hand over what it holds, once the target is within reach (``closing`` seconds to act)."""

    closing = 2.0
    patience = 10.0

    def on_start(self) -> None:
        self.reached = None

    def step(self) -> None:
        cmd, target = self.params[0], self.params[1]
        rel = self.get(self.port_in("pose", self.device, target))
        if rel is None:
            return
        world = self.world
        robot = world.spec["robots"][self.device]
        reach = robot["radius"] + robot["actuators"].get("gripper", {}).get("reach", 0.0)
        if target in world.spec["persons"]:
            reach += world.spec["persons"][target]["radius"]
        if distance_to(rel) > reach:
            if self.now - self.started_at > self.patience:
                self.fail(f"{target} is out of reach ({distance_to(rel):.2f} m)")
            return
        if self.reached is None:
            self.reached = self.now
        if self.now - self.reached < self.closing:
            return
        try:
            if cmd == "close":
                result = world.pick(self.device, target)
            else:
                held = world.held_by(self.device)
                if not held:
                    self.fail(f"{self.device} holds nothing to give")
                    return
                result = world.give(self.device, target, held[0])
        except WorldError as exc:
            self.fail(str(exc))
            return
        if result["ok"]:
            self.done(f"gripper {cmd} ({target})")
        else:
            self.fail(result["reason"])


@implements("speech")
class Speech(Simulated):
    """Speech synthesis (Astrid, Section 7.2.2): says its message to ``?p`` for ``seconds``."""

    seconds = 3.0

    def step(self) -> None:
        if self.now - self.started_at >= self.seconds:
            self.done(f"said good morning to {self.params[0] if self.params else 'everyone'}")
