"""Formulas over a state: evaluation and the generation of bindings.

A formula is a tagged tuple:
``('true',)``, ``('false',)``, ``('lit', key, value)``, ``('eq', x, y)``,
``('not', f)``, ``('and', fs)``, ``('or', fs)``, ``('exists', vars, f)``,
``('forall', vars, f)``. :func:`solve` yields every substitution extending
``sigma`` under which the formula holds, in state-fact order (LANGUAGE.md 3-4).
"""
from __future__ import annotations

from itertools import product

from .model import FALSE_VALUES, TRUE, BindingGroup
from .terms import Var, is_ground, match, subst, variables

TRUE_F = ("true",)


def free_vars(f, acc: set | None = None) -> set:
    """Variables of a formula that no quantifier inside it binds."""
    if acc is None:
        acc = set()
    tag = f[0]
    if tag == "lit":
        variables(f[1], acc)
        variables(f[2], acc)
    elif tag == "eq":
        variables(f[1], acc)
        variables(f[2], acc)
    elif tag == "not":
        free_vars(f[1], acc)
    elif tag in ("and", "or"):
        for g in f[1]:
            free_vars(g, acc)
    elif tag in ("exists", "forall"):
        inner = free_vars(f[2])
        acc |= inner - set(f[1])
    return acc


def _value(x, sigma, state):
    """The value an ``=`` operand stands for: a variable's binding, a state variable's value, or itself."""
    x = subst(x, sigma)
    if isinstance(x, tuple):
        return state.value(x) if is_ground(x) else None
    return x


def _lit_holds(key, value, state) -> bool:
    actual = state.value(key)
    if value in FALSE_VALUES:
        return actual is None or actual in FALSE_VALUES
    return actual == value


def _enumerate(vs, sigma, state):
    """Every assignment of ``vs`` over the state's universe (for negation and equality)."""
    vs = sorted(vs, key=lambda v: v.name)
    for combo in product(state.universe, repeat=len(vs)):
        s = dict(sigma)
        s.update(zip(vs, combo))
        yield s


def solve(f, sigma: dict, state):
    """Yield each extension of ``sigma`` that makes ``f`` true in ``state``."""
    tag = f[0]
    if tag == "lit":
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
    elif tag == "true":
        yield sigma
    elif tag == "false":
        return
    elif tag == "and":
        yield from _solve_all(f[1], 0, sigma, state)
    elif tag == "or":
        for g in f[1]:
            yield from solve(g, sigma, state)
    elif tag == "not":
        unbound = {v for v in free_vars(f[1]) if v not in sigma}
        if not unbound:
            if not holds(f[1], sigma, state):
                yield sigma
            return
        for s in _enumerate(unbound, sigma, state):
            if not holds(f[1], s, state):
                yield s
    elif tag == "eq":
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
    elif tag == "exists":
        inner = {k: v for k, v in sigma.items() if k not in f[1]}
        for _ in solve(f[2], inner, state):
            yield sigma
            return
    elif tag == "forall":
        inner = {k: v for k, v in sigma.items() if k not in f[1]}
        if not holds(("not", f[2]), inner, state):
            yield sigma
    else:  # pragma: no cover - the parser builds only the tags above
        raise ValueError(f"unknown formula tag {tag!r}")


def _solve_all(fs, i, sigma, state):
    if i == len(fs):
        yield sigma
        return
    for s in solve(fs[i], sigma, state):
        yield from _solve_all(fs, i + 1, s, state)


def holds(f, sigma: dict, state) -> bool:
    for _ in solve(f, sigma, state):
        return True
    return False


def precondition_bindings(precond, sigma: dict, state):
    """Yield every substitution satisfying a precondition list, left to right (LANGUAGE.md 4)."""
    return _bind(precond, 0, sigma, state)


def _bind(precond, i, sigma, state):
    if i == len(precond):
        yield sigma
        return
    element = precond[i]
    if isinstance(element, BindingGroup):
        for s in solve(element.gen, sigma, state):
            if element.test is None or holds(element.test, s, state):
                yield from _bind(precond, i + 1, s, state)
    elif element[0] == "lit":
        for s in solve(element, sigma, state):
            yield from _bind(precond, i + 1, s, state)
    elif holds(element, sigma, state):
        yield from _bind(precond, i + 1, sigma, state)


def ground_precondition(element, sigma: dict):
    """The ground formula a precondition element stands for under ``sigma`` (for reporting)."""
    if isinstance(element, BindingGroup):
        parts = [element.gen] + ([element.test] if element.test is not None else [])
        return tuple(subst_formula(p, sigma) for p in parts)
    return (subst_formula(element, sigma),)


def subst_formula(f, sigma: dict):
    tag = f[0]
    if tag in ("lit", "eq"):
        return (tag, subst(f[1], sigma), subst(f[2], sigma))
    if tag == "not":
        return ("not", subst_formula(f[1], sigma))
    if tag in ("and", "or"):
        return (tag, tuple(subst_formula(g, sigma) for g in f[1]))
    if tag in ("exists", "forall"):
        inner = {k: v for k, v in sigma.items() if k not in f[1]}
        return (tag, f[1], subst_formula(f[2], inner))
    return f


def formula_term(f):
    """Turn a formula back into the s-expression term it was written as (canonical form)."""
    tag = f[0]
    if tag == "true":
        return TRUE
    if tag == "false":
        return "nil"
    if tag == "lit":
        return f[1] if f[2] == TRUE else f[1] + ("=", f[2])
    if tag == "eq":
        return ("=", f[1], f[2])
    if tag == "not":
        return ("not", formula_term(f[1]))
    if tag in ("and", "or"):
        return (tag,) + tuple(formula_term(g) for g in f[1])
    return (tag, tuple(f[1]), formula_term(f[2]))
