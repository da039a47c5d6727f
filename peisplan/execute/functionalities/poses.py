"""Planar pose algebra shared by the functionalities: poses are ``[x, y, theta]`` (theta may be None
when only a position is known, e.g. a robot seen by a camera that cannot tell its heading)."""

from __future__ import annotations

import math

from ...sim.geometry import wrap


def compose(a, b) -> list:
    """``a ⊕ b``: pose ``b`` (given in frame ``a``) expressed in the frame ``a`` is given in."""
    x, y, th = a
    c, s = math.cos(th), math.sin(th)
    bth = b[2] if len(b) > 2 else None
    return [x + c * b[0] - s * b[1], y + s * b[0] + c * b[1], None if bth is None else wrap(th + bth)]


def inverse(a) -> list:
    """The pose of the frame's origin as seen from ``a``."""
    x, y, th = a
    c, s = math.cos(th), math.sin(th)
    return [-c * x - s * y, s * x - c * y, wrap(-th)]


def relative(a, b) -> list:
    """``b`` expressed in the frame of ``a`` (``inverse(a) ⊕ b``)."""
    return compose(inverse(a), b)


def polar(distance: float, bearing: float, heading: float | None = None) -> list:
    """A detection (range, bearing, maybe the thing's own heading) as a relative pose."""
    return [distance * math.cos(bearing), distance * math.sin(bearing), heading]


def distance_to(p) -> float:
    return math.hypot(p[0], p[1])


def bearing_to(p) -> float:
    return math.atan2(p[1], p[0])
