"""The simulated PEIS-Home: a headless pybullet scene plus the kinematic state that moves in it.

pybullet is used as a geometry engine (collision queries, closest points, batched rays); nothing is
integrated dynamically, so a run is a pure function of the spec, the step, the seed and the
commands. Every method takes and returns plain data (names, numbers, lists, dicts) so that the same
world can later be served to other processes over a pub/sub fabric.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .bullet import pybullet, quiet
from .errors import WorldError
from .geometry import door_frame, fridge_door_pose, fridge_frame, rect_center, room_at, wall_boxes, wrap
from .spec import FRIDGE_WALL, validate_world

OBSTACLE_KINDS = frozenset({"wall", "furniture", "device", "door", "person", "robot"})
LAMP_ON = [1.0, 0.9, 0.4, 1.0]
LAMP_OFF = [0.35, 0.35, 0.35, 1.0]


@dataclass
class _Body:
    """What a pybullet body stands for, and how to draw it."""

    kind: str  # wall, furniture, device, door (a block in a gap), person, object, robot, lamp
    name: str
    shape: str  # box, cylinder, sphere
    size: tuple[float, float, float]
    color: list[float]


@dataclass
class _Robot:
    x: float
    y: float
    theta: float
    body: int
    v: float = 0.0
    omega: float = 0.0
    blocked: bool = False
    odom: list[float] | None = None
    odom_vel: tuple[float, float] = (0.0, 0.0)


@dataclass
class _Object:
    position: list[float]
    yaw: float
    body: int
    holder: str | None = None
    inside: str | None = None
    on: str | None = None


@dataclass
class _Fridge:
    angle: float  # degrees, 0 closed
    target: float
    door_body: int


def _quat(yaw: float) -> tuple[float, float, float, float]:
    return (0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0))


def _ok(**extra: Any) -> dict:
    return {"ok": True, "reason": "", **extra}


def _refused(reason: str) -> dict:
    return {"ok": False, "reason": reason}


class World:
    """A running apartment: build it from a spec, command it, step it, query it, close it."""

    def __init__(self, spec: dict, *, step: float = 0.05, seed: int = 0) -> None:
        if not step > 0:
            raise ValueError("step must be > 0")
        self.spec = validate_world(spec)
        self.step_size = float(step)
        self.seed = int(seed)
        self._ticks = 0
        self._rngs: dict[str, np.random.Generator] = {}
        self._p = pybullet()
        with quiet():
            self._cid = self._p.connect(self._p.DIRECT)
        self._bodies: dict[int, _Body] = {}
        self._rects = {n: r["rect"] for n, r in self.spec["rooms"].items()}
        self._robots: dict[str, _Robot] = {}
        self._objects: dict[str, _Object] = {}
        self._fridges: dict[str, _Fridge] = {}
        self._lamps = {n: d["on"] for n, d in self.spec["devices"].items() if d["kind"] == "lamp"}
        self._blocked: dict[str, int | None] = {n: None for n in self.spec["doors"]}
        with quiet():
            self._build()

    # ------------------------------------------------------------------ lifecycle

    def close(self) -> None:
        """Disconnect this world's pybullet client (other worlds are unaffected)."""
        if self._cid is not None:
            with quiet():
                self._p.disconnect(physicsClientId=self._cid)
            self._cid = None

    def __enter__(self) -> World:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def time(self) -> float:
        """Simulated seconds since the start (a whole number of steps)."""
        return round(self._ticks * self.step_size, 9)

    def rng(self, stream: str) -> np.random.Generator:
        """A noise generator per named stream, so one sensor's queries never shift another's noise."""
        if stream not in self._rngs:
            self._rngs[stream] = np.random.default_rng([self.seed, zlib.crc32(stream.encode())])
        return self._rngs[stream]

    # ------------------------------------------------------------------ building

    def _add_body(
        self,
        kind: str,
        name: str,
        shape: str,
        size: Sequence[float],
        position: Sequence[float],
        yaw: float = 0.0,
        color: Sequence[float] = (0.8, 0.8, 0.8, 1.0),
        collide: bool = True,
    ) -> int:
        p, cid = self._p, self._cid
        sx, sy, sz = (float(v) for v in size)
        if shape == "box":
            col = (
                p.createCollisionShape(p.GEOM_BOX, halfExtents=[sx / 2, sy / 2, sz / 2], physicsClientId=cid)
                if collide
                else -1
            )
            vis = p.createVisualShape(
                p.GEOM_BOX, halfExtents=[sx / 2, sy / 2, sz / 2], rgbaColor=list(color), physicsClientId=cid
            )
        elif shape == "cylinder":
            col = (
                p.createCollisionShape(p.GEOM_CYLINDER, radius=sx / 2, height=sz, physicsClientId=cid)
                if collide
                else -1
            )
            vis = p.createVisualShape(
                p.GEOM_CYLINDER, radius=sx / 2, length=sz, rgbaColor=list(color), physicsClientId=cid
            )
        else:
            col = -1
            vis = p.createVisualShape(p.GEOM_SPHERE, radius=sx / 2, rgbaColor=list(color), physicsClientId=cid)
        body = p.createMultiBody(
            baseMass=0,
            baseCollisionShapeIndex=col,
            baseVisualShapeIndex=vis,
            basePosition=list(position),
            baseOrientation=_quat(yaw),
            physicsClientId=cid,
        )
        self._bodies[body] = _Body(kind, name, shape, (sx, sy, sz), list(color))
        return body

    def _build(self) -> None:
        spec = self.spec
        h = spec["wall_height"]
        for i, wall in enumerate(wall_boxes(self._rects, spec["doors"], spec["wall_thickness"])):
            (cx, cy), (sx, sy) = wall["center"], wall["size"]
            self._add_body("wall", f"wall{i}", "box", (sx, sy, h), (cx, cy, h / 2), color=(0.9, 0.9, 0.85, 1.0))
        for name, item in sorted(spec["furniture"].items()):
            x0, y0, x1, y1 = item["rect"]
            self._add_body(
                "furniture",
                name,
                "box",
                (x1 - x0, y1 - y0, item["height"]),
                ((x0 + x1) / 2, (y0 + y1) / 2, item["height"] / 2),
                color=item["color"],
            )
        for name, device in sorted(spec["devices"].items()):
            if device["kind"] == "fridge":
                self._build_fridge(name, device)
            elif device["kind"] == "lamp":
                x, y = device["at"]
                self._add_body(
                    "lamp",
                    name,
                    "sphere",
                    (0.2, 0.2, 0.2),
                    (x, y, h - 0.15),
                    color=LAMP_ON if device["on"] else LAMP_OFF,
                    collide=False,
                )
            elif device.get("rect") is not None:
                x0, y0, x1, y1 = device["rect"]
                self._add_body(
                    "device",
                    name,
                    "box",
                    (x1 - x0, y1 - y0, device["height"]),
                    ((x0 + x1) / 2, (y0 + y1) / 2, device["height"] / 2),
                    color=device["color"],
                )
        for name, door in sorted(spec["doors"].items()):
            if door["blocked"]:
                self.block_door(name)
        for name, person in sorted(spec["persons"].items()):
            x, y = person["at"]
            self._add_body(
                "person",
                name,
                "cylinder",
                (2 * person["radius"], 2 * person["radius"], person["height"]),
                (x, y, person["height"] / 2),
                math.radians(person["yaw"]),
                person["color"],
            )
        for name, robot in sorted(spec["robots"].items()):
            x, y, yaw = robot["pose"]
            th = wrap(math.radians(yaw))
            body = self._add_body(
                "robot",
                name,
                "cylinder",
                (2 * robot["radius"], 2 * robot["radius"], robot["height"]),
                (x, y, robot["height"] / 2),
                th,
                robot["color"],
            )
            odom = [x, y, th] if "odometer" in robot["sensors"] else None
            self._robots[name] = _Robot(x, y, th, body, odom=odom)
        for name, obj in sorted(spec["objects"].items()):
            sx, sy, sz = obj["size"]
            position = list(obj["at"]) if obj["at"] is not None else [0.0, 0.0, sz / 2]
            body = self._add_body("object", name, "box", (sx, sy, sz), position, color=obj["color"])
            self._objects[name] = _Object(
                position, 0.0, body, holder=obj["held_by"], inside=obj["inside"], on=obj["on"]
            )
        for name in self._fridges:
            self._arrange_fridge(name)
        self._follow_holders()

    def _build_fridge(self, name: str, device: dict) -> None:
        """A hollow cabinet of five plates (so what is inside is seen only through the open door) and a door."""
        w, d, h = device["size"]
        t = FRIDGE_WALL
        c, u, s = fridge_frame(device)
        yaw = math.radians(device["facing"])
        color = device["color"]
        plates = [
            ((-d / 2 + t / 2) * u, (t, w, h), h / 2),  # back
            ((-w / 2 + t / 2) * s, (d, t, h), h / 2),  # side
            ((w / 2 - t / 2) * s, (d, t, h), h / 2),  # side
            (0 * u, (d, w, t), t / 2),  # bottom
            (0 * u, (d, w, t), h - t / 2),
        ]  # top
        for offset, size, z in plates:
            x, y = c + offset
            self._add_body("device", name, "box", size, (x, y, z), yaw, color)
        angle = device["open_angle"] if device["open"] else 0.0
        door = self._add_body("device", name, "box", (t, w, h), (0.0, 0.0, h / 2), yaw, color)
        self._fridges[name] = _Fridge(angle, angle, door)
        self._place_fridge_door(name)

    def _place_fridge_door(self, name: str) -> None:
        fridge = self._fridges[name]
        x, y, yaw = fridge_door_pose(self.spec["devices"][name], fridge.angle, FRIDGE_WALL)
        h = self.spec["devices"][name]["size"][2]
        self._p.resetBasePositionAndOrientation(fridge.door_body, (x, y, h / 2), _quat(yaw), physicsClientId=self._cid)

    def _arrange_fridge(self, name: str) -> None:
        """Objects inside a fridge stand on its floor, spread across its width in name order."""
        device = self.spec["devices"][name]
        w, _, _ = device["size"]
        c, _, s = fridge_frame(device)
        inside = sorted(o for o, st in self._objects.items() if st.inside == name)
        span = w / 2 - FRIDGE_WALL - 0.06
        for i, obj in enumerate(inside):
            offset = 0.0 if len(inside) == 1 else -span + 2 * span * i / (len(inside) - 1)
            x, y = c + s * offset
            sz = self.spec["objects"][obj]["size"][2]
            self._set_object(obj, [float(x), float(y), FRIDGE_WALL + sz / 2], math.radians(device["facing"]))

    def _set_object(self, name: str, position: list[float], yaw: float) -> None:
        state = self._objects[name]
        if state.position == position and state.yaw == yaw:
            return
        state.position, state.yaw = position, yaw
        self._p.resetBasePositionAndOrientation(state.body, position, _quat(yaw), physicsClientId=self._cid)

    # ------------------------------------------------------------------ names and lookups

    def _robot(self, name: str) -> _Robot:
        if name not in self._robots:
            raise WorldError(f"no robot named {name!r}")
        return self._robots[name]

    def _object(self, name: str) -> _Object:
        if name not in self._objects:
            raise WorldError(f"no object named {name!r}")
        return self._objects[name]

    def _device(self, name: str) -> dict:
        if name not in self.spec["devices"]:
            raise WorldError(f"no device named {name!r}")
        return self.spec["devices"][name]

    def robots(self) -> list[str]:
        """Names of the robots still in the world, sorted."""
        return sorted(self._robots)

    def objects(self) -> list[str]:
        return sorted(self._objects)

    def carrier(self, name: str) -> dict:
        """The spec of a robot or device (sensors, actuators, functionalities)."""
        if name in self._robots:
            return self.spec["robots"][name]
        if name in self.spec["devices"]:
            return self.spec["devices"][name]
        raise WorldError(f"no robot or device named {name!r}")

    def pose(self, robot: str) -> tuple[float, float, float]:
        """Ground-truth pose (x, y, heading in radians)."""
        r = self._robot(robot)
        return (r.x, r.y, r.theta)

    def velocity(self, robot: str) -> tuple[float, float]:
        """The wheel command in force (v m/s, omega rad/s)."""
        r = self._robot(robot)
        return (r.v, r.omega)

    def is_blocked(self, robot: str) -> bool:
        """True when the last step's translation was cut short by an obstacle."""
        return self._robot(robot).blocked

    def position(self, name: str) -> tuple[float, float, float]:
        """Where a thing is (x, y, z of its reference point): robot, object, person, device, door or place."""
        spec = self.spec
        if name in self._robots:
            r = self._robots[name]
            return (r.x, r.y, spec["robots"][name]["height"] / 2)
        if name in self._objects:
            return tuple(self._objects[name].position)
        if name in spec["persons"]:
            person = spec["persons"][name]
            return (person["at"][0], person["at"][1], person["height"] / 2)
        if name in spec["devices"]:
            return self._device_point(name)
        if name in spec["doors"]:
            x, y = spec["doors"][name]["at"]
            return (x, y, 1.0)
        if name in spec["places"]:
            x, y, _ = spec["places"][name]["pose"]
            return (x, y, 0.0)
        raise WorldError(f"nothing named {name!r}")

    def _device_point(self, name: str) -> tuple[float, float, float]:
        device = self.spec["devices"][name]
        if device["kind"] == "fridge":
            return (device["at"][0], device["at"][1], device["size"][2] / 2)
        if device.get("rect") is not None:
            x, y = rect_center(device["rect"])
            return (x, y, device["height"] / 2)
        if device["kind"] == "lamp":
            return (device["at"][0], device["at"][1], self.spec["wall_height"] - 0.15)
        if device["place"] is not None:
            x, y, _ = self.spec["places"][device["place"]]["pose"]
            return (x, y, device.get("height", 0.3) / 2)
        if device["room"] is not None:
            x, y = rect_center(self._rects[device["room"]])
            return (x, y, 1.0)
        raise WorldError(f"device {name!r} has no location")

    def room_at(self, x: float, y: float) -> str | None:
        return room_at(self._rects, x, y)

    def room_of(self, name: str) -> str | None:
        """The room a robot, object, person or located device is in (None if it is nowhere)."""
        if name in self._objects and self._objects[name].holder is not None:
            return self.room_of(self._objects[name].holder)
        if name in self.spec["devices"]:
            return self.spec["devices"][name]["room"]
        x, y, _ = self.position(name)
        return room_at(self._rects, x, y)

    def place_of(self, name: str) -> str | None:
        """The place a robot, object or person is at: the nearest place within its radius (docking aside)."""
        spec = self.spec
        if name in self._objects:
            state = self._objects[name]
            if state.holder is not None:
                return self.place_of(state.holder)
            if state.inside is not None:
                return spec["devices"][state.inside]["place"]
        if name in spec["persons"] and spec["persons"][name]["place"] is not None:
            return spec["persons"][name]["place"]
        if name in spec["devices"]:
            return spec["devices"][name]["place"]
        x, y, _ = self.position(name)
        room = room_at(self._rects, x, y)
        best: tuple[float, str] | None = None
        for place, info in sorted(spec["places"].items()):
            if info["room"] != room:
                continue
            dist = math.hypot(info["pose"][0] - x, info["pose"][1] - y)
            radius = info["radius"] if info["radius"] is not None else spec["at_tolerance"]
            if dist <= radius + 1e-9 and (best is None or dist < best[0] - 1e-12):
                best = (dist, place)
        return best[1] if best else None

    def docked_at(self, robot: str) -> str | None:
        """The dockable place the robot sits on, within the dock tolerances of its pose."""
        r = self._robot(robot)
        tol = self.spec["dock_tolerance"]
        htol = math.radians(self.spec["dock_heading_tolerance"])
        for place, info in sorted(self.spec["places"].items()):
            if not info["dockable"]:
                continue
            px, py, pyaw = info["pose"]
            if math.hypot(px - r.x, py - r.y) <= tol and abs(wrap(math.radians(pyaw) - r.theta)) <= htol:
                return place
        return None

    def holder_of(self, obj: str) -> str | None:
        return self._object(obj).holder

    def container_of(self, obj: str) -> str | None:
        return self._object(obj).inside

    def held_by(self, holder: str) -> list[str]:
        return sorted(o for o, st in self._objects.items() if st.holder == holder)

    # ------------------------------------------------------------------ stepping and motion

    def step(self, n: int = 1) -> None:
        """Advance simulated time by ``n`` steps: fridge doors, then robots in name order, then carried objects."""
        for _ in range(n):
            for name in sorted(self._fridges):
                self._move_fridge_door(name)
            for name in sorted(self._robots):
                self._move_robot(name)
            self._follow_holders()
            self._ticks += 1

    def set_wheel_command(self, robot: str, v: float, omega: float) -> None:
        """Set forward speed (m/s) and turn rate (rad/s), clipped to the robot's limits; kept until changed."""
        state = self._robot(robot)
        spec = self.spec["robots"][robot]
        if "wheels" not in spec["actuators"]:
            raise WorldError(f"robot {robot!r} has no wheels")
        vmax, wmax = spec["max_speed"], math.radians(spec["max_turn"])
        state.v = float(min(max(v, -vmax), vmax))
        state.omega = float(min(max(omega, -wmax), wmax))

    def stop(self, robot: str) -> None:
        self.set_wheel_command(robot, 0.0, 0.0)

    def set_pose(self, robot: str, x: float, y: float, theta: float) -> dict:
        """Place a robot (a scenario set-up or a test); refused when that would overlap an obstacle."""
        state = self._robot(robot)
        if self._collides(robot, x, y):
            self._put_robot(state, state.x, state.y, state.theta)
            return _refused(f"{robot} would overlap an obstacle at ({x:.2f}, {y:.2f})")
        self._put_robot(state, float(x), float(y), wrap(float(theta)))
        self._follow_holders()
        return _ok()

    def _put_robot(self, state: _Robot, x: float, y: float, theta: float) -> None:
        state.x, state.y, state.theta = x, y, theta
        height = self._bodies[state.body].size[2]
        self._p.resetBasePositionAndOrientation(state.body, (x, y, height / 2), _quat(theta), physicsClientId=self._cid)

    def _collides(self, robot: str, x: float, y: float) -> bool:
        """Would the robot's cylinder at (x, y) penetrate a wall, furniture, device, person or robot?"""
        state = self._robots[robot]
        body = self._bodies[state.body]
        r, height = body.size[0] / 2, body.size[2]
        self._p.resetBasePositionAndOrientation(
            state.body, (x, y, height / 2), _quat(state.theta), physicsClientId=self._cid
        )
        found = (
            self._p.getOverlappingObjects(
                [x - r - 0.01, y - r - 0.01, 0.0], [x + r + 0.01, y + r + 0.01, height], physicsClientId=self._cid
            )
            or ()
        )
        for other, _link in found:
            info = self._bodies.get(other)
            if other == state.body or info is None or info.kind not in OBSTACLE_KINDS:
                continue
            for point in self._p.getClosestPoints(state.body, other, 0.0, physicsClientId=self._cid):
                if point[8] < -1e-5:
                    return True
        return False

    def contact_bearings(self, robot: str, margin: float) -> list[float]:
        """World-frame bearings from the robot's centre to obstacles within ``margin`` of its body."""
        state = self._robot(robot)
        body = self._bodies[state.body]
        r, height = body.size[0] / 2, body.size[2]
        x, y = state.x, state.y
        found = (
            self._p.getOverlappingObjects(
                [x - r - margin, y - r - margin, 0.0],
                [x + r + margin, y + r + margin, height],
                physicsClientId=self._cid,
            )
            or ()
        )
        bearings = []
        for other, _link in sorted(set(found)):
            info = self._bodies.get(other)
            if other == state.body or info is None or info.kind not in OBSTACLE_KINDS:
                continue
            for point in self._p.getClosestPoints(state.body, other, margin, physicsClientId=self._cid):
                bearings.append(math.atan2(point[5][1] - y, point[5][0] - x))
        return bearings

    def _move_robot(self, name: str) -> None:
        """Unicycle integration over one step; translation stops short of any obstacle, turning never does."""
        state = self._robots[name]
        dt = self.step_size
        v, w = state.v, state.omega
        state.blocked = False
        if v == 0.0 and w == 0.0:
            state.odom_vel = (0.0, 0.0)
            return
        th0 = state.theta
        th1 = th0 + w * dt
        if abs(w) < 1e-9:
            dx, dy = v * dt * math.cos(th0), v * dt * math.sin(th0)
        else:
            dx = v / w * (math.sin(th1) - math.sin(th0))
            dy = -v / w * (math.cos(th1) - math.cos(th0))
        fraction = 1.0
        if (dx or dy) and self._collides(name, state.x + dx, state.y + dy):
            lo, hi = 0.0, 1.0
            for _ in range(8):
                mid = (lo + hi) / 2
                if self._collides(name, state.x + mid * dx, state.y + mid * dy):
                    hi = mid
                else:
                    lo = mid
            fraction = lo
            state.blocked = True
        x0, y0 = state.x, state.y
        self._put_robot(state, state.x + fraction * dx, state.y + fraction * dy, wrap(th1))
        self._integrate_odometry(name, state, math.hypot(state.x - x0, state.y - y0) * (1 if v >= 0 else -1), w * dt)

    def _integrate_odometry(self, name: str, state: _Robot, dd: float, dth: float) -> None:
        """Dead reckoning from the motion actually made, with noise that grows with distance and turning."""
        if state.odom is None:
            return
        params = self.spec["robots"][name]["sensors"]["odometer"]
        rng = self.rng(f"{name}/odometer")
        dd_m = dd * (1.0 + rng.normal(0.0, params["trans_noise"]))
        sigma = params["rot_noise"] * abs(dth) + params["drift"] * abs(dd)
        dth_m = dth + (rng.normal(0.0, sigma) if sigma > 0 else 0.0)
        x, y, th = state.odom
        mid = th + dth_m / 2
        state.odom = [x + dd_m * math.cos(mid), y + dd_m * math.sin(mid), wrap(th + dth_m)]
        state.odom_vel = (dd_m / self.step_size, dth_m / self.step_size)

    def odometry_state(self, robot: str) -> dict:
        """The dead-reckoned pose and velocity (used by the odometer sensor)."""
        state = self._robot(robot)
        if state.odom is None:
            raise WorldError(f"robot {robot!r} has no odometer")
        return {
            "x": state.odom[0],
            "y": state.odom[1],
            "theta": state.odom[2],
            "v": state.odom_vel[0],
            "omega": state.odom_vel[1],
        }

    def _follow_holders(self) -> None:
        """Carried objects ride on top of their robot, in front of a fridge or in a person's hands."""
        for name in sorted(self._objects):
            state = self._objects[name]
            holder = state.holder
            if holder is None:
                continue
            sz = self.spec["objects"][name]["size"][2]
            if holder in self._robots:
                r = self._robots[holder]
                top = self.spec["robots"][holder]["height"]
                self._set_object(name, [r.x, r.y, top + sz / 2 + 1e-3], r.theta)
            elif holder in self.spec["persons"]:
                person = self.spec["persons"][holder]
                self._set_object(name, [person["at"][0], person["at"][1], person["height"] + sz / 2 + 1e-3], 0.0)
            else:
                device = self.spec["devices"][holder]
                if device["kind"] == "fridge":
                    c, u, _ = fridge_frame(device)
                    x, y = c + u * (device["size"][1] / 2 - 0.08)
                    self._set_object(name, [float(x), float(y), device["size"][2] / 2], math.radians(device["facing"]))
                else:
                    x, y, z = self._device_point(holder)
                    self._set_object(name, [x, y, 2 * z + sz / 2], 0.0)

    # ------------------------------------------------------------------ devices

    def _move_fridge_door(self, name: str) -> None:
        """The motorised door turns toward its target; it stalls rather than push through a robot."""
        fridge = self._fridges[name]
        if fridge.angle == fridge.target:
            return
        speed = self.spec["devices"][name]["door_speed"] * self.step_size
        delta = max(-speed, min(speed, fridge.target - fridge.angle))
        previous = fridge.angle
        fridge.angle = fridge.target if abs(fridge.target - fridge.angle) <= speed else fridge.angle + delta
        self._place_fridge_door(name)
        for robot in self._robots.values():
            if any(
                pt[8] < -1e-5
                for pt in self._p.getClosestPoints(fridge.door_body, robot.body, 0.0, physicsClientId=self._cid)
            ):
                fridge.angle = previous
                self._place_fridge_door(name)
                return

    def fridge_door(self, fridge: str, command: str) -> dict:
        """Start opening or closing a fridge door ("open" / "close"); it moves at door_speed while stepping."""
        device = self._device(fridge)
        if device["kind"] != "fridge":
            raise WorldError(f"{fridge!r} is not a fridge")
        if command not in ("open", "close"):
            return _refused(f"unknown fridge command {command!r} (open or close)")
        self._fridges[fridge].target = device["open_angle"] if command == "open" else 0.0
        return _ok()

    def door_angle(self, fridge: str) -> float:
        """How far the fridge door is open, in degrees (0 closed)."""
        if fridge not in self._fridges:
            raise WorldError(f"no fridge named {fridge!r}")
        return self._fridges[fridge].angle

    def is_open(self, device: str) -> bool:
        """A fridge is open when its door has reached its open angle."""
        if device not in self._fridges:
            return False
        return self._fridges[device].angle >= self.spec["devices"][device]["open_angle"] - 1e-9

    def set_lamp(self, lamp: str, on: bool) -> dict:
        """Switch a lamp on or off (its room's light level changes at once)."""
        if lamp not in self._lamps:
            raise WorldError(f"no lamp named {lamp!r}")
        self._lamps[lamp] = bool(on)
        for info in self._bodies.values():
            if info.kind == "lamp" and info.name == lamp:
                info.color = list(LAMP_ON if on else LAMP_OFF)
        return _ok()

    def lamp_on(self, lamp: str) -> bool:
        if lamp not in self._lamps:
            raise WorldError(f"no lamp named {lamp!r}")
        return self._lamps[lamp]

    def light_level(self, room: str) -> float:
        """Ambient light of the room plus the intensity of each lamp on in it."""
        if room not in self._rects:
            raise WorldError(f"no room named {room!r}")
        level = self.spec["rooms"][room]["ambient"]
        for lamp, on in sorted(self._lamps.items()):
            if on and self.spec["devices"][lamp]["room"] == room:
                level += self.spec["devices"][lamp]["intensity"]
        return level

    def is_lit(self, room: str | None) -> bool:
        return room is not None and self.light_level(room) >= self.spec["light_threshold"] - 1e-12

    def block_door(self, door: str) -> dict:
        """Put an obstacle in a door gap: robots cannot pass and paths avoid it."""
        if door not in self.spec["doors"]:
            raise WorldError(f"no door named {door!r}")
        if self._blocked[door] is None:
            info = self.spec["doors"][door]
            x, y = info["at"]
            t, w, h = self.spec["wall_thickness"], info["width"], self.spec["wall_height"]
            frame = door_frame(info, self._rects)
            size = (t, w, h) if frame["axis"] == "x" else (w, t, h)
            for robot, state in sorted(self._robots.items()):
                half = self._bodies[state.body].size[0] / 2
                if abs(state.x - x) < size[0] / 2 + half and abs(state.y - y) < size[1] / 2 + half:
                    return _refused(f"{robot} is standing in {door}")
            self._blocked[door] = self._add_body("door", door, "box", size, (x, y, h / 2), color=(0.5, 0.3, 0.2, 1.0))
        return _ok()

    def unblock_door(self, door: str) -> dict:
        if door not in self.spec["doors"]:
            raise WorldError(f"no door named {door!r}")
        body = self._blocked[door]
        if body is not None:
            self._p.removeBody(body, physicsClientId=self._cid)
            del self._bodies[body]
            self._blocked[door] = None
        return _ok()

    def blocked_doors(self) -> list[str]:
        return sorted(d for d, b in self._blocked.items() if b is not None)

    def remove_robot(self, robot: str) -> dict:
        """Take a robot out of the world (switched off); what it carried drops to the floor beside it."""
        state = self._robot(robot)
        for obj in self.held_by(robot):
            sz = self.spec["objects"][obj]["size"][2]
            self._objects[obj].holder = None
            self._set_object(obj, [state.x, state.y, sz / 2], state.theta)
        self._p.removeBody(state.body, physicsClientId=self._cid)
        del self._bodies[state.body]
        del self._robots[robot]
        return _ok()

    # ------------------------------------------------------------------ manipulation

    def _reach_of(self, holder: str) -> float | None:
        spec = self.carrier(holder)
        for name in ("gripper", "manipulator"):
            if name in spec["actuators"]:
                return spec["actuators"][name]["reach"]
        return None

    def _holder_body_radius(self, name: str) -> float:
        if name in self._robots:
            return self.spec["robots"][name]["radius"]
        if name in self.spec["persons"]:
            return self.spec["persons"][name]["radius"]
        return 0.0

    def _distance(self, a: str, b: str) -> float:
        ax, ay, _ = self.position(a)
        bx, by, _ = self.position(b)
        return math.hypot(ax - bx, ay - by)

    def pick(self, holder: str, obj: str) -> dict:
        """Grasp an object with a robot's gripper or a device's manipulator (``have-object``)."""
        state = self._object(obj)
        reach = self._reach_of(holder)
        if reach is None:
            return _refused(f"{holder} has no gripper or manipulator")
        if state.holder is not None:
            return _refused(f"{obj} is held by {state.holder}")
        if state.inside is not None and state.inside != holder and not self.is_open(state.inside):
            return _refused(f"{obj} is inside {state.inside}, which is closed")
        if state.inside != holder:
            if self.room_of(holder) != self.room_of(obj):
                return _refused(f"{obj} is not in the same room as {holder}")
            if self._distance(holder, obj) > self._holder_body_radius(holder) + reach:
                return _refused(f"{obj} is out of reach of {holder}")
        previous = state.inside
        state.holder, state.inside, state.on = holder, None, None
        if previous is not None:
            self._arrange_fridge(previous)
        self._follow_holders()
        return _ok()

    def give(self, holder: str, receiver: str, obj: str) -> dict:
        """Hand a held object to a robot, person or device within reach (a fridge hands out only when open)."""
        state = self._object(obj)
        if state.holder != holder:
            return _refused(f"{holder} does not hold {obj}")
        if (
            receiver not in self._robots
            and receiver not in self.spec["persons"]
            and receiver not in self.spec["devices"]
        ):
            raise WorldError(f"no robot, person or device named {receiver!r}")
        if holder in self._fridges and not self.is_open(holder):
            return _refused(f"{holder} is closed")
        reach = self._reach_of(holder) or 0.0
        near = self._distance(holder, receiver) <= self._holder_body_radius(holder) + reach + self._holder_body_radius(
            receiver
        )
        docked = (
            receiver in self._robots
            and self.docked_at(receiver) is not None
            and self.docked_at(receiver) == self.spec["devices"].get(holder, {}).get("place")
        )
        if not (near or docked):
            return _refused(f"{receiver} is out of reach of {holder}")
        state.holder = receiver
        self._follow_holders()
        return _ok()

    def put_down(self, holder: str, obj: str, on: str | None = None) -> dict:
        """Release a held object: on a piece of furniture or into an open fridge within reach, else on the floor."""
        state = self._object(obj)
        if state.holder != holder:
            return _refused(f"{holder} does not hold {obj}")
        sx, sy, sz = self.spec["objects"][obj]["size"]
        reach = self._reach_of(holder) or 0.0
        if on is None and holder in self._fridges:
            on = holder
        if on is not None and on in self._fridges:
            if not self.is_open(on):
                return _refused(f"{on} is closed")
            if on != holder and self._distance(holder, on) > self._holder_body_radius(holder) + reach + 0.3:
                return _refused(f"{on} is out of reach of {holder}")
            state.holder, state.inside = None, on
            self._arrange_fridge(on)
            return _ok()
        if holder not in self._robots:
            return _refused(f"{holder} can only put objects back inside itself")
        r = self._robots[holder]
        radius = self.spec["robots"][holder]["radius"]
        if on is None:
            d = radius + max(sx, sy) / 2 + 0.05
            x, y = r.x + d * math.cos(r.theta), r.y + d * math.sin(r.theta)
            state.holder, state.on = None, None
            self._set_object(obj, [x, y, sz / 2], r.theta)
            return _ok()
        if on not in self.spec["furniture"]:
            raise WorldError(f"no furniture or fridge named {on!r}")
        x0, y0, x1, y1 = self.spec["furniture"][on]["rect"]
        x = min(max(r.x, x0 + sx / 2), x1 - sx / 2)
        y = min(max(r.y, y0 + sy / 2), y1 - sy / 2)
        if math.hypot(x - r.x, y - r.y) > radius + reach:
            return _refused(f"{on} is out of reach of {holder}")
        state.holder, state.on = None, on
        self._set_object(obj, [x, y, self.spec["furniture"][on]["height"] + sz / 2], r.theta)
        return _ok()

    # ------------------------------------------------------------------ rays and line of sight

    def cast_rays(
        self, starts: Sequence[Sequence[float]], ends: Sequence[Sequence[float]]
    ) -> list[tuple[str | None, str | None, float]]:
        """Batched ray test: for each ray (kind, name, fraction) of the first body hit, or (None, None, 1.0)."""
        out: list[tuple[str | None, str | None, float]] = []
        if not starts:
            return out
        for chunk in range(0, len(starts), 16000):
            results = self._p.rayTestBatch(
                list(starts[chunk : chunk + 16000]), list(ends[chunk : chunk + 16000]), physicsClientId=self._cid
            )
            for hit in results:
                info = self._bodies.get(hit[0])
                if info is None:
                    out.append((None, None, 1.0))
                else:
                    out.append((info.kind, info.name, float(hit[2])))
        return out

    def target_point(self, name: str, eye_z: float) -> tuple[float, float, float]:
        """The point a line of sight aims at: a body's centre, or a door/place at the observer's eye height."""
        x, y, z = self.position(name)
        bodiless = name in self.spec["doors"] or (name in self.spec["places"] and name not in self.spec["devices"])
        if bodiless:
            z = min(max(eye_z, 0.05), self.spec["wall_height"] - 0.05)
        return (x, y, z)

    def lines_of_sight(self, queries: Sequence[tuple[str, Sequence[float], str]]) -> list[bool]:
        """For each (observer, eye point, target) whether the target is seen unobstructed.

        The first hit must belong to the target (or to an object it carries); for doors and places,
        which have no body, nothing may be hit before the point (a block in the door counts as the
        door). Objects the observer carries never obstruct.
        """
        if not queries:
            return []
        ends = [self.target_point(target, eye[2]) for _obs, eye, target in queries]
        starts = [tuple(eye) for _obs, eye, _t in queries]
        hits = self.cast_rays(starts, ends)
        out = []
        for (observer, eye, target), end, hit in zip(queries, ends, hits):
            carried = set(self.held_by(observer))
            while hit[1] in carried and hit[0] == "object" and hit[2] < 1.0:
                start = tuple(s + (e - s) * (hit[2] + 1e-4) for s, e in zip(eye, end))
                eye = start
                hit = self.cast_rays([start], [end])[0]
            out.append(self._sees(target, hit))
        return out

    def _sees(self, target: str, hit: tuple[str | None, str | None, float]) -> bool:
        kind, name, _fraction = hit
        if kind is None:
            return True
        if name == target and kind != "wall":
            return True
        return kind == "object" and self._objects.get(name) is not None and self._objects[name].holder == target

    # ------------------------------------------------------------------ snapshots for traces

    def snapshot(self) -> dict:
        """The changing state as plain data: time, robot poses, objects, devices, doors."""
        return {
            "time": self.time,
            "robots": {
                n: {"pose": [r.x, r.y, r.theta], "v": r.v, "omega": r.omega, "blocked": r.blocked}
                for n, r in sorted(self._robots.items())
            },
            "objects": {
                n: {"position": list(o.position), "holder": o.holder, "inside": o.inside, "on": o.on}
                for n, o in sorted(self._objects.items())
            },
            "fridges": {n: {"door_angle": f.angle, "open": self.is_open(n)} for n, f in sorted(self._fridges.items())},
            "lamps": dict(sorted(self._lamps.items())),
            "doors": {n: {"blocked": b is not None} for n, b in sorted(self._blocked.items())},
        }

    def scene(self) -> list[dict]:
        """Every drawn primitive with its current pose, for 3-D views (e.g. foxglove.SceneUpdate)."""
        out = []
        for body in sorted(self._bodies):
            info = self._bodies[body]
            pos, orn = self._p.getBasePositionAndOrientation(body, physicsClientId=self._cid)
            yaw = 2.0 * math.atan2(orn[2], orn[3])
            out.append(
                {
                    "id": body,
                    "kind": info.kind,
                    "name": info.name,
                    "shape": info.shape,
                    "position": list(pos),
                    "yaw": yaw,
                    "size": list(info.size),
                    "color": list(info.color),
                }
            )
        return out

    # ------------------------------------------------------------------ navigation

    def plan_path(
        self, robot: str, target: str | Sequence[float], *, start: Sequence[float] | None = None
    ) -> list[list[float | None]]:
        """Waypoints from the robot (or ``start``) to a place, room or [x, y]; see navigation.plan_path."""
        from .navigation import plan_path

        x, y, _ = self.pose(robot) if start is None else start
        return plan_path(
            self.spec, (x, y), target, radius=self.spec["robots"][robot]["radius"], blocked=self.blocked_doors()
        )
