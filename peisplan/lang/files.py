"""Files to task model: domains, states and goals, with the whole-domain checks.

This is the file-reading adapter around :mod:`peisplan.lang.parser` (which is pure).
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from dataclasses import replace
from typing import TypeAlias

from ..errors import InputError, Pos, quote
from .costs import CostWarning, cost_facts
from .formats import reader_for
from .formulas import Formula
from .lint import check_domain
from .model import Domain, Fact, State
from .parser import Interner, add_domain_forms, add_state_text, parse_formula, parse_term
from .reader import read_file, read_file_text, read_one, read_text
from .terms import Goal, Var, is_goal, plain, variables

PathName: TypeAlias = str | bytes | os.PathLike[str] | os.PathLike[bytes]
Paths: TypeAlias = PathName | Iterable[PathName]
"""One file name, or several in order."""


def _paths(paths: Paths) -> list[str]:
    if isinstance(paths, (str, bytes, os.PathLike)):
        return [os.fsdecode(paths)]
    return [os.fsdecode(p) for p in paths]


def load_domain(paths: Paths, *, check: bool = True) -> Domain:
    """Read and merge domain files in order; refuse a domain with an error finding.

    A file in a registered format (:mod:`peisplan.lang.formats`, e.g. a PDDL domain) gives action
    operators whose configuration goals come from ``(execute ACTION (GOAL args…))`` forms.
    """
    domain = Domain()
    names = _paths(paths)
    if not names:
        raise InputError("no domain file given")
    foreign: list[str] = []
    for path in names:
        reader = reader_for(path)
        if reader is not None:
            foreign += reader.add_domain(domain, path)
            domain.sources = domain.sources + (path,)
            continue
        forms = read_file(path)
        if not forms:
            raise InputError(
                "empty domain file: expected (functionality …), (method …) or (action …) forms", Pos(path, 1, 1)
            )
        add_domain_forms(domain, forms, path)
    apply_execute_ties(domain, foreign)
    if check:
        for finding in check_domain(domain):
            if finding.severity == "error":
                raise InputError(finding.message, finding.pos)
    return domain


def load_state(paths: Paths) -> State:
    """Read and merge state files in order (static facts, then dynamic ones)."""
    return load_state_and_tasks(paths)[0]


def load_state_and_tasks(paths: Paths) -> tuple[State, list[Formula]]:
    """``(state, tasks)``: the merged state, and the tasks that files in other formats state (a PDDL
    problem's goal).

    A peisplan state file is read one item at a time into one :class:`~peisplan.lang.model.StateBuilder`,
    so a large state never exists as a tree of read items or a list of facts (issue 13).
    """
    builder = State.build()
    intern = Interner()
    tasks: list[Formula] = []
    for path in _paths(paths):
        reader = reader_for(path)
        if reader is not None:
            more, goals = reader.state(path)
            for fact in more:
                builder.add(fact.key, fact.value, fact.pos)
            tasks.extend(goals)
            continue
        text = read_file_text(path)
        if not add_state_text(builder, text, path, intern) and not _has_state_form(text, path):
            raise InputError(
                "empty state file: expected (state FACT …); write (state) for an empty state", Pos(path, 1, 1)
            )
        del text
    return builder.finish(), tasks


def _has_state_form(text: str, path: str) -> bool:
    """Does a text without facts hold a form, ``(state)``?"""
    return bool(read_text(text, path))


def apply_execute_ties(domain: Domain, foreign: Iterable[str]) -> None:
    """Give actions their ``:execute`` goals from the ``(execute ACTION …)`` forms; every action read from
    another format (``foreign``: names) needs one."""
    for name, (goals, pos) in domain.ties.items():
        alternatives = domain.actions.get(name)
        if not alternatives:
            raise InputError(f"(execute {name} …) names no action (actions: {', '.join(sorted(domain.actions))})", pos)
        params = {v.name for v in alternatives[0].params if isinstance(v, Var)}
        for op in alternatives:
            if op.execute:
                raise InputError(
                    f"action {name} already has :execute (at {op.pos}); (execute {name} …) would replace it", pos
                )
        unbound = sorted({v.name for g in goals for v in variables(g)} - params)
        if unbound:
            listed = " ".join(str(v) for v in alternatives[0].params) or "none"
            raise InputError(
                f"(execute {name} …) uses {', '.join(unbound)}, which is no parameter of {name} ({listed})", pos
            )
        domain.actions[name] = [replace(op, execute=goals) for op in alternatives]
    for name in foreign:
        if name not in domain.ties:
            op = domain.actions[name][0]
            listed = " ".join(str(v) for v in op.params)
            raise InputError(
                f"the PDDL action {name} has no configuration goal: tie it with (execute {name} "
                f"(GOAL {listed}…)) in a peisplan file",
                op.pos,
            )


def load_costs(path: PathName) -> tuple[list[Fact], list[CostWarning]]:
    """The cost facts of a costs file (a state file, as ``peisplan costs learn`` writes them) and a
    warning for every other fact in it."""
    return cost_facts(load_state(path))


def read_goal(text: str, source: str = "--goal", start: tuple[int, int] = (1, 1)) -> Goal:
    """A configuration goal from text; it must be a list naming a method or functionality."""
    term = parse_term(text, source, start)
    if not is_goal(term):
        raise InputError(f"a goal is (NAME args …), got {quote(repr(text))}", Pos(source, *start))
    return term


def read_task(text: str, source: str = "--task", start: tuple[int, int] = (1, 1)) -> Formula:
    """A task formula from text (LANGUAGE.md Section 11)."""
    return parse_formula(read_one(text, source, start))


__all__ = ["load_costs", "load_domain", "load_state", "read_goal", "read_task", "plain"]
__all__ = ["apply_execute_ties", "load_domain", "load_state", "load_state_and_tasks", "read_goal", "read_task", "plain"]
