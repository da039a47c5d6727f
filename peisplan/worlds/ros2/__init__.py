"""``[world] kind = "ros2"``: the robots are whatever answers on ROS 2 (docs/ros2.md).

The rest of the ``[world]`` table is the pybullet world's (docs/world.md: the apartment, its
devices, the robots with their sensors and instances) plus a few keys of this kind
(:data:`OPTIONS`). The executor commands a robot only through ``/<robot>/cmd_vel`` and sees it only
through ``/<robot>/odom``, ``/<robot>/scan`` and ``/tf`` (:class:`.world.Ros2World`); the rest of the
ecology — rooms, doors, lamps, the Fridge, the Tracker's cameras — it keeps in a model of the
apartment that follows the robots' poses. ``peisplan ros2-sim SCENARIO`` serves the pybullet world
that way (:mod:`.sim`), so that a run closes the loop executor -> ROS 2 -> simulator -> ROS 2 ->
executor; a real robot speaking the same topics can take the simulator's place.

It runs on ``--fabric ros2`` only (the world's topics go through the fabric's ROS 2 context).
The built-in implementations run here as in the pybullet world. A robot whose odometry stops for
``odom_timeout`` seconds leaves the ecology: its instances fail, and the run re-configures or
re-plans as for any failure.
"""

from __future__ import annotations

import math

from ..base import WorldConfigError, WorldKind, runs_in
from ..pybullet import Pybullet

OPTIONS = {
    "use_sim_time": False,  # follow /clock (a simulator's time) rather than this machine's clock
    "odom_timeout": 1.0,  # s without odometry after which a robot has left
    "wait": 10.0,  # s to wait at the start for every robot's first odometry (and scan, and /clock)
}


class Ros2(WorldKind):
    name = "ros2"
    summary = "robots on ROS 2: commanded on /<robot>/cmd_vel, seen on odom, scan and /tf (docs/ros2.md)"
    events = frozenset({"light-off", "light-on", "remove-robot", "set", "unset"})
    geometry = True
    fabrics = ("ros2",)
    robots_leave = True

    def load(self, table: dict, scenario) -> dict:
        own = dict(OPTIONS)
        for key in OPTIONS.keys() & table.keys():
            value = table[key]
            if key == "use_sim_time":
                if not isinstance(value, bool):
                    raise WorldConfigError(f"must be true or false, got {value!r}", f"world.{key}")
            elif (
                isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0
            ):
                raise WorldConfigError(f"must be a number of seconds > 0, got {value!r}", f"world.{key}")
            own[key] = value if key == "use_sim_time" else float(value)
        spec = Pybullet().load({k: v for k, v in table.items() if k not in OPTIONS}, scenario)
        spec["ros2"] = own
        return spec

    def open(self, spec: dict, *, step: float, seed: int, fabric=None):
        from .world import Ros2World

        if fabric is None or not hasattr(fabric, "ros"):
            raise WorldConfigError("a ros2 world needs the ros2 fabric (--fabric ros2)", "world.kind")
        return Ros2World(spec, step=step, seed=seed, fabric=fabric)

    def check_event(self, event, spec: dict, scenario) -> tuple | None:
        return Pybullet().check_event(event, spec, scenario)

    def implementation(self, spec: dict, ftype: str) -> type | None:
        """The built-in implementations run here as in the pybullet world (the world answers alike)."""
        from ...execute.implementations import registry

        cls = registry().get(ftype)
        return cls if cls is not None and (runs_in(cls, self.name) or runs_in(cls, "pybullet")) else None

    def fact_key(self, spec: dict):
        return Pybullet().fact_key(spec)

    def observes(self, predicate: str) -> bool:
        return Pybullet().observes(predicate)


WORLD = Ros2()
