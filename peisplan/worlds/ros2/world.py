"""The running ros2 world: a model of the apartment whose robots are the ones that answer on ROS 2.

:class:`Ros2World` is the pybullet world in which the robots do not move by themselves: each step it
waits for the middleware's clock (``/clock`` with ``use_sim_time``, else this machine's), then puts
every robot where ``/tf`` says it is (``map -> … -> <robot>/base_link``; without a chain to ``map``,
where its odometry says), and steps the rest (the Fridge's door, carried objects). A wheel command
goes out on ``/<robot>/cmd_vel``; the odometer reads ``/<robot>/odom``, the laser ``/<robot>/scan``;
every other sensor (the Tracker's cameras, a camera, the e-nose, the RFID reader, the sonars) is read
in the model, at the robots' poses. A robot whose odometry has not arrived for ``odom_timeout``
seconds of the middleware's time is gone: :meth:`Ros2World.departures` reports it once, and the model
removes it.
"""

from __future__ import annotations

import math
import threading
import time

from ...errors import PeisplanError
from ...fabrics.ros2 import names, types
from ...fabrics.ros2.robots import twist
from ...sim.errors import WorldError
from ..pybullet import PybulletWorld

ODOM, SCAN = "nav_msgs/msg/Odometry", "sensor_msgs/msg/LaserScan"
TF, CLOCK = "tf2_msgs/msg/TFMessage", "rosgraph_msgs/msg/Clock"
POLL = 0.002  # s between looks at the clock while a step waits


class NoRobot(PeisplanError):
    """A robot of the scenario does not answer on ROS 2 at the start."""


def _frame(name: str) -> str:
    return name.lstrip("/")


class Ros2World(PybulletWorld):
    """The apartment with ROS 2 robots, on the ROS 2 context of ``fabric`` (a ``Ros2Fabric``)."""

    def __init__(self, spec: dict, *, step: float, seed: int, fabric) -> None:
        own = spec["ros2"]
        super().__init__({k: v for k, v in spec.items() if k != "ros2"}, step=step, seed=seed)
        self.spec = dict(self.spec, ros2=own)
        self.fabric = fabric
        self.sim_time = own["use_sim_time"]
        self.odom_timeout = own["odom_timeout"]
        self._lock = threading.Lock()
        self._odom: dict = {}  # robot -> latest nav_msgs/Odometry, as plain data
        self._scan: dict = {}  # robot -> latest LaserScan, as plain data
        self._edges: dict = {}  # child frame -> (parent frame, planar pose in the parent)
        self._clock = (None, time.monotonic())  # latest /clock seconds, when it last changed
        self._heard: dict = {}  # robot -> the middleware's time at which its last odometry arrived
        self._departed: list = []
        self._subscriptions = []
        self._cmd = {
            robot: fabric.cmd_vel(robot)
            for robot in self.robots()
            if "wheels" in self.spec["robots"][robot]["actuators"]
        }
        for robot in self.robots():
            node, token = fabric.node(robot), names.topic_token(robot)
            self._subscriptions.append(node.subscription(f"/{token}/odom", ODOM, self._on(self._odom, robot)))
            if "laser" in self.spec["robots"][robot]["sensors"]:
                self._subscriptions.append(
                    node.subscription(f"/{token}/scan", SCAN, self._on(self._scan, robot), names.SENSOR_QOS)
                )
        world_node = fabric.node(None)
        self._subscriptions.append(world_node.subscription("/tf", TF, self._on_tf, names.QoS(depth=100)))
        if self.sim_time:
            self._subscriptions.append(
                world_node.subscription("/clock", CLOCK, self._on_clock, names.QoS(reliability="best_effort", depth=1))
            )
        try:
            self._wait_for_robots(own["wait"])
        except BaseException:
            self.close()
            raise
        self._t0 = self._now()
        self._follow()

    # -- what arrives (on Zenoh's threads) --------------------------------------------------------

    def _on(self, into: dict, robot: str):
        def receive(msg, _info):
            into[robot] = types.plain(msg)
            if into is self._odom:
                self._heard[robot] = self._now()  # when it arrived, on the middleware's clock

        return receive

    def _on_tf(self, msg, _info) -> None:
        with self._lock:
            for tf in types.plain(msg)["transforms"]:
                tr, q = tf["transform"]["translation"], tf["transform"]["rotation"]
                self._edges[_frame(tf["child_frame_id"])] = (
                    _frame(tf["header"]["frame_id"]),
                    (tr["x"], tr["y"], types.quaternion_yaw(q)),
                )

    def _on_clock(self, msg, _info) -> None:
        value = types.seconds(types.plain(msg)["clock"])
        if value != self._clock[0]:
            self._clock = (value, time.monotonic())

    def _wait_for_robots(self, timeout: float) -> None:
        deadline = time.monotonic() + timeout
        while True:
            missing = [f"/{names.topic_token(r)}/odom" for r in self.robots() if r not in self._odom]
            missing += [
                f"/{names.topic_token(r)}/scan"
                for r in self.robots()
                if "laser" in self.spec["robots"][r]["sensors"] and r not in self._scan
            ]
            if self.sim_time and self._clock[0] is None:
                missing.append("/clock")
            if not missing:
                now = self._now()
                self._heard = {robot: now for robot in self.robots()}  # every one has just answered
                return
            if time.monotonic() > deadline:
                raise NoRobot(
                    f"nothing arrives on {', '.join(missing)} after {timeout:g} s (ROS 2 domain "
                    f"{self.fabric.ros.domain_id}): start `peisplan ros2-sim SCENARIO` or the robots"
                )
            time.sleep(0.01)

    # -- the clock --------------------------------------------------------------------------------

    def _now(self) -> float:
        """The middleware's time: /clock (once it stops for ``odom_timeout`` s, this machine's clock
        takes over from where it stopped), or this machine's clock."""
        if not self.sim_time:
            return time.monotonic()
        value, changed = self._clock
        if value is None:
            return 0.0
        return value + max(0.0, time.monotonic() - changed - self.odom_timeout)

    def step(self, n: int = 1) -> None:
        """Wait until ``n`` steps of the middleware's clock have passed, follow the robots, step the rest."""
        target = self._t0 + (self._ticks + n) * self.step_size
        while self._now() < target - 1e-9:
            time.sleep(POLL)
        super().step(n)
        self._follow()

    def _move_robot(self, name: str) -> None:
        """The robots move by themselves, on ROS 2: the model only follows them."""

    # -- following the robots ---------------------------------------------------------------------

    def _pose_in_map(self, robot: str):
        frame, pose, hops = f"{robot}/base_link", (0.0, 0.0, 0.0), 0
        with self._lock:
            while frame != "map" and frame in self._edges and hops < 16:
                parent, edge = self._edges[frame]
                c, s = math.cos(edge[2]), math.sin(edge[2])
                pose = (edge[0] + c * pose[0] - s * pose[1], edge[1] + s * pose[0] + c * pose[1], edge[2] + pose[2])
                frame, hops = parent, hops + 1
        return pose if frame == "map" else None

    def _follow(self) -> None:
        now = self._now()
        for robot in self.robots():
            odom, heard = self._odom[robot], self._heard[robot]
            if now - heard > self.odom_timeout + 1e-9:
                self._leave(robot, f"no odometry on /{names.topic_token(robot)}/odom for {self.odom_timeout:g} s")
                continue
            pose = self._pose_in_map(robot)
            if pose is None:
                p = odom["pose"]["pose"]
                pose = (p["position"]["x"], p["position"]["y"], types.quaternion_yaw(p["orientation"]))
            state = self._robots[robot]
            self._put_robot(state, float(pose[0]), float(pose[1]), math.remainder(pose[2], 2 * math.pi))
        self._follow_holders()

    def _leave(self, robot: str, reason: str) -> None:
        self._departed.append((robot, reason))
        super().remove_robot(robot)

    def departures(self) -> list:
        out, self._departed = self._departed, []
        return out

    # -- commands and sensors ---------------------------------------------------------------------

    def set_wheel_command(self, robot: str, v: float, omega: float) -> None:
        super().set_wheel_command(robot, v, omega)  # checks the wheels and clips to the limits
        state = self._robots[robot]
        self._cmd[robot].publish(twist(state.v, state.omega))

    def set_pose(self, robot: str, x: float, y: float, theta: float) -> dict:
        return {"ok": False, "reason": f"{robot} is a robot on ROS 2: it cannot be placed"}

    def remove_robot(self, robot: str) -> dict:
        if robot in self._cmd and robot in self._robots:
            self._cmd[robot].publish(twist(0.0, 0.0))
        return super().remove_robot(robot)

    def odometry_state(self, robot: str) -> dict:
        state = self._robot(robot)
        if state.odom is None:
            raise WorldError(f"robot {robot!r} has no odometer")
        o = self._odom[robot]
        p, tw = o["pose"]["pose"], o["twist"]["twist"]
        return {
            "x": p["position"]["x"],
            "y": p["position"]["y"],
            "theta": types.quaternion_yaw(p["orientation"]),
            "v": tw["linear"]["x"],
            "omega": tw["angular"]["z"],
        }

    def sense(self, sensor: str, carrier: str) -> dict:
        if sensor == "laser":
            self._robot(carrier)
            if "laser" not in self.spec["robots"][carrier]["sensors"]:
                raise WorldError(f"{carrier!r} carries no laser")
            scan = self._scan[carrier]
            n, top = len(scan["ranges"]), scan["range_max"]
            angles = [scan["angle_min"] + i * scan["angle_increment"] for i in range(n)]
            ranges = [r if math.isfinite(r) and r <= top else top for r in scan["ranges"]]
            return {"time": self.time, "angles": angles, "ranges": ranges, "max_range": top}
        return super().sense(sensor, carrier)

    def close(self) -> None:
        if not self.fabric.ros.closed:
            for robot, pub in sorted(self._cmd.items()):
                if robot in self._robots:
                    pub.publish(twist(0.0, 0.0))  # a robot stops with the run
            for subscription in self._subscriptions:
                subscription.close()
        self._subscriptions.clear()
        super().close()
