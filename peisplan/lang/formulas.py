"""Formulas (LANGUAGE.md Sections 3-4): one set of node types, one walker, and their meaning in a state.

A formula is one of the node types below. Each node is a tuple ``(tag, fields…)`` — formulas are
immutable data that hash, compare and print as values, and a node equals the tagged tuple it
stands for (``Lit(k, v) == ("lit", k, v)``).

* :class:`Lit` ``(P args = V)`` — true iff the state variable's value is V (``t`` by default);
* :class:`Eq` ``(= X Y)`` — equality of terms, a list operand standing for a state variable's value;
* :class:`Not`, :class:`And`, :class:`Or`, :class:`Exists`, :class:`Forall`, and the constants
  :data:`TRUE_F` and :data:`FALSE_F`.

Every analysis of formulas goes through one walker: :class:`FormulaVisitor` dispatches on the node
type (each concern is a subclass with one method per kind), and :func:`walk` enumerates the
subformulas with the variables their quantifiers bind. Precondition lists (LANGUAGE.md Section 4)
are read through :func:`precondition_steps`, so every consumer treats binding groups, generators
and tests alike.

:func:`solve` yields every substitution extending ``sigma`` under which a formula holds, in
state-fact order; :func:`precondition_bindings` does the same for a precondition list.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache
from itertools import product
from typing import Any, ClassVar, Generic, Protocol, Self, TypeAlias, TypeVar, cast

from ..errors import Pos
from .terms import FALSE_VALUES, TRUE, Compound, Key, Substitution, Term, Var, is_ground, match, subst, variables

# --------------------------------------------------------------------------- node types


class Formula(tuple[object, ...]):
    """Base of the node types: the tuple ``(tag, fields…)``.

    Each node type also derives from the tuple type of its fields (``Lit`` is a
    ``tuple[str, Key, Term]``), so ``f[1]`` on a node whose type is known is typed as precisely as
    the property that names it; the hot paths index, since a property costs a call.
    """

    __slots__ = ()
    tag: ClassVar[str]
    method: ClassVar[str]  # the FormulaVisitor method for this kind

    def __repr__(self) -> str:
        return f"{type(self).__name__}{tuple(self[1:])!r}"


class Constant(Formula, tuple[str]):
    """``t`` (:data:`TRUE_F`) or ``nil`` (:data:`FALSE_F`)."""

    __slots__ = ()

    def __new__(cls, tag: str) -> Self:
        return tuple.__new__(cls, (tag,))

    def __getnewargs__(self) -> tuple[str]:
        return (self[0],)

    def __repr__(self) -> str:
        return "TRUE_F" if self[0] == "true" else "FALSE_F"


class Lit(Formula, tuple[str, Key, Term]):
    """``(P a … = V)``: the state variable ``key`` has ``value``."""

    __slots__ = ()
    tag, method = "lit", "lit"

    def __new__(cls, key: Key, value: Term = TRUE) -> Self:
        return tuple.__new__(cls, ("lit", key, value))

    def __getnewargs__(self) -> tuple[Key, Term]:
        return (self[1], self[2])

    @property
    def key(self) -> Key:
        return self[1]

    @property
    def value(self) -> Term:
        return self[2]


class Eq(Formula, tuple[str, Term, Term]):
    """``(= X Y)``: equal terms; a list operand stands for that state variable's value."""

    __slots__ = ()
    tag, method = "eq", "eq"

    def __new__(cls, left: Term, right: Term) -> Self:
        return tuple.__new__(cls, ("eq", left, right))

    def __getnewargs__(self) -> tuple[Term, Term]:
        return (self[1], self[2])

    @property
    def left(self) -> Term:
        return self[1]

    @property
    def right(self) -> Term:
        return self[2]


class Not(Formula, tuple[str, Formula]):
    __slots__ = ()
    tag, method = "not", "not_"

    def __new__(cls, body: Formula) -> Self:
        return tuple.__new__(cls, ("not", body))

    def __getnewargs__(self) -> tuple[Formula]:
        return (self[1],)

    @property
    def body(self) -> Formula:
        return self[1]


class _Junction(Formula, tuple[str, tuple[Formula, ...]]):
    __slots__ = ()

    def __new__(cls, parts: Iterable[Formula]) -> Self:
        return tuple.__new__(cls, (cls.tag, tuple(parts)))

    def __getnewargs__(self) -> tuple[tuple[Formula, ...]]:
        return (self[1],)

    @property
    def parts(self) -> tuple[Formula, ...]:
        return self[1]


class And(_Junction):
    __slots__ = ()
    tag, method = "and", "and_"


class Or(_Junction):
    __slots__ = ()
    tag, method = "or", "or_"


class _Quantifier(Formula, tuple[str, tuple[Var, ...], Formula]):
    __slots__ = ()

    def __new__(cls, variables_: Iterable[Var], body: Formula) -> Self:
        return tuple.__new__(cls, (cls.tag, tuple(variables_), body))

    def __getnewargs__(self) -> tuple[tuple[Var, ...], Formula]:
        return (self[1], self[2])

    @property
    def vars(self) -> tuple[Var, ...]:
        return self[1]

    @property
    def body(self) -> Formula:
        return self[2]


class Exists(_Quantifier):
    __slots__ = ()
    tag, method = "exists", "exists"


class Forall(_Quantifier):
    __slots__ = ()
    tag, method = "forall", "forall"


class _True(Constant):
    __slots__ = ()
    tag, method = "true", "true"


class _False(Constant):
    __slots__ = ()
    tag, method = "false", "false"


TRUE_F = _True("true")
FALSE_F = _False("false")

NODE_TYPES: tuple[type[Formula], ...] = (Lit, Eq, Not, And, Or, Exists, Forall, _True, _False)
_BY_TAG: dict[str, Callable[..., Formula]] = {cls.tag: cls for cls in NODE_TYPES}


@dataclass(frozen=True)
class BindingGroup:
    """``((?v …) GEN [TEST])``: GEN binds the listed variables, TEST filters (LANGUAGE.md 4)."""

    variables: tuple[Var, ...]
    gen: Lit
    test: Formula | None
    pos: Pos | None = None


PreconditionElement: TypeAlias = BindingGroup | Formula
"""An element of a precondition list: a binding group, or a formula (a bare literal generates)."""

Precondition: TypeAlias = tuple[PreconditionElement, ...]
"""A precondition list (LANGUAGE.md Section 4), read left to right."""


def as_formula(f: tuple[Any, ...]) -> Formula:
    """A formula from its tagged-tuple spelling (``("lit", key, value)`` …); nodes are returned as they are."""
    if isinstance(f, Formula):
        return f
    tag = f[0]
    if tag in ("true", "false"):
        return TRUE_F if tag == "true" else FALSE_F
    if tag in ("and", "or"):
        return _BY_TAG[tag](as_formula(g) for g in f[1])
    if tag == "not":
        return Not(as_formula(f[1]))
    if tag in ("exists", "forall"):
        return _BY_TAG[tag](f[1], as_formula(f[2]))
    return _BY_TAG[tag](f[1], f[2])


def conjunction(parts: Iterable[Formula]) -> Formula:
    """``(and parts…)``, or the single part itself."""
    parts = tuple(parts)
    return parts[0] if len(parts) == 1 else And(parts)


# --------------------------------------------------------------------------- the walker


R = TypeVar("R")


class FormulaVisitor(Generic[R]):
    """One dispatch on the node type: ``visit(f, *args)`` calls ``self.<kind>(f, *args)``.

    A subclass defines the kinds it cares about — ``lit``, ``eq``, ``not_``, ``and_``, ``or_``,
    ``exists``, ``forall``, ``true``, ``false``; the others go to :meth:`default`.
    """

    def __init__(self) -> None:
        self._table: dict[type[Formula], Callable[..., R]] = {
            cls: getattr(self, cls.method, self.default) for cls in NODE_TYPES
        }

    def visit(self, f: Formula, *args: Any) -> R:
        return self._table[type(f)](f, *args)

    def default(self, f: Formula, *args: Any) -> R:
        raise TypeError(f"{type(self).__name__} does not handle {type(f).__name__} formulas")


def children(f: Formula) -> tuple[Formula, ...]:
    """The direct subformulas of a node."""
    if isinstance(f, _Junction):
        return f[1]
    if type(f) is Not:
        return (f[1],)
    if isinstance(f, _Quantifier):
        return (f[2],)
    return ()


def walk(f: Formula, bound: frozenset[Var] = frozenset()) -> Iterator[tuple[Formula, frozenset[Var]]]:
    """Every subformula, pre-order, with the variables that quantifiers around it bind."""
    yield f, bound
    if isinstance(f, _Quantifier):
        yield from walk(f[2], bound | frozenset(f[1]))
    else:
        for g in children(f):
            yield from walk(g, bound)


def terms_of(f: Formula) -> tuple[Term, ...]:
    """The terms a literal or an equality reads (empty for other nodes)."""
    return (f[1], f[2]) if isinstance(f, (Lit, Eq)) else ()


@lru_cache(maxsize=65536)
def free_vars(f: Formula) -> frozenset[Var]:
    """Variables of a formula that no quantifier inside it binds (cached: negations ask on every test)."""
    acc: set[Var] = set()
    for node, bound in walk(f):
        for t in terms_of(node):
            acc |= variables(t) - bound
    return frozenset(acc)


def predicates(f: Formula) -> set[Term]:
    """The predicates a formula reads: its literals' and the list operands of its equalities."""
    out: set[Term] = set()
    for node, _ in walk(f):
        if type(node) is Lit:
            out.add(node[1][0])
        elif type(node) is Eq:
            for t in terms_of(node):
                if isinstance(t, tuple) and t and isinstance(t[0], str):
                    out.add(t[0])
    return out


class _Substitute(FormulaVisitor[Formula]):
    """The formula with ``sigma`` applied to its free variables."""

    def lit(self, f: Lit, sigma: Mapping[Var, Term]) -> Formula:
        return Lit(subst(f[1], sigma), subst(f[2], sigma))

    def eq(self, f: Eq, sigma: Mapping[Var, Term]) -> Formula:
        return Eq(subst(f[1], sigma), subst(f[2], sigma))

    def not_(self, f: Not, sigma: Mapping[Var, Term]) -> Formula:
        return Not(self.visit(f[1], sigma))

    def and_(self, f: _Junction, sigma: Mapping[Var, Term]) -> Formula:
        return type(f)(self.visit(g, sigma) for g in f[1])

    or_ = and_

    def exists(self, f: _Quantifier, sigma: Mapping[Var, Term]) -> Formula:
        inner = {k: v for k, v in sigma.items() if k not in f[1]}
        return type(f)(f[1], self.visit(f[2], inner))

    forall = exists

    def default(self, f: Formula, *args: Any) -> Formula:
        return f


subst_formula: Callable[[Formula, Mapping[Var, Term]], Formula] = _Substitute().visit


class _ToTerm(FormulaVisitor[Term]):
    """The s-expression term a formula was written as (canonical form)."""

    def true(self, f: Constant) -> Term:
        return TRUE

    def false(self, f: Constant) -> Term:
        return "nil"

    def lit(self, f: Lit) -> Term:
        return f[1] if f[2] == TRUE else f[1] + ("=", f[2])

    def eq(self, f: Eq) -> Term:
        return ("=", f[1], f[2])

    def not_(self, f: Not) -> Term:
        return ("not", self.visit(f[1]))

    def and_(self, f: _Junction) -> Term:
        return (f[0],) + tuple(self.visit(g) for g in f[1])

    or_ = and_

    def exists(self, f: _Quantifier) -> Term:
        return (f[0], tuple(f[1]), self.visit(f[2]))

    forall = exists


formula_term: Callable[[Formula], Term] = _ToTerm().visit


@lru_cache(maxsize=8192)
def term_formula(term: Term) -> Formula:
    """The formula a canonical term stands for: the inverse of :func:`formula_term`.

    Configurations keep their ground preconditions as terms (their data form, as JSON and on the
    wire show them); the planners read them back with this, without the parser's checks.
    """
    if term == TRUE:
        return TRUE_F
    if term == "nil":
        return FALSE_F
    term = cast(Compound, term)  # trusted: what formula_term made, so every other term is a list
    head = term[0]
    if head in ("and", "or"):
        return (And if head == "and" else Or)(term_formula(t) for t in term[1:])
    if head == "not":
        return Not(term_formula(term[1]))
    if head in ("exists", "forall"):
        return (Exists if head == "exists" else Forall)(cast("tuple[Var, ...]", term[1]), term_formula(term[2]))
    if head == "=":
        return Eq(term[1], term[2])
    if len(term) >= 3 and term[-2] == "=":
        return Lit(term[:-2], term[-1])
    return Lit(term, TRUE)


class StateView(Protocol):
    """What evaluation reads of a state (:class:`peisplan.lang.model.State` is one)."""

    def value(self, key: Key) -> Term | None: ...

    def candidates(self, key: Key) -> Sequence[Fact]: ...

    @property
    def universe(self) -> list[Term]: ...

    def in_universe(self, term: Term) -> bool: ...


class Fact(Protocol):
    """A state fact as evaluation reads it: the state variable and its value."""

    @property
    def key(self) -> Key: ...

    @property
    def value(self) -> Term: ...


# --------------------------------------------------------------------------- precondition lists


def precondition_steps(precond: Precondition) -> Iterator[tuple[Lit | None, Formula | None]]:
    """Each element of a precondition list as ``(generator, test)``, left to right.

    A binding group gives its literal generator and its optional test; a bare literal is a
    generator (it binds what is unbound and tests what is bound); any other formula is a test.
    """
    for element in precond:
        if isinstance(element, BindingGroup):
            yield element.gen, element.test
        elif type(element) is Lit:
            yield element, None
        else:
            yield None, element


def precondition_vars(precond: Precondition, bound: Iterable[Var] = frozenset()) -> set[Var]:
    """The variables bound after a precondition list: ``bound`` plus what its generators bind."""
    out = set(bound)
    for gen, _ in precondition_steps(precond):
        if gen is not None:
            out |= variables(gen[1]) | variables(gen[2])
    return out


def tested_before_bound(precond: Precondition, bound: Iterable[Var] = frozenset()) -> set[Var]:
    """The variables a test of the precondition list reads before the elements before it bind them
    (besides ``bound``): at planning time such a test would meet them unbound."""
    known = set(bound)
    early: set[Var] = set()
    for gen, test in precondition_steps(precond):
        if gen is not None:
            known |= variables(gen[1]) | variables(gen[2])
        if test is not None:
            early |= free_vars(test) - known
    return early


# --------------------------------------------------------------------------- meaning in a state


def _value(x: Term, sigma: Substitution, state: StateView) -> Term | None:
    """The value an ``=`` operand stands for: a variable's binding, a state variable's value, or itself."""
    x = subst(x, sigma)
    if isinstance(x, tuple):
        return state.value(x) if is_ground(x) else None
    return x


def _lit_holds(key: Key, value: Term, state: StateView) -> bool:
    actual = state.value(key)
    if value in FALSE_VALUES:
        return actual is None or actual in FALSE_VALUES
    return actual == value


def _enumerate(vs: Iterable[Var], sigma: Substitution, state: StateView) -> Iterator[Substitution]:
    """Every assignment of ``vs`` over the state's universe (for negation and equality)."""
    vs = sorted(vs, key=lambda v: v.name)
    for combo in product(state.universe, repeat=len(vs)):
        s = dict(sigma)
        s.update(zip(vs, combo))
        yield s


class _Solver(FormulaVisitor[Iterator[Substitution]]):
    """``visit(f, sigma, state)`` yields each extension of ``sigma`` that makes ``f`` true."""

    def lit(self, f: Lit, sigma: Substitution, state: StateView) -> Iterator[Substitution]:
        key = subst(f[1], sigma)
        value = subst(f[2], sigma)
        if is_ground(key) and is_ground(value):
            if _lit_holds(key, value, state):
                yield sigma
            return
        for fact in state.candidates(key):
            s = match(key, fact.key, sigma)
            if s is not None:
                s = match(value, fact.value, s)
                if s is not None:
                    yield s

    def true(self, f: Constant, sigma: Substitution, state: StateView) -> Iterator[Substitution]:
        yield sigma

    def false(self, f: Constant, sigma: Substitution, state: StateView) -> Iterator[Substitution]:
        return iter(())

    def and_(self, f: And, sigma: Substitution, state: StateView) -> Iterator[Substitution]:
        return self._all(f[1], 0, sigma, state)

    def _all(self, fs: tuple[Formula, ...], i: int, sigma: Substitution, state: StateView) -> Iterator[Substitution]:
        if i == len(fs):
            yield sigma
            return
        for s in self.visit(fs[i], sigma, state):
            yield from self._all(fs, i + 1, s, state)

    def or_(self, f: Or, sigma: Substitution, state: StateView) -> Iterator[Substitution]:
        for g in f[1]:
            yield from self.visit(g, sigma, state)

    def not_(self, f: Not, sigma: Substitution, state: StateView) -> Iterator[Substitution]:
        unbound = {v for v in free_vars(f[1]) if v not in sigma}
        if not unbound:
            if not holds(f[1], sigma, state):
                yield sigma
            return
        for s in _enumerate(unbound, sigma, state):
            if not holds(f[1], s, state):
                yield s

    def eq(self, f: Eq, sigma: Substitution, state: StateView) -> Iterator[Substitution]:
        x, y = subst(f[1], sigma), subst(f[2], sigma)
        # binding a variable by equality: quantified variables range over the state's terms only
        if isinstance(x, Var) and not isinstance(y, Var) and is_ground(y):
            value = _value(y, sigma, state)
            if value is not None and state.in_universe(value):
                yield {**sigma, x: value}
            return
        if isinstance(y, Var) and not isinstance(x, Var) and is_ground(x):
            value = _value(x, sigma, state)
            if value is not None and state.in_universe(value):
                yield {**sigma, y: value}
            return
        unbound = variables(x) | variables(y)
        candidates = _enumerate(unbound, sigma, state) if unbound else (sigma,)
        for s in candidates:
            a, b = _value(f[1], s, state), _value(f[2], s, state)
            if a is not None and a == b:
                yield s

    def exists(self, f: Exists, sigma: Substitution, state: StateView) -> Iterator[Substitution]:
        inner = {k: v for k, v in sigma.items() if k not in f[1]}
        for _ in self.visit(f[2], inner, state):
            yield sigma
            return

    def forall(self, f: Forall, sigma: Substitution, state: StateView) -> Iterator[Substitution]:
        inner = {k: v for k, v in sigma.items() if k not in f[1]}
        if not holds(Not(f[2]), inner, state):
            yield sigma


_SOLVE = _Solver()._table


def solve(f: Formula, sigma: Substitution, state: StateView) -> Iterator[Substitution]:
    """Yield each extension of ``sigma`` that makes ``f`` true in ``state``, in state-fact order."""
    return _SOLVE[type(f)](f, sigma, state)


def holds(f: Formula, sigma: Substitution, state: StateView) -> bool:
    for _ in solve(f, sigma, state):
        return True
    return False


def precondition_bindings(precond: Precondition, sigma: Substitution, state: StateView) -> Iterator[Substitution]:
    """Yield every substitution satisfying a precondition list, left to right (LANGUAGE.md 4).

    The elements are read as :func:`precondition_steps` reads them (inlined: this is the hot path).
    """
    return _bind(precond, 0, sigma, state)


def _bind(precond: Precondition, i: int, sigma: Substitution, state: StateView) -> Iterator[Substitution]:
    if i == len(precond):
        yield sigma
        return
    element = precond[i]
    if isinstance(element, BindingGroup):
        for s in solve(element.gen, sigma, state):
            if element.test is None or holds(element.test, s, state):
                yield from _bind(precond, i + 1, s, state)
    elif type(element) is Lit:
        for s in solve(element, sigma, state):
            yield from _bind(precond, i + 1, s, state)
    elif holds(element, sigma, state):
        yield from _bind(precond, i + 1, sigma, state)


def ground_precondition(element: PreconditionElement, sigma: Mapping[Var, Term]) -> tuple[Formula, ...]:
    """The ground formulas a precondition element stands for under ``sigma`` (for reporting)."""
    if isinstance(element, BindingGroup):
        parts = [element.gen] + ([element.test] if element.test is not None else [])
        return tuple(subst_formula(p, sigma) for p in parts)
    return (subst_formula(element, sigma),)


def ground_precondition_terms(precond: Precondition, sigma: Mapping[Var, Term]) -> tuple[Term, ...]:
    """The distinct ground precondition terms of a precondition list under ``sigma``, in order."""
    out: list[Term] = []
    for element in precond:
        for f in ground_precondition(element, sigma):
            t = formula_term(f)
            if t not in out:
                out.append(t)
    return tuple(out)
