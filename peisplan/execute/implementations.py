"""Which functionality types can run: the built-in implementations and the plug-ins.

The built-ins are the modules of :mod:`peisplan.execute.functionalities`. A user package adds its
own through the entry-point group ``peisplan.functionalities``: an entry point names a module
(importing it registers what it decorates with :func:`~peisplan.execute.runtime.implements`) or one
such class (``mypkg.drives:WarpDrive``). They are loaded the first time the registry is asked, in
every process that runs functionalities (the device agents too). See ``docs/extending.md``.
:func:`check_domain_implemented` refuses a domain before execution starts.
"""

from __future__ import annotations

import inspect

from ..errors import InputError, PeisplanError
from . import functionalities  # noqa: F401  (importing the built-ins registers them)
from .runtime import REGISTRY

GROUP = "peisplan.functionalities"
GUIDE = "docs/extending.md"

_loaded: set = set()  # the entry points loaded so far, as "name = value"
_scanned = False


def load_plugins() -> list:
    """Load the entry points of :data:`GROUP` not loaded yet (all are, the first time the registry is
    asked; call it again for a package put on ``sys.path`` since); their ``name = value`` texts."""
    global _scanned
    from importlib.metadata import entry_points

    _scanned = True
    new = []
    for ep in sorted(entry_points(group=GROUP), key=lambda e: (e.name, e.value)):
        text = f"{ep.name} = {ep.value}"
        if text in _loaded:
            continue
        _loaded.add(text)
        _load(ep, text)
        new.append(text)
    return new


def _load(ep, text: str) -> None:
    origin = f"the functionality plug-in {text} ({GROUP})"
    try:
        loaded = ep.load()
    except Exception as exc:  # its module is missing, broken, or registers a type twice
        raise PeisplanError(f"{origin} cannot be loaded: {type(exc).__name__}: {exc}") from None
    if inspect.ismodule(loaded):
        mine = [
            cls
            for cls in REGISTRY.values()
            if cls.__module__ == loaded.__name__ or cls.__module__.startswith(loaded.__name__ + ".")
        ]
        if not mine:
            raise PeisplanError(
                f"{origin}: module {loaded.__name__} registers no implementation "
                '(decorate a Functionality subclass with @implements("TYPE"))'
            )
    elif not (inspect.isclass(loaded) and loaded in REGISTRY.values()):
        raise PeisplanError(f'{origin} names {loaded!r}, which no @implements("TYPE") registers')


def registry() -> dict[str, type]:
    """Every implemented functionality type: the built-ins and the plug-ins."""
    if not _scanned:
        load_plugins()
    return REGISTRY


def missing_types(domain, execution=None) -> list:
    """The domain's functionality types that have no implementation, in name order (that runs in
    the world of ``execution``, when given: :meth:`peisplan.worlds.base.WorldKind.implementation`)."""
    if execution is not None:
        kind = execution.kind
        return sorted(name for name in domain.functionalities if kind.implementation(execution.world, name) is None)
    known = registry()
    return sorted(name for name in domain.functionalities if name not in known)


def check_domain_implemented(domain, execution=None) -> None:
    """Refuse a domain whose functionality types cannot run (in the world of ``execution``, when
    given): exit status 2, located at the first."""
    missing = missing_types(domain, execution)
    if missing:
        op = domain.functionalities[missing[0]]
        raise InputError(
            f"no implementation for functionality type(s) {', '.join(missing)}: execution needs "
            f'one per type ({len(registry())} implemented); add one with @implements("{missing[0]}") '
            f"on a Functionality subclass in a module of the entry-point group {GROUP} "
            f"(see {GUIDE})",
            op.pos,
        )
