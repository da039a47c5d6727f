"""What a property of ``peisplan verify`` is: the contract of its check, its registration, its examples.

A check ``check(ctx, problem)`` returns normally when the property holds on the problem and raises
:class:`PropertyFailure` when it does not; :class:`Unverifiable` discards the example. :func:`register`
adds a property to :data:`PROPERTIES`; :func:`load` and :func:`load_task` read a generated example as
``peisplan plan`` reads its files. The property modules (:mod:`.properties`, :mod:`.plan_properties`,
:mod:`.merge_properties`) build on this one; read the registry from :mod:`.properties`, which imports
them all.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from ..lang import lint
from ..lang.files import read_task
from ..lang.parser import parse_domain, parse_state, parse_term
from .oracle import DEFAULT_MAX_DEPTH
from .strategies import problems


class PropertyFailure(AssertionError):
    """The property does not hold; ``expected`` and ``got`` say how."""

    def __init__(self, message: str, expected=None, got=None):
        super().__init__(message)
        self.message = message
        self.expected = expected
        self.got = got


class Unverifiable(Exception):
    """The example cannot be judged (e.g. too big for the oracle); it is discarded."""


@dataclass
class Context:
    """What the checks need besides the problem: the planner under test and the oracle's bounds."""

    planner: Callable | None
    planner_name: str = "peisplan:plan_configurations"
    task_planner: Callable | None = None  # Chapter 5 properties (``--task-planner``)
    merger: Callable | None = None  # Chapter 6 properties (``--merger``)
    max_depth: int = DEFAULT_MAX_DEPTH
    max_nodes: int = 200_000
    known_issues: bool = False  # fail on the divergences listed in strategies.KNOWN_ISSUES too
    known: set = field(default_factory=set)  # known issues met (and tolerated) so far
    cache: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Property:
    name: str
    theorem: str
    summary: str
    check: Callable
    strategy: Callable = problems  # scale -> hypothesis strategy
    uses: str | None = "planner"  # which implementation under test: planner, task_planner, merger
    kind: str = "configuration"
    replay_flags: tuple = ()  # extra ``peisplan plan`` flags of the replay command
    share: float = 1.0  # its examples: this share of the profile's (when not --examples)

    @property
    def uses_planner(self) -> bool:
        return self.uses == "planner"


PROPERTIES: dict = {}


_PLANNER_UNLESS_SAID = object()


def register(
    name: str,
    theorem: str,
    summary: str,
    *,
    strategy=problems,
    uses_planner=True,
    uses=_PLANNER_UNLESS_SAID,
    kind="configuration",
    replay_flags=(),
    share=1.0,
):
    """Add a property to :data:`PROPERTIES` (decorator). ``uses`` names the implementation under test
    the check calls (``"planner"``, ``"task_planner"`` or ``"merger"``; None: only the oracle and the
    checker); ``uses_planner=False`` is short for ``uses=None``."""

    def deco(fn):
        PROPERTIES[name] = Property(
            name,
            theorem,
            summary,
            fn,
            strategy,
            ("planner" if uses_planner else None) if uses is _PLANNER_UNLESS_SAID else uses,
            kind,
            tuple(replay_flags),
            share,
        )
        return fn

    return deco


# --------------------------------------------------------------------------- helpers


def _domain(problem):
    domain = parse_domain(problem.domain_text, "domain.dom")
    for finding in lint.check_domain(domain):
        if finding.severity == "error":
            raise Unverifiable(f"the generated domain is refused by the loader: {finding}")
    return domain


def load(problem):
    """Domain, state and configuration goal of a problem (as ``peisplan plan --goal`` reads them)."""
    return _domain(problem), parse_state(problem.state_text, "state.state"), parse_term(problem.goal_text, "goal.txt")


def load_task(problem):
    """Domain, state and task formula of a task problem (as ``peisplan plan --task`` reads them)."""
    return _domain(problem), parse_state(problem.state_text, "state.state"), read_task(problem.goal_text, "goal.txt")


def _num(x):
    if isinstance(x, float) and x.is_integer():
        return int(x)
    return x
