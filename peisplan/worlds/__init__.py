"""The kinds of world ``peisplan execute`` can run a scenario in, in one registry by name.

A scenario picks one with ``[world] kind = "NAME"`` (default ``pybullet``: the simulated PEIS-Home
of docs/world.md). A kind is a module of this package, or of a user package named by an entry
point of the group ``peisplan.worlds``, that defines ``WORLD``, a
:class:`~peisplan.worlds.base.WorldKind` (an entry point may also name the instance itself). The
registry finds the modules here with :mod:`pkgutil` and the entry points with
:mod:`importlib.metadata` the first time it is asked; :func:`register` adds one from a script (seen
by that process only: the processes ``--spawn`` starts find only modules and entry points). See
``docs/extending.md``, *World kinds*.

``pybullet`` is the apartment of the eight experiments; ``symbolic`` is a discrete-event world of
facts in which any domain runs without geometry (docs/scenarios.md).
"""

from __future__ import annotations

import functools

from ..errors import PeisplanError
from ..plugins import Found, Kind
from .base import COMMON_EVENTS, LiveWorld, WorldConfigError, WorldKind, random_failure, runs_in

GROUP = "peisplan.worlds"
DEFAULT = "pybullet"

__all__ = [
    "COMMON_EVENTS",
    "DEFAULT",
    "GROUP",
    "LiveWorld",
    "WorldConfigError",
    "WorldKind",
    "get",
    "names",
    "random_failure",
    "register",
    "registry",
    "runs_in",
]

_added: dict[str, WorldKind] = {}


def _check_name(kind: WorldKind, origin: str) -> None:
    if not kind.name or any(c.isspace() or c in "/,|" for c in kind.name):
        raise PeisplanError(f"{origin}: not a world kind name: {kind.name!r}")


_KIND = Kind(WorldKind, "WORLD", GROUP, "world kind", _check_name)


@functools.cache
def _discovered() -> Found:
    """name -> (kind, origin) of the modules of this package and the entry points, found once."""
    return _KIND.discover(__path__, __name__)


def registry() -> dict[str, WorldKind]:
    """Every registered world kind by name: the default first, then by name."""
    return _KIND.ordered(_discovered(), _added, DEFAULT)


def names() -> list[str]:
    return list(registry())


def get(name: str) -> WorldKind:
    """The world kind registered as ``name`` (a PeisplanError lists the known ones)."""
    kind: WorldKind = _KIND.get(registry(), name)
    return kind


def register(kind: WorldKind) -> WorldKind:
    """Add a world kind from code (a script, a test); modules and entry points need no call."""
    added: WorldKind = _KIND.add(_discovered(), _added, kind)
    return added
