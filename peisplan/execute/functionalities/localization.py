"""Localization: global poses from range scans matched against the map, or from odometry alone.

Scan matching (Astrid's and Emil's "self-localization based on scan-matching techniques",
Section 7.2.2; the sonar localization of Experiment 2) scores a pose by how close the scan's end
points fall to the map's obstacles — a likelihood field computed once from the walls, furniture
and devices of the world spec that are tall enough for the scan to hit — the robot's map. The first
match searches widely around the odometry pose (a global fix), later ones track it from the
previous estimate moved by the odometry since.
"""

from __future__ import annotations

import math

import numpy as np

from ...sim.geometry import box_footprint, circle_footprint, footprint_distance, wall_boxes, wrap
from ..runtime import implements
from .poses import compose, relative
from .simulated import Simulated

FIELD_RESOLUTION = 0.04  # m per cell
FIELD_CLIP = 0.3  # m: beyond this an end point counts as an outlier (a robot not on the map)
MAX_BEAMS = 48


def footprints_at(spec: dict, height: float) -> list:
    """The static obstacles a horizontal scan at ``height`` can hit (a low charger is not on the
    map of a laser above it): walls, furniture, device bodies and persons taller than that."""
    rooms = {n: r["rect"] for n, r in spec["rooms"].items()}
    out = [
        box_footprint(w["center"], w["size"])
        for w in wall_boxes(rooms, spec["doors"], spec["wall_thickness"])
        if spec["wall_height"] > height
    ]
    boxes = [(item["rect"], item["height"]) for item in spec["furniture"].values()]
    boxes += [
        (d["rect"], d["height"])
        for d in spec["devices"].values()
        if d["kind"] != "fridge" and d.get("rect") is not None
    ]
    for (x0, y0, x1, y1), top in boxes:
        if top > height:
            out.append(box_footprint(((x0 + x1) / 2, (y0 + y1) / 2), (x1 - x0, y1 - y0)))
    for d in spec["devices"].values():
        if d["kind"] == "fridge" and d["size"][2] > height:
            out.append(box_footprint(d["at"], d["size"][:2], math.radians(d["facing"])))
    out += [circle_footprint(p["at"], p["radius"]) for p in spec["persons"].values() if p["height"] > height]
    return out


def surface_distance(points: np.ndarray, footprint: dict) -> np.ndarray:
    """Distance to a footprint's outline, from outside or inside: a beam ends on a surface, so an
    end point deep inside a wall fits no better than one in front of it."""
    outside = footprint_distance(points, footprint)
    cx, cy = footprint["center"]
    d = points - np.array([cx, cy])
    if footprint["shape"] == "circle":
        inside = footprint["radius"] - np.hypot(d[:, 0], d[:, 1])
    else:
        c, s = math.cos(footprint["yaw"]), math.sin(footprint["yaw"])
        lx = footprint["half"][0] - np.abs(d[:, 0] * c + d[:, 1] * s)
        ly = footprint["half"][1] - np.abs(-d[:, 0] * s + d[:, 1] * c)
        inside = np.minimum(lx, ly)
    return np.where(outside > 0.0, outside, np.maximum(inside, 0.0))


class LikelihoodField:
    """Distance from each map cell to the nearest static obstacle."""

    def __init__(self, spec: dict, height: float = 0.0) -> None:
        rects = np.array([r["rect"] for r in spec["rooms"].values()], dtype=float)
        self.x0, self.y0 = rects[:, 0].min() - 0.5, rects[:, 1].min() - 0.5
        x1, y1 = rects[:, 2].max() + 0.5, rects[:, 3].max() + 0.5
        self.nx = int(math.ceil((x1 - self.x0) / FIELD_RESOLUTION))
        self.ny = int(math.ceil((y1 - self.y0) / FIELD_RESOLUTION))
        xs = self.x0 + (np.arange(self.nx) + 0.5) * FIELD_RESOLUTION
        ys = self.y0 + (np.arange(self.ny) + 0.5) * FIELD_RESOLUTION
        gx, gy = np.meshgrid(xs, ys, indexing="ij")
        points = np.stack([gx.ravel(), gy.ravel()], axis=1)
        dist = np.full(len(points), FIELD_CLIP)
        occupied = np.zeros(len(points), dtype=bool)
        for fp in footprints_at(spec, height):
            dist = np.minimum(dist, surface_distance(points, fp))
            occupied |= footprint_distance(points, fp) <= 0.0
        self.grid = np.minimum(dist, FIELD_CLIP).reshape(self.nx, self.ny)
        self.occupied = occupied.reshape(self.nx, self.ny)

    def inside(self, xy: np.ndarray) -> np.ndarray:
        """Whether points (... x 2) lie inside an obstacle (outside the map counts as inside)."""
        i = np.floor((xy[..., 0] - self.x0) / FIELD_RESOLUTION).astype(int)
        j = np.floor((xy[..., 1] - self.y0) / FIELD_RESOLUTION).astype(int)
        ok = (i >= 0) & (i < self.nx) & (j >= 0) & (j < self.ny)
        return ~ok | self.occupied[np.where(ok, i, 0), np.where(ok, j, 0)]

    def lookup(self, xy: np.ndarray) -> np.ndarray:
        """Distances at points (... x 2), interpolated bilinearly; outside the map is an outlier."""
        fx = (xy[..., 0] - self.x0) / FIELD_RESOLUTION - 0.5
        fy = (xy[..., 1] - self.y0) / FIELD_RESOLUTION - 0.5
        i, j = np.floor(fx).astype(int), np.floor(fy).astype(int)
        ax, ay = fx - i, fy - j
        inside = (i >= 0) & (i < self.nx - 1) & (j >= 0) & (j < self.ny - 1)
        i, j = np.where(inside, i, 0), np.where(inside, j, 0)
        g = self.grid
        value = (
            g[i, j] * (1 - ax) * (1 - ay)
            + g[i + 1, j] * ax * (1 - ay)
            + g[i, j + 1] * (1 - ax) * ay
            + g[i + 1, j + 1] * ax * ay
        )
        return np.where(inside, value, FIELD_CLIP)


def field_of(ctx, height: float) -> LikelihoodField:
    """The map of the current world for a scan at ``height`` (built once per run and height)."""
    key = f"likelihood-field/{height:.3f}"
    if key not in ctx.cache:
        ctx.cache[key] = LikelihoodField(ctx.world.spec, height)
    return ctx.cache[key]


BACK = 0.06  # m before an end point that must be free space (the beam came through it)


def scan_points(scan: dict) -> np.ndarray:
    """End points (robot frame) of the beams that hit something, at most MAX_BEAMS of them, each
    with the point BACK metres before it along the beam: ``N x 4`` (x, y, back x, back y)."""
    angles = np.asarray(scan["angles"], dtype=float)
    ranges = np.asarray(scan["ranges"], dtype=float)
    hit = ranges < scan["max_range"] - 1e-6
    angles, ranges = angles[hit], ranges[hit]
    if len(angles) > MAX_BEAMS:
        keep = np.linspace(0, len(angles) - 1, MAX_BEAMS).round().astype(int)
        angles, ranges = angles[keep], ranges[keep]
    back = np.maximum(ranges - BACK, 0.0)
    return np.stack(
        [ranges * np.cos(angles), ranges * np.sin(angles), back * np.cos(angles), back * np.sin(angles)], axis=1
    )


def _world(poses: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    c, s = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
    return np.stack(
        [
            poses[:, 0][:, None] + c * x[None, :] - s * y[None, :],
            poses[:, 1][:, None] + s * x[None, :] + c * y[None, :],
        ],
        axis=-1,
    )


TRACK_WEIGHT = 0.5  # cost per m² of moving away from the odometric prediction while tracking
FIX_WEIGHT = 0.002  # the same for the first, global fix (the odometry may have drifted far)
HEADING_SCALE = 0.3  # m per radian in that cost


def _scores(
    field: LikelihoodField, points: np.ndarray, poses: np.ndarray, prior: np.ndarray, weight: float
) -> np.ndarray:
    """Mean squared end-point distance to the map's surfaces (an end point whose beam would have
    passed through an obstacle — the far side of a thin wall — is an outlier), plus the motion
    prior: where the scan says nothing (a wall out of range) the odometry's prediction stands."""
    d = field.lookup(_world(poses, points[:, 0], points[:, 1]))
    d = np.where(field.inside(_world(poses, points[:, 2], points[:, 3])), FIELD_CLIP, d)
    dth = (poses[:, 2] - prior[2] + np.pi) % (2 * np.pi) - np.pi
    away = (poses[:, 0] - prior[0]) ** 2 + (poses[:, 1] - prior[1]) ** 2 + (HEADING_SCALE * dth) ** 2
    return (d**2).mean(axis=1) + weight * away


def match(
    field: LikelihoodField,
    points: np.ndarray,
    prior,
    *,
    span: float,
    turn: float,
    weight: float = FIX_WEIGHT,
    cells: tuple = (11, 5, 5, 5),
) -> tuple:
    """The pose near ``prior`` that best explains the scan: (pose, score).

    A grid of ``cells[0]`` cells a side over ±``span`` metres and ±``turn`` radians, then, around
    the best pose so far, grids of ``cells[k]`` cells over plus or minus one cell of the last one.
    """
    best = np.array(prior, dtype=float)
    origin = best.copy()
    if len(points) < 5:
        return list(best), None
    half_xy, half_th = span, turn
    score = None
    for n in cells:
        offs = np.linspace(-half_xy, half_xy, n)
        rots = np.linspace(-half_th, half_th, n)
        gx, gy, gt = np.meshgrid(offs, offs, rots, indexing="ij")
        grid = best + np.stack([gx.ravel(), gy.ravel(), gt.ravel()], axis=1)
        scores = _scores(field, points, grid, origin, weight)
        k = int(np.argmin(scores))
        best, score = grid[k], float(scores[k])
        half_xy, half_th = 2 * half_xy / (n - 1), 2 * half_th / (n - 1)
    return [float(best[0]), float(best[1]), wrap(float(best[2]))], score


class _ScanMatching(Simulated):
    """Global pose from a range scan and the odometry."""

    rate = 5.0
    sensor = "laser"
    scan_head = "laser-ranges"
    odom_head = "pose"
    first_span, first_turn = 0.6, math.radians(12)
    track_span, track_turn = 0.1, math.radians(3)

    def on_start(self) -> None:
        self.estimate = None
        self.odom_then = None
        self.scan_port = self.port_in(self.scan_head)
        self.odom_port = next((p for p in self.inputs if p is not self.scan_port), None)

    def step(self) -> None:
        scan, odom = self.get(self.scan_port), self.get(self.odom_port)
        if scan is None or odom is None:
            return
        if self.estimate is None:
            prior, span, turn, weight, cells = list(odom), self.first_span, self.first_turn, FIX_WEIGHT, (11, 5, 5, 5)
        else:
            prior = compose(self.estimate, relative(self.odom_then, odom))
            span, turn, weight, cells = self.track_span, self.track_turn, TRACK_WEIGHT, (5, 5, 5)
        height = self.world.spec["robots"][self.device]["sensors"][self.sensor]["height"]
        pose, _score = match(
            field_of(self.ctx, height), scan_points(scan), prior, span=span, turn=turn, weight=weight, cells=cells
        )
        self.estimate, self.odom_then = pose, list(odom)
        self.put_all("pose", pose)
        self.put_all("global-pose", pose)


@implements("self-localization")
class SelfLocalization(_ScanMatching):
    """Scan matching on the laser (Appendix A scanmatch-localization)."""


@implements("sonar-localization")
class SonarLocalization(_ScanMatching):
    """Experiment 2: global localization from the sonar ring and the odometry."""

    sensor = "sonars"
    scan_head = "sonar-ranges"
    track_span, track_turn = 0.12, math.radians(4)


@implements("odometry-localization")
class OdometryLocalization(Simulated):
    """Dead reckoning: the odometric pose taken as the global one (it drifts with the trip)."""

    rate = 10.0

    def step(self) -> None:
        odom = self.get(self.inputs[0]) if self.inputs else None
        if odom is not None:
            self.put_all("pose", list(odom))
