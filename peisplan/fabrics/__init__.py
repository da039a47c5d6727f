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

from ..plugins import Found, Kind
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


_KIND = Kind(FabricSpec, "FABRIC", GROUP, "fabric")


@functools.cache
def _discovered() -> Found:
    """name -> (spec, origin) of the modules of this package and the entry points, found once."""
    return _KIND.discover(__path__, __name__)


def registry() -> dict[str, FabricSpec]:
    """Every registered fabric by name: the default first, then by name."""
    return _KIND.ordered(_discovered(), _added, DEFAULT)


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
    spec: FabricSpec = _KIND.get(registry(), name)
    return spec


def register(spec: FabricSpec) -> FabricSpec:
    """Add a fabric from code (a script, a test); modules and entry points need no call."""
    added: FabricSpec = _KIND.add(_discovered(), _added, spec)
    return added
