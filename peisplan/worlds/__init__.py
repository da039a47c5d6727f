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
import importlib
import pkgutil

from ..errors import PeisplanError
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


def _put(found: dict, kind, origin: str) -> None:
    if not isinstance(kind, WorldKind):
        raise PeisplanError(f"{origin}: WORLD is not a WorldKind (peisplan.worlds.base)")
    if not kind.name or any(c.isspace() or c in "/,|" for c in kind.name):
        raise PeisplanError(f"{origin}: not a world kind name: {kind.name!r}")
    if kind.name in found:
        raise PeisplanError(f"world kind {kind.name!r} is registered twice: by {found[kind.name][1]} and by {origin}")
    found[kind.name] = (kind, origin)


@functools.cache
def _discovered() -> dict:
    """name -> (kind, origin) of the modules of this package and the entry points, found once."""
    from importlib.metadata import entry_points

    found: dict = {}
    for info in sorted(pkgutil.iter_modules(__path__, __name__ + "."), key=lambda m: m.name):
        kind = getattr(importlib.import_module(info.name), "WORLD", None)
        if kind is not None:
            _put(found, kind, info.name)
    for ep in sorted(entry_points(group=GROUP), key=lambda e: (e.name, e.value)):
        origin = f"entry point {ep.name} = {ep.value} ({GROUP})"
        try:
            loaded = ep.load()
        except Exception as exc:
            raise PeisplanError(f"{origin} cannot be loaded: {type(exc).__name__}: {exc}") from None
        kind = loaded if isinstance(loaded, WorldKind) else getattr(loaded, "WORLD", loaded)
        _put(found, kind, origin)
        if kind.name != ep.name:
            raise PeisplanError(f"{origin} names the world kind {kind.name!r}: name the entry point {kind.name}")
    return found


def registry() -> dict[str, WorldKind]:
    """Every registered world kind by name: the default first, then by name."""
    found = {name: kind for name, (kind, _origin) in _discovered().items()}
    found.update(_added)
    return {name: found[name] for name in sorted(found, key=lambda n: (n != DEFAULT, n))}


def names() -> list[str]:
    return list(registry())


def get(name: str) -> WorldKind:
    """The world kind registered as ``name`` (a PeisplanError lists the known ones)."""
    known = registry()
    if name not in known:
        raise PeisplanError(f"unknown world kind {name!r} (known: {', '.join(known)})")
    return known[name]


def register(kind: WorldKind) -> WorldKind:
    """Add a world kind from code (a script, a test); modules and entry points need no call."""
    if not isinstance(kind, WorldKind):
        raise TypeError(f"not a WorldKind: {kind!r}")
    found = {name: origin for name, (_kind, origin) in _discovered().items()}
    if kind.name in found or kind.name in _added:
        raise PeisplanError(f"world kind {kind.name!r} is registered already ({found.get(kind.name, 'by register()')})")
    _put({}, kind, "register()")
    _added[kind.name] = kind
    return kind
