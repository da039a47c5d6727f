"""The world as the functionalities, the session and the recorder see it: a small client interface.

Functionalities must not hold the simulator itself, so that they can run in a process of their
own (a device agent, issue 7) while the pybullet world runs in another. :class:`WorldClient` is
what they may ask: the world's public queries and commands in :data:`METHODS`, a sensor reading
(:meth:`WorldClient.sense`, one of :data:`SENSORS`) and the world's facts for state acquisition
(:meth:`WorldClient.facts`). :class:`DirectWorld` answers in-process from a :class:`~peisplan.sim.World`
(the default); :class:`peisplan.distributed.worldclient.RemoteWorld` asks a world server over the fabric.
Both give the same answers, so a run is the same either way.
"""

from __future__ import annotations

import abc
from typing import Any

# The World methods a client forwards (queries and commands, all taking and giving plain data).
METHODS = (
    "robots",
    "objects",
    "carrier",
    "pose",
    "position",
    "docked_at",
    "container_of",
    "held_by",
    "lamp_on",
    "set_lamp",
    "fridge_door",
    "door_angle",
    "is_open",
    "pick",
    "give",
    "set_wheel_command",
    "stop",
    "plan_path",
    "set_pose",
    "remove_robot",
    "block_door",
    "unblock_door",
    "blocked_doors",
    "scene",
)

SENSORS = ("odometry", "laser", "sonars", "vision", "tracker", "compass", "nose", "rfid")


def read_sensor(world, sensor: str, carrier: str) -> dict:
    """A reading of ``sensor`` on ``carrier`` from the simulator (``vision``: what the camera's vision
    system extracts, :func:`peisplan.sim.vision.camera_image`)."""
    from ..sim import sensors as sim

    if sensor == "vision":
        from ..sim.vision import camera_image

        return camera_image(world, carrier)
    if sensor not in SENSORS:
        raise ValueError(f"unknown sensor {sensor!r} (known: {', '.join(SENSORS)})")
    return getattr(sim, sensor)(world, carrier)


def world_facts(world) -> list:
    """What state acquisition reads from the world: structure, situation and visibility facts."""
    from ..sim.acquire import situation_facts, structure_facts, visibility_facts

    return structure_facts(world) + situation_facts(world) + visibility_facts(world)


class WorldClient(abc.ABC):
    """The world's queries and commands (:data:`METHODS`, same names and arguments as
    :class:`~peisplan.sim.World`), :meth:`sense` and :meth:`facts`; ``spec`` is the validated spec."""

    spec: dict

    @abc.abstractmethod
    def call(self, method: str, *args, **kwargs) -> Any:
        """Run one of :data:`METHODS` on the world; a refusal raises :class:`~peisplan.sim.WorldError`."""

    @abc.abstractmethod
    def sense(self, sensor: str, carrier: str) -> dict:
        """A reading of one of :data:`SENSORS` on a robot or device."""

    @abc.abstractmethod
    def facts(self) -> list:
        """The world's facts for state acquisition (:func:`world_facts`)."""


def _forward(name: str):
    def method(self, *args, **kwargs):
        return self.call(name, *args, **kwargs)

    method.__name__ = name
    method.__doc__ = f"``World.{name}`` through :meth:`WorldClient.call`."
    return method


for _name in METHODS:
    setattr(WorldClient, _name, _forward(_name))


class DirectWorld(WorldClient):
    """The client of a world in this process: every call goes straight to it (a running world of
    :mod:`peisplan.worlds` answers ``sense`` and ``facts`` itself; a bare simulator is read here)."""

    def __init__(self, world) -> None:
        self.world = world
        self.spec = world.spec

    def call(self, method: str, *args, **kwargs):
        return getattr(self.world, method)(*args, **kwargs)

    def sense(self, sensor: str, carrier: str) -> dict:
        if hasattr(self.world, "sense"):
            return self.world.sense(sensor, carrier)
        return read_sensor(self.world, sensor, carrier)

    def facts(self) -> list:
        if hasattr(self.world, "facts"):
            return self.world.facts()
        return world_facts(self.world)


def world_client(world) -> WorldClient:
    """``world`` itself when it is a client already, else a :class:`DirectWorld` on it."""
    return world if isinstance(world, WorldClient) else DirectWorld(world)
