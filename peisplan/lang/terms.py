"""Terms: symbols are ``str``, numbers are ``int``/``float``, lists are ``tuple``.

Variables (:class:`Var`) and strings (:class:`Str`) have classes of their own so
that a symbol can never be mistaken for either. ``term_str`` gives the canonical
s-expression text used in every output: lower case, single spaces.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import TYPE_CHECKING, TypeAlias, TypeGuard, overload

if TYPE_CHECKING:
    from ..errors import Pos


TRUE = "t"
"""The value of a boolean state variable that holds (``(P a)`` is ``(P a = t)``)."""

FALSE_VALUES = ("f", "nil")
"""Values that make a boolean state variable false (absent is false too)."""


class Var:
    """A ``?variable``; equal to another variable of the same name."""

    __slots__ = ("name", "pos")

    def __init__(self, name: str, pos: Pos | None = None):
        self.name = name
        self.pos = pos

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Var) and other.name == self.name

    def __hash__(self) -> int:
        return hash(("?var", self.name))

    def __repr__(self) -> str:
        return self.name

    def __lt__(self, other: Var) -> bool:
        return self.name < other.name


class Str:
    """A string literal ``"a b"`` (distinct from the symbol ``a b``)."""

    __slots__ = ("text",)

    def __init__(self, text: str):
        self.text = text

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Str) and other.text == self.text

    def __hash__(self) -> int:
        return hash(("?str", self.text))

    def __repr__(self) -> str:
        return '"' + self.text.replace("\\", "\\\\").replace('"', '\\"') + '"'


Term: TypeAlias = str | int | float | Var | Str | tuple["Term", ...]
"""A term: a symbol, a number (``bool`` included), a variable, a string, or a list of terms."""

Compound: TypeAlias = tuple[Term, ...]
"""A list term ``(HEAD args …)``: a goal, a body element, a resource, a port's description."""

Goal: TypeAlias = tuple[str, *tuple[Term, ...]]
"""A list term headed by a symbol ``(NAME args …)``: a configuration goal, an operator's head, a body element."""

Key: TypeAlias = tuple[Term, ...]
"""A state variable ``(P args …)``: the key of a fact, whose value is a :data:`Term`."""

Substitution: TypeAlias = dict[Var, Term]
"""A binding of variables to terms, as :func:`match` and the formula solver build them."""


_PLAIN_SYMBOL = re.compile(r"[^\s()\";|?A-Z][^\s()\";|A-Z]*\Z")
_NUMBERLIKE = re.compile(r"[+-]?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?\Z")


def term_str(term: Term) -> str:
    """Canonical s-expression text of a term."""
    if isinstance(term, tuple):
        return "(" + " ".join(term_str(t) for t in term) + ")"
    if isinstance(term, str):
        if _PLAIN_SYMBOL.match(term) and not _NUMBERLIKE.match(term):
            return str.__str__(term)
        return "|" + term + "|"
    if isinstance(term, bool):
        return "t" if term else "nil"
    if isinstance(term, (int, float)):
        return repr(term)
    return repr(term)


@overload
def plain(term: str) -> str: ...
@overload
def plain(term: Goal) -> Goal: ...
@overload
def plain(term: tuple[Term, ...]) -> tuple[Term, ...]: ...
@overload
def plain(term: Term) -> Term: ...


def plain(term: Term) -> Term:
    """Strip reader positions: ``Sym`` becomes ``str``, ``SList`` becomes ``tuple``."""
    if isinstance(term, tuple):
        return tuple(plain(t) for t in term)
    if isinstance(term, str):
        return str.__str__(term)
    return term


def is_var(term: Term) -> bool:
    return isinstance(term, Var)


def is_goal(term: Term) -> TypeGuard[Goal]:
    """Whether ``term`` is ``(NAME args …)``: a non-empty list headed by a symbol."""
    return isinstance(term, tuple) and len(term) > 0 and isinstance(term[0], str)


def variables(term: Term, acc: set[Var] | None = None) -> set[Var]:
    """The variables occurring in a term."""
    if acc is None:
        acc = set()
    if isinstance(term, Var):
        acc.add(term)
    elif isinstance(term, tuple):
        for t in term:
            variables(t, acc)
    return acc


def is_ground(term: Term) -> bool:
    if isinstance(term, Var):
        return False
    if isinstance(term, tuple):
        return all(is_ground(t) for t in term)
    return True


@overload
def subst(term: Goal, sigma: Mapping[Var, Term]) -> Goal: ...
@overload
def subst(term: tuple[Term, ...], sigma: Mapping[Var, Term]) -> tuple[Term, ...]: ...
@overload
def subst(term: Term, sigma: Mapping[Var, Term]) -> Term: ...


def subst(term: Term, sigma: Mapping[Var, Term]) -> Term:
    """Apply a substitution (``Var -> term``); unbound variables stay."""
    if isinstance(term, Var):
        return sigma.get(term, term)
    if isinstance(term, tuple):
        return tuple(subst(t, sigma) for t in term)
    return term


def match(pattern: Term, term: Term, sigma: Substitution) -> Substitution | None:
    """One-way match of ``pattern`` (may hold variables) against ground ``term``.

    Returns the extended substitution or ``None``; ``sigma`` is not changed.
    """
    if isinstance(pattern, Var):
        bound = sigma.get(pattern)
        if bound is None:
            out = dict(sigma)
            out[pattern] = term
            return out
        return sigma if bound == term else None
    if isinstance(pattern, tuple):
        if not isinstance(term, tuple) or len(term) != len(pattern):
            return None
        for p, t in zip(pattern, term):
            # The planners' hottest loop: rebinding sigma to the Optional result spares a second
            # local (two bytecodes per element, +0.14% instructions on the ecology-32 benchmark).
            sigma = match(p, t, sigma)  # type: ignore[assignment]
            if sigma is None:
                return None
        return sigma
    return sigma if pattern == term else None


def atoms(term: Term, acc: list[Term], seen: set[Term]) -> None:
    """Collect the atoms and compound sub-terms of a ground term, first occurrence first."""
    if isinstance(term, tuple):
        for t in term:
            atoms(t, acc, seen)
    if term not in seen:
        seen.add(term)
        acc.append(term)
