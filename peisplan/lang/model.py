"""The task model: domains (functionality operators, methods, actions) and states.

Everything here is plain, immutable data built by :mod:`peisplan.lang.parser`. Operators are
frozen and compare by identity (one operator per form read), so planners may key caches on them;
formulas are the nodes of :mod:`peisplan.lang.formulas`. Nothing in this module does I/O.
"""

from __future__ import annotations

from array import array
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import TypeAlias, TypeVar, cast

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

T = TypeVar("T")


@dataclass(frozen=True, eq=False)
class FunctionalityOp:
    """A functionality operator schema (LANGUAGE.md Section 7)."""

    name: str
    params: Compound  # (robot, id, p …) terms, usually variables
    inputs: tuple[Port, ...]
    outputs: tuple[Port, ...]
    precond: Precondition  # implicit ones first
    postcond: tuple[Effect, ...]
    resources: tuple[Compound, ...]  # resource terms (RTYPE a …), one unit each
    cost: Number | None
    terminating: bool
    duration: Number | None
    pos: Pos | None = None
    must_bind: tuple[int, ...] = ()  # name positions a test reads before binding: the caller gives them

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
    alternative: int = 0  # index among the methods of this name, file order
    pos: Pos | None = None
    label_pos: dict[Label, Pos | None] = field(default_factory=dict)
    must_bind: tuple[int, ...] = ()  # name positions a test reads before binding: the caller gives them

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
    execute: tuple[Goal, ...]  # configuration goals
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
    methods: dict[str, list[Method]] = field(default_factory=dict)  # alternatives in file order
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


@dataclass(frozen=True, slots=True)
class Fact:
    """One state variable and its value; ``str`` gives the canonical fact text."""

    key: Key
    value: Term
    pos: Pos | None = None

    def __str__(self) -> str:
        if self.value == TRUE:
            return term_str(self.key)
        return term_str(self.key)[:-1] + " = " + term_str(self.value) + ")"


class Positions:
    """Where the facts of a state were read: one packed integer per fact, in fact order.

    A :class:`~peisplan.errors.Pos` object per fact would cost more than the fact itself (issue 13:
    a 50 MB state took 4.4 GB); here a position is 8 bytes — the file's number, the line and the
    column — and a ``Pos`` is made only when a message or a :class:`Fact` asks for one.
    """

    __slots__ = ("sources", "_source_index", "packed")

    _LINE = 1 << 20  # columns below 2**20, files below 2**11, lines below 2**32
    _FILE = 1 << 52

    def __init__(self) -> None:
        self.sources: list[str] = []
        self._source_index: dict[str, int] = {}
        self.packed = array("Q")

    def append(self, pos: Pos | None) -> None:
        if pos is None:
            self.packed.append(0)
        else:
            self.append_at(pos.file, pos.line, pos.col)

    def append_at(self, file: str, line: int, col: int) -> None:
        """:meth:`append` of ``Pos(file, line, col)``, without the object."""
        if line >= 1 << 32 or col >= self._LINE:
            self.packed.append(0)
            return
        i = self._source_index.get(file)
        if i is None:
            if len(self.sources) >= (1 << 11) - 1:
                self.packed.append(0)
                return
            i = self._source_index[file] = len(self.sources)
            self.sources.append(file)
        self.packed.append((i + 1) * self._FILE + line * self._LINE + col)

    def __len__(self) -> int:
        return len(self.packed)

    def __getitem__(self, i: int) -> Pos | None:
        if i >= len(self.packed):
            return None
        p = self.packed[i]
        if not p:
            return None
        return Pos(self.sources[p // self._FILE - 1], p % self._FILE // self._LINE, p % self._LINE)


_NO_POSITIONS = Positions()
INDEX_ABOVE = 32
"""A predicate with more facts than this gets an index on whichever argument a pattern binds
(smaller ones are scanned: the index would cost more than the scan)."""


class State:
    """A mapping from state variables to values, kept in fact order.

    Built once and then read only: the planners never mutate a state, they
    derive new ones (:meth:`updated`).

    Memory (issue 13): a fact is its key (a tuple of shared atoms) and one entry of
    :attr:`values`, plus 8 bytes for where it was read (:class:`Positions`); :class:`Fact` objects
    are made when asked for (:attr:`facts`, :meth:`facts_of`). The derived views — facts and keys
    by predicate, the argument indexes of :meth:`candidates`, the universe — are built on first
    use; a state made by :meth:`updated` takes over the views of the predicates its effects do not
    touch, so a planner's many states share them.
    """

    values: dict[Key, Term]
    _positions: Positions
    _keys: dict[Term, list[Key]] | None
    _ordinals: dict[Term, list[int]] | None  # each key's place in fact order (-1: added by updated)
    _fact_lists: dict[Term, list[Fact]]
    _by_pred: dict[Term, list[Fact]] | None
    _by_first: dict[Term, dict[Term, list[Fact]]]
    _by_arg: dict[tuple[Term, int], dict[Term, list[Fact]]]
    _universe: list[Term] | None
    _universe_set: set[Term] | None
    _costs: dict[tuple[Term, Term], Number] | None
    _resources: dict[Key, tuple[Number, Number]] | None
    _memo: dict[str, object] | None
    _hash: int | None

    def __init__(self, facts: Iterable[Fact] = ()):
        self.values = {}
        self._positions = Positions()
        for fact in facts:
            self._add(fact.key, fact.value, fact.pos)
        self._reset()

    @classmethod
    def build(cls) -> StateBuilder:
        """A builder that takes facts one at a time (:class:`StateBuilder`): the state files' path."""
        return StateBuilder()

    def _add(self, key: Key, value: Term, pos: Pos | None) -> None:
        old = self.values.get(key, _ABSENT)
        if old is not _ABSENT:
            if old != value:
                first = self.position(key)
                where = f" (first given at {first})" if first else ""
                raise InputError(
                    f"state variable {term_str(key)} given two values, "
                    f"{term_str(cast(Term, old))} and {term_str(value)}{where}",
                    pos,
                )
            return
        self.values[key] = value
        self._positions.append(pos)

    def _reset(self) -> None:
        """No derived views yet: each is built on first use (many states made by :meth:`updated`,
        e.g. while merging plans, are never queried)."""
        self._keys = None
        self._ordinals = None
        self._fact_lists = {}
        self._by_pred = None
        self._by_first = {}  # predicate -> first argument -> facts, filled by candidates()
        self._by_arg = {}  # (predicate, argument position) -> argument -> facts
        self._universe = None
        self._universe_set = None
        self._costs = None
        self._resources = None
        self._memo = None
        self._hash = None

    def memo(self, name: str, compute: Callable[[], T]) -> T:
        """What ``compute()`` derives from this state, computed on the first call for ``name`` and kept
        (the planners keep their analyses of a state here, e.g. its symmetry classes)."""
        if self._memo is None:
            self._memo = {}
        if name not in self._memo:
            self._memo[name] = compute()
        return cast(T, self._memo[name])

    # ------------------------------------------------------------------ positions
    def position(self, key: Key) -> Pos | None:
        """Where the fact of ``key`` was read (None: made by a program, or not a fact)."""
        if key not in self.values:
            return None
        for i, k in enumerate(self.values):
            if i >= len(self._positions):
                return None
            if k == key:
                return self._positions[i]
        return None

    # ------------------------------------------------------------------ views
    def _key_lists(self) -> dict[Term, list[Key]]:
        if self._keys is None:
            keys: dict[Term, list[Key]] = {}
            for key in self.values:
                lst = keys.get(key[0])
                if lst is None:
                    keys[key[0]] = [key]
                else:
                    lst.append(key)
            self._keys = keys
        return self._keys

    def _ordinal_lists(self) -> dict[Term, list[int]]:
        if self._ordinals is None:
            ords: dict[Term, list[int]] = {}
            for i, key in enumerate(self.values):
                lst = ords.get(key[0])
                if lst is None:
                    ords[key[0]] = [i]
                else:
                    lst.append(i)
            self._ordinals = ords
        return self._ordinals

    def keys_of(self, pred: Term) -> Sequence[Key]:
        """The state variables of a predicate, in fact order."""
        return self._key_lists().get(pred, ())

    def facts_of(self, pred: Term) -> list[Fact]:
        """The facts of a predicate, in fact order (the same list every time)."""
        facts = self._fact_lists.get(pred)
        if facts is None:
            values = self.values
            keys = self._key_lists().get(pred, ())
            positions = self._positions
            if keys and len(positions):
                ords = self._ordinal_lists()[pred]
                facts = [Fact(k, values[k], positions[i] if i >= 0 else None) for k, i in zip(keys, ords)]
            else:
                facts = [Fact(k, values[k]) for k in keys]
            self._fact_lists[pred] = facts
        return facts

    @property
    def by_pred(self) -> dict[Term, list[Fact]]:
        """The facts of each predicate, in fact order."""
        if self._by_pred is None:
            self._by_pred = {pred: self.facts_of(pred) for pred in self._key_lists()}
        return self._by_pred

    def candidates(self, key: Key) -> Sequence[Fact]:
        """The facts a literal pattern ``key`` may match, in fact order.

        A ground first argument (usually the robot, as in ``(funct ?r camera ?id)``
        with ``?r`` bound) narrows the predicate's facts to those with an equal first
        argument, so the planners need not scan every robot's facts; in a predicate of more
        than :data:`INDEX_ABOVE` facts, so does the first ground argument of any other position
        (``(funct ?p door-camera ?id)``). The result is a superset of the matches in fact order,
        so callers that still ``match`` each fact bind exactly as a full scan would, in the same
        order. Each index is built on its first such query, at the cost of one scan: states
        made by :meth:`updated` and queried once stay as cheap as before.
        """
        pred = key[0]
        n = len(key)
        if n < 2:
            return self.facts_of(pred)
        if is_ground(key[1]):
            index = self._by_first.get(pred)
            if index is None:
                index = {}
                for fact in self.facts_of(pred):
                    if len(fact.key) > 1:
                        index.setdefault(fact.key[1], []).append(fact)
                self._by_first[pred] = index
            return index.get(key[1], ())
        facts = self.facts_of(pred)
        if n > 2 and len(facts) > INDEX_ABOVE:
            for i in range(2, n):
                if is_ground(key[i]):
                    return self._arg_index(pred, i, facts).get(key[i], ())
        return facts

    def _arg_index(self, pred: Term, i: int, facts: list[Fact]) -> dict[Term, list[Fact]]:
        index = self._by_arg.get((pred, i))
        if index is None:
            index = {}
            for fact in facts:
                if len(fact.key) > i:
                    index.setdefault(fact.key[i], []).append(fact)
            self._by_arg[(pred, i)] = index
        return index

    @property
    def facts(self) -> list[Fact]:
        positions = self._positions
        return [Fact(k, v, positions[i]) for i, (k, v) in enumerate(self.values.items())]

    def __len__(self) -> int:
        return len(self.values)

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
            for key, value in self.values.items():
                for t in key[1:]:
                    atoms(t, acc, seen)
                atoms(value, acc, seen)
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
            values = self.values
            for k in self.keys_of("cost"):
                if values[k] == TRUE and len(k) in (4, 5) and isinstance(k[3], (int, float)):
                    self._costs.setdefault((k[1], k[2]), k[3])
        return self._costs.get((robot, ident))

    def resource(self, rkey: Key) -> tuple[Number, Number]:
        """``(avail, max)`` for a resource term; absent means exclusive, 1 of 1."""
        if self._resources is None:
            self._resources = {}
            values = self.values
            for k in self.keys_of("re"):
                if (
                    values[k] == TRUE
                    and len(k) >= 4
                    and isinstance(k[-1], (int, float))
                    and isinstance(k[-2], (int, float))
                ):
                    self._resources.setdefault(k[1:-2], (k[-2], k[-1]))
        return self._resources.get(rkey, (1, 1))

    def updated(self, effects: Iterable[Effect]) -> State:
        """A new state with ``(key, value)`` effects applied (later ones win)."""
        new = State.__new__(State)
        values = dict(self.values)
        changed: dict[Term, list[Key]] = {}  # predicate -> its keys new to the state
        for key, value in effects:
            if key not in values:
                changed.setdefault(key[0], []).append(key)
            elif key[0] not in changed:
                changed[key[0]] = []
            values[key] = value
        new.values = values
        new._positions = self._positions
        new._reset()
        if self._keys is not None:
            keys = {p: lst for p, lst in self._keys.items() if p not in changed}
            for p, added in changed.items():
                if added or p in self._keys:
                    keys[p] = self._keys.get(p, []) + list(dict.fromkeys(added))
            new._keys = keys
        if self._ordinals is not None:
            ords = {p: lst for p, lst in self._ordinals.items() if p not in changed}
            for p, added in changed.items():
                if added or p in self._ordinals:
                    ords[p] = self._ordinals.get(p, []) + [-1] * len(dict.fromkeys(added))
            new._ordinals = ords
        if self._fact_lists:
            new._fact_lists = {p: lst for p, lst in self._fact_lists.items() if p not in changed}
        if self._by_first:
            new._by_first = {p: ix for p, ix in self._by_first.items() if p not in changed}
        if self._by_arg:
            new._by_arg = {pi: ix for pi, ix in self._by_arg.items() if pi[0] not in changed}
        if self._costs is not None and "cost" not in changed:
            new._costs = self._costs
        if self._resources is not None and "re" not in changed:
            new._resources = self._resources
        return new

    def __eq__(self, other: object) -> bool:
        return isinstance(other, State) and self.values == other.values

    def __hash__(self) -> int:
        if self._hash is None:
            self._hash = hash(frozenset(self.values.items()))
        return self._hash


_ABSENT = object()


class StateBuilder:
    """Facts in, a :class:`State` out, without a list of :class:`Fact` objects in between.

    The state-file readers feed it one fact at a time (a 1e6-fact file then never holds a
    million ``Fact`` objects), with the cross-fact checks of :func:`peisplan.lang.parser.check_state_facts`
    done as the facts arrive.
    """

    def __init__(self) -> None:
        self.state = State.__new__(State)
        self.state.values = {}
        self.state._positions = Positions()
        self.state._reset()
        self._costs: dict[Key, tuple[Key, Pos | None]] = {}
        self._resources: dict[Key, tuple[Key, Pos | None]] = {}
        self._conflict: InputError | None = None

    def add(self, key: Key, value: Term, pos: Pos | None = None) -> None:
        """One fact: a second value for a variable, a second cost for an instance or other units
        for a resource are input errors, located at the fact."""
        if value == TRUE:
            if key[0] == "cost":
                prev = self._costs.setdefault(key[1:3], (key, pos))
                if prev[0] is not key and prev[0][3] != key[3]:
                    raise InputError(
                        f"instance {term_str(key[1])} {term_str(key[2])} given two costs, "
                        f"{prev[0][3]} (at {prev[1]}) and {key[3]}",
                        pos,
                    )
            elif key[0] == "re":
                prev = self._resources.setdefault(key[1:-2], (key, pos))
                if prev[0] is not key and prev[0][-2:] != key[-2:]:
                    raise InputError(
                        f"resource {term_str(key[1:-2])} given twice with different units (first at {prev[1]})", pos
                    )
        if self._conflict is None:
            try:
                self.state._add(key, value, pos)
            except InputError as exc:  # reported after the checks above have seen every fact
                self._conflict = exc

    def add_at(self, key: Key, value: Term, file: str, line: int, col: int) -> None:
        """:meth:`add` of a fact read at ``file:line:col``, making no :class:`Pos` unless one is kept
        or reported (a state file of a million facts would make a million)."""
        values = self.state.values
        if key in values or (value == TRUE and key[0] in ("cost", "re")):
            self.add(key, value, Pos(file, line, col))
        elif self._conflict is None:
            values[key] = value
            self.state._positions.append_at(file, line, col)

    def finish(self) -> State:
        if self._conflict is not None:
            raise self._conflict
        self._costs.clear()
        self._resources.clear()
        return self.state


def effect_str(effect: Effect) -> str:
    """The canonical text of an effect ``(key, value)``: ``(P a)``, ``(not (P a))`` or ``(P a = V)``."""
    key, value = effect
    if value == "t":
        return term_str(key)
    if value in ("f", "nil"):
        return "(not " + term_str(key) + ")"
    return term_str(key)[:-1] + " = " + term_str(value) + ")"
