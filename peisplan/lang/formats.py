"""Readers for files in other formats (e.g. PDDL), registered by suffix — the language imports none.

An adapter registers ``register(".pddl", loader)``; ``loader()`` returns (and is called once) a
:class:`ForeignReader`:

* ``add_domain(domain, path) -> [action names]``: adds the file's action operators to ``domain``
  (their ``:execute`` goals come from ``(execute ACTION (GOAL args…))`` ties in peisplan files);
* ``state(path) -> (facts, tasks)``: the file's facts and the tasks it states (formulas).

:func:`peisplan.lang.files.load_domain` and :func:`peisplan.lang.files.load_state` ask
:func:`reader_for` before reading a file as s-expressions.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Protocol

if TYPE_CHECKING:
    from .formulas import Formula
    from .model import Domain, Fact


class ForeignReader(Protocol):
    def add_domain(self, domain: Domain, path: str) -> list[str]: ...

    def state(self, path: str) -> tuple[list[Fact], list[Formula]]: ...


_LOADERS: dict[str, Callable[[], ForeignReader]] = {}
_READERS: dict[str, ForeignReader] = {}


def register(suffix: str, loader: Callable[[], ForeignReader]) -> None:
    """Read files ending in ``suffix`` (case-insensitive) with the reader ``loader()`` returns."""
    _LOADERS[suffix.lower()] = loader


def reader_for(path: str) -> ForeignReader | None:
    """The registered reader of ``path``'s format, or None (a peisplan file)."""
    for suffix, loader in _LOADERS.items():
        if str(path).lower().endswith(suffix):
            if suffix not in _READERS:
                _READERS[suffix] = loader()
            return _READERS[suffix]
    return None


def suffixes() -> tuple[str, ...]:
    return tuple(sorted(_LOADERS))
