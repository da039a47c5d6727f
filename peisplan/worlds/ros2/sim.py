"""``peisplan ros2-sim SCENARIO``: the scenario's pybullet world served as ROS 2 topics.

The simulator a ``[world] kind = "ros2"`` run talks to (or anything else speaking ROS 2: rviz, a
teleop node): node ``peisplan_sim`` takes ``/<robot>/cmd_vel`` (``geometry_msgs/msg/Twist``, kept
until the next one) for every robot with wheels, steps the world with the scenario's step at
``real_time_factor`` times real time, and publishes ``/clock`` every step and ``/<robot>/odom``,
``/tf`` and ``/<robot>/scan`` at 10 Hz (:class:`peisplan.fabrics.ros2.robots.RobotTopics`). The
world is the one a pybullet run of the same scenario starts with (same spec, step and seed).
"""

from __future__ import annotations

import threading
import time

from ...fabrics.ros2 import names, types
from ...fabrics.ros2.robots import TWIST, RobotTopics
from ...sim.errors import WorldError
from ..pybullet import PybulletWorld


def pybullet_spec(execution) -> dict:
    """The pybullet world of a scenario whose world is ``ros2`` (or ``pybullet``)."""
    if execution.world_kind not in ("ros2", "pybullet"):
        raise ValueError(f"ros2-sim serves the pybullet apartment; this scenario's world is {execution.world_kind!r}")
    return {k: v for k, v in execution.world.items() if k != "ros2"}


class Simulator:
    """The pybullet world of ``execution`` on the ROS 2 context ``context``."""

    def __init__(self, execution, context, *, real_time_factor: float = 1.0, seed: int | None = None) -> None:
        if not real_time_factor > 0:
            raise ValueError("the real-time factor must be > 0")
        self.world = PybulletWorld(
            pybullet_spec(execution), step=execution.step, seed=execution.seed if seed is None else seed
        )
        self.factor = real_time_factor
        self.node = context.node("peisplan_sim")
        self.topics = RobotTopics(self.world, lambda _robot: self.node)
        self._commands: dict = {}
        self._lock = threading.Lock()
        self.commands = 0
        for robot in self.world.robots():
            if "wheels" in self.world.spec["robots"][robot]["actuators"]:
                self.node.subscription(f"/{names.topic_token(robot)}/cmd_vel", TWIST, self._on_command(robot))

    def _on_command(self, robot: str):
        def receive(msg, _info):
            with self._lock:
                self._commands[robot] = (float(msg.linear.x), float(msg.angular.z))
                self.commands += 1

        return receive

    def run(self, *, duration: float | None = None, stop: threading.Event | None = None) -> float:
        """Step until ``duration`` s of simulated time (or forever), or until ``stop`` is set; the
        simulated time reached."""
        stop = stop or threading.Event()
        world = self.world
        started = time.monotonic()
        self.topics.step(world.time)
        while not stop.is_set() and (duration is None or world.time < duration - 1e-9):
            with self._lock:
                commands = dict(self._commands)
            for robot, (v, omega) in commands.items():
                if robot in world.robots():
                    try:
                        world.set_wheel_command(robot, v, omega)
                    except WorldError:
                        pass
            world.step()
            self.topics.step(world.time)
            ahead = started + world.time / self.factor - time.monotonic()
            if ahead > 0:
                stop.wait(ahead)
        return world.time

    def close(self) -> None:
        self.world.close()


def describe(execution, context) -> str:
    robots = ", ".join(sorted(execution.world["robots"])) or "none"
    return (
        f"ros2-sim: {execution.name}: robots {robots} on ROS 2 domain {context.domain_id} through the router "
        f"at {context.endpoint} ({types.DISTRIBUTION.lower()} types)"
    )
