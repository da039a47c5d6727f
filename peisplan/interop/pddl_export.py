"""peisplan's action layer and a task as a PDDL task (:class:`peisplan.interop.pddl_task.Task`).

What carries over, and how:

* **State variables.** A boolean fact ``(P a)`` is the atom ``(P a)``; a state variable with a
  value, ``(in pippi = kitchen)``, is the atom ``(in pippi kitchen)`` of a predicate one longer.
  The single-value constraint is kept by the effects: setting ``(in ?r = ?x)`` deletes the old
  value — directly when the preconditions bind it (``(in ?r = ?y)``), otherwise with
  ``(forall (?v) (not (in ?r ?v)))`` (a universal effect, ``:conditional-effects``). For planners
  without universal effects (:func:`export_task` with ``engine=True``) such an action is split in
  two: one with a parameter for the old value, one for the variable without a value.
* **Formulas.** Literals, ``not``, ``and``, ``or``, ``exists``, ``forall`` carry over; ``(= X Y)``
  of terms is PDDL equality; an ``=`` operand that is a state variable, ``(= (in ?a) (in ?b))``,
  becomes ``(exists (?v) (and (in ?a ?v) (in ?b ?v)))``. Quantifiers range over the objects.
* **Parameters.** The PDDL parameters are the operator's parameters, the variables its results or
  ``:execute`` goal use, and the variables that hold an old value; the other variables its
  preconditions bind are existentially quantified, so each ground PDDL action is one peisplan
  ground action (:attr:`Action.identity` says which parameters identify it).
* **Types** come from the state where it allows: a static unary predicate used to bind a
  parameter, ``((?r) (robot ?r))``, whose objects no other chosen type has, becomes a type; the
  parameter is typed and the literal dropped.
* **Costs.** Equal action costs give unit costs; others ``:action-costs`` (integers).
* **Objects** are the terms of the facts the action layer reads (numbers as ``n3``), and every
  term of the state when some formula ranges over all of them (a ``forall``, a negation with free
  variables). Names are made valid PDDL names and kept unique (:class:`Names` maps back).

What does not: compound terms as arguments, actions that read or write the resource facts
(``re``, footnote 3 of Algorithm 5.2, rewrites them between steps) — an :class:`InputError` says so.
"""

from __future__ import annotations

import re

from ..errors import InputError
from ..lang.formulas import And, Eq, Exists, Forall, Lit, Not, Or, free_vars, precondition_steps
from ..lang.formulas import predicates as formula_predicates
from ..lang.model import FALSE_VALUES, TRUE
from ..lang.terms import Str, Var, term_str, variables
from ..planning.actions import precondition_reads
from .pddl_task import FALSE, ROOT_TYPE, Action, Task, conj, disj, negate

RESERVED = {
    "and",
    "or",
    "not",
    "imply",
    "exists",
    "forall",
    "when",
    "either",
    "object",
    "define",
    "domain",
    "problem",
    "number",
    "increase",
    "decrease",
    "minimize",
    "maximize",
    "total-cost",
    "-",
}
_VALID = re.compile(r"[a-z][a-z0-9_-]*\Z")


class Names:
    """Unique valid PDDL names for peisplan terms, one table per kind, with the way back."""

    def __init__(self) -> None:
        self.to_pddl: dict = {}  # (kind, term) -> name
        self.to_term: dict = {}  # (kind, name) -> term

    def name(self, kind: str, term, hint: str | None = None) -> str:
        key = (kind, term)
        if key in self.to_pddl:
            return self.to_pddl[key]
        base = _sanitize(term if hint is None else hint)
        name, i = base, 2
        while (kind, name) in self.to_term:
            name, i = f"{base}-{i}", i + 1
        self.to_pddl[key] = name
        self.to_term[(kind, name)] = term
        return name

    def term(self, kind: str, name: str):
        return self.to_term[(kind, name.lower())]


def _sanitize(term) -> str:
    if isinstance(term, bool):
        text = "t" if term else "nil"
    elif isinstance(term, (int, float)):
        text = "n" + repr(term).replace("-", "m").replace(".", "_").replace("+", "")
    elif isinstance(term, Str):
        text = "s-" + term.text
    else:
        text = str(term).lower()
    text = re.sub(r"[^a-z0-9_-]", "_", text)
    if not text or not text[0].isalpha():
        text = "x" + text
    if text in RESERVED:
        text += "_"
    assert _VALID.match(text), text
    return text


def _err(message: str, pos=None) -> InputError:
    return InputError("cannot export to PDDL: " + message, pos)


class _Exporter:
    def __init__(self, domain, state, task, *, typing: bool, engine: bool, name: str):
        self.domain, self.state, self.task, self.engine = domain, state, task, engine
        self.names = Names()
        self.name = _sanitize(name)
        ops = [op for alts in domain.actions.values() for op in alts]
        if not ops:
            raise _err("the domain has no action operators")
        self.ops = ops
        self.written = {k[0] for op in ops for k, _ in op.results}
        self.read = set(formula_predicates(task))
        self.universe = precondition_reads((task,))[2]
        for op in ops:
            preds, _, whole = precondition_reads(op.precond)
            self.read |= preds
            self.universe |= whole
        if "re" in self.read | self.written:
            raise _err(
                "an action reads or writes resource facts (re …), which footnote 3 of Algorithm 5.2 "
                "resets between steps",
                ops[0].pos,
            )
        self.relevant = self.read | self.written
        self.valued = self._valued_signatures()
        self.sig_names: dict = {}
        self.predicates: dict = {}
        self.constants: set = set()
        self.types = self._choose_types() if typing else {}

    # ------------------------------------------------------------------ signatures
    def _valued_signatures(self) -> set:
        valued = set()

        def note(key, value):
            if value != TRUE and value not in FALSE_VALUES:
                valued.add((key[0], len(key) - 1))

        for fact in self.state.facts:
            if fact.key[0] in self.relevant:
                note(fact.key, fact.value)
        formulas = [self.task]
        for op in self.ops:
            for k, v in op.results:
                note(k, v)
            for gen, test in precondition_steps(op.precond):
                formulas += [f for f in (gen, test) if f is not None]
        for f in formulas:
            for node in _nodes(f):
                if type(node) is Lit:
                    note(node[1], node[2])
                elif type(node) is Eq:
                    for t in (node[1], node[2]):
                        if _is_state_variable(t):
                            valued.add((t[0], len(t) - 1))
        return valued

    def pred(self, key) -> str:
        """The PDDL predicate of a state variable's key (declared on first use)."""
        sig = (key[0], len(key) - 1)
        if sig not in self.sig_names:
            hint = key[0] if not any(s[0] == key[0] for s in self.sig_names) else f"{key[0]}-{sig[1]}"
            name = self.names.name("pred", sig, hint)
            self.sig_names[sig] = name
            arity = sig[1] + (1 if sig in self.valued else 0)
            self.predicates[name] = tuple((f"?a{i}", ROOT_TYPE) for i in range(1, arity + 1))
        return self.sig_names[sig]

    def obj(self, term, pos=None) -> str:
        if isinstance(term, tuple):
            raise _err(f"the compound term {term_str(term)} has no PDDL object", pos)
        self.constants.add(term)
        return self.names.name("obj", term)

    # ------------------------------------------------------------------ typing
    def _choose_types(self) -> dict:
        """Static unary boolean predicates that bind parameters, with disjoint extensions -> type name."""
        uses: dict = {}
        for op in self.ops:
            for gen, test in precondition_steps(op.precond):
                for f in (g for x in (gen, test) if x is not None for g in _conjuncts(x)):
                    if type(f) is Lit and len(f[1]) == 2 and isinstance(f[1][1], Var) and f[2] == TRUE:
                        uses[f[1][0]] = uses.get(f[1][0], 0) + 1
        extension: dict = {}
        for fact in self.state.facts:
            if len(fact.key) == 2 and fact.value == TRUE:
                extension.setdefault(fact.key[0], set()).add(fact.key[1])
        chosen, covered = {}, set()
        for p in sorted(uses, key=lambda p: (-uses[p], p)):
            ext = extension.get(p)
            if (
                p in self.written
                or (p, 1) in self.valued
                or not ext
                or ext & covered
                or any(isinstance(x, tuple) for x in ext)
            ):
                continue
            chosen[p] = self.names.name("type", p, p if p != ROOT_TYPE else p + "-type")
            covered |= ext
        self.type_of = {x: chosen[p] for p in chosen for x in extension[p]}
        return chosen

    # ------------------------------------------------------------------ formulas
    def formula(self, f, vm: dict, fresh) -> tuple:
        kind = type(f)
        if kind is Lit:
            return self.literal(f[1], f[2], vm, fresh)
        if kind is Eq:
            return self.equality(f[1], f[2], vm, fresh)
        if kind is Not:
            return negate(self.formula(f[1], vm, fresh))
        if kind is And:
            return conj(self.formula(g, vm, fresh) for g in f[1])
        if kind is Or:
            return disj(self.formula(g, vm, fresh) for g in f[1])
        if kind is Exists or kind is Forall:
            inner = dict(vm)
            params = []
            for v in f[1]:
                inner[v] = fresh(v.name)
                params.append((inner[v], ROOT_TYPE))
            body = self.formula(f[2], inner, fresh)
            return ("exists" if kind is Exists else "forall", tuple(params), body)
        return ("true",) if f[0] == "true" else FALSE

    def arg(self, t, vm) -> str:
        if isinstance(t, Var):
            if t not in vm:
                raise _err(f"the variable {t.name} is not bound where it is used")
            return vm[t]
        return self.obj(t)

    def literal(self, key, value, vm, fresh) -> tuple:
        p = self.pred(key)
        args = tuple(self.arg(t, vm) for t in key[1:])
        if (key[0], len(key) - 1) in self.valued:
            if value in FALSE_VALUES:
                v = fresh("v")
                return ("not", ("exists", ((v, ROOT_TYPE),), ("atom", p, args + (v,))))
            return ("atom", p, args + (self.arg(value, vm),))
        if value == TRUE:
            return ("atom", p, args)
        return ("not", ("atom", p, args))

    def equality(self, x, y, vm, fresh) -> tuple:
        sx, sy = _is_state_variable(x), _is_state_variable(y)
        if not sx and not sy:
            a, b = self.arg(x, vm), self.arg(y, vm)
            if not a.startswith("?") and not b.startswith("?"):
                return ("true",) if a == b else FALSE
            return ("=", a, b)
        if sx and sy:
            left, right = self._value_of(x, vm), self._value_of(y, vm)
            return ("eqv", left, right, fresh("v"))
        sv, other = (x, y) if sx else (y, x)
        if (sv[0], len(sv) - 1) in self.valued:
            return self.literal(sv, other, vm, fresh)
        if other == TRUE or other in FALSE_VALUES:
            return self.literal(sv, other, vm, fresh)
        return FALSE if not isinstance(other, Var) else self._unsupported_eq(sv)

    def _value_of(self, sv, vm) -> tuple:
        """``(pred, args)`` of a valued state variable (its value is the atom's last argument)."""
        if (sv[0], len(sv) - 1) not in self.valued:
            self._unsupported_eq(sv)
        return (self.pred(sv), tuple(self.arg(t, vm) for t in sv[1:]))

    def _unsupported_eq(self, sv):
        raise _err(f"(= …) compares the boolean state variable {term_str(sv)} with a value")

    # ------------------------------------------------------------------ actions
    def actions(self) -> list:
        out = []
        for op in self.ops:
            out.extend(self.action(op))
        return out

    def action(self, op) -> list:
        used_names: set = set()

        def fresh(hint: str) -> str:
            base = "?" + _sanitize(hint.lstrip("?"))
            name, i = base, 2
            while name in used_names:
                name, i = f"{base}{i}", i + 1
            used_names.add(name)
            return name

        steps = list(precondition_steps(op.precond))
        identity_vars = list(
            dict.fromkeys(
                [v for v in op.params if isinstance(v, Var)]
                + [v for k, val in op.results for v in sorted(variables(k) | variables(val), key=lambda v: v.name)]
                + [v for g in op.execute for v in sorted(variables(g), key=lambda v: v.name)]
            )
        )
        generators = {}  # key -> the variable holding its old value
        for gen, _ in steps:
            if gen is not None and isinstance(gen[2], Var) and (gen[1][0], len(gen[1]) - 1) in self.valued:
                generators.setdefault(gen[1], gen[2])
        olds = [generators[k] for k, v in op.results if k in generators and generators[k] not in identity_vars]
        param_vars = identity_vars + [v for v in dict.fromkeys(olds)]
        vm = {v: fresh(v.name) for v in param_vars}
        types = {v: ROOT_TYPE for v in param_vars}
        parts = []  # the conjuncts, in order
        for gen, test in steps:
            parts += [g for f in (gen, test) if f is not None for g in _conjuncts(f)]
        kept = []
        for f in parts:
            t = self._type_literal(f)
            if t is not None and t[0] in types and types[t[0]] == ROOT_TYPE:
                types[t[0]] = t[1]
                continue
            kept.append(f)
        bound = set(param_vars)
        outside, inside = [], []
        for f in kept:
            (inside if free_vars(f) - bound else outside).append(f)
        extras = sorted({v for f in inside for v in free_vars(f)} - bound, key=lambda v: v.name)
        pre_out = [self.formula(f, vm, fresh) for f in outside]
        pre = conj(pre_out)
        if extras:
            inner = dict(vm)
            params = []
            for v in extras:
                inner[v] = fresh(v.name)
                params.append((inner[v], ROOT_TYPE))
            pre = conj([pre, ("exists", tuple(params), conj(self.formula(f, inner, fresh) for f in inside))])
        params = tuple((vm[v], types[v]) for v in param_vars)
        identity = {vm[v]: v for v in identity_vars}
        results = {}
        for k, v in op.results:
            results[k] = v
        variants = [((), pre, [], [])]  # (extra params, precondition, deletes, adds)
        for key, value in results.items():
            p = self.pred(key)
            args = tuple(self.arg(t, vm) for t in key[1:])
            if (key[0], len(key) - 1) not in self.valued:
                if value == TRUE:
                    variants = [(x, c, d, a + [("add", ("atom", p, args))]) for x, c, d, a in variants]
                elif value in FALSE_VALUES:
                    variants = [(x, c, d + [("del", ("atom", p, args))], a) for x, c, d, a in variants]
                else:
                    raise _err(f"action {op.name} gives the boolean state variable {term_str(key)} a value", op.pos)
                continue
            add = [] if value in FALSE_VALUES else [("add", ("atom", p, args + (self.arg(value, vm),)))]
            if key in generators:
                old = ("atom", p, args + (vm[generators[key]],))
                variants = [(x, c, d + [("del", old)], a + add) for x, c, d, a in variants]
            elif not self.engine:
                v = fresh("old")
                delete = ("forall", ((v, ROOT_TYPE),), (("del", ("atom", p, args + (v,))),))
                variants = [(x, c, d + [delete], a + add) for x, c, d, a in variants]
            else:
                v = fresh("old")
                has = ("atom", p, args + (v,))
                w = fresh("v")
                unset = ("not", ("exists", ((w, ROOT_TYPE),), ("atom", p, args + (w,))))
                split = []
                for x, c, d, a in variants:
                    split.append((x + ((v, ROOT_TYPE),), conj([c, has]), d + [("del", has)], a + add))
                    split.append((x, conj([c, unset]), d, a + add))
                variants = split
        out = []
        alt = f"-alt{op.alternative + 1}" if op.alternative else ""
        for i, (extra, cond, dels, adds) in enumerate(variants):
            suffix = alt + (f"-case{i + 1}" if len(variants) > 1 else "")
            name = self.names.name("action", (op.name, op.alternative, i), _sanitize(op.name) + suffix)
            out.append(
                Action(
                    name=name,
                    params=params + extra,
                    pre=cond,
                    effects=tuple(dels + adds),
                    cost=op.cost,
                    op=op,
                    identity=identity,
                )
            )
        return out

    def _type_literal(self, f):
        """``(var, type)`` if ``f`` is a literal of a chosen type predicate on a variable."""
        if type(f) is Lit and f[2] == TRUE and len(f[1]) == 2 and isinstance(f[1][1], Var) and f[1][0] in self.types:
            return f[1][1], self.types[f[1][0]]
        return None

    # ------------------------------------------------------------------ the task
    def build(self) -> Task:
        actions = self.actions()
        counter = iter(range(1, 10**9))
        goal = self.formula(self.task, {}, lambda hint: f"?{_sanitize(hint.lstrip('?'))}{next(counter)}")
        used = set()
        for a in actions:
            _atoms(a.pre, used)
            for e in a.effects:
                _effect_atoms(e, used)
        _atoms(goal, used)
        init = []
        for fact in self.state.facts:
            sig = (fact.key[0], len(fact.key) - 1)
            name = self.sig_names.get(sig)
            if name is None or name not in used:
                continue
            if sig in self.valued:
                if fact.value in FALSE_VALUES:
                    continue
                atom = ("atom", name, tuple(self.obj(t, fact.pos) for t in fact.key[1:]) + (self.obj(fact.value),))
            elif fact.value == TRUE:
                atom = ("atom", name, tuple(self.obj(t, fact.pos) for t in fact.key[1:]))
            else:
                continue
            init.append(atom)
        if self.universe:
            for t in self.state.universe:
                if not isinstance(t, tuple):
                    self.obj(t)
        domain_constants = set()
        for a in actions:
            _constants(a.pre, domain_constants)
            for e in a.effects:
                _effect_constants(e, domain_constants)
        objects = {}
        for term in self.constants:
            objects[self.names.name("obj", term)] = self.type_of.get(term, ROOT_TYPE) if self.types else ROOT_TYPE
        objects = dict(sorted(objects.items()))
        costs = {a.cost for a in actions}
        with_costs = len(costs) > 1
        if with_costs and any(not float(c).is_integer() for c in costs):
            raise _err("action costs must be whole numbers for PDDL's :action-costs")
        predicates = {n: p for n, p in self.predicates.items() if n in used}
        types = {
            t: ROOT_TYPE
            for t in self.types.values()
            if t in objects.values() or any(pt == t for a in actions for _, pt in a.params)
        }
        return Task(
            domain_name=self.name,
            problem_name=self.name + "-task",
            types=types,
            predicates=predicates,
            actions=actions,
            objects=objects,
            init=init,
            goal=goal,
            costs=with_costs,
            names=self.names,
            constants=tuple(sorted(o for o in domain_constants)),
        )


def _nodes(f):
    yield f
    kind = type(f)
    if kind is And or kind is Or:
        for g in f[1]:
            yield from _nodes(g)
    elif kind is Not:
        yield from _nodes(f[1])
    elif kind is Exists or kind is Forall:
        yield from _nodes(f[2])


def _conjuncts(f) -> list:
    return [g for part in f[1] for g in _conjuncts(part)] if type(f) is And else [f]


def _is_state_variable(t) -> bool:
    return isinstance(t, tuple) and bool(t) and isinstance(t[0], str) and not isinstance(t[0], Var)


def _atoms(f, acc: set) -> None:
    if f[0] == "atom":
        acc.add(f[1])
    elif f[0] == "eqv":
        acc.update((f[1][0], f[2][0]))
    elif f[0] in ("and", "or"):
        for g in f[1]:
            _atoms(g, acc)
    elif f[0] == "not":
        _atoms(f[1], acc)
    elif f[0] in ("exists", "forall"):
        _atoms(f[2], acc)


def _effect_atoms(e, acc: set) -> None:
    if e[0] in ("add", "del"):
        acc.add(e[1][1])
    else:
        for x in e[2]:
            _effect_atoms(x, acc)


def _constants(f, acc: set) -> None:
    if f[0] == "atom":
        acc.update(a for a in f[2] if not a.startswith("?"))
    elif f[0] == "eqv":
        acc.update(a for a in f[1][1] + f[2][1] if not a.startswith("?"))
    elif f[0] == "=":
        acc.update(a for a in f[1:] if not a.startswith("?"))
    elif f[0] in ("and", "or"):
        for g in f[1]:
            _constants(g, acc)
    elif f[0] == "not":
        _constants(f[1], acc)
    elif f[0] in ("exists", "forall"):
        _constants(f[2], acc)


def _effect_constants(e, acc: set) -> None:
    if e[0] in ("add", "del"):
        _constants(e[1], acc)
    else:
        for x in e[2]:
            _effect_constants(x, acc)


def export_task(domain, state, task, *, name: str = "peisplan", typing: bool = True, engine: bool = False) -> Task:
    """The PDDL task of ``domain``'s action layer, ``state`` and ``task`` (a formula).

    ``engine=True`` avoids universal effects (for planners without them) and leaves typing off.
    """
    if engine:
        typing = False
    return _Exporter(domain, state, task, typing=typing, engine=engine, name=name).build()


__all__ = ["Names", "export_task"]
