"""Builders for ``foxglove.SceneEntity`` dicts, so the simulator can describe the apartment and
the robots as boxes and cylinders without knowing the Foxglove field names.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from .foxglove_schemas import SCENE_PRIMITIVE_KINDS

Vec3 = Sequence[float]
Quat = Sequence[float]
RGBA = Sequence[float]

IDENTITY: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)


def yaw_quaternion(yaw: float) -> tuple[float, float, float, float]:
    """Quaternion ``(x, y, z, w)`` of a rotation by ``yaw`` radians about +z."""
    return (0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0))


def vector(v: Vec3) -> dict[str, float]:
    x, y, z = v
    return {"x": float(x), "y": float(y), "z": float(z)}


def quaternion(q: Quat) -> dict[str, float]:
    x, y, z, w = q
    return {"x": float(x), "y": float(y), "z": float(z), "w": float(w)}


def pose(position: Vec3, orientation: Quat = IDENTITY) -> dict[str, Any]:
    """``foxglove.Pose`` from a position and an ``(x, y, z, w)`` quaternion (pybullet's order)."""
    return {"position": vector(position), "orientation": quaternion(orientation)}


def color(rgba: RGBA) -> dict[str, float]:
    r, g, b, a = rgba
    return {"r": float(r), "g": float(g), "b": float(b), "a": float(a)}


def cube(position: Vec3, size: Vec3, rgba: RGBA, orientation: Quat = IDENTITY) -> dict[str, Any]:
    """``foxglove.CubePrimitive`` centred at ``position`` (walls, doors, furniture)."""
    return {"pose": pose(position, orientation), "size": vector(size), "color": color(rgba)}


def cylinder(
    position: Vec3, diameter: float, height: float, rgba: RGBA, orientation: Quat = IDENTITY
) -> dict[str, Any]:
    """``foxglove.CylinderPrimitive`` standing on its flat face (robot bodies, lamps)."""
    return {
        "pose": pose(position, orientation),
        "size": vector((diameter, diameter, height)),
        "bottom_scale": 1.0,
        "top_scale": 1.0,
        "color": color(rgba),
    }


def text(position: Vec3, label: str, rgba: RGBA = (1.0, 1.0, 1.0, 1.0), font_size: float = 0.25) -> dict[str, Any]:
    """``foxglove.TextPrimitive`` facing the camera (names of rooms and robots)."""
    return {
        "pose": pose(position),
        "billboard": True,
        "font_size": float(font_size),
        "scale_invariant": False,
        "color": color(rgba),
        "text": label,
    }


def entity(
    entity_id: str,
    *,
    frame_id: str = "world",
    frame_locked: bool = False,
    metadata: Mapping[str, str] | None = None,
    **primitives: Sequence[Mapping[str, Any]],
) -> dict[str, Any]:
    """``foxglove.SceneEntity`` without its timestamp (the trace writer stamps it).

    ``primitives`` are lists by Foxglove kind: ``cubes=[...]``, ``cylinders=[...]``, ``texts=[...]``.
    An entity with ``frame_id`` set to a robot and ``frame_locked=True`` moves with that robot's
    ``/tf`` transform. Every primitive list is present (empty if unused), as Foxglove expects.
    """
    unknown = sorted(set(primitives) - set(SCENE_PRIMITIVE_KINDS))
    if unknown:
        raise ValueError(f"unknown primitive kind(s) {', '.join(unknown)}; use {', '.join(SCENE_PRIMITIVE_KINDS)}")
    result: dict[str, Any] = {
        "frame_id": frame_id,
        "id": entity_id,
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": frame_locked,
        "metadata": [{"key": k, "value": str(v)} for k, v in (metadata or {}).items()],
    }
    for kind in SCENE_PRIMITIVE_KINDS:
        result[kind] = [dict(p) for p in primitives.get(kind, ())]
    return result
