"""Simulated time conversions: traces are stamped with simulation seconds, never the wall clock."""

from __future__ import annotations

import math

NS_PER_S = 1_000_000_000


def to_ns(t: float) -> int:
    """Nanoseconds for ``t`` simulated seconds; rejects negative and non-finite times."""
    if isinstance(t, bool) or not isinstance(t, (int, float)):
        raise ValueError(f"time must be a number of simulated seconds, got {t!r}")
    if not math.isfinite(t) or t < 0:
        raise ValueError(f"time must be finite and >= 0, got {t!r}")
    return round(t * NS_PER_S)


def to_seconds(ns: int) -> float:
    """Simulated seconds for a nanosecond timestamp."""
    return ns / NS_PER_S


def stamp(ns: int) -> dict[str, int]:
    """A Foxglove ``time`` object ``{sec, nsec}`` for a nanosecond timestamp."""
    sec, nsec = divmod(ns, NS_PER_S)
    return {"sec": sec, "nsec": nsec}


def from_stamp(value: dict[str, int]) -> int:
    """Nanoseconds for a Foxglove ``time`` object."""
    return int(value.get("sec", 0)) * NS_PER_S + int(value.get("nsec", 0))
