"""The task model: domains (functionality operators, methods, actions) and states.

Everything here is plain, immutable data built by :mod:`peisplan.lang.parser`. Operators are
frozen and compare by identity (one operator per form read), so planners may key caches on them;
formulas are the nodes of :mod:`peisplan.lang.formulas`. Nothing in this module does I/O.
"""
from __future__ import annotations

from dataclasses import dataclass, field

from ..errors import InputError, Pos
from .terms import atoms, is_ground, term_str

TRUE = "t"
FALSE_VALUES = ("f", "nil")


@dataclass(frozen=True)
class BindingGroup:
    """``((?v …) GEN [TEST])``: GEN binds the listed variables, TEST filters."""

    variables: tuple
    gen: tuple          # a Lit formula
    test: tuple | None  # a formula or None
    pos: Pos | None = None


@dataclass(frozen=True, eq=False)
class FunctionalityOp:
    """A functionality operator schema (LANGUAGE.md Section 7)."""

    name: str
    params: tuple                   # (robot, id, p …) terms, usually variables
    inputs: tuple                   # ports (desc, dom)
    outputs: tuple
    precond: tuple                  # BindingGroup | formula, implicit ones first
    postcond: tuple                 # effects (key, value)
    resources: tuple                # resource terms, one unit each
    cost: float | int | None
    terminating: bool
    duration: float | None
    pos: Pos | None = None

    @property
    def head(self) -> tuple:
        return (self.name,) + self.params


@dataclass(frozen=True, eq=False)
class Method:
    """A method schema (LANGUAGE.md Section 8); alternatives share ``name``."""

    name: str
    params: tuple
    precond: tuple
    inputs: tuple                   # (label, port)
    outputs: tuple                  # (label, port)
    channels: tuple                 # (from_label, to_label, port)
    body: tuple                     # (label, term)
    alternative: int = 0            # index among the methods of this name, file order
    pos: Pos | None = None
    label_pos: dict = field(default_factory=dict)

    @property
    def head(self) -> tuple:
        return (self.name,) + self.params


@dataclass(frozen=True, eq=False)
class ActionOp:
    """An action operator (LANGUAGE.md Section 9)."""

    name: str
    params: tuple
    precond: tuple
    results: tuple
    execute: tuple                  # configuration goal terms
    cost: float | int = 1
    duration: float | None = None
    alternative: int = 0
    pos: Pos | None = None

    @property
    def head(self) -> tuple:
        return (self.name,) + self.params


@dataclass
class Domain:
    """Functionalities, methods and actions by name, plus the cost weights of Equation 3.2."""

    functionalities: dict = field(default_factory=dict)   # name -> FunctionalityOp
    methods: dict = field(default_factory=dict)           # name -> [Method]
    actions: dict = field(default_factory=dict)           # name -> [ActionOp]
    robot_cost: float | int = 10
    channel_cost: float | int = 1
    sources: tuple = ()
    ties: dict = field(default_factory=dict)              # action name -> (execute goals, Pos): (execute …) forms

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

    key: tuple
    value: object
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

    def __init__(self, facts=()):
        self.values: dict = {}
        self._facts: dict = {}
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
        self._by_first: dict = {}   # predicate -> first argument -> facts, filled by candidates()
        self._universe = None
        self._universe_set = None
        self._costs = None
        self._resources = None

    @property
    def by_pred(self) -> dict:
        """The facts of each predicate, in fact order."""
        if self._by_pred is None:
            self._by_pred = {}
            for fact in self._facts.values():
                self._by_pred.setdefault(fact.key[0], []).append(fact)
        return self._by_pred

    def candidates(self, key: tuple):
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
    def facts(self) -> list:
        return list(self._facts.values())

    def __len__(self) -> int:
        return len(self._facts)

    def value(self, key: tuple):
        return self.values.get(key)

    def holds(self, key: tuple) -> bool:
        return self.values.get(key) == TRUE

    @property
    def universe(self) -> list:
        """Terms that appear in the state: the range of quantified variables."""
        if self._universe is None:
            acc, seen = [], set()
            for fact in self._facts.values():
                for t in fact.key[1:]:
                    atoms(t, acc, seen)
                atoms(fact.value, acc, seen)
            self._universe = acc
        return self._universe

    def in_universe(self, term) -> bool:
        if self._universe_set is None:
            self._universe_set = set(self.universe)
        return term in self._universe_set

    def cost_of(self, robot, ident):
        """The state's ``(cost R ID VALUE [on|off])`` for an instance, or ``None``."""
        if self._costs is None:
            self._costs = {}
            for fact in self.by_pred.get("cost", ()):
                if fact.value == TRUE and len(fact.key) in (4, 5) and isinstance(fact.key[3], (int, float)):
                    self._costs.setdefault((fact.key[1], fact.key[2]), fact.key[3])
        return self._costs.get((robot, ident))

    def resource(self, rkey: tuple) -> tuple:
        """``(avail, max)`` for a resource term; absent means exclusive, 1 of 1."""
        if self._resources is None:
            self._resources = {}
            for fact in self.by_pred.get("re", ()):
                k = fact.key
                if fact.value == TRUE and len(k) >= 4 and isinstance(k[-1], (int, float)) and isinstance(k[-2], (int, float)):
                    self._resources.setdefault(k[1:-2], (k[-2], k[-1]))
        return self._resources.get(rkey, (1, 1))

    def updated(self, effects) -> State:
        """A new state with ``(key, value)`` effects applied (later ones win)."""
        new = State.__new__(State)
        new._facts = dict(self._facts)
        new.values = dict(self.values)
        for key, value in effects:
            new._facts[key] = Fact(key, value)
            new.values[key] = value
        new._index()
        return new

    def __eq__(self, other):
        return isinstance(other, State) and self.values == other.values

    def __hash__(self):
        return hash(frozenset(self.values.items()))


def effect_str(effect) -> str:
    """The canonical text of an effect ``(key, value)``: ``(P a)``, ``(not (P a))`` or ``(P a = V)``."""
    key, value = effect
    if value == "t":
        return term_str(key)
    if value in ("f", "nil"):
        return "(not " + term_str(key) + ")"
    return term_str(key)[:-1] + " = " + term_str(value) + ")"
