"""From s-expressions to the task model (LANGUAGE.md Sections 2-11).

Each ``parse_*`` function takes what :mod:`peisplan.lang.reader` read and either
returns model objects or raises :class:`InputError` at the offending place.
Checks that need the whole domain (unknown names, recursion, ports) live in
:mod:`peisplan.lang.lint`.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Iterable, Sequence
from dataclasses import replace
from typing import TypeGuard

from ..errors import InputError, Pos, quote
from .formulas import (
    FALSE_F,
    TRUE_F,
    And,
    Eq,
    Exists,
    Forall,
    Formula,
    Lit,
    Not,
    Or,
    Precondition,
    PreconditionElement,
    free_vars,
    precondition_vars,
    tested_before_bound,
)
from .model import (
    TRUE,
    ActionOp,
    BindingGroup,
    Domain,
    Effect,
    Fact,
    FunctionalityOp,
    Label,
    Method,
    Number,
    Port,
    State,
    StateBuilder,
)
from .reader import pos_of, read_one, read_state_entries, read_text, starts_with_list
from .terms import Compound, Goal, Key, Term, Var, is_goal, is_ground, plain, term_str, variables

_RESERVED_HEADS = {"and", "or", "not", "exists", "forall", "="}

MAX_QUANTITY = 10**15
"""Largest cost, duration, cost weight or resource count: large enough for anything, small enough
that the sums the planners form of them stay finite."""


def _err(message: str, item: object, fallback: Pos | None = None) -> InputError:
    return InputError(message, pos_of(item, fallback))


def _shown(item: Term) -> str:
    """A datum of the input as a message quotes it: canonical text, at most 40 characters."""
    return quote(term_str(plain(item)))


def _is_empty(value: Term) -> bool:
    return value == "-" or (isinstance(value, tuple) and len(value) == 0) or value == "nil"


def _is_number(value: Term) -> TypeGuard[Number]:
    """A number, and not ``t``/``nil`` read as a ``bool``."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _is_var_list(items: tuple[Term, ...]) -> TypeGuard[tuple[Var, ...]]:
    """Every item is a variable (a quantifier's or a binding group's variable list)."""
    return all(isinstance(v, Var) for v in items)


def _as_list(value: Term, what: str, where: object) -> tuple[Term, ...]:
    if _is_empty(value):
        return ()
    if not isinstance(value, tuple):
        raise _err(f"{what} must be a list, got {_shown(value)}", value, pos_of(where))
    return value


# --------------------------------------------------------------------------- terms


def parse_term(text: str, source: str = "<term>", start: tuple[int, int] = (1, 1)) -> Term:
    """Read one term from text (a goal such as ``(do-cross-door pippi door1)``)."""
    return plain(read_one(text, source, start))


def _symbol(item: Term, what: str, where: object = None) -> str:
    if not isinstance(item, str) or isinstance(item, Var):
        raise _err(f"{what} must be a symbol, got {_shown(item)}", item, pos_of(where))
    return plain(item)


# --------------------------------------------------------------------------- formulas


def parse_formula(item: Term, where: object = None) -> Formula:
    """A formula (LANGUAGE.md Section 3) as a node of :mod:`peisplan.lang.formulas`."""
    pos = pos_of(item, pos_of(where))
    if isinstance(item, str) and not isinstance(item, Var):
        if item == "t":
            return TRUE_F
        if item in ("nil", "f"):
            return FALSE_F
        raise InputError(f"expected a formula, got the symbol {_shown(item)}", pos)
    if not isinstance(item, tuple) or not item:
        raise InputError(f"expected a formula, got {_shown(item)}", pos)
    head = item[0]
    if head == "and" or head == "or":
        return (And if head == "and" else Or)(parse_formula(x, item) for x in item[1:])
    if head == "not":
        if len(item) != 2:
            raise InputError("(not F) takes exactly one formula", pos)
        return Not(parse_formula(item[1], item))
    if head in ("exists", "forall"):
        if len(item) != 3 or not isinstance(item[1], tuple) or not _is_var_list(item[1]):
            raise InputError(f"({head} (?v …) F): expected a list of variables and one formula", pos)
        _check_distinct(item[1], f"({head} …)", pos)
        return (Exists if head == "exists" else Forall)(tuple(item[1]), parse_formula(item[2], item))
    if head == "=":
        if len(item) != 3:
            raise InputError("(= X Y) takes exactly two terms", pos)
        return Eq(plain(item[1]), plain(item[2]))
    if isinstance(head, Var):
        if len(item) == 3 and item[1] == "=":
            return Eq(head, plain(item[2]))
        raise InputError("a formula cannot start with a variable (except (?x = Y))", pos)
    if not isinstance(head, str):
        raise InputError(f"a literal must start with a predicate symbol, got {_shown(head)}", pos)
    return _literal(item, pos)


def _literal(item: tuple[Term, ...], pos: Pos | None) -> Lit:
    """``(P a …)`` or ``(P a … = V)`` as a :class:`Lit`."""
    if len(item) >= 3 and item[-2] == "=" and not isinstance(item[-2], Var):
        key, value = item[:-2], item[-1]
    else:
        key, value = item, TRUE
    if any(x == "=" for x in key[1:] if isinstance(x, str)):
        raise InputError("'=' may only stand before the value, as in (P a … = V)", pos)
    return Lit(plain(tuple(key)), plain(value))


def parse_preconditions(value: Term, where: object, bound: set[Var], context: str) -> Precondition:
    """A precondition list (LANGUAGE.md Section 4); checks that tests use bound variables only."""
    if _is_empty(value):
        return ()
    if not isinstance(value, tuple):
        raise _err(f":precond must be a list, got {_shown(value)}", value, pos_of(where))
    items = (value,) if _is_formula_head(value) else value
    out: list[PreconditionElement] = []
    bound = set(bound)
    for item in items:
        pos = pos_of(item, pos_of(where))
        if isinstance(item, tuple) and item and isinstance(item[0], tuple) and _is_var_list(item[0]):
            if len(item) not in (2, 3):
                raise InputError("a binding group is ((?v …) GENERATOR [TEST])", pos)
            _check_distinct(item[0], "binding group", pos)
            gen = parse_formula(item[1], item)
            if type(gen) is not Lit:
                raise InputError(
                    "the generator of a binding group must be a literal such as (room ?r)", pos_of(item[1], pos)
                )
            bound |= variables(gen[1]) | variables(gen[2])
            missing = [v.name for v in item[0] if v not in bound]
            if missing:
                raise InputError(f"binding group lists {', '.join(missing)} but its generator does not bind it", pos)
            test = parse_formula(item[2], item) if len(item) == 3 else None
            if test is not None:
                _check_bound(test, bound, pos, context)
            out.append(BindingGroup(tuple(item[0]), gen, test, pos))
            continue
        f = parse_formula(item, where)
        if type(f) is Lit and not (variables(f[1]) | variables(f[2])) <= bound:
            bound |= variables(f[1]) | variables(f[2])
        else:
            _check_bound(f, bound, pos, context)
        out.append(f)
    return tuple(out)


def _check_distinct(names: tuple[Var, ...], what: str, pos: Pos | None) -> None:
    """A variable list names each variable once: ``((?x ?x) …)`` is a contradiction, not a choice."""
    seen: set[Var] = set()
    twice: set[str] = set()
    for v in names:
        if v in seen:
            twice.add(v.name)
        seen.add(v)
    if twice:
        raise InputError(f"{what} lists {', '.join(sorted(twice))} twice", pos_of(names, pos))


def _is_formula_head(value: tuple[Term, ...]) -> bool:
    head = value[0] if value else None
    return (
        isinstance(head, str)
        and not isinstance(head, Var)
        or (isinstance(head, Var) and len(value) == 3 and value[1] == "=")
    )


def _check_bound(f: Formula, bound: set[Var], pos: Pos | None, context: str) -> None:
    unbound = sorted(v.name for v in free_vars(f) if v not in bound)
    if unbound:
        raise InputError(
            f"unbound variable {', '.join(unbound)} in a test of {context} "
            "(bind it first with a generator or a binding group)",
            pos,
        )


def parse_effects(value: Term, where: object) -> tuple[Effect, ...]:
    """Effects (LANGUAGE.md Section 5) as ``(key, value)`` pairs with variables."""
    if _is_empty(value):
        return ()
    if not isinstance(value, tuple):
        raise _err(f"effects must be a list, got {_shown(value)}", value, pos_of(where))
    if value[0] == "and":
        items = value[1:]
    elif isinstance(value[0], str) and not isinstance(value[0], Var):
        items = (value,)
    else:
        items = value
    out: list[Effect] = []
    for item in items:
        pos = pos_of(item, pos_of(where))
        if isinstance(item, tuple) and item and item[0] == "not":
            if len(item) != 2 or not isinstance(item[1], tuple):
                raise InputError("(not (P args)) takes one literal", pos)
            f = parse_formula(item[1], item)
            if type(f) is not Lit or f[2] != TRUE:
                raise InputError("only (not (P args)) may be negated in effects", pos)
            out.append((f[1], "f"))
            continue
        f = parse_formula(item, where)
        if type(f) is not Lit:
            raise InputError("an effect is (P args = V), (P args) or (not (P args))", pos)
        # nil and f are one false value: (P a = nil) and (not (P a)) are the same effect
        out.append((f[1], "f" if f[2] == "nil" else f[2]))
    return tuple(out)


# --------------------------------------------------------------------------- ports


def parse_port(item: Term, where: object) -> Port:
    """``(DESC DOM)`` or the flat ``(DOM DESCNAME a …)`` of Appendix A, as ``(desc, dom)``."""
    pos = pos_of(item, pos_of(where))
    if not isinstance(item, tuple) or len(item) < 2:
        raise InputError(f"a port is (DESC DOM) or (DOM DESCNAME args …), got {_shown(item)}", pos)
    if isinstance(item[0], tuple):
        if len(item) != 2:
            raise InputError("a port (DESC DOM) has exactly two elements", pos)
        desc, dom = item
    else:
        if isinstance(item[0], Var) or isinstance(item[1], tuple):
            raise InputError(f"malformed port {_shown(item)}", pos)
        dom, desc = item[0], tuple(item[1:])
    if not isinstance(dom, str) or isinstance(dom, Var):
        raise InputError(f"the domain of a port must be a symbol, got {_shown(dom)}", pos)
    return (plain(desc), plain(dom))


def _ports(value: Term, where: object, what: str) -> tuple[Port, ...]:
    return tuple(parse_port(p, where) for p in _as_list(value, what, where))


# --------------------------------------------------------------------------- forms


def _fields(form: tuple[Term, ...], allowed: dict[str, str], kind: str) -> dict[str, Term]:
    """The ``:keyword value`` pairs of a form, with aliases resolved."""
    out: dict[str, Term] = {}
    where: dict[str, Pos | None] = {}
    items = form[1:]
    i = 0
    while i < len(items):
        key = items[i]
        if not (isinstance(key, str) and key.startswith(":")):
            raise _err(f"expected a :keyword in {kind}, got {_shown(key)}", key, pos_of(form))
        name = allowed.get(str(key))
        if name is None:
            known = ", ".join(sorted(set(allowed)))
            raise _err(f"unknown field {_shown(key)} in {kind} (known: {known})", key)
        if i + 1 >= len(items):
            raise _err(f"{_shown(key)} has no value", key)
        if name in out:
            raise _err(f"{_shown(key)} given twice (first at {where[name]})", key)
        out[name] = items[i + 1]
        where[name] = pos_of(key)
        i += 2
    return out


def _head(value: Term, kind: str, form: tuple[Term, ...], min_params: int = 0) -> tuple[str, Compound]:
    if not isinstance(value, tuple) or not value or not isinstance(value[0], str) or isinstance(value[0], Var):
        raise _err(f"the :name of a {kind} must be a list (NAME args …)", value, pos_of(form))
    if len(value) - 1 < min_params:
        raise _err(
            f"{kind} {_shown(value[0])} needs at least {min_params} parameters "
            "(the device it runs on and the instance id)",
            value,
        )
    return plain(value[0]), plain(tuple(value[1:]))


def _number(value: Term, what: str, where: object, *, minimum: Number | None = None) -> Number:
    if not _is_number(value):
        raise _err(f"{what} must be a number, got {_shown(value)}", value, pos_of(where))
    if minimum is not None and value < minimum:
        raise _err(f"{what} must be at least {minimum}, got {value}", value, pos_of(where))
    if value > MAX_QUANTITY:
        raise _err(f"{what} must be at most {MAX_QUANTITY:.0e}, got {quote(value)}", value, pos_of(where))
    return value


def _flag(value: Term, what: str, where: object) -> bool:
    if value == "t":
        return True
    if _is_empty(value) or value == "f":
        return False
    raise _err(f"{what} must be t or nil, got {_shown(value)}", value, pos_of(where))


_FUNCT_FIELDS = {
    ":name": "name",
    ":input": "input",
    ":in": "input",
    ":output": "output",
    ":out": "output",
    ":precond": "precond",
    ":postcond": "postcond",
    ":resource": "resource",
    ":resources": "resource",
    ":cost": "cost",
    ":term": "term",
    ":duration": "duration",
}


def parse_functionality(form: tuple[Term, ...]) -> FunctionalityOp:
    f = _fields(form, _FUNCT_FIELDS, "functionality")
    if "name" not in f:
        raise _err("functionality has no :name", form)
    name, params = _head(f["name"], "functionality", form, min_params=2)
    robot, ident = params[0], params[1]
    implicit = (Lit(("funct", robot, name, ident), TRUE), Not(Lit(("failed", robot, ident), TRUE)))
    bound = variables(params)
    precond = implicit + parse_preconditions(
        f.get("precond", "-"), f.get("precond", form), bound, f"functionality {name}"
    )
    inputs = _ports(f.get("input", "-"), form, ":input")
    outputs = _ports(f.get("output", "-"), form, ":output")
    resources: list[Compound] = []
    for entry in _as_list(f.get("resource", "-"), ":resource", form):
        if not isinstance(entry, tuple) or not entry:
            raise _err(f"a resource is (re RTYPE a …), got {_shown(entry)}", entry, pos_of(form))
        body = entry[1:] if entry[0] == "re" else entry
        if not body:
            raise _err("a resource needs a type: (re RTYPE a …)", entry)
        resources.append(plain(tuple(body)))
    cost = _number(f["cost"], ":cost", form, minimum=0) if "cost" in f else None
    duration = _number(f["duration"], ":duration", form, minimum=0) if "duration" in f else None
    op = FunctionalityOp(
        name=name,
        params=params,
        inputs=inputs,
        outputs=outputs,
        precond=precond,
        postcond=parse_effects(f.get("postcond", "-"), form),
        resources=tuple(resources),
        cost=cost,
        terminating=_flag(f.get("term", "-"), ":term", form),
        duration=duration,
        pos=pos_of(form),
        must_bind=_must_bind(params, precond),
    )
    _check_determined(op, form)
    return op


def _must_bind(params: Compound, precond: Precondition) -> tuple[int, ...]:
    """Positions of the name variables that a test reads before any element binds them: the caller
    must give them values (a goal that leaves one unbound is refused, LANGUAGE.md Section 4)."""
    early = tested_before_bound(precond)
    return tuple(i for i, p in enumerate(params) if isinstance(p, Var) and p in early)


def _check_determined(op: FunctionalityOp, form: tuple[Term, ...]) -> None:
    """Ports, effects and resources may only use variables the name or the preconditions bind."""
    bound = precondition_vars(op.precond, variables(op.params))
    for what, terms in (
        (":input", op.inputs),
        (":output", op.outputs),
        (":postcond", op.postcond),
        (":resource", op.resources),
    ):
        loose = sorted(v.name for v in variables(terms) - bound)
        if loose:
            raise _err(
                f"{what} of functionality {op.name} uses {', '.join(loose)}, "
                "which neither the :name nor the :precond binds",
                form,
            )


_METHOD_FIELDS = {
    ":name": "name",
    ":precond": "precond",
    ":in": "in",
    ":input": "in",
    ":out": "out",
    ":output": "out",
    ":channels": "channels",
    ":body": "body",
}


def _label(item: Term, what: str, form: tuple[Term, ...]) -> Label:
    if isinstance(item, Var):
        return item
    if isinstance(item, str):
        return plain(item)
    raise _err(f"{what} must be a label such as ?f1, got {_shown(item)}", item, pos_of(form))


def parse_method(form: tuple[Term, ...]) -> Method:
    f = _fields(form, _METHOD_FIELDS, "method")
    if "name" not in f:
        raise _err("method has no :name", form)
    name, params = _head(f["name"], "method", form)
    precond = parse_preconditions(f.get("precond", "-"), f.get("precond", form), variables(params), f"method {name}")
    body: list[tuple[Label, Goal]] = []
    label_pos: dict[Label, Pos | None] = {}
    for entry in _as_list(f.get("body", "-"), ":body", form):
        if not isinstance(entry, tuple) or len(entry) != 2 or not isinstance(entry[1], tuple) or not entry[1]:
            raise _err("a body element is (?label (NAME args …))", entry, pos_of(form))
        label = _label(entry[0], "a body label", form)
        if label in label_pos:
            raise _err(f"body label {_shown(label)} used twice (first at {label_pos[label]})", entry[0])
        if not is_goal(entry[1]):
            raise _err("a body element must name a functionality or a method", entry[1])
        label_pos[label] = pos_of(entry[0], pos_of(entry))
        body.append((label, plain(entry[1])))
    if not body:
        raise _err(f"method {name} has an empty :body", form)

    def known(label: Label, item: Term) -> Label:
        if label not in label_pos:
            raise _err(f"label {_shown(label)} is not in the :body of method {name}", item)
        return label

    inputs: list[tuple[Label, Port]] = []
    outputs: list[tuple[Label, Port]] = []
    for key, acc in (("in", inputs), ("out", outputs)):
        for entry in _as_list(f.get(key, "-"), f":{key}", form):
            if not isinstance(entry, tuple) or len(entry) != 2:
                raise _err(f"a :{key} entry is (?label PORT)", entry, pos_of(form))
            acc.append((known(_label(entry[0], "a label", form), entry), parse_port(entry[1], entry)))
    channels: list[tuple[Label, Label, Port]] = []
    for entry in _as_list(f.get("channels", "-"), ":channels", form):
        if not isinstance(entry, tuple) or len(entry) != 3:
            raise _err("a channel is (?from ?to PORT)", entry, pos_of(form))
        channels.append(
            (
                known(_label(entry[0], "a label", form), entry),
                known(_label(entry[1], "a label", form), entry),
                parse_port(entry[2], entry),
            )
        )
    return Method(
        name=name,
        params=params,
        precond=precond,
        inputs=tuple(inputs),
        outputs=tuple(outputs),
        channels=tuple(channels),
        body=tuple(body),
        pos=pos_of(form),
        label_pos=label_pos,
        must_bind=_must_bind(params, precond),
    )


_ACTION_FIELDS = {
    ":name": "name",
    ":precond": "precond",
    ":results": "results",
    ":effects": "results",
    ":execute": "execute",
    ":cost": "cost",
    ":duration": "duration",
}


def parse_action(form: tuple[Term, ...]) -> ActionOp:
    """An action; nothing binds its variables but its own preconditions (the action planner grounds
    an action from them alone), so its tests, name and results may use only the variables its
    generators bind (an :execute goal may leave some to the goal's operator: see lint)."""
    f = _fields(form, _ACTION_FIELDS, "action")
    if "name" not in f:
        raise _err("action has no :name", form)
    name, params = _head(f["name"], "action", form)
    precond = parse_preconditions(f.get("precond", "-"), f.get("precond", form), set(), f"action {name}")
    bound = precondition_vars(precond)
    execute = _as_list(f.get("execute", "-"), ":execute", form)
    if execute and isinstance(execute[0], str) and not isinstance(execute[0], Var):
        execute = (execute,)
    goals: list[Goal] = []
    for goal in execute:
        if not is_goal(goal):
            raise _err("an :execute goal is (METHOD args …)", goal, pos_of(form))
        goals.append(plain(goal))
    _check_action_vars(name, ":name", params, bound, pos_of(f["name"], pos_of(form)))
    results = parse_effects(f.get("results", "-"), form)
    _check_action_vars(
        name, ":results", tuple(t for effect in results for t in effect), bound, pos_of(f.get("results"), pos_of(form))
    )
    cost = _number(f["cost"], ":cost", form, minimum=0) if "cost" in f else 1
    duration = _number(f["duration"], ":duration", form, minimum=0) if "duration" in f else None
    return ActionOp(
        name=name,
        params=params,
        precond=precond,
        results=results,
        execute=tuple(goals),
        cost=cost,
        duration=duration,
        pos=pos_of(form),
    )


def _check_action_vars(name: str, what: str, terms: Term, bound: set[Var], pos: Pos | None) -> None:
    loose = sorted(v.name for v in variables(terms) - bound)
    if loose:
        raise InputError(
            f"{what} of action {name} uses {', '.join(loose)}, which no precondition binds "
            "(an action's variables are bound by its :precond alone)",
            pos,
        )


def _weight(value: Term, what: str, form: tuple[Term, ...]) -> Number:
    number = _number(value, what, form, minimum=0)
    if not math.isfinite(number):
        raise _err(f"{what} must be a finite number, got {number}", value, pos_of(form))
    return number


def parse_costs(form: tuple[Term, ...], domain: Domain) -> None:
    f = _fields(form, {":robot": "robot", ":channel": "channel", ":failure": "failure"}, "costs")
    if "robot" in f:
        domain.robot_cost = _weight(f["robot"], ":robot", form)
    if "channel" in f:
        domain.channel_cost = _weight(f["channel"], ":channel", form)
    if "failure" in f:
        domain.failure_cost = _weight(f["failure"], ":failure", form)


_DOMAIN_FORMS = {
    "functionality": "functionality",
    "cfg-functionality": "functionality",
    "method": "method",
    "config-method": "method",
    "cfg-method": "method",
    "action": "action",
    "ptl-action": "action",
    "costs": "costs",
    "execute": "execute",
}


def _not_peisplan(forms: Sequence[Term], what: str, source: str) -> None:
    """A file whose first datum is not a list (every form of a domain or a state is one) is not
    peisplan syntax at all: refuse it by name and quote nothing of it (it may be any file,
    ``/etc/shadow`` included)."""
    if forms and not isinstance(forms[0], tuple):
        raise InputError(f"not a peisplan {what} file: {source}")


def add_domain_forms(domain: Domain, forms: Sequence[Term], source: str) -> None:
    """Add the forms of one domain file to ``domain`` (files merge in order)."""
    _not_peisplan(forms, "domain", source)
    for form in forms:
        if not isinstance(form, tuple) or not form or not isinstance(form[0], str):
            raise _err(
                "expected (functionality …), (method …), (action …), (execute …) or (costs …)", form, Pos(source, 1, 1)
            )
        kind = _DOMAIN_FORMS.get(str(form[0]))
        if kind is None:
            raise _err(
                f"unknown form ({_shown(form[0])} …); expected functionality, method, action, execute or costs", form
            )
        if kind == "functionality":
            op = parse_functionality(form)
            if op.name in domain.functionalities:
                raise _err(
                    f"functionality {op.name} defined twice (first at {domain.functionalities[op.name].pos})", form
                )
            if op.name in domain.methods:
                raise _err(
                    f"{op.name} is already a method (at {domain.methods[op.name][0].pos}); a name may not be both", form
                )
            domain.functionalities[op.name] = op
        elif kind == "method":
            m = parse_method(form)
            if m.name in domain.functionalities:
                raise _err(
                    f"{m.name} is already a functionality (at {domain.functionalities[m.name].pos}); "
                    "a name may not be both",
                    form,
                )
            methods = domain.methods.setdefault(m.name, [])
            methods.append(replace(m, alternative=len(methods)))
        elif kind == "action":
            a = parse_action(form)
            if a.name in domain.actions:
                raise _err(
                    f"action {a.name} defined twice (first at {domain.actions[a.name][0].pos}); "
                    "a plan names its steps by action, so two actions may not share a name",
                    form,
                )
            domain.actions[a.name] = [a]
        elif kind == "execute":
            parse_execute_tie(form, domain)
        else:
            parse_costs(form, domain)
    domain.sources = domain.sources + (source,)


def parse_execute_tie(form: tuple[Term, ...], domain: Domain) -> None:
    """``(execute ACTION (GOAL args…) …)``: the configuration goals of an action defined elsewhere (a PDDL
    domain, LANGUAGE.md §16); the variables are the action's parameters."""
    if len(form) < 3:
        raise _err("(execute ACTION (GOAL args …) …) names an action and at least one configuration goal", form)
    name = _symbol(form[1], "the action of (execute …)", form)
    goals: list[Goal] = []
    for goal in form[2:]:
        if not is_goal(goal):
            raise _err("an execute goal is (METHOD args …)", goal, pos_of(form))
        goals.append(plain(goal))
    if name in domain.ties:
        raise _err(f"(execute {name} …) given twice (first at {domain.ties[name][1]})", form)
    domain.ties[name] = (tuple(goals), pos_of(form))


def parse_domain(text: str, source: str = "<domain>") -> Domain:
    """A domain from text (no whole-domain checks: see :func:`peisplan.lang.files.load_domain`)."""
    domain = Domain()
    add_domain_forms(domain, read_text(text, source), source)
    return domain


# --------------------------------------------------------------------------- states


def state_facts(forms: Sequence[Term], source: str) -> list[Fact]:
    """The facts of one state file: ``(state FACT …)`` or a plain sequence of facts."""
    _not_peisplan(forms, "state", source)
    items: Sequence[Term]
    if len(forms) == 1 and isinstance(forms[0], tuple) and forms[0] and forms[0][0] == "state":
        items = forms[0][1:]
    else:
        items = forms
    facts: list[Fact] = []
    for item in items:
        if isinstance(item, tuple) and item and item[0] == "state":
            raise _err("(state …) must be the only form of a state file", item)
        facts.append(parse_fact(item, source))
    return facts


def parse_fact(item: Term, source: str = "<state>") -> Fact:
    """One fact, from text such as ``"(light kitchen)"`` or from an item the reader returned."""
    if type(item) is str:
        item = read_one(item, source)
    key, value, pos = fact_parts(item, source)
    return Fact(key, value, pos)


class Interner:
    """One object per distinct atom (and compound argument) of a state: a 1e6-fact state names the
    same robots and predicates over and over, and would otherwise hold a copy per mention."""

    def __init__(self) -> None:
        self._table: dict[tuple[type, Term], Term] = {}

    def __call__(self, term: Term) -> Term:
        if type(term) is str:
            return sys.intern(term)
        if isinstance(term, tuple):
            term = tuple([self(t) for t in term])
        elif not isinstance(term, (int, float)):
            return term
        return self._table.setdefault((type(term), term), term)

    def key(self, key: Key) -> Key:
        return tuple([self(t) for t in key])


def fact_parts(item: Term, source: str = "<state>", intern: Interner | None = None) -> tuple[Key, Term, Pos | None]:
    """``(key, value, position)`` of the fact an item read from a state file stands for (the checks
    of :func:`parse_fact`); ``intern`` shares the atoms between facts."""
    pos = pos_of(item, Pos(source, 1, 1))
    return (*_fact_at(item, pos, intern), pos)


def _fact_at(item: Term, pos: Pos | None, intern: Interner | None = None) -> tuple[Key, Term]:
    """``(key, value)`` of the fact ``item`` read at ``pos`` (:func:`fact_parts`)."""
    if not isinstance(item, tuple) or not item:
        raise InputError(f"a fact is (P args …) or (P args … = V), got {_shown(item)}", pos)
    if not isinstance(item[0], str) or isinstance(item[0], Var) or item[0] in _RESERVED_HEADS:
        raise InputError(f"a fact must start with a predicate symbol, got {_shown(item[0])}", pos)
    f = _literal(item, pos)
    key, value = f[1], f[2]
    if not is_ground(key) or not is_ground(value):
        raise InputError("a state fact must be ground (no ?variables)", pos)
    _check_reserved(key, pos)
    if intern is not None:
        return intern.key(key), intern(value)
    return key, value


_CHECKED_HEADS = _RESERVED_HEADS | {"robot", "peis", "funct", "failed", "cost", "re", "state"}
"""Predicates whose facts :func:`_plain_fact` leaves to :func:`_fact_at`: not predicates at all, or
with a shape of their own (:func:`_check_reserved`), or ``state`` (an error)."""


def _plain_fact(item: tuple[Term, ...]) -> tuple[Key, Term] | None:
    """``(key, value)`` of a flat item of :func:`~peisplan.lang.reader.read_state_entries` (plain,
    shared atoms, no variables) when the fact needs no check beyond its shape — what
    :func:`_fact_at` makes of it; None: let :func:`_fact_at` read it (and word any error)."""
    if not item:
        return None
    head = item[0]
    if type(head) is not str or head in _CHECKED_HEADS:
        return None
    if len(item) >= 3 and item[-2] == "=":
        key, value = item[:-2], item[-1]
    else:
        key, value = item, TRUE
    if "=" in key:
        return None
    return key, value


def _check_reserved(key: Key, pos: Pos | None) -> None:
    """Shape checks for the reserved predicates of LANGUAGE.md Section 2."""
    pred, args = key[0], key[1:]
    if pred in ("robot", "peis") and len(args) != 1:
        raise InputError(f"({pred} X) takes one argument", pos)
    if pred == "funct" and len(args) != 3:
        raise InputError("(funct R TYPE ID) takes three arguments", pos)
    if pred == "failed" and len(args) != 2:
        raise InputError("(failed R ID) takes two arguments", pos)
    if pred == "cost":
        if len(args) not in (3, 4) or not _is_number(args[2]):
            raise InputError("(cost R ID VALUE [on|off]) needs a numeric VALUE", pos)
        if args[2] < 0:
            raise InputError(f"cost must not be negative, got {args[2]}", pos)
        if args[2] > MAX_QUANTITY:
            raise InputError(f"cost must be at most {MAX_QUANTITY:.0e}, got {quote(args[2])}", pos)
        if len(args) == 4 and args[3] not in ("on", "off"):
            raise InputError("the last argument of (cost R ID VALUE [on|off]) must be on or off", pos)
    if pred == "re":
        if len(args) < 3 or not (_is_number(args[-2]) and _is_number(args[-1])):
            raise InputError("(re TYPE a … AVAIL MAX) needs a type and two numbers", pos)
        avail, maximum = args[-2], args[-1]
        if avail < 0 or maximum < 0 or avail > maximum:
            raise InputError(f"resource needs 0 <= AVAIL <= MAX, got {quote(avail)} of {quote(maximum)}", pos)
        if maximum > MAX_QUANTITY:
            raise InputError(f"resource MAX must be at most {MAX_QUANTITY:.0e}, got {quote(maximum)}", pos)


def check_state_facts(facts: Iterable[Fact]) -> None:
    """Cross-fact checks: one cost per instance and one availability per resource."""
    costs: dict[Key, Fact] = {}
    resources: dict[Key, Fact] = {}
    for fact in facts:
        key = fact.key
        if key[0] == "cost" and fact.value == TRUE:
            prev = costs.setdefault(key[1:3], fact)
            if prev is not fact and prev.key[3] != key[3]:
                raise InputError(
                    f"instance {_shown(key[1])} {_shown(key[2])} given two costs, "
                    f"{prev.key[3]} (at {prev.pos}) and {key[3]}",
                    fact.pos,
                )
        if key[0] == "re" and fact.value == TRUE:
            prev = resources.setdefault(key[1:-2], fact)
            if prev is not fact and prev.key[-2:] != key[-2:]:
                raise InputError(
                    f"resource {_shown(key[1:-2])} given twice with different units (first at {prev.pos})", fact.pos
                )


def parse_state(text: str, source: str = "<state>") -> State:
    """A state from text: ``(state FACT …)`` or a sequence of facts."""
    builder = State.build()
    add_state_text(builder, text, source)
    return builder.finish()


def add_state_text(builder: StateBuilder, text: str, source: str, intern: Interner | None = None) -> int:
    """Feed the facts of one state text to ``builder``, one item at a time (see
    :func:`peisplan.lang.reader.read_state_entries`); the number of items read.

    A flat item (nearly every fact) that needs no check beyond its shape goes straight to the
    builder, with its line and column and no :class:`Pos` object; every other one takes the path of
    :func:`fact_parts`, with the same checks and messages."""
    if not starts_with_list(text):
        raise InputError(f"not a peisplan state file: {source}")  # quote nothing of it (/etc/shadow …)
    intern = intern or Interner()
    add_at = builder.add_at
    n = 0
    for item, line, col in read_state_entries(text, source, intern):
        n += 1
        if type(item) is tuple:  # flat: plain atoms, and its place in line and col
            fact = _plain_fact(item)
            if fact is not None:
                add_at(fact[0], fact[1], source, line, col)
                continue
            pos: Pos | None = Pos(source, line, col)
        else:
            pos = pos_of(item, Pos(source, 1, 1))
        if isinstance(item, tuple) and item and item[0] == "state":
            raise InputError("(state …) must be the only form of a state file", pos)
        key, value = _fact_at(item, pos, intern)
        builder.add(key, value, pos)
    return n
