"""Functionalities that move robots: the ThinkingCap navigator, the wheels, door crossing, leading
and following with a bar, vacuum cleaning.

Navigation never reads the true pose: the ThinkingCap fuses the odometry with the reference pose
its configuration feeds it (a global pose from a localization, a device's pose relative to the
robot from visual tracking, or the odometry itself when backing out of a dock), and follows a
route planned on the map from that estimate.
"""

from __future__ import annotations

import math

import numpy as np

from ...sim.errors import WorldError
from ...sim.geometry import points_free, rect_center, wrap
from ...sim.navigation import PathFollower, steer_to
from ...sim.spec import static_footprints
from ..runtime import implements
from .poses import compose, inverse, relative
from .simulated import Simulated

FUSION_GAIN = 0.5  # weight of a new reference against the odometric prediction
PROGRESS_WINDOW = 25.0  # s without getting closer before navigation gives up


def arrival_point(ctx, room: str, radius: float) -> list:
    """Where "in ROOM" is reached: the free point nearest the room's centre that is at no place,
    so that a robot that went to a room is at the room (Appendix A's goto results)."""
    key = f"arrival/{room}/{radius}"
    if key not in ctx.cache:
        spec = ctx.world.spec
        x0, y0, x1, y1 = spec["rooms"][room]["rect"]
        xs, ys = np.meshgrid(np.arange(x0 + 0.05, x1, 0.05), np.arange(y0 + 0.05, y1, 0.05), indexing="ij")
        pts = np.stack([xs.ravel(), ys.ravel()], axis=1)
        ok = points_free(pts, static_footprints(spec), radius + 0.15)
        for info in spec["places"].values():
            tol = info["radius"] if info["radius"] is not None else spec["at_tolerance"]
            ok &= np.hypot(pts[:, 0] - info["pose"][0], pts[:, 1] - info["pose"][1]) > tol + 0.15
        if not ok.any():
            raise WorldError(f"no free point at no place in {room!r}")
        cx, cy = rect_center(spec["rooms"][room]["rect"])
        cand = pts[ok]
        k = int(np.argmin((cand[:, 0] - cx) ** 2 + (cand[:, 1] - cy) ** 2))
        ctx.cache[key] = [float(cand[k, 0]), float(cand[k, 1])]
    return ctx.cache[key]


class PoseFusion:
    """Odometry between references, blended with each new reference (heading from the odometry when
    the reference has none)."""

    def __init__(self) -> None:
        self.estimate = None
        self.odom = None

    def predict(self, odom) -> None:
        if self.estimate is not None and self.odom is not None:
            self.estimate = compose(self.estimate, relative(self.odom, odom))
        self.odom = list(odom)

    def correct(self, measured) -> None:
        theta = measured[2] if len(measured) > 2 else None
        if self.estimate is None:
            base = self.odom[2] if self.odom is not None else 0.0
            self.estimate = [measured[0], measured[1], base if theta is None else theta]
            return
        x, y, th = self.estimate
        x += FUSION_GAIN * (measured[0] - x)
        y += FUSION_GAIN * (measured[1] - y)
        if theta is not None:
            th = wrap(th + FUSION_GAIN * wrap(theta - th))
        self.estimate = [x, y, th]


class _Driving(Simulated):
    """Shared by the functionalities that command a robot's wheels directly."""

    def drive(self, v: float, omega: float) -> None:
        self.world.set_wheel_command(self.device, v, omega)

    def on_stop(self) -> None:
        if self.device in self.world.robots():
            self.world.stop(self.device)

    def limits(self) -> tuple:
        spec = self.world.spec["robots"][self.device]
        return spec["max_speed"], math.radians(spec["max_turn"])


@implements("tc")
class ThinkingCap(Simulated):
    """The ThinkingCap navigation controller (Appendix A tc). Modes: ``goto`` a room, ``goto-position``
    a place, ``dock`` at a place, ``undock`` from one; it terminates when the route is done."""

    rate = 10.0

    def on_start(self) -> None:
        self.mode, self.target, self.frame, self.obj = self.params[:4]
        self.odom_port = self.port_in("pose", "odom", self.device)
        self.ref_port = self.port_in("pose", self.frame, self.obj)
        self.fusion = PoseFusion()
        self.used_ref = None
        self.follower = None
        self.best = (math.inf, self.now)

    def _reference(self):
        """The robot's global pose implied by the latest reference, if a new one arrived."""
        if self.ref_port == self.odom_port or self.ref_port not in self._received:
            return None
        stamp = self._received[self.ref_port]
        if stamp == self.used_ref:
            return None
        self.used_ref = stamp
        ref = self.get(self.ref_port)
        if self.frame == "world":
            return ref
        device = self.world.spec["devices"].get(self.obj)
        if device is None:
            return None
        if device["kind"] == "fridge":
            anchor = [device["at"][0], device["at"][1], math.radians(device["facing"])]
        else:
            x, y, _ = self.world.position(self.obj)
            anchor = [x, y, None]
        if anchor[2] is not None and len(ref) > 2 and ref[2] is not None:
            return compose(anchor, inverse([ref[0], ref[1], ref[2]]))
        heading = self.fusion.estimate[2] if self.fusion.estimate else (self.fusion.odom or [0, 0, 0])[2]
        c, s = math.cos(heading), math.sin(heading)
        return [anchor[0] - (c * ref[0] - s * ref[1]), anchor[1] - (s * ref[0] + c * ref[1]), None]

    def _plan(self, start) -> PathFollower:
        vmax, wmax = (
            self.world.spec["robots"][self.device]["max_speed"],
            math.radians(self.world.spec["robots"][self.device]["max_turn"]),
        )
        follow = dict(max_speed=vmax, max_turn=wmax)
        if self.mode == "undock":
            back = (
                self.world.spec["places"][self.target]["approach"] if self.target in self.world.spec["places"] else 0.5
            )
            x, y, th = start
            return PathFollower(
                [[x - back * math.cos(th), y - back * math.sin(th), None]], reverse=True, tolerance=0.05, **follow
            )
        if self.mode == "goto":
            radius = self.world.spec["robots"][self.device]["radius"]
            goal = arrival_point(self.ctx, self.target, radius)
            path = self.world.plan_path(self.device, goal, start=start)
            return PathFollower(path, tolerance=0.12, **follow)
        path = self.world.plan_path(self.device, self.target, start=start)
        if self.mode == "dock" and len(path) >= 2:
            x, y, heading = path[-1]
            ax, ay = path[-2][:2]
            ahead = math.hypot(x - start[0], y - start[1]) < math.hypot(x - ax, y - ay) and abs(
                wrap(heading - start[2])
            ) < math.radians(45)
            if ahead:  # already on the docking line (a docking resumed): no going back
                path = path[-1:]
        return PathFollower(path, tolerance=0.03 if self.mode == "dock" else 0.05, **follow)

    def step(self) -> None:
        odom = self.get(self.odom_port)
        if odom is None:
            return
        self.fusion.predict(odom)
        if self.ref_port == self.odom_port:
            self.fusion.estimate = list(odom)
        else:
            ref = self._reference()
            if ref is not None:
                self.fusion.correct(ref)
        if self.fusion.estimate is None and self.frame != "world":
            self.fusion.estimate = list(odom)  # turn towards the target until the device is in view
        pose = self.fusion.estimate
        out = self.port_out("target-vel", self.device)
        if pose is None:
            self.put(out, [0.0, 0.0])  # waiting for the first global pose
            return
        if self.follower is None:
            try:
                self.follower = self._plan(pose)
            except WorldError as exc:
                self.fail(f"no route: {exc}")
                return
        v, omega = self.follower.command(pose)
        if self.follower.done:
            self.put(out, [0.0, 0.0])
            self.done(f"reached {self.target}")
            return
        self.put(out, [v, omega])
        goal = self.follower.waypoints[-1]
        left = math.hypot(goal[0] - pose[0], goal[1] - pose[1]) + len(self.follower.waypoints) - self.follower.index
        if left < self.best[0] - 0.05:
            self.best = (left, self.now)
        elif self.now - self.best[1] > PROGRESS_WINDOW:
            self.fail(f"no progress towards {self.target} for {PROGRESS_WINDOW:g} s")


@implements("wheel-actuators")
class WheelActuators(_Driving):
    """Drives the wheels with the velocity on its input; stops them when undeployed."""

    rate = 10.0
    timeout = 1.0

    def step(self) -> None:
        cmd = self.get(self.inputs[0]) if self.inputs else None
        if cmd is not None:
            try:
                self.drive(cmd[0], cmd[1])
            except WorldError as exc:
                self.fail(str(exc))


@implements("cross-door")
class CrossDoor(_Driving):
    """Crosses door ``?d`` on the door's pose relative to the robot (Table 3.3): follows a carrot on
    the door's axis and terminates 0.4 m past the door (clear of the wall)."""

    rate = 10.0
    clear = 0.4
    lookahead = 0.5

    def on_start(self) -> None:
        self.forward = None

    def step(self) -> None:
        door = self.params[0]
        pos = self.get(self.port_in("pos", self.device, door))
        orient = self.get(self.port_in("orient", self.device, door))
        if pos is None or orient is None:
            return
        n = (math.cos(orient), math.sin(orient))
        along = -(pos[0] * n[0] + pos[1] * n[1])
        if self.forward is None:
            self.forward = 1.0 if along < 0 else -1.0
        f = (n[0] * self.forward, n[1] * self.forward)
        s = along * self.forward
        if s >= self.clear:
            self.drive(0.0, 0.0)
            self.done(f"crossed {door}")
            return
        carrot = (pos[0] + f[0] * (s + self.lookahead), pos[1] + f[1] * (s + self.lookahead))
        vmax, wmax = self.limits()
        self.drive(*steer_to((0.0, 0.0, 0.0), carrot, max_speed=min(vmax, 0.2), max_turn=wmax, slow_radius=0.05))


@implements("follow-robot")
class FollowRobot(_Driving):
    """The follower of Experiment 2: keeps the bar's length behind the leader from distance, angle and
    relative speed."""

    rate = 10.0
    spacing = 1.0

    def on_start(self) -> None:
        self.v = 0.0

    def step(self) -> None:
        leader = self.params[0]
        d = self.get(self.port_in("distance", self.device, leader))
        a = self.get(self.port_in("angle", self.device, leader))
        speed = self.get(self.port_in("speed", self.device, leader)) or 0.0
        if d is None or a is None:
            return
        vmax, wmax = self.limits()
        dt = 1.0 / self.rate
        self.v = min(max(self.v + dt * (1.2 * (d - self.spacing) + 1.5 * speed), 0.0), vmax)
        self.drive(self.v, max(-wmax, min(wmax, 1.5 * a)))


@implements("lead-robot")
class LeadRobot(_Driving):
    """The leader of Experiment 2: drives on its own odometry to the person its postcondition names
    (``(at bar1 = operator-b)``), slowing down when the follower lags and failing if the bar would
    fall (the follower more than ``drop`` metres away)."""

    rate = 10.0
    spacing, slack, drop = 1.0, 0.3, 1.8
    cruise, crawl = 0.15, 0.04

    def on_start(self) -> None:
        self.follower = None
        self.goal = None

    def step(self) -> None:
        distance = self.get(self.inputs[0]) if self.inputs else None
        if distance is None:
            return
        if distance > self.drop:
            self.drive(0.0, 0.0)
            self.fail(f"the follower is {distance:.2f} m away: the bar would fall")
            return
        odom = self.world.sense("odometry", self.device)
        pose = [odom["x"], odom["y"], odom["theta"]]
        if self.follower is None:
            person = self.postcondition_value("at")
            if person is None or person not in self.world.spec["persons"]:
                self.fail("no person to carry to")
                return
            px, py = self.world.spec["persons"][person]["at"]
            reach = 0.6 + self.world.spec["persons"][person]["radius"]
            dx, dy = px - pose[0], py - pose[1]
            k = max(0.0, 1.0 - reach / max(math.hypot(dx, dy), 1e-9))
            self.goal = (person, [pose[0] + k * dx, pose[1] + k * dy])
            _vmax, wmax = self.limits()
            self.follower = PathFollower(
                self.world.plan_path(self.device, self.goal[1], start=pose),
                max_speed=self.cruise,
                max_turn=wmax,
                tolerance=0.08,
            )
        self.follower.max_speed = self.cruise if distance < self.spacing + self.slack else self.crawl
        v, omega = self.follower.command(pose)
        if self.follower.done:
            self.drive(0.0, 0.0)
            self.done(f"brought the bar to {self.goal[0]}")
            return
        self.drive(v, omega)


def coverage_lanes(spec: dict, room: str, radius: float, spacing: float = 0.5) -> list:
    """Boustrophedon lane ends across a room, kept clear of walls and furniture."""
    x0, y0, x1, y1 = spec["rooms"][room]["rect"]
    margin = radius + 0.15
    fps = static_footprints(spec)
    points = []
    ys = np.arange(y0 + margin, y1 - margin + 1e-9, spacing)
    for i, y in enumerate(ys):
        xs = np.arange(x0 + margin, x1 - margin + 1e-9, 0.05)
        pts = np.stack([xs, np.full(len(xs), y)], axis=1)
        free = pts[points_free(pts, fps, radius + 0.05)]
        if len(free) == 0:
            continue
        ends = [list(free[0]), list(free[-1])]
        points.extend(ends if i % 2 == 0 else ends[::-1])
    return [[float(x), float(y)] for x, y in points]


class _Vacuum(Simulated):
    """Section 6.2.3: cleans ``?room`` lane by lane, slowly while the person is near."""

    rate = 10.0
    near = 1.5

    def on_start(self) -> None:
        self.follower = None

    def pose(self):
        raise NotImplementedError

    def person(self):
        return None

    def commanded(self, omega: float) -> None:
        """What was just commanded (for estimates that integrate it)."""

    def step(self) -> None:
        pose = self.pose()
        if pose is None:
            return
        room = self.params[0]
        spec = self.world.spec["robots"][self.device]
        if self.follower is None:
            lanes = coverage_lanes(self.world.spec, room, spec["radius"])
            if not lanes:
                self.fail(f"no free lane in {room}")
                return
            path = []
            start = pose
            for point in lanes:
                path.extend(self.world.plan_path(self.device, point, start=start))
                start = point
            self.follower = PathFollower(path, max_speed=0.25, max_turn=math.radians(spec["max_turn"]), tolerance=0.1)
        person = self.person()
        near = person is not None and math.hypot(person[0] - pose[0], person[1] - pose[1]) < self.near
        self.follower.max_speed = 0.1 if near else 0.25
        v, omega = self.follower.command(pose)
        self.world.set_wheel_command(self.device, v, omega)
        self.commanded(omega)
        if self.follower.done:
            self.world.stop(self.device)
            self.done(f"cleaned {room}")

    def on_stop(self) -> None:
        if self.device in self.world.robots():
            self.world.stop(self.device)


@implements("vacuum-cleaner")
class VacuumCleaner(_Vacuum):
    """Localizes with its odometry; the person's position comes from the person tracker."""

    def pose(self):
        return self.get(self.port_in("pose", self.device))

    def person(self):
        return self.get(self.port_in("pos", self.params[1]))


@implements("vacuum-cleaner-tracked")
class VacuumCleanerTracked(_Vacuum):
    """Localizes with the tracker's position of itself; the heading comes from the direction it moved
    in, and from the turns it commanded since."""

    def on_start(self) -> None:
        super().on_start()
        self.last = None
        self.heading = None

    def pose(self):
        pos = self.get(self.port_in("pos", self.device))
        if pos is None:
            return None
        if self.last is not None and math.hypot(pos[0] - self.last[0], pos[1] - self.last[1]) > 0.05:
            self.heading = math.atan2(pos[1] - self.last[1], pos[0] - self.last[0])
            self.last = list(pos)
        elif self.last is None:
            self.last = list(pos)
        if self.heading is None:
            self.world.set_wheel_command(self.device, 0.1, 0.0)
            return None
        return [pos[0], pos[1], self.heading]

    def commanded(self, omega: float) -> None:
        if self.heading is not None:
            self.heading = wrap(self.heading + omega / self.rate)
