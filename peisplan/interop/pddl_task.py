"""A PDDL planning task as data, and its text (the target of :mod:`peisplan.interop.pddl_export`).

Formulas are tuples: ``("atom", pred, args)`` (args are ``?var`` names or object names),
``("=", a, b)``, ``("not", f)``, ``("and", fs)``, ``("or", fs)``, ``("exists", params, f)``,
``("forall", params, f)``, ``("true",)``, ``("false",)`` and ``("eqv", (p, args), (q, args), v)``
— two valued state variables have the same value, ``(exists (v) (and (p args v) (q args v)))``,
kept as one node so that its negation can be compiled without quantifiers; ``params`` is a tuple
of ``(var, type)``. Effects are ``("add", atom)``, ``("del", atom)`` and ``("forall", params,
effects)``. Each action remembers the peisplan operator it stands for and which of its parameters
identify the peisplan ground action (``identity``: PDDL variable -> peisplan variable), so that a
plan read back names peisplan actions.

The writer puts in ``:requirements`` exactly what the task uses.
"""

from __future__ import annotations

from dataclasses import dataclass, field

TRUE = ("true",)
FALSE = ("false",)
ROOT_TYPE = "object"


@dataclass
class Action:
    name: str
    params: tuple  # ((var, type), …)
    pre: tuple  # formula
    effects: tuple  # effects
    cost: int | float = 1
    op: object = None  # the peisplan ActionOp
    identity: dict = field(default_factory=dict)  # PDDL var -> peisplan Var
    goal_action: bool = False  # the action that reaches a compiled goal (not a peisplan action)
    fixed: dict = field(default_factory=dict)  # peisplan Var -> term fixed in this copy of the action


@dataclass
class Task:
    domain_name: str
    problem_name: str
    types: dict  # type -> parent (ROOT_TYPE at the top)
    predicates: dict  # name -> ((var, type), …)
    actions: list
    objects: dict  # name -> type
    init: list  # atoms
    goal: tuple  # formula
    costs: bool  # action costs (:action-costs) or unit costs
    names: object = None  # the Names table (PDDL name <-> peisplan term)
    constants: tuple = ()  # objects the actions name (declared in the domain)

    @property
    def requirements(self) -> list:
        used: set = set()
        for a in self.actions:
            _formula_features(a.pre, used)
            _effect_features(a.effects, used)
        _formula_features(self.goal, used)
        if self.types:
            used.add(":typing")
        if self.costs:
            used.add(":action-costs")
        order = [
            ":strips",
            ":typing",
            ":negative-preconditions",
            ":disjunctive-preconditions",
            ":equality",
            ":existential-preconditions",
            ":universal-preconditions",
            ":conditional-effects",
            ":action-costs",
        ]
        return [":strips"] + [r for r in order[1:] if r in used]

    def domain_text(self) -> str:
        lines = [f"(define (domain {self.domain_name})", f"  (:requirements {' '.join(self.requirements)})"]
        if self.types:
            lines.append("  (:types " + " ".join(f"{t} - {p}" for t, p in sorted(self.types.items())) + ")")
        if self.constants:
            lines.append(
                "  (:constants "
                + " ".join(f"{o} - {self.objects[o]}" if self.types else o for o in self.constants)
                + ")"
            )
        preds = " ".join(
            "(" + " ".join([name] + _typed(params, self.types)) + ")"
            for name, params in sorted(self.predicates.items())
        )
        lines.append(f"  (:predicates {preds})")
        if self.costs:
            lines.append("  (:functions (total-cost) - number)")
        for a in self.actions:
            lines.append(f"  (:action {a.name}")
            lines.append("    :parameters (" + " ".join(_typed(a.params, self.types)) + ")")
            lines.append("    :precondition " + formula_text(a.pre, self.types))
            effects = [effect_text(e, self.types) for e in a.effects]
            if self.costs:
                effects.append(f"(increase (total-cost) {_num(a.cost)})")
            lines.append("    :effect (and " + " ".join(effects) + "))")
        lines.append(")")
        return "\n".join(lines) + "\n"

    def problem_text(self) -> str:
        lines = [f"(define (problem {self.problem_name})", f"  (:domain {self.domain_name})"]
        objs = " ".join(f"{o} - {t}" if self.types else o for o, t in self.objects.items() if o not in self.constants)
        lines.append(f"  (:objects {objs})")
        init = [atom_text(a) for a in self.init]
        if self.costs:
            init.append("(= (total-cost) 0)")
        lines.append("  (:init")
        lines += [f"    {a}" for a in init]
        lines.append("  )")
        lines.append("  (:goal " + formula_text(self.goal, self.types) + ")")
        if self.costs:
            lines.append("  (:metric minimize (total-cost))")
        lines.append(")")
        return "\n".join(lines) + "\n"


def _num(x) -> str:
    return str(int(x)) if float(x).is_integer() else repr(x)


def _typed(params, types) -> list:
    if not types:
        return [v for v, _ in params]
    return [f"{v} - {t}" for v, t in params]


def atom_text(atom) -> str:
    return "(" + " ".join((atom[1],) + tuple(atom[2])) + ")"


def formula_text(f, types=None) -> str:
    tag = f[0]
    if tag == "atom":
        return atom_text(f)
    if tag == "=":
        return f"(= {f[1]} {f[2]})"
    if tag == "eqv":
        (p, a), (q, b), v = f[1], f[2], f[3]
        t = f" - {ROOT_TYPE}" if types else ""
        return (
            f"(exists ({v}{t}) (and " + atom_text(("atom", p, a + (v,))) + " " + atom_text(("atom", q, b + (v,))) + "))"
        )
    if tag == "not":
        return f"(not {formula_text(f[1], types)})"
    if tag in ("and", "or"):
        if not f[1]:
            return "(and)" if tag == "and" else "(or)"
        return f"({tag} " + " ".join(formula_text(g, types) for g in f[1]) + ")"
    if tag in ("exists", "forall"):
        return f"({tag} (" + " ".join(_typed(f[1], types)) + ") " + formula_text(f[2], types) + ")"
    if tag == "true":
        return "(and)"
    return "(or)"


def effect_text(e, types=None) -> str:
    if e[0] == "add":
        return atom_text(e[1])
    if e[0] == "del":
        return f"(not {atom_text(e[1])})"
    inner = " ".join(effect_text(x, types) for x in e[2])
    return "(forall (" + " ".join(_typed(e[1], types)) + f") (and {inner}))"


def _formula_features(f, used: set) -> None:
    tag = f[0]
    if tag == "not":
        used.add(":negative-preconditions")
    elif tag == "or":
        used.add(":disjunctive-preconditions")
    elif tag == "exists" or tag == "eqv":
        used.add(":existential-preconditions")
    elif tag == "forall":
        used.add(":universal-preconditions")
    elif tag == "=":
        used.add(":equality")
    for g in subformulas(f):
        _formula_features(g, used)


def _effect_features(effects, used: set) -> None:
    for e in effects:
        if e[0] == "forall":
            used.add(":conditional-effects")


def subformulas(f) -> tuple:
    tag = f[0]
    if tag in ("and", "or"):
        return tuple(f[1])
    if tag == "not":
        return (f[1],)
    if tag in ("exists", "forall"):
        return (f[2],)
    return ()


def conj(parts) -> tuple:
    """``(and parts…)`` flattened, without ``true`` parts; ``false`` absorbs."""
    out = []
    for p in parts:
        if p == TRUE:
            continue
        if p == FALSE:
            return FALSE
        out.extend(p[1] if p[0] == "and" else (p,))
    return out[0] if len(out) == 1 else ("and", tuple(out)) if out else TRUE


def disj(parts) -> tuple:
    out = []
    for p in parts:
        if p == FALSE:
            continue
        if p == TRUE:
            return TRUE
        out.extend(p[1] if p[0] == "or" else (p,))
    return out[0] if len(out) == 1 else ("or", tuple(out)) if out else FALSE


def negate(f) -> tuple:
    if f == TRUE:
        return FALSE
    if f == FALSE:
        return TRUE
    if f[0] == "not":
        return f[1]
    return ("not", f)


def substitute(f, sigma: dict) -> tuple:
    """The formula with the variables of ``sigma`` replaced (quantified ones shadow)."""
    tag = f[0]
    if tag == "atom":
        return ("atom", f[1], tuple(sigma.get(x, x) for x in f[2]))
    if tag == "eqv":
        return (
            "eqv",
            (f[1][0], tuple(sigma.get(x, x) for x in f[1][1])),
            (f[2][0], tuple(sigma.get(x, x) for x in f[2][1])),
            f[3],
        )
    if tag == "=":
        a, b = sigma.get(f[1], f[1]), sigma.get(f[2], f[2])
        if not a.startswith("?") and not b.startswith("?"):
            return TRUE if a == b else FALSE
        return ("=", a, b)
    if tag == "not":
        return negate(substitute(f[1], sigma))
    if tag == "and":
        return conj(substitute(g, sigma) for g in f[1])
    if tag == "or":
        return disj(substitute(g, sigma) for g in f[1])
    if tag in ("exists", "forall"):
        inner = {k: v for k, v in sigma.items() if k not in {v_ for v_, _ in f[1]}}
        return (tag, f[1], substitute(f[2], inner))
    return f


def substitute_effects(effects, sigma: dict) -> tuple:
    out = []
    for e in effects:
        if e[0] in ("add", "del"):
            out.append((e[0], substitute(e[1], sigma)))
        else:
            inner = {k: v for k, v in sigma.items() if k not in {v_ for v_, _ in e[1]}}
            out.append(("forall", e[1], substitute_effects(e[2], inner)))
    return tuple(out)
