"""The task model: domains (functionality operators, methods, actions) and states.

Everything here is plain, immutable data built by :mod:`peisplan.lang.parser`. Operators are
frozen and compare by identity (one operator per form read), so planners may key caches on them;
formulas are the nodes of :mod:`peisplan.lang.formulas`. Nothing in this module does I/O.
"""
from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import TypeAlias

from ..errors import InputError, Pos
from .formulas import BindingGroup as BindingGroup  # re-exported: operators hold them
from .formulas import Precondition
from .terms import FALSE_VALUES as FALSE_VALUES
from .terms import TRUE as TRUE
from .terms import Compound, Goal, Key, Term, Var, atoms, is_ground, term_str

Effect: TypeAlias = tuple[Key, Term]
"""An effect: the state variable and the value it gets (``"f"`` for a negated one)."""

Port: TypeAlias = tuple[Term, str]
"""A port ``(desc, dom)``: what information flows, and its domain symbol."""

Label: TypeAlias = Var | str
"""A method's body label (``?f1`` or a symbol)."""

Number: TypeAlias = int | float
"""A cost, a duration or a resource count."""


@dataclass(frozen=True, eq=False)
class FunctionalityOp:
    """A functionality operator schema (LANGUAGE.md Section 7)."""

    name: str
    params: Compound                # (robot, id, p …) terms, usually variables
    inputs: tuple[Port, ...]
    outputs: tuple[Port, ...]
    precond: Precondition           # implicit ones first
    postcond: tuple[Effect, ...]
    resources: tuple[Compound, ...]  # resource terms (RTYPE a …), one unit each
    cost: Number | None
    terminating: bool
    duration: Number | None
    pos: Pos | None = None

    @property
    def head(self) -> Goal:
        return (self.name, *self.params)


@dataclass(frozen=True, eq=False)
class Method:
    """A method schema (LANGUAGE.md Section 8); alternatives share ``name``."""

    name: str
    params: Compound
    precond: Precondition
    inputs: tuple[tuple[Label, Port], ...]
    outputs: tuple[tuple[Label, Port], ...]
    channels: tuple[tuple[Label, Label, Port], ...]  # (from_label, to_label, port)
    body: tuple[tuple[Label, Goal], ...]
    alternative: int = 0            # index among the methods of this name, file order
    pos: Pos | None = None
    label_pos: dict[Label, Pos | None] = field(default_factory=dict)

    @property
    def head(self) -> Goal:
        return (self.name, *self.params)


@dataclass(frozen=True, eq=False)
class ActionOp:
    """An action operator (LANGUAGE.md Section 9)."""

    name: str
    params: Compound
    precond: Precondition
    results: tuple[Effect, ...]
    execute: tuple[Goal, ...]       # configuration goals
    cost: Number = 1
    duration: Number | None = None
    alternative: int = 0
    pos: Pos | None = None

    @property
    def head(self) -> Goal:
        return (self.name, *self.params)


DEFAULT_FAILURE_COST: Number = 10
"""The cost of one failure of an instance (a re-configuration) unless ``(costs :failure W)`` says
otherwise: as much as one more device in a configuration (Equation 3.2's default robot weight)."""


@dataclass
class Domain:
    """Functionalities, methods and actions by name, plus the cost weights of Equation 3.2 and the
    weight of a failure in learned costs (``failure_cost``, read by ``peisplan costs learn``)."""

    functionalities: dict[str, FunctionalityOp] = field(default_factory=dict)
    methods: dict[str, list[Method]] = field(default_factory=dict)    # alternatives in file order
    actions: dict[str, list[ActionOp]] = field(default_factory=dict)
    robot_cost: Number = 10
    channel_cost: Number = 1
    failure_cost: Number = DEFAULT_FAILURE_COST
    sources: tuple[str, ...] = ()
    #: action name -> (execute goals, where): the ``(execute ACTION (GOAL args…))`` forms (LANGUAGE.md §16)
    ties: dict[str, tuple[tuple[Goal, ...], Pos | None]] = field(default_factory=dict)

    def kind_of(self, name: str) -> str | None:
        if name in self.functionalities:
            return "functionality"
        if name in self.methods:
            return "method"
        if name in self.actions:
            return "action"
        return None


@dataclass(frozen=True)
class Fact:
    """One state variable and its value; ``str`` gives the canonical fact text."""

    key: Key
    value: Term
    pos: Pos | None = None

    def __str__(self) -> str:
        if self.value == TRUE:
            return term_str(self.key)
        return term_str(self.key)[:-1] + " = " + term_str(self.value) + ")"


class State:
    """A mapping from state variables to values, kept in fact order.

    Built once and then read only: the planners never mutate a state, they
    derive new ones (:meth:`updated`).
    """

    values: dict[Key, Term]
    _facts: dict[Key, Fact]
    # derived views, built on first use (see _index)
    _by_pred: dict[Term, list[Fact]] | None
    _by_first: dict[Term, dict[Term, list[Fact]]]
    _universe: list[Term] | None
    _universe_set: set[Term] | None
    _costs: dict[tuple[Term, Term], Number] | None
    _resources: dict[Key, tuple[Number, Number]] | None

    def __init__(self, facts: Iterable[Fact] = ()):
        self.values = {}
        self._facts = {}
        for fact in facts:
            self._add(fact)
        self._index()

    def _add(self, fact: Fact) -> None:
        old = self._facts.get(fact.key)
        if old is not None:
            if old.value != fact.value:
                where = f" (first given at {old.pos})" if old.pos else ""
                raise InputError(f"state variable {term_str(fact.key)} given two values, "
                                 f"{term_str(old.value)} and {term_str(fact.value)}{where}", fact.pos)
            return
        self._facts[fact.key] = fact
        self.values[fact.key] = fact.value

    def _index(self) -> None:
        """Reset the derived views; each is built on first use, since many states made by
        :meth:`updated` (e.g. while merging plans) are never queried."""
        self._by_pred = None
        self._by_first = {}   # predicate -> first argument -> facts, filled by candidates()
        self._universe = None
        self._universe_set = None
        self._costs = None
        self._resources = None

    @property
    def by_pred(self) -> dict[Term, list[Fact]]:
        """The facts of each predicate, in fact order."""
        if self._by_pred is None:
            self._by_pred = {}
            for fact in self._facts.values():
                self._by_pred.setdefault(fact.key[0], []).append(fact)
        return self._by_pred

    def candidates(self, key: Key) -> Sequence[Fact]:
        """The facts a literal pattern ``key`` may match, in fact order.

        A ground first argument (usually the robot, as in ``(funct ?r camera ?id)``
        with ``?r`` bound) narrows the predicate's facts to those with an equal first
        argument, so the planners need not scan every robot's facts.  The result is a
        superset of the matches in fact order, so callers that still ``match`` each
        fact bind exactly as a full scan would, in the same order.  Each predicate's
        index is built on its first such query, at the cost of one scan: states made
        by :meth:`updated` and queried once stay as cheap as before.
        """
        pred = key[0]
        if len(key) < 2 or not is_ground(key[1]):
            return self.by_pred.get(pred, ())
        index = self._by_first.get(pred)
        if index is None:
            index = {}
            for fact in self.by_pred.get(pred, ()):
                if len(fact.key) > 1:
                    index.setdefault(fact.key[1], []).append(fact)
            self._by_first[pred] = index
        return index.get(key[1], ())

    @property
    def facts(self) -> list[Fact]:
        return list(self._facts.values())

    def __len__(self) -> int:
        return len(self._facts)

    def value(self, key: Key) -> Term | None:
        return self.values.get(key)

    def holds(self, key: Key) -> bool:
        return self.values.get(key) == TRUE

    @property
    def universe(self) -> list[Term]:
        """Terms that appear in the state: the range of quantified variables."""
        if self._universe is None:
            acc: list[Term] = []
            seen: set[Term] = set()
            for fact in self._facts.values():
                for t in fact.key[1:]:
                    atoms(t, acc, seen)
                atoms(fact.value, acc, seen)
            self._universe = acc
        return self._universe

    def in_universe(self, term: Term) -> bool:
        if self._universe_set is None:
            self._universe_set = set(self.universe)
        return term in self._universe_set

    def cost_of(self, robot: Term, ident: Term) -> Number | None:
        """The state's ``(cost R ID VALUE [on|off])`` for an instance, or ``None``."""
        if self._costs is None:
            self._costs = {}
            for fact in self.by_pred.get("cost", ()):
                if fact.value == TRUE and len(fact.key) in (4, 5) and isinstance(fact.key[3], (int, float)):
                    self._costs.setdefault((fact.key[1], fact.key[2]), fact.key[3])
        return self._costs.get((robot, ident))

    def resource(self, rkey: Key) -> tuple[Number, Number]:
        """``(avail, max)`` for a resource term; absent means exclusive, 1 of 1."""
        if self._resources is None:
            self._resources = {}
            for fact in self.by_pred.get("re", ()):
                k = fact.key
                if (fact.value == TRUE and len(k) >= 4 and isinstance(k[-1], (int, float))
                        and isinstance(k[-2], (int, float))):
                    self._resources.setdefault(k[1:-2], (k[-2], k[-1]))
        return self._resources.get(rkey, (1, 1))

    def updated(self, effects: Iterable[Effect]) -> State:
        """A new state with ``(key, value)`` effects applied (later ones win)."""
        new = State.__new__(State)
        new._facts = dict(self._facts)
        new.values = dict(self.values)
        for key, value in effects:
            new._facts[key] = Fact(key, value)
            new.values[key] = value
        new._index()
        return new

    def __eq__(self, other: object) -> bool:
        return isinstance(other, State) and self.values == other.values

    def __hash__(self) -> int:
        return hash(frozenset(self.values.items()))


def effect_str(effect: Effect) -> str:
    """The canonical text of an effect ``(key, value)``: ``(P a)``, ``(not (P a))`` or ``(P a = V)``."""
    key, value = effect
    if value == "t":
        return term_str(key)
    if value in ("f", "nil"):
        return "(not " + term_str(key) + ")"
    return term_str(key)[:-1] + " = " + term_str(value) + ")"
