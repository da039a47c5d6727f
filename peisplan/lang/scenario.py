"""Scenario files (TOML): which domain and state files, and the goal or tasks.

Paths are relative to the scenario file. Later issues add ``[world]``,
``[simulation]`` and ``[[events]]`` tables; their contents are kept in
``Scenario.extra`` for the components that read them, so a scenario file stays
one format for ``plan`` and ``execute``.
"""

from __future__ import annotations

import os
import re
import tomllib
from dataclasses import dataclass, field
from typing import Any

from ..errors import InputError, Pos
from .files import load_domain, load_state_and_tasks, read_goal, read_task
from .formulas import Formula, formula_term
from .model import Domain, State
from .reader import MAX_DEPTH, MAX_INT_DIGITS, data_problem, nesting_offset, read_bytes
from .terms import Goal, term_str

KNOWN_KEYS = {
    "name",
    "description",
    "domain",
    "state",
    "goal",
    "task",
    "world",
    "simulation",
    "events",
    "planner",
    "expect",
}


@dataclass
class Scenario:
    path: str
    name: str
    description: str
    domain_files: list[str]
    state_files: list[str]
    domain: Domain
    state: State
    goal: Goal | None
    goal_pos: Pos | None = None
    tasks: list[Formula] = field(default_factory=list)
    task_pos: Pos | None = None
    task_texts: list[str] = field(default_factory=list)
    extra: dict[str, Any] = field(default_factory=dict)  # the other tables, as TOML values


def _key_pos(path: str, text: str, key: str) -> Pos:
    """Where ``key = …`` stands in the file (TOML parsers do not keep positions)."""
    m = re.search(rf"^[ \t]*{re.escape(key)}[ \t]*=", text, re.M)
    if not m:
        return Pos(path, 1, 1)
    line = text.count("\n", 0, m.start()) + 1
    return Pos(path, line, m.start() - (text.rfind("\n", 0, m.start()) + 1) + 1)


def _value_start(path: str, text: str, key: str) -> tuple[int, int]:
    """Line and column of the first character inside a ``key = "…"`` string value."""
    m = re.search(rf"^[ \t]*{re.escape(key)}[ \t]*=[ \t]*(\"\"\"|'''|\"|')", text, re.M)
    if not m:
        p = _key_pos(path, text, key)
        return (p.line, p.col)
    off = m.end()
    line = text.count("\n", 0, off) + 1
    return (line, off - (text.rfind("\n", 0, off) + 1) + 1)


EXECUTE_TABLES = ("world", "simulation", "events")
"""The tables only ``peisplan execute`` reads: it checks their numbers itself, with messages that
name what each number means, and then by :func:`check_finite` (non-finite numbers elsewhere are
refused when the file is read)."""


def read_scenario_table(path: str) -> tuple[dict[str, Any], str]:
    """The parsed TOML table and the raw text of a scenario file."""
    raw = read_bytes(path)
    if b"\x00" in raw:
        raise InputError("binary file, expected a TOML scenario", Pos(path, 1, 1))
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise InputError("scenario is not UTF-8 text", Pos(path, 1, 1)) from None
    try:
        table = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        msg = str(exc)
        m = re.search(r"\(at line (\d+), column (\d+)\)", msg)
        pos = Pos(path, int(m.group(1)), int(m.group(2))) if m else Pos(path, 1, 1)
        raise InputError("TOML syntax: " + re.sub(r"\s*\(at line \d+, column \d+\)", "", msg), pos) from None
    except RecursionError:  # tomllib reads nested arrays and inline tables recursively
        at = nesting_offset(text, comments="#") or 0
        raise InputError(f"nested too deeply (more than {MAX_DEPTH} levels)", _offset_pos(path, text, at)) from None
    except ValueError:  # an integer of more digits than Python converts
        long = re.search(rf"\d{{{MAX_INT_DIGITS + 1},}}", text)
        raise InputError(
            f"an integer of more than {MAX_INT_DIGITS} digits", _offset_pos(path, text, long.start() if long else 0)
        ) from None
    _refuse(data_problem(table, finite=False), path, text)
    _refuse(data_problem({k: v for k, v in table.items() if k not in EXECUTE_TABLES}), path, text)
    return table, text


def check_finite(table: dict[str, Any], path: str, text: str) -> None:
    """Refuse a non-finite number in the tables of :data:`EXECUTE_TABLES` (after their own checks)."""
    _refuse(data_problem({k: table[k] for k in EXECUTE_TABLES if k in table}), path, text)


def _refuse(problem: tuple[str, str] | None, path: str, text: str) -> None:
    if problem is not None:
        where, what = problem
        raise InputError(f"{where}: {what}", _problem_pos(path, text, where, what))


_NON_FINITE = re.compile(r"(?<![\w.+-])[+-]?(?:inf|nan)(?![\w.+-])(?![ \t]*[=.])")
_STRING_OR_COMMENT = re.compile(r"\"\"\"[\s\S]*?\"\"\"|'''[\s\S]*?'''|\"(?:\\.|[^\"\\\n])*\"|'[^'\n]*'|#[^\n]*")


def _offset_pos(path: str, text: str, offset: int) -> Pos:
    line = text.count("\n", 0, offset) + 1
    return Pos(path, line, offset - (text.rfind("\n", 0, offset) + 1) + 1)


def _problem_pos(path: str, text: str, where: str, what: str) -> Pos:
    """Where a bound of :func:`data_problem` is broken: the list or table opened too deep, the first
    bare ``inf``/``nan`` value of the text (strings and comments blanked out), else the top-level
    key of the path."""
    if what.startswith("nested"):
        at = nesting_offset(text, comments="#")
        if at is not None:
            return _offset_pos(path, text, at)
    if what.startswith("numbers"):
        blanked = _STRING_OR_COMMENT.sub(lambda m: re.sub(r"[^\n]", " ", m.group()), text)
        m = _NON_FINITE.search(blanked)
        if m:
            return _offset_pos(path, text, m.start())
    return _key_pos(path, text, re.split(r"[.\[]", where, maxsplit=1)[0])


def _file_list(table: dict[str, Any], key: str, path: str, text: str) -> list[str]:
    value = table.get(key)
    if value is None:
        raise InputError(f"scenario has no '{key}' (a file or a list of files)", Pos(path, 1, 1))
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
        raise InputError(f"'{key}' must be a file name or a non-empty list of file names", _key_pos(path, text, key))
    return [scenario_relative(path, v) for v in value]


def scenario_relative(scenario_path: str, name: str) -> str:
    """A file named in a scenario, relative to the scenario file (absolute names stay)."""
    return os.path.normpath(os.path.join(os.path.dirname(scenario_path), name))


def load_scenario(path: str | os.PathLike[str]) -> Scenario:
    """Read a scenario and the domain and state files it names."""
    path = str(path)
    table, text = read_scenario_table(path)
    for key in table:
        if key not in KNOWN_KEYS:
            raise InputError(
                f"unknown scenario key '{key}' (known: {', '.join(sorted(KNOWN_KEYS))})", _key_pos(path, text, key)
            )
    domain_files = _file_list(table, "domain", path, text)
    state_files = _file_list(table, "state", path, text)
    domain = load_domain(domain_files)
    state, stated_tasks = load_state_and_tasks(state_files)
    if "goal" in table and "task" in table:
        raise InputError(
            f"a scenario gives a goal or tasks, not both (the goal is at {_key_pos(path, text, 'goal')})",
            _key_pos(path, text, "task"),
        )
    goal, goal_pos = None, None
    if "goal" in table:
        goal_pos = Pos(path, *_value_start(path, text, "goal"))
        if not isinstance(table["goal"], str):
            raise InputError(
                "'goal' must be a string such as \"(do-cross-door pippi door1)\"", _key_pos(path, text, "goal")
            )
        goal = read_goal(table["goal"], path, _value_start(path, text, "goal"))
    task_texts = table.get("task", [])
    if isinstance(task_texts, str):
        task_texts = [task_texts]
    if not isinstance(task_texts, list) or not all(isinstance(t, str) for t in task_texts):
        raise InputError("'task' must be a formula string or a list of them", _key_pos(path, text, "task"))
    task_pos = Pos(path, *_value_start(path, text, "task")) if "task" in table else None
    tasks = [read_task(t, path, _value_start(path, text, "task")) for t in task_texts]
    if not tasks and "goal" not in table and stated_tasks:  # a PDDL problem's goal
        tasks = list(stated_tasks)
        task_texts = [term_str(formula_term(t)) for t in tasks]
    name = table.get("name", os.path.splitext(os.path.basename(path))[0])
    extra = {k: v for k, v in table.items() if k in ("world", "simulation", "events", "planner", "expect")}
    return Scenario(
        path=path,
        name=str(name),
        description=str(table.get("description", "")),
        domain_files=domain_files,
        state_files=state_files,
        domain=domain,
        state=state,
        goal=goal,
        goal_pos=goal_pos,
        tasks=tasks,
        task_pos=task_pos,
        task_texts=list(task_texts),
        extra=extra,
    )
