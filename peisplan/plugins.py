"""What the registries of fabrics and world kinds share: finding plug-ins by module and entry point.

A registry holds objects of one class (a :class:`~peisplan.fabrics.base.FabricSpec`, a
:class:`~peisplan.worlds.base.WorldKind`), each with a ``name``. They come from the modules of the
registry's package that define an attribute (``FABRIC``, ``WORLD``), from the entry points of a
group (``peisplan.fabrics``, ``peisplan.worlds``; an entry point may name the object itself or a
module defining the attribute), and from ``register()`` calls in the running process.
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Callable, Iterable
from typing import Any

from .errors import PeisplanError

Found = dict[str, tuple[Any, str]]  # name -> (object, where it came from)


class Kind:
    """What one registry holds: ``cls`` objects, found as ``attribute`` of modules or entry points of
    ``group``, called ``what`` in messages; ``check(obj, origin)`` may refuse one further."""

    def __init__(
        self, cls: type, attribute: str, group: str, what: str, check: Callable[[Any, str], None] | None = None
    ) -> None:
        self.cls, self.attribute, self.group, self.what, self.check = cls, attribute, group, what, check

    def put(self, found: Found, obj: Any, origin: str) -> None:
        if not isinstance(obj, self.cls):
            raise PeisplanError(f"{origin}: {self.attribute} is not a {self.cls.__name__} ({self.cls.__module__})")
        if self.check is not None:
            self.check(obj, origin)
        if obj.name in found:
            raise PeisplanError(
                f"{self.what} {obj.name!r} is registered twice: by {found[obj.name][1]} and by {origin}"
            )
        found[obj.name] = (obj, origin)

    def discover(self, path: Iterable[str], package: str) -> Found:
        """The objects of the modules of ``package`` (at ``path``) and of the entry points, by name."""
        from importlib.metadata import entry_points

        found: Found = {}
        for info in sorted(pkgutil.iter_modules(path, package + "."), key=lambda m: m.name):
            obj = getattr(importlib.import_module(info.name), self.attribute, None)
            if obj is not None:
                self.put(found, obj, info.name)
        for ep in sorted(entry_points(group=self.group), key=lambda e: (e.name, e.value)):
            origin = f"entry point {ep.name} = {ep.value} ({self.group})"
            try:
                loaded = ep.load()
            except Exception as exc:
                raise PeisplanError(f"{origin} cannot be loaded: {type(exc).__name__}: {exc}") from None
            obj = loaded if isinstance(loaded, self.cls) else getattr(loaded, self.attribute, loaded)
            self.put(found, obj, origin)
            if obj.name != ep.name:
                raise PeisplanError(f"{origin} names the {self.what} {obj.name!r}: name the entry point {obj.name}")
        return found

    def ordered(self, found: Found, added: dict[str, Any], default: str) -> dict[str, Any]:
        """Every object by name, discovered and added: the default first, then by name."""
        every = {name: obj for name, (obj, _origin) in found.items()}
        every.update(added)
        return {name: every[name] for name in sorted(every, key=lambda n: (n != default, n))}

    def get(self, known: dict[str, Any], name: str) -> Any:
        if name not in known:
            raise PeisplanError(f"unknown {self.what} {name!r} (known: {', '.join(known)})")
        return known[name]

    def add(self, found: Found, added: dict[str, Any], obj: Any) -> Any:
        """``register(obj)``: an object from code, refused when its name is taken."""
        if not isinstance(obj, self.cls):
            raise TypeError(f"not a {self.cls.__name__}: {obj!r}")
        if obj.name in found or obj.name in added:
            origin = found[obj.name][1] if obj.name in found else "by register()"
            raise PeisplanError(f"{self.what} {obj.name!r} is registered already ({origin})")
        self.put({}, obj, "register()")
        added[obj.name] = obj
        return obj
