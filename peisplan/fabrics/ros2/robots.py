"""A simulated world's robots as ROS 2 topics, as a robot's base driver and laser driver show them.

:class:`RobotTopics` publishes, for the robots of a pybullet world (:class:`peisplan.sim.World`):

* ``/<robot>/odom`` (``nav_msgs/msg/Odometry``): the odometer's dead-reckoned pose and measured
  velocity, in the frame ``<robot>/odom`` (which starts where the robot starts, in the map's axes)
  for ``<robot>/base_link``; a robot without an odometer reports its true pose;
* ``/tf`` (``tf2_msgs/msg/TFMessage``): ``map -> <robot>/odom`` (the odometry's drift, so that the
  chain gives the true pose) and ``<robot>/odom -> <robot>/base_link``;
* ``/<robot>/scan`` (``sensor_msgs/msg/LaserScan``, frame ``<robot>/base_link``) where the robot has
  a laser;
* ``/clock`` (``rosgraph_msgs/msg/Clock``): the simulated time, for nodes with ``use_sim_time``.

A removed robot's topics fall silent. :class:`CommandMirror` is a world client that also publishes
every wheel command given through it as a ``geometry_msgs/msg/Twist`` on ``/<robot>/cmd_vel``.
"""

from __future__ import annotations

import math

from ...execute.worldclient import WorldClient
from . import names, types
from .mapping import scan_message

PERIOD = 0.1  # s of simulated time between odometry, transforms and scans (10 Hz)
ODOM, SCAN, TWIST = "nav_msgs/msg/Odometry", "sensor_msgs/msg/LaserScan", "geometry_msgs/msg/Twist"
TF, CLOCK = "tf2_msgs/msg/TFMessage", "rosgraph_msgs/msg/Clock"
TF_QOS = names.QoS(depth=100)  # tf2's broadcaster profile


def compose(a, b) -> tuple:
    """The planar pose ``b`` (given in the frame of ``a``) in ``a``'s parent frame."""
    c, s = math.cos(a[2]), math.sin(a[2])
    return (a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], a[2] + b[2])


def inverse(a) -> tuple:
    c, s = math.cos(a[2]), math.sin(a[2])
    return (-c * a[0] - s * a[1], s * a[0] - c * a[1], -a[2])


def transform(t: float, parent: str, child: str, pose) -> dict:
    """A ``geometry_msgs/msg/TransformStamped`` of a planar pose."""
    return {
        "header": {"stamp": types.stamp(t), "frame_id": parent},
        "child_frame_id": child,
        "transform": {"translation": {"x": pose[0], "y": pose[1], "z": 0.0}, "rotation": types.yaw_quaternion(pose[2])},
    }


def odometry(t: float, robot: str, pose, v: float, omega: float) -> dict:
    return {
        "header": {"stamp": types.stamp(t), "frame_id": f"{robot}/odom"},
        "child_frame_id": f"{robot}/base_link",
        "pose": {
            "pose": {"position": {"x": pose[0], "y": pose[1], "z": 0.0}, "orientation": types.yaw_quaternion(pose[2])}
        },
        "twist": {"twist": {"linear": {"x": v}, "angular": {"z": omega}}},
    }


class RobotTopics:
    """The topics of a simulated world's robots. ``node_for(robot)`` is the node that publishes a
    robot's topics (``node_for(None)``: ``/clock``'s); ``scan_stream(robot)``, if given, names the noise
    stream of the scans it reads (so that reading them changes nothing of the run's own readings)."""

    def __init__(self, world, node_for, *, scan_stream=None, period: float = PERIOD) -> None:
        self.world = world
        self.period = period
        self.scan_stream = scan_stream
        self.clock = node_for(None).publisher("/clock", CLOCK, names.QoS(reliability="best_effort", depth=1))
        self.tf = {}
        self.odom = {}
        self.scan = {}
        for robot in world.robots():
            node = node_for(robot)
            spec = world.spec["robots"][robot]
            self.odom[robot] = node.publisher(f"/{names.topic_token(robot)}/odom", ODOM)
            self.tf[robot] = node.publisher("/tf", TF, TF_QOS)
            if "laser" in spec["sensors"]:
                self.scan[robot] = node.publisher(f"/{names.topic_token(robot)}/scan", SCAN, names.SENSOR_QOS)
        self._next = 0.0

    def step(self, t: float) -> None:
        """Publish what is due at simulated time ``t`` (the clock every step)."""
        self.clock.publish({"clock": types.stamp(t)})
        if t + 1e-9 < self._next:
            return
        self._next = t + self.period
        from ...sim.sensors import laser

        world = self.world
        for robot in world.robots():
            truth = world.pose(robot)
            if "odometer" in world.spec["robots"][robot]["sensors"]:
                o = world.odometry_state(robot)
                odom, v, omega = (o["x"], o["y"], o["theta"]), o["v"], o["omega"]
            else:
                odom, (v, omega) = truth, world.velocity(robot)
            self.odom[robot].publish(odometry(t, robot, odom, v, omega))
            drift = compose(truth, inverse(odom))
            self.tf[robot].publish(
                {
                    "transforms": [
                        transform(t, "map", f"{robot}/odom", drift),
                        transform(t, f"{robot}/odom", f"{robot}/base_link", odom),
                    ]
                }
            )
            if robot in self.scan:
                stream = self.scan_stream(robot) if self.scan_stream else None
                reading = laser(world, robot, stream=stream)
                self.scan[robot].publish(
                    scan_message(reading["angles"], reading["ranges"], reading["max_range"], t, f"{robot}/base_link")
                )


class CommandMirror(WorldClient):
    """A world client that forwards everything to ``inner`` and publishes each wheel command given
    through it on ``/<robot>/cmd_vel`` (``publisher_for(robot)`` gives that robot's publisher)."""

    def __init__(self, inner: WorldClient, publisher_for) -> None:
        self.inner = inner
        self.spec = inner.spec
        self.publisher_for = publisher_for

    def call(self, method: str, *args, **kwargs):
        result = self.inner.call(method, *args, **kwargs)
        if method in ("set_wheel_command", "stop"):
            robot = args[0] if args else kwargs["robot"]
            v, omega = (0.0, 0.0) if method == "stop" else _command(args[1:], kwargs)
            self.publisher_for(robot).publish(twist(v, omega))
        return result

    def sense(self, sensor: str, carrier: str) -> dict:
        return self.inner.sense(sensor, carrier)

    def facts(self) -> list:
        return self.inner.facts()


def _command(args, kwargs) -> tuple:
    v = args[0] if len(args) > 0 else kwargs["v"]
    omega = args[1] if len(args) > 1 else kwargs["omega"]
    return float(v), float(omega)


def twist(v: float, omega: float) -> dict:
    """A ``geometry_msgs/msg/Twist``: forward speed (m/s) and turn rate (rad/s)."""
    return {"linear": {"x": float(v), "y": 0.0, "z": 0.0}, "angular": {"x": 0.0, "y": 0.0, "z": float(omega)}}
