"""Heuristics for the action planner: a protocol and a registry by name.

A heuristic is built once per planning problem from ``(domain, state, task)`` (the initial state)
and then called on states: ``h(state)`` is an estimate of the cost of the cheapest plan from there
to a state where the task holds, ``math.inf`` for a dead end (a state from which no plan exists:
the planner prunes it, so say so only when it is certain). Its class declares ``admissible``:
True promises that ``h`` never overestimates and is consistent (``h(s) <= cost(a) + h(s')`` for
every action ``a`` from ``s`` to ``s'``) — the A* of :mod:`peisplan.planning.search` closes a
state at its first expansion, so its plans are cheapest only then, and results say ``optimal``
only then. ``tests/test_action_planner.py`` checks both promises against exact distances for
every registered admissible heuristic.

Names are looked up here by the planners (``ActionPlanner(..., heuristic="hmax")``,
``plan_task(..., heuristic=...)``, ``peisplan plan --task … --heuristic NAME``). A new heuristic
needs no edit elsewhere: ``register("name", Factory)`` (or ``@register("name")`` on the class);
see ``docs/extending.md``.
"""

from __future__ import annotations

from typing import Any, Protocol

from ...errors import InputError
from ...lang.model import Domain, State
from .blind import Blind
from .hmax import HMax
from .lmcut import LMCut


class Heuristic(Protocol):
    """What the planners call: ``h(state) -> float`` (``math.inf``: dead end)."""

    admissible: bool

    def __call__(self, state: State) -> float: ...


class HeuristicFactory(Protocol):
    """What is registered: usually the heuristic's class (``admissible`` is a class attribute)."""

    admissible: bool

    def __call__(self, domain: Domain, state: State, task: Any) -> Heuristic: ...


HEURISTICS: dict[str, HeuristicFactory] = {}
DEFAULT_HEURISTIC = "hmax"


def register(name: str, factory: Any = None) -> Any:
    """Register ``factory`` under ``name`` and return it; without ``factory``, a class decorator that
    does so."""
    if factory is None:
        return lambda f: register(name, f)
    if not isinstance(getattr(factory, "admissible", None), bool):
        raise TypeError(f"heuristic {name!r} must declare admissible = True or False")
    if name in HEURISTICS and HEURISTICS[name] is not factory:
        raise ValueError(f"a heuristic named {name!r} is registered already")
    HEURISTICS[name] = factory
    return factory


def heuristic_names() -> tuple[str, ...]:
    """The registered names, in registration order."""
    return tuple(HEURISTICS)


def admissible_heuristics() -> tuple[str, ...]:
    """The names of the registered heuristics that declare themselves admissible."""
    return tuple(name for name, factory in HEURISTICS.items() if factory.admissible)


def make_heuristic(name: str, domain: Domain, state: State, task: Any) -> Heuristic:
    """The heuristic registered as ``name``, built for this problem."""
    factory = HEURISTICS.get(str(name))
    if factory is None:
        raise InputError(f"unknown heuristic {name!r} (registered: {', '.join(HEURISTICS)})")
    return factory(domain, state, task)


register("hmax", HMax)
register("blind", Blind)
register("lmcut", LMCut)
