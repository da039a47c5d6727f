"""Plane geometry of the apartment: rooms, door gaps, walls and 2-D obstacle footprints.

Pure functions over plain data, shared by spec validation, world building and path planning, so
that the walls pybullet collides with and the map the planner searches are the same geometry.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np

EPS = 1e-6


def wrap(angle: float) -> float:
    """Angle folded into [-pi, pi), so headings compare and subtract safely."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def rect_contains(rect: Sequence[float], x: float, y: float, margin: float = 0.0) -> bool:
    """True when (x, y) lies in the rectangle shrunk by ``margin`` (boundary included)."""
    x0, y0, x1, y1 = rect
    return x0 + margin - EPS <= x <= x1 - margin + EPS and y0 + margin - EPS <= y <= y1 - margin + EPS


def rect_center(rect: Sequence[float]) -> tuple[float, float]:
    x0, y0, x1, y1 = rect
    return ((x0 + x1) / 2.0, (y0 + y1) / 2.0)


def room_at(rooms: dict[str, Sequence[float]], x: float, y: float) -> str | None:
    """The room containing the point; on a shared boundary (a door gap) the deeper one, then by name."""
    best: tuple[float, str] | None = None
    for name in sorted(rooms):
        x0, y0, x1, y1 = rooms[name]
        if rect_contains(rooms[name], x, y):
            depth = min(x - x0, x1 - x, y - y0, y1 - y)
            if best is None or depth > best[0] + EPS:
                best = (depth, name)
    return best[1] if best else None


def door_frame(door: dict, rooms: dict[str, Sequence[float]]) -> dict | None:
    """Where a door sits: the wall line, the gap and the normal pointing from its first room to the second.

    Returns None when the door is not on a wall shared by its two rooms (the spec check uses this).
    """
    a, b = door["between"]
    ra, rb = rooms[a], rooms[b]
    x, y = door["at"]
    half = door["width"] / 2.0
    # Vertical shared wall (x = const).
    for xa, xb, sign in ((ra[2], rb[0], 1.0), (ra[0], rb[2], -1.0)):
        if abs(xa - xb) < EPS and abs(x - xa) < EPS:
            lo, hi = max(ra[1], rb[1]), min(ra[3], rb[3])
            if lo - EPS <= y - half and y + half <= hi + EPS:
                return {"axis": "x", "coord": xa, "gap": (y - half, y + half), "normal": (sign, 0.0)}
    # Horizontal shared wall (y = const).
    for ya, yb, sign in ((ra[3], rb[1], 1.0), (ra[1], rb[3], -1.0)):
        if abs(ya - yb) < EPS and abs(y - ya) < EPS:
            lo, hi = max(ra[0], rb[0]), min(ra[2], rb[2])
            if lo - EPS <= x - half and x + half <= hi + EPS:
                return {"axis": "y", "coord": ya, "gap": (x - half, x + half), "normal": (0.0, sign)}
    return None


def _union(intervals: Iterable[tuple[float, float]]) -> list[tuple[float, float]]:
    merged: list[list[float]] = []
    for lo, hi in sorted(intervals):
        if merged and lo <= merged[-1][1] + EPS:
            merged[-1][1] = max(merged[-1][1], hi)
        else:
            merged.append([lo, hi])
    return [(lo, hi) for lo, hi in merged]


def wall_boxes(rooms: dict[str, Sequence[float]], doors: dict[str, dict], thickness: float) -> list[dict]:
    """Wall segments as boxes ``{"center": (x, y), "size": (sx, sy)}`` along room edges, minus door gaps.

    Room rectangles are wall centre lines; shared edges give one wall; corners are closed by
    extending outer ends by half the thickness, gap edges are not extended.
    """
    lines: dict[tuple[str, float], list[tuple[float, float]]] = {}
    for x0, y0, x1, y1 in rooms.values():
        for key, span in ((("y", y0), (x0, x1)), (("y", y1), (x0, x1)), (("x", x0), (y0, y1)), (("x", x1), (y0, y1))):
            lines.setdefault((key[0], round(key[1], 6)), []).append(span)
    gaps: dict[tuple[str, float], list[tuple[float, float]]] = {}
    for door in doors.values():
        frame = door_frame(door, rooms)
        if frame is not None:
            gaps.setdefault((frame["axis"], round(frame["coord"], 6)), []).append(frame["gap"])
    boxes: list[dict] = []
    half = thickness / 2.0
    for (axis, coord), spans in sorted(lines.items()):
        for lo, hi in _union(spans):
            pieces = [(lo - half, hi + half)]
            for glo, ghi in sorted(gaps.get((axis, coord), [])):
                cut: list[tuple[float, float]] = []
                for plo, phi in pieces:
                    if ghi <= plo or glo >= phi:
                        cut.append((plo, phi))
                        continue
                    if glo > plo + EPS:
                        cut.append((plo, glo))
                    if ghi < phi - EPS:
                        cut.append((ghi, phi))
                pieces = cut
            for plo, phi in pieces:
                mid, length = (plo + phi) / 2.0, phi - plo
                if axis == "y":
                    boxes.append({"center": (mid, coord), "size": (length, thickness)})
                else:
                    boxes.append({"center": (coord, mid), "size": (thickness, length)})
    return boxes


def box_footprint(center: Sequence[float], size: Sequence[float], yaw: float = 0.0) -> dict:
    """An oriented rectangle obstacle: centre, half extents and yaw (radians)."""
    return {
        "shape": "box",
        "center": (float(center[0]), float(center[1])),
        "half": (float(size[0]) / 2.0, float(size[1]) / 2.0),
        "yaw": float(yaw),
    }


def circle_footprint(center: Sequence[float], radius: float) -> dict:
    return {"shape": "circle", "center": (float(center[0]), float(center[1])), "radius": float(radius)}


def footprint_distance(points: np.ndarray, footprint: dict) -> np.ndarray:
    """Distance from each point (N x 2) to the footprint (0 inside)."""
    cx, cy = footprint["center"]
    d = points - np.array([cx, cy])
    if footprint["shape"] == "circle":
        return np.maximum(np.hypot(d[:, 0], d[:, 1]) - footprint["radius"], 0.0)
    c, s = math.cos(footprint["yaw"]), math.sin(footprint["yaw"])
    lx = np.abs(d[:, 0] * c + d[:, 1] * s) - footprint["half"][0]
    ly = np.abs(-d[:, 0] * s + d[:, 1] * c) - footprint["half"][1]
    return np.hypot(np.maximum(lx, 0.0), np.maximum(ly, 0.0))


def points_free(points: np.ndarray, footprints: Sequence[dict], clearance: float) -> np.ndarray:
    """Boolean mask of points farther than ``clearance`` from every footprint."""
    free = np.ones(len(points), dtype=bool)
    for fp in footprints:
        free &= footprint_distance(points, fp) > clearance
    return free


def segment_free(
    a: Sequence[float], b: Sequence[float], footprints: Sequence[dict], clearance: float, resolution: float = 0.02
) -> bool:
    """True when a disc of radius ``clearance`` swept from a to b touches no footprint."""
    length = math.hypot(b[0] - a[0], b[1] - a[1])
    n = max(2, int(math.ceil(length / resolution)) + 1)
    t = np.linspace(0.0, 1.0, n)[:, None]
    pts = np.asarray(a[:2], dtype=float) * (1.0 - t) + np.asarray(b[:2], dtype=float) * t
    return bool(points_free(pts, footprints, clearance).all())


def fridge_frame(device: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Centre, facing unit vector u (out through the door) and lateral s (on the right, seen from the front)."""
    phi = math.radians(device["facing"])
    u = np.array([math.cos(phi), math.sin(phi)])
    return np.array(device["at"], dtype=float), u, np.array([-u[1], u[0]])


def fridge_door_pose(device: dict, angle_deg: float, thickness: float) -> tuple[float, float, float]:
    """Centre (x, y) and yaw of a fridge door opened by ``angle_deg`` about its hinge, swinging outward."""
    w, d, _ = device["size"]
    c, u, s = fridge_frame(device)
    sign = 1.0 if device["hinge"] == "right" else -1.0
    hinge = c + u * (d / 2 + thickness / 2) + sign * s * (w / 2)
    a = math.radians(angle_deg)
    direction = math.cos(a) * (-sign * s) + math.sin(a) * u
    centre = hinge + direction * (w / 2)
    return float(centre[0]), float(centre[1]), math.atan2(direction[1], direction[0]) - math.pi / 2
