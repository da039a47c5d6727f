"""Navigation primitives: a route over the room/door graph and controllers that follow it.

Planning reads only the world spec (plus which doors are blocked), and the controllers take the
pose estimate as an argument: which localisation feeds them is a functionality choice made by the
configuration planner, so ground truth never leaks into control unless a caller passes it in.
Waypoints are ``[x, y, heading]`` with heading in radians or None (no heading required there).
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Sequence

import numpy as np

from .errors import WorldError
from .geometry import door_frame, points_free, rect_center, room_at, segment_free, wrap
from .spec import static_footprints

Waypoint = list  # [x, y, heading | None]


# --------------------------------------------------------------------------- planning


def _goal(spec: dict, target: str | Sequence[float], radius: float, clearance: float) -> list[Waypoint]:
    """The final waypoints for a target: a place (via its approach point when dockable), a room, a door or a point."""
    if isinstance(target, str):
        if target in spec["places"]:
            place = spec["places"][target]
            x, y, yaw = place["pose"]
            heading = math.radians(yaw)
            if not place["dockable"]:
                return [[x, y, heading]]
            a = place["approach"]
            return [[x - a * math.cos(heading), y - a * math.sin(heading), heading], [x, y, heading]]
        if target in spec["rooms"]:
            return [
                [*_free_point_near(spec, target, rect_center(spec["rooms"][target]["rect"]), radius, clearance), None]
            ]
        if target in spec["doors"]:
            x, y = spec["doors"][target]["at"]
            return [[x, y, None]]
        raise WorldError(f"no place, room or door named {target!r}")
    if len(target) not in (2, 3):
        raise WorldError(f"a target point is [x, y] or [x, y, heading], got {target!r}")
    return [[float(target[0]), float(target[1]), None if len(target) == 2 else float(target[2])]]


def _room_grid(spec: dict, room: str, radius: float, clearance: float, cell: float = 0.05):
    """Cell centres of a room's interior and which of them a robot of this radius can stand on."""
    x0, y0, x1, y1 = spec["rooms"][room]["rect"]
    xs = np.arange(x0 + cell / 2, x1, cell)
    ys = np.arange(y0 + cell / 2, y1, cell)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    pts = np.stack([gx.ravel(), gy.ravel()], axis=1)
    free = points_free(pts, static_footprints(spec), radius + clearance).reshape(len(xs), len(ys))
    return xs, ys, free


def _free_point_near(
    spec: dict, room: str, point: Sequence[float], radius: float, clearance: float
) -> tuple[float, float]:
    xs, ys, free = _room_grid(spec, room, radius, clearance)
    if not free.any():
        raise WorldError(f"no free space for a robot of radius {radius} in {room!r}")
    ii, jj = np.nonzero(free)
    d = (xs[ii] - point[0]) ** 2 + (ys[jj] - point[1]) ** 2
    k = int(np.argmin(d))
    return (float(xs[ii[k]]), float(ys[jj[k]]))


def _door_route(
    spec: dict, start: Sequence[float], start_room: str, goal: Sequence[float], goal_room: str, blocked: set[str]
) -> list[tuple[str, str, str]]:
    """Doors to pass, as (door, from-room, to-room): Dijkstra over (door, room entered) by straight distances."""
    doors = {d: info for d, info in sorted(spec["doors"].items()) if d not in blocked}
    points = {d: tuple(info["at"]) for d, info in doors.items()}
    points["<start>"], points["<goal>"] = tuple(start[:2]), tuple(goal[:2])
    origin = ("<start>", start_room)
    best = {origin: 0.0}
    previous: dict[tuple[str, str], tuple[str, str]] = {}
    heap = [(0.0, origin)]
    done: set[tuple[str, str]] = set()
    end = ("<goal>", goal_room)
    while heap:
        cost, state = heapq.heappop(heap)
        if state in done:
            continue
        done.add(state)
        if state == end:
            break
        node, room = state
        successors = [
            ((d, next(r for r in info["between"] if r != room)), points[d])
            for d, info in doors.items()
            if room in info["between"] and d != node
        ]
        if room == goal_room:
            successors.append((end, points["<goal>"]))
        for nxt, point in successors:
            total = cost + math.dist(points[node], point)
            if nxt not in done and total < best.get(nxt, math.inf) - 1e-12:
                best[nxt] = total
                previous[nxt] = state
                heapq.heappush(heap, (total, nxt))
    if end not in done:
        raise WorldError(f"no open way from {start_room!r} to {goal_room!r}")
    route = []
    state = end
    while state != origin:
        state = previous[state]
        if state != origin:
            route.append(state)
    route.reverse()
    out = []
    for door, entered in route:
        here = next(r for r in doors[door]["between"] if r != entered)
        out.append((door, here, entered))
    return out


def _astar(
    spec: dict, room: str, a: Sequence[float], b: Sequence[float], radius: float, clearance: float
) -> list[list[float]]:
    """Grid A* inside one room around furniture, then shortcut to the fewest straight segments."""
    xs, ys, free = _room_grid(spec, room, radius, clearance)
    fps = static_footprints(spec)

    def cell_of(p: Sequence[float]) -> tuple[int, int]:
        i = int(np.clip(np.searchsorted(xs, p[0]) - 1, 0, len(xs) - 1))
        j = int(np.clip(np.searchsorted(ys, p[1]) - 1, 0, len(ys) - 1))
        if free[i, j]:
            return (i, j)
        ii, jj = np.nonzero(free)
        k = int(np.argmin((xs[ii] - p[0]) ** 2 + (ys[jj] - p[1]) ** 2))
        return (int(ii[k]), int(jj[k]))

    if not free.any():
        raise WorldError(f"no free space for a robot of radius {radius} in {room!r}")
    s, g = cell_of(a), cell_of(b)
    heap = [(0.0, 0.0, s)]
    came: dict[tuple[int, int], tuple[int, int]] = {}
    cost = {s: 0.0}
    moves = [(-1, 0), (1, 0), (0, -1), (0, 1), (-1, -1), (-1, 1), (1, -1), (1, 1)]
    while heap:
        _, c, cur = heapq.heappop(heap)
        if cur == g:
            break
        if c > cost[cur] + 1e-12:
            continue
        for di, dj in moves:
            n = (cur[0] + di, cur[1] + dj)
            if not (0 <= n[0] < len(xs) and 0 <= n[1] < len(ys)) or not free[n]:
                continue
            nc = c + math.hypot(di, dj)
            if nc < cost.get(n, math.inf) - 1e-12:
                cost[n] = nc
                came[n] = cur
                h = math.hypot(g[0] - n[0], g[1] - n[1])
                heapq.heappush(heap, (nc + h, nc, n))
    if g not in cost:
        raise WorldError(f"no way around the furniture in {room!r}")
    cells = [g]
    while cells[-1] != s:
        cells.append(came[cells[-1]])
    cells.reverse()
    pts = [list(a[:2])] + [[float(xs[i]), float(ys[j])] for i, j in cells] + [list(b[:2])]
    out = [pts[0]]
    k = 0
    while k < len(pts) - 1:
        far = k + 1
        for m in range(len(pts) - 1, k + 1, -1):
            if segment_free(pts[k], pts[m], fps, radius):
                far = m
                break
        out.append(pts[far])
        k = far
    return out[1:-1]


def plan_path(
    spec: dict,
    start: Sequence[float],
    target: str | Sequence[float],
    *,
    radius: float,
    blocked: Sequence[str] = (),
    clearance: float = 0.06,
    door_offset: float = 0.5,
) -> list[Waypoint]:
    """Waypoints from ``start`` to ``target`` (place, room, door or [x, y(, heading)]).

    Rooms are joined through door centres, each door passed straight: a point ``door_offset`` before
    it, its centre, a point after it. A straight stretch inside a room that would graze furniture,
    a device or a person is replaced by a grid A* detour within that room.
    """
    rects = {n: r["rect"] for n, r in spec["rooms"].items()}
    start_room = room_at(rects, start[0], start[1])
    if start_room is None:
        raise WorldError(f"start ({start[0]:.2f}, {start[1]:.2f}) is in no room")
    goal = _goal(spec, target, radius, clearance)
    goal_room = room_at(rects, goal[-1][0], goal[-1][1])
    if goal_room is None:
        raise WorldError(f"target {target!r} is in no room")
    route = _door_route(spec, start, start_room, goal[0], goal_room, set(blocked))
    # Pass points with the room each stretch lies in; door crossings are kept straight.
    legs: list[tuple[Waypoint, str | None]] = [([float(start[0]), float(start[1]), None], start_room)]
    for door, here, there in route:
        info = spec["doors"][door]
        frame = door_frame(info, rects)
        nx, ny = frame["normal"]
        if info["between"][0] != here:
            nx, ny = -nx, -ny
        cx, cy = info["at"]
        legs.append(([cx - nx * door_offset, cy - ny * door_offset, None], here))
        legs.append(([cx, cy, None], None))
        legs.append(([cx + nx * door_offset, cy + ny * door_offset, None], there))
    for wp in goal:
        legs.append((wp, goal_room))
    fps = static_footprints(spec)
    path: list[Waypoint] = [legs[0][0]]
    for (a, room_a), (b, room_b) in zip(legs, legs[1:]):
        if room_a is not None and room_a == room_b and not segment_free(a, b, fps, radius + clearance):
            path.extend([x, y, None] for x, y in _astar(spec, room_a, a, b, radius, clearance))
        path.append(b)
    return [wp for k, wp in enumerate(path[1:], 1) if k == len(path) - 1 or math.dist(wp[:2], path[k - 1][:2]) > 1e-6]


def undock_path(spec: dict, place: str) -> list[Waypoint]:
    """The single waypoint to back away to from a dockable place (its approach point); follow with reverse=True."""
    if place not in spec["places"]:
        raise WorldError(f"no place named {place!r}")
    info = spec["places"][place]
    x, y, yaw = info["pose"]
    h = math.radians(yaw)
    return [[x - info["approach"] * math.cos(h), y - info["approach"] * math.sin(h), None]]


# --------------------------------------------------------------------------- control


def steer_to(
    pose: Sequence[float],
    point: Sequence[float],
    *,
    max_speed: float,
    max_turn: float,
    reverse: bool = False,
    slow_radius: float = 0.3,
    min_speed: float = 0.03,
    gain: float = 2.0,
) -> tuple[float, float]:
    """(v, omega) that drives a unicycle at ``pose`` toward ``point``: turn on the spot first when far off."""
    x, y, theta = pose
    dx, dy = point[0] - x, point[1] - y
    dist = math.hypot(dx, dy)
    facing = theta + (math.pi if reverse else 0.0)
    err = wrap(math.atan2(dy, dx) - facing)
    omega = max(-max_turn, min(max_turn, gain * err))
    if abs(err) > math.radians(25):
        return (0.0, omega)
    v = max(min_speed, max_speed * min(1.0, dist / slow_radius)) * math.cos(err)
    return (-v if reverse else v, omega)


def turn_to(theta: float, heading: float, *, max_turn: float, gain: float = 2.0) -> float:
    """Turn rate that rotates from ``theta`` to ``heading`` on the spot."""
    return max(-max_turn, min(max_turn, gain * wrap(heading - theta)))


class PathFollower:
    """Follows waypoints from pose estimates; ends by turning to the last waypoint's heading, if any.

    Its state is the waypoint index and whether it is turning on the spot at a stop.
    """

    def __init__(
        self,
        waypoints: Sequence[Sequence[float | None]],
        *,
        max_speed: float = 0.3,
        max_turn: float = math.radians(90),
        tolerance: float = 0.04,
        pass_tolerance: float = 0.15,
        heading_tolerance: float = math.radians(3),
        reverse: bool = False,
        index: int = 0,
    ) -> None:
        if not waypoints:
            raise ValueError("a path needs at least one waypoint")
        self.waypoints = [list(w) + [None] * (3 - len(w)) for w in waypoints]
        self.max_speed, self.max_turn = max_speed, max_turn
        self.tolerance, self.pass_tolerance = tolerance, pass_tolerance
        self.heading_tolerance = heading_tolerance
        self.reverse = reverse
        self.index = index
        self.done = False
        self.aligning = False

    def command(self, pose: Sequence[float]) -> tuple[float, float]:
        """The wheel command for this pose estimate; (0, 0) once the path is done.

        A waypoint with a heading is a stop: reached within ``tolerance``, then turned to; one
        without is passed within ``pass_tolerance`` (the last one is always reached precisely).
        """
        if self.done:
            return (0.0, 0.0)
        last = len(self.waypoints) - 1
        while True:
            x, y, heading = self.waypoints[self.index]
            stop = self.index == last or heading is not None
            if math.hypot(x - pose[0], y - pose[1]) > (self.tolerance if stop else self.pass_tolerance):
                if not (self.aligning and stop):
                    break
            if heading is not None and abs(wrap(heading - pose[2])) > self.heading_tolerance:
                self.aligning = True
                return (0.0, turn_to(pose[2], heading, max_turn=self.max_turn))
            self.aligning = False
            if self.index == last:
                self.done = True
                return (0.0, 0.0)
            self.index += 1
        return steer_to(
            pose,
            (x, y),
            max_speed=self.max_speed,
            max_turn=self.max_turn,
            reverse=self.reverse,
            slow_radius=0.3 if stop else 0.05,
        )
