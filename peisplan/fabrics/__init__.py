"""The fabrics ``peisplan execute --fabric NAME`` can run on, in one registry by name.

A fabric is a module of this package, or of a user package named by an entry point of the group
``peisplan.fabrics``, that defines ``FABRIC``, a :class:`~peisplan.fabrics.base.FabricSpec` (an entry
point may also name the spec itself). Adding one needs no edit anywhere else: the registry finds
the modules here with :mod:`pkgutil` and the entry points with :mod:`importlib.metadata`, the first
time it is asked (building the command line imports no fabric). :func:`register` adds one from a
script; processes started by ``--spawn`` do not see those, only modules and entry points.
See ``docs/extending.md``.

``inprocess`` runs everything in this process; ``zenoh`` runs device agents and a world server in
processes of their own, over Eclipse Zenoh (:mod:`peisplan.distributed` is the transport-neutral
side of that).
"""

from __future__ import annotations

import functools
import importlib
import pkgutil

from ..errors import PeisplanError
from .base import Fabric, FabricOption, FabricSpec, NetworkFabric

GROUP = "peisplan.fabrics"
DEFAULT = "inprocess"  # execute's --fabric
DEFAULT_DISTRIBUTED = "zenoh"  # the fabric of `peisplan agent` and `peisplan world-server`

__all__ = [
    "DEFAULT",
    "DEFAULT_DISTRIBUTED",
    "GROUP",
    "Fabric",
    "FabricOption",
    "FabricSpec",
    "NetworkFabric",
    "get",
    "names",
    "options",
    "register",
    "registry",
]

_added: dict[str, FabricSpec] = {}


def _put(found: dict, spec, origin: str) -> None:
    if not isinstance(spec, FabricSpec):
        raise PeisplanError(f"{origin}: FABRIC is not a FabricSpec (peisplan.fabrics.base)")
    if spec.name in found:
        raise PeisplanError(f"fabric {spec.name!r} is registered twice: by {found[spec.name][1]} and by {origin}")
    found[spec.name] = (spec, origin)


@functools.cache
def _discovered() -> dict:
    """name -> (spec, origin) of the modules of this package and the entry points, found once."""
    from importlib.metadata import entry_points

    found: dict = {}
    for info in sorted(pkgutil.iter_modules(__path__, __name__ + "."), key=lambda m: m.name):
        spec = getattr(importlib.import_module(info.name), "FABRIC", None)
        if spec is not None:
            _put(found, spec, info.name)
    for ep in sorted(entry_points(group=GROUP), key=lambda e: (e.name, e.value)):
        origin = f"entry point {ep.name} = {ep.value} ({GROUP})"
        try:
            loaded = ep.load()
        except Exception as exc:
            raise PeisplanError(f"{origin} cannot be loaded: {type(exc).__name__}: {exc}") from None
        spec = loaded if isinstance(loaded, FabricSpec) else getattr(loaded, "FABRIC", loaded)
        _put(found, spec, origin)
        if spec.name != ep.name:
            raise PeisplanError(f"{origin} names the fabric {spec.name!r}: name the entry point {spec.name}")
    return found


def registry() -> dict[str, FabricSpec]:
    """Every registered fabric by name: the default first, then by name."""
    found = {name: spec for name, (spec, _origin) in _discovered().items()}
    found.update(_added)
    return {name: found[name] for name in sorted(found, key=lambda n: (n != DEFAULT, n))}


def names(*, separate_processes: bool | None = None) -> list[str]:
    """The registered names (only those whose devices do or do not run in processes of their own)."""
    return [
        name
        for name, spec in registry().items()
        if separate_processes is None or spec.separate_processes == separate_processes
    ]


def options() -> dict:
    """Every fabric's own command-line options: flag -> (the option, the names of the fabrics declaring it)."""
    found: dict = {}
    for name, spec in registry().items():
        for option in spec.options:
            first, declaring = found.get(option.flag, (option, ()))
            found[option.flag] = (first, declaring + (name,))
    return found


def get(name: str) -> FabricSpec:
    """The fabric registered as ``name`` (a PeisplanError lists the known ones)."""
    known = registry()
    if name not in known:
        raise PeisplanError(f"unknown fabric {name!r} (known: {', '.join(known)})")
    return known[name]


def register(spec: FabricSpec) -> FabricSpec:
    """Add a fabric from code (a script, a test); modules and entry points need no call."""
    if not isinstance(spec, FabricSpec):
        raise TypeError(f"not a FabricSpec: {spec!r}")
    found = {name: origin for name, (_spec, origin) in _discovered().items()}
    if spec.name in found or spec.name in _added:
        raise PeisplanError(f"fabric {spec.name!r} is registered already ({found.get(spec.name, 'by register()')})")
    _added[spec.name] = spec
    return spec
