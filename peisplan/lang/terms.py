"""Terms: symbols are ``str``, numbers are ``int``/``float``, lists are ``tuple``.

Variables (:class:`Var`) and strings (:class:`Str`) have classes of their own so
that a symbol can never be mistaken for either. ``term_str`` gives the canonical
s-expression text used in every output: lower case, single spaces.
"""
from __future__ import annotations

import re


class Var:
    """A ``?variable``; equal to another variable of the same name."""

    __slots__ = ("name", "pos")

    def __init__(self, name: str, pos=None):
        self.name = name
        self.pos = pos

    def __eq__(self, other):
        return isinstance(other, Var) and other.name == self.name

    def __hash__(self):
        return hash(("?var", self.name))

    def __repr__(self):
        return self.name

    def __lt__(self, other):
        return self.name < other.name


class Str:
    """A string literal ``"a b"`` (distinct from the symbol ``a b``)."""

    __slots__ = ("text",)

    def __init__(self, text: str):
        self.text = text

    def __eq__(self, other):
        return isinstance(other, Str) and other.text == self.text

    def __hash__(self):
        return hash(("?str", self.text))

    def __repr__(self):
        return '"' + self.text.replace("\\", "\\\\").replace('"', '\\"') + '"'


_PLAIN_SYMBOL = re.compile(r"[^\s()\";|?A-Z][^\s()\";|A-Z]*\Z")
_NUMBERLIKE = re.compile(r"[+-]?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?\Z")


def term_str(term) -> str:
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


def plain(term):
    """Strip reader positions: ``Sym`` becomes ``str``, ``SList`` becomes ``tuple``."""
    if isinstance(term, tuple):
        return tuple(plain(t) for t in term)
    if isinstance(term, str):
        return str.__str__(term)
    return term


def is_var(term) -> bool:
    return isinstance(term, Var)


def variables(term, acc: set | None = None) -> set:
    """The variables occurring in a term."""
    if acc is None:
        acc = set()
    if isinstance(term, Var):
        acc.add(term)
    elif isinstance(term, tuple):
        for t in term:
            variables(t, acc)
    return acc


def is_ground(term) -> bool:
    if isinstance(term, Var):
        return False
    if isinstance(term, tuple):
        return all(is_ground(t) for t in term)
    return True


def subst(term, sigma: dict):
    """Apply a substitution (``Var -> term``); unbound variables stay."""
    if isinstance(term, Var):
        return sigma.get(term, term)
    if isinstance(term, tuple):
        return tuple(subst(t, sigma) for t in term)
    return term


def match(pattern, term, sigma: dict) -> dict | None:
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
            sigma = match(p, t, sigma)
            if sigma is None:
                return None
        return sigma
    return sigma if pattern == term else None


def atoms(term, acc: list, seen: set) -> None:
    """Collect the atoms and compound sub-terms of a ground term, first occurrence first."""
    if isinstance(term, tuple):
        for t in term:
            atoms(t, acc, seen)
    if term not in seen:
        seen.add(term)
        acc.append(term)
