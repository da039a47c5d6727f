"""The meaning of states and formulas, written from LANGUAGE.md Sections 2-4 and 10.

This is the verifier's own reading of the language. It deliberately shares no
code with :mod:`peisplan.lang.formulas` (the planner's evaluator): a bug there must
not be copied here. Only the data model (parsed domains and states) is shared.

* :class:`World` -- a state seen as a map from state variables to values, with
  the universe of terms, instance costs and resource availability.
* :meth:`World.holds` -- truth of a formula under an environment.
* :meth:`World.solutions` -- every environment satisfying a precondition list.

Quantified variables range over the terms that appear in the state (every
argument and value of every fact, and their sub-terms), as the language says.
"""

from __future__ import annotations

from itertools import product

from ..lang.model import BindingGroup
from ..lang.terms import Var, term_str

TRUE = "t"
FALSE_LIKE = ("f", "nil")


class NotGround(Exception):
    """A test met a variable that nothing bound (a malformed domain)."""


# --------------------------------------------------------------------------- terms


def instantiate(term, env: dict):
    """Replace bound variables by their values; unbound ones stay."""
    if isinstance(term, Var):
        return env.get(term, term)
    if isinstance(term, tuple):
        return tuple(instantiate(t, env) for t in term)
    return term


def has_vars(term) -> bool:
    if isinstance(term, Var):
        return True
    if isinstance(term, tuple):
        return any(has_vars(t) for t in term)
    return False


def vars_of(term, acc=None) -> set:
    if acc is None:
        acc = set()
    if isinstance(term, Var):
        acc.add(term)
    elif isinstance(term, tuple):
        for t in term:
            vars_of(t, acc)
    return acc


def bind(pattern, ground, env: dict):
    """Extend ``env`` so that ``pattern`` equals the ground term, or return None."""
    if isinstance(pattern, Var):
        if pattern in env:
            return env if same_term(env[pattern], ground) else None
        out = dict(env)
        out[pattern] = ground
        return out
    if isinstance(pattern, tuple):
        if not isinstance(ground, tuple) or len(ground) != len(pattern):
            return None
        for p, g in zip(pattern, ground):
            env = bind(p, g, env)
            if env is None:
                return None
        return env
    return env if same_term(pattern, ground) else None


def same_term(a, b) -> bool:
    """Term equality: symbols, strings, numbers (by value) and lists, element by element."""
    return a == b


def _sub_terms(term, acc: dict) -> None:
    if isinstance(term, tuple):
        for t in term:
            _sub_terms(t, acc)
    acc.setdefault(term, None)


# --------------------------------------------------------------------------- formulas as text


def formula_text(f, env: dict | None = None) -> str:
    """A formula as the s-expression it was written as, with ``env`` applied."""
    env = env or {}
    tag = f[0]
    if tag == "true":
        return "t"
    if tag == "false":
        return "nil"
    if tag == "lit":
        key, value = instantiate(f[1], env), instantiate(f[2], env)
        if value == TRUE:
            return term_str(key)
        return term_str(key)[:-1] + " = " + term_str(value) + ")"
    if tag == "eq":
        return "(= " + term_str(instantiate(f[1], env)) + " " + term_str(instantiate(f[2], env)) + ")"
    if tag == "not":
        return "(not " + formula_text(f[1], env) + ")"
    if tag in ("and", "or"):
        return "(" + tag + "".join(" " + formula_text(g, env) for g in f[1]) + ")"
    if tag in ("exists", "forall"):
        inner = {k: v for k, v in env.items() if k not in f[1]}
        return "(" + tag + " (" + " ".join(v.name for v in f[1]) + ") " + formula_text(f[2], inner) + ")"
    return repr(f)


def element_text(element, env: dict | None = None) -> str:
    """A precondition element (binding group or formula) as text."""
    if isinstance(element, BindingGroup):
        parts = [formula_text(element.gen, env)]
        if element.test is not None:
            parts.append(formula_text(element.test, env))
        return " ".join(parts)
    return formula_text(element, env)


def effect_text(key, value) -> str:
    if value == TRUE:
        return term_str(key)
    if value in FALSE_LIKE:
        return "(not " + term_str(key) + ")"
    return term_str(key)[:-1] + " = " + term_str(value) + ")"


# --------------------------------------------------------------------------- the world


class World:
    """A state read from its facts (never from the planner's indexes)."""

    def __init__(self, state):
        facts = state.facts if hasattr(state, "facts") else state
        self.values: dict = {}
        self.by_pred: dict = {}
        self.costs: dict = {}
        self.resources: dict = {}
        universe: dict = {}
        for fact in facts:
            key, value = fact.key, fact.value
            if key in self.values:
                continue
            self.values[key] = value
            self.by_pred.setdefault(key[0], []).append((key, value))
            for t in key[1:]:
                _sub_terms(t, universe)
            _sub_terms(value, universe)
            if value != TRUE:
                continue
            if key[0] == "cost" and len(key) in (4, 5) and _is_number(key[3]):
                self.costs.setdefault((key[1], key[2]), key[3])
            if key[0] == "re" and len(key) >= 4 and _is_number(key[-1]) and _is_number(key[-2]):
                self.resources.setdefault(key[1:-2], (key[-2], key[-1]))
        self.universe = list(universe)

    # --- reserved predicates
    def available(self, rkey) -> tuple:
        """``(AVAIL, MAX)`` of a resource; a resource without an ``re`` fact is 1 of 1."""
        return self.resources.get(rkey, (1, 1))

    def instance_cost(self, robot, ident, default):
        """The state's ``(cost R ID V)`` if any, else the operator's ``:cost``, else 0."""
        if (robot, ident) in self.costs:
            return self.costs[(robot, ident)]
        return default if default is not None else 0

    # --- literals
    def literal(self, key, value) -> bool:
        actual = self.values.get(key)
        if value in FALSE_LIKE:
            return actual is None or actual in FALSE_LIKE
        return actual is not None and same_term(actual, value)

    def operand(self, x):
        """What an ``=`` operand denotes: a state variable's value for a list, else the term."""
        if isinstance(x, tuple):
            return self.values.get(x)
        return x

    # --- truth
    def holds(self, f, env: dict) -> bool:
        tag = f[0]
        if tag == "true":
            return True
        if tag == "false":
            return False
        if tag == "lit":
            key, value = instantiate(f[1], env), instantiate(f[2], env)
            if has_vars(key) or has_vars(value):
                raise NotGround(formula_text(f, env))
            return self.literal(key, value)
        if tag == "eq":
            x, y = instantiate(f[1], env), instantiate(f[2], env)
            if has_vars(x) or has_vars(y):
                raise NotGround(formula_text(f, env))
            a, b = self.operand(x), self.operand(y)
            return a is not None and b is not None and same_term(a, b)
        if tag == "not":
            return not self.holds(f[1], env)
        if tag == "and":
            return all(self.holds(g, env) for g in f[1])
        if tag == "or":
            return any(self.holds(g, env) for g in f[1])
        if tag in ("exists", "forall"):
            qvars = list(f[1])
            want = tag == "exists"
            for combo in product(self.universe, repeat=len(qvars)):
                inner = dict(env)
                inner.update(zip(qvars, combo))
                if self.holds(f[2], inner) == want:
                    return want
            return not want
        raise ValueError(f"unknown formula {f!r}")

    # --- generation
    def matches(self, lit, env: dict):
        """Every extension of ``env`` under which a literal matches a fact of the state."""
        key, value = instantiate(lit[1], env), instantiate(lit[2], env)
        if not has_vars(key) and not has_vars(value):
            return [env] if self.literal(key, value) else []
        out = []
        for fkey, fvalue in self.by_pred.get(key[0], ()):
            e = bind(key, fkey, env)
            if e is not None:
                e = bind(value, fvalue, e)
                if e is not None:
                    out.append(e)
        return out

    def solutions(self, precond, env: dict) -> list:
        """Every environment extending ``env`` that satisfies a precondition list (Section 4)."""
        return self.trace(precond, env)[0]

    def trace(self, precond, env: dict) -> tuple:
        """``(solutions, failing)``: the solutions, and the index of the element at which the
        last partial solutions died (None when there are solutions)."""
        envs = [env]
        for i, element in enumerate(precond):
            nxt = []
            for e in envs:
                if isinstance(element, BindingGroup):
                    for s in self.matches(element.gen, e):
                        if element.test is None or self.holds(element.test, s):
                            nxt.append(s)
                elif element[0] == "lit" and (
                    has_vars(instantiate(element[1], e)) or has_vars(instantiate(element[2], e))
                ):
                    nxt.extend(self.matches(element, e))
                elif self.holds(element, e):
                    nxt.append(e)
            if not nxt:
                return [], (i, envs)
            envs = nxt
        return envs, None


def _is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def bind_params(params, args, env: dict | None = None):
    """Bind a schema's parameters to a goal's arguments; an argument with variables leaves its
    parameter free (to be bound by the preconditions). Returns None on a clash."""
    env = dict(env or {})
    if len(params) != len(args):
        return None
    for p, a in zip(params, args):
        if has_vars(a):
            continue
        env = bind(p, a, env)
        if env is None:
            return None
    return env
