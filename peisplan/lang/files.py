"""Files to task model: domains, states and goals, with the whole-domain checks.

This is the file-reading adapter around :mod:`peisplan.lang.parser` (which is pure).
"""
from __future__ import annotations

import os
from collections.abc import Iterable
from typing import TypeAlias

from ..errors import InputError, Pos
from .formulas import Formula
from .lint import check_domain
from .model import Domain, State
from .parser import Interner, add_domain_forms, add_state_text, parse_formula, parse_term
from .reader import read_file, read_file_text, read_one, read_text
from .terms import Goal, is_goal, plain

PathName: TypeAlias = str | bytes | os.PathLike[str] | os.PathLike[bytes]
Paths: TypeAlias = PathName | Iterable[PathName]
"""One file name, or several in order."""


def _paths(paths: Paths) -> list[str]:
    if isinstance(paths, (str, bytes, os.PathLike)):
        return [os.fsdecode(paths)]
    return [os.fsdecode(p) for p in paths]


def load_domain(paths: Paths, *, check: bool = True) -> Domain:
    """Read and merge domain files in order; refuse a domain with an error finding."""
    domain = Domain()
    paths = _paths(paths)
    if not paths:
        raise InputError("no domain file given")
    for path in paths:
        forms = read_file(path)
        if not forms:
            raise InputError("empty domain file: expected (functionality …), (method …) or (action …) forms",
                             Pos(path, 1, 1))
        add_domain_forms(domain, forms, path)
    if check:
        for finding in check_domain(domain):
            if finding.severity == "error":
                raise InputError(finding.message, finding.pos)
    return domain


def load_state(paths: Paths) -> State:
    """Read and merge state files in order (static facts, then dynamic ones).

    Each file is read one item at a time into one :class:`~peisplan.lang.model.StateBuilder`, so a
    large state never exists as a tree of read items or a list of facts (issue 13).
    """
    builder = State.build()
    intern = Interner()
    for path in _paths(paths):
        text = read_file_text(path)
        if not add_state_text(builder, text, path, intern) and not _has_state_form(text, path):
            raise InputError("empty state file: expected (state FACT …); write (state) for an empty state",
                             Pos(path, 1, 1))
        del text
    return builder.finish()


def _has_state_form(text: str, path: str) -> bool:
    """Does a text without facts hold a form, ``(state)``?"""
    return bool(read_text(text, path))


def read_goal(text: str, source: str = "--goal", start: tuple[int, int] = (1, 1)) -> Goal:
    """A configuration goal from text; it must be a list naming a method or functionality."""
    term = parse_term(text, source, start)
    if not is_goal(term):
        raise InputError(f"a goal is (NAME args …), got {text!r}", Pos(source, *start))
    return term


def read_task(text: str, source: str = "--task", start: tuple[int, int] = (1, 1)) -> Formula:
    """A task formula from text (LANGUAGE.md Section 11)."""
    return parse_formula(read_one(text, source, start))


__all__ = ["load_domain", "load_state", "read_goal", "read_task", "plain"]
