"""Files to task model: domains, states and goals, with the whole-domain checks.

This is the file-reading adapter around :mod:`peisplan.lang.parser` (which is pure).
"""
from __future__ import annotations

from dataclasses import replace

from ..errors import InputError, Pos
from .formats import reader_for
from .lint import check_domain
from .model import Domain, State
from .parser import add_domain_forms, check_state_facts, parse_formula, parse_term, state_facts
from .reader import read_file, read_one
from .terms import plain, variables


def _paths(paths) -> list:
    if isinstance(paths, (str, bytes)) or hasattr(paths, "__fspath__"):
        return [str(paths)]
    return [str(p) for p in paths]


def load_domain(paths, *, check: bool = True) -> Domain:
    """Read and merge domain files in order; refuse a domain with an error finding.

    A file in a registered format (:mod:`peisplan.lang.formats`, e.g. a PDDL domain) gives action
    operators whose configuration goals come from ``(execute ACTION (GOAL args…))`` forms.
    """
    domain = Domain()
    paths = _paths(paths)
    if not paths:
        raise InputError("no domain file given")
    foreign: list = []
    for path in paths:
        reader = reader_for(path)
        if reader is not None:
            foreign += reader.add_domain(domain, path)
            domain.sources = domain.sources + (path,)
            continue
        forms = read_file(path)
        if not forms:
            raise InputError("empty domain file: expected (functionality …), (method …) or (action …) forms",
                             Pos(path, 1, 1))
        add_domain_forms(domain, forms, path)
    apply_execute_ties(domain, foreign)
    if check:
        for finding in check_domain(domain):
            if finding.severity == "error":
                raise InputError(finding.message, finding.pos)
    return domain


def load_state(paths) -> State:
    """Read and merge state files in order (static facts, then dynamic ones)."""
    return load_state_and_tasks(paths)[0]


def load_state_and_tasks(paths) -> tuple:
    """``(state, tasks)``: the merged state, and the tasks that files in other formats state (a PDDL
    problem's goal)."""
    facts, tasks = [], []
    for path in _paths(paths):
        reader = reader_for(path)
        if reader is not None:
            more, goals = reader.state(path)
            facts.extend(more)
            tasks.extend(goals)
            continue
        forms = read_file(path)
        if not forms:
            raise InputError("empty state file: expected (state FACT …); write (state) for an empty state",
                             Pos(path, 1, 1))
        facts.extend(state_facts(forms, path))
    check_state_facts(facts)
    return State(facts), tasks


def apply_execute_ties(domain: Domain, foreign) -> None:
    """Give actions their ``:execute`` goals from the ``(execute ACTION …)`` forms; every action read from
    another format (``foreign``: names) needs one."""
    for name, (goals, pos) in domain.ties.items():
        alternatives = domain.actions.get(name)
        if not alternatives:
            raise InputError(f"(execute {name} …) names no action (actions: {', '.join(sorted(domain.actions))})",
                             pos)
        for op in alternatives:
            if op.execute:
                raise InputError(f"action {name} already has :execute (at {op.pos}); (execute {name} …) would "
                                 "replace it", pos)
            unbound = sorted({v.name for g in goals for v in variables(g)} - {v.name for v in op.params})
            if unbound:
                raise InputError(f"(execute {name} …) uses {', '.join(unbound)}, which is no parameter of {name} "
                                 f"({' '.join(v.name for v in op.params) or 'none'})", pos)
        domain.actions[name] = [replace(op, execute=goals) for op in alternatives]
    for name in foreign:
        if name not in domain.ties:
            op = domain.actions[name][0]
            raise InputError(f"the PDDL action {name} has no configuration goal: tie it with (execute {name} "
                             f"(GOAL {' '.join(v.name for v in op.params)}…)) in a peisplan file", op.pos)


def read_goal(text: str, source: str = "--goal", start: tuple = (1, 1)):
    """A configuration goal from text; it must be a list naming a method or functionality."""
    term = parse_term(text, source, start)
    if not isinstance(term, tuple) or not term or not isinstance(term[0], str):
        raise InputError(f"a goal is (NAME args …), got {text!r}", Pos(source, *start))
    return term


def read_task(text: str, source: str = "--task", start: tuple = (1, 1)):
    """A task formula from text (LANGUAGE.md Section 11)."""
    return parse_formula(read_one(text, source, start))


__all__ = ["apply_execute_ties", "load_domain", "load_state", "load_state_and_tasks", "read_goal", "read_task",
           "plain"]
