"""PDDL domains and problems read as peisplan's action layer, state and task (an adapter).

The parser is unified-planning's ``PDDLReader`` (see docs/interop.md for why); what it reads is
translated into the task model of :mod:`peisplan.lang.model` and the formula nodes of
:mod:`peisplan.lang.formulas`, so every planner works on it unchanged.

* **Requirements** read: ``:strips``, ``:typing``, ``:negative-preconditions``,
  ``:disjunctive-preconditions``, ``:equality``, ``:existential-preconditions``,
  ``:universal-preconditions``, ``:quantified-preconditions``, ``:conditional-effects`` (``when``;
  not universal effects), ``:adl`` (the same) and ``:action-costs``. Any other is refused at its
  place in the file, naming it.
* **Types** are predicates: an object of type ``truck`` (a ``vehicle``) gives the facts
  ``(truck t1)``, ``(vehicle t1)`` and ``(object t1)``; a parameter ``?t - truck`` is bound by the
  generator ``(truck ?t)`` unless a positive atom of the precondition binds it (then ``(truck ?t)``
  is a test). A type whose name is also a predicate's is ``NAME-type``.
* **Actions** become action operators with the same name and parameters (the variables keep their
  names, so ``(execute drive (m-drive ?t ?to))`` reads them); the precondition's positive atoms are
  the generators, the rest tests. Conditional effects ``(when C E)`` are compiled into alternatives
  of the operator (LANGUAGE.md §9): one per truth assignment of the conditions, ``C`` or
  ``(not C)`` added to its precondition — at most 2^6. Costs are ``(increase (total-cost) N)``.
* **Problems** give facts (the ``:init`` atoms and the type facts of every object and constant) and
  a task (the ``:goal``), used when the scenario names no task.
"""

from __future__ import annotations

import re
from itertools import product

from ..errors import InputError, Pos
from ..lang.formats import register
from ..lang.formulas import FALSE_F, TRUE_F, And, Eq, Exists, Forall, Lit, Not, Or, conjunction
from ..lang.model import TRUE, ActionOp, Fact
from ..lang.reader import read_bytes
from ..lang.terms import Var

SUPPORTED = (
    ":strips",
    ":typing",
    ":negative-preconditions",
    ":disjunctive-preconditions",
    ":equality",
    ":existential-preconditions",
    ":universal-preconditions",
    ":quantified-preconditions",
    ":conditional-effects",
    ":adl",
    ":action-costs",
)
ALLOWED_FEATURES = {
    "ACTION_BASED",
    "FLAT_TYPING",
    "HIERARCHICAL_TYPING",
    "NEGATIVE_CONDITIONS",
    "DISJUNCTIVE_CONDITIONS",
    "EQUALITIES",
    "EXISTENTIAL_CONDITIONS",
    "UNIVERSAL_CONDITIONS",
    "CONDITIONAL_EFFECTS",
    "ACTIONS_COST",
    "INT_NUMBERS_IN_ACTIONS_COST",
    "STATIC_FLUENTS_IN_BOOLEAN_ASSIGNMENTS",
    "PLAN_LENGTH",
}
#: unified-planning features we do not read: what to call them, and a pattern for where they are
UNSUPPORTED = {
    "FORALL_EFFECTS": ("universal effects (forall in :effect)", r"\(\s*forall\b"),
    "CONTINUOUS_TIME": ("durative actions (:durative-actions)", r":durative-action\b"),
    "DISCRETE_TIME": ("durative actions (:durative-actions)", r":durative-action\b"),
    "NUMERIC_FLUENTS": ("numeric fluents (:numeric-fluents)", r":functions\b"),
    "INT_FLUENTS": ("numeric fluents (:numeric-fluents)", r":functions\b"),
    "REAL_FLUENTS": ("numeric fluents (:numeric-fluents)", r":functions\b"),
    "OBJECT_FLUENTS": ("object fluents (:object-fluents)", r":functions\b"),
    "INCREASE_EFFECTS": ("numeric effects other than (increase (total-cost) N)", r"\(\s*increase\b"),
    "DECREASE_EFFECTS": ("numeric effects (decrease)", r"\(\s*decrease\b"),
    "FLUENTS_IN_BOOLEAN_ASSIGNMENTS": ("effects whose value is a fluent", r":effect\b"),
    "FLUENTS_IN_ACTIONS_COST": ("action costs that depend on fluents", r"total-cost"),
    "STATIC_FLUENTS_IN_ACTIONS_COST": ("action costs that depend on fluents", r"total-cost"),
    "REAL_NUMBERS_IN_ACTIONS_COST": ("action costs that are not whole numbers", r"total-cost"),
}
MAX_CONDITIONS = 6


def _pos_at(path: str, text: str, offset: int) -> Pos:
    line = text.count("\n", 0, offset) + 1
    return Pos(path, line, offset - (text.rfind("\n", 0, offset) + 1) + 1)


def _find(path: str, text: str, pattern: str, start: int = 0) -> Pos:
    m = re.compile(pattern, re.I).search(text, start)
    return _pos_at(path, text, m.start() if m else 0)


def _read(path: str) -> str:
    raw = read_bytes(path)
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        raise InputError("PDDL file is not UTF-8 text", Pos(path, 1, 1)) from None


def check_requirements(path: str, text: str) -> None:
    """Refuse a requirement this reader does not translate, at its place in the file."""
    for m in re.finditer(r"\(\s*:requirements\b([^)]*)\)", text, re.I):
        for req in re.finditer(r"\S+", m.group(1)):
            if req.group(0).lower() not in SUPPORTED:
                raise InputError(
                    f"unsupported PDDL requirement {req.group(0).lower()} (peisplan reads {', '.join(SUPPORTED)})",
                    _pos_at(path, text, m.start(1) + req.start()),
                )


def _parse_error(exc: Exception, path: str, text: str) -> InputError:
    """A located error from what unified-planning's reader raised."""
    message = str(exc).strip().splitlines()
    located = re.search(r"line:?\s*(\d+),?\s*col(?:umn)?:?\s*(\d+)", str(exc), re.I)
    first = message[0] if message else type(exc).__name__
    first = re.sub(r"^(SyntaxError|UPTypeError)\(?['\"]?", "", first).rstrip("'\")")
    lineno = getattr(exc, "lineno", None)
    col = getattr(exc, "col", None) or getattr(exc, "column", None)
    file = path
    if located:
        return InputError(f"PDDL: {first}", Pos(file, int(located.group(1)), int(located.group(2))))
    if lineno:
        return InputError(f"PDDL: {first}", Pos(file, int(lineno), int(col or 1)))
    return InputError(f"PDDL: {first}", Pos(file, 1, 1))


class PddlReader:
    """The registered reader of ``.pddl`` files (:mod:`peisplan.lang.formats`)."""

    def __init__(self) -> None:
        try:
            from unified_planning.environment import get_environment
            from unified_planning.io import PDDLReader
        except ImportError:
            raise InputError("reading PDDL needs the interop extra: pip install 'peisplan[interop]'") from None
        self.env = get_environment()
        self.env.credits_stream = None
        self.env.error_used_name = False
        self.PDDLReader = PDDLReader
        self.domains: dict = {}  # domain name -> (path, text)

    # ------------------------------------------------------------------ parsing
    def _parse(self, domain_path: str, domain_text: str, problem_path: str | None = None, problem_text: str = ""):
        if not problem_text:
            m = re.search(r"\(\s*domain\s+([^\s()]+)", domain_text, re.I)
            if not m:
                raise InputError("not a PDDL domain: expected (define (domain NAME) …)", Pos(domain_path, 1, 1))
            metric = " (:metric minimize (total-cost))" if re.search(r"total-cost", domain_text, re.I) else ""
            problem_text = f"(define (problem peisplan-empty) (:domain {m.group(1)}) (:init) (:goal (and)){metric})"
        try:
            return self.PDDLReader(environment=self.env).parse_problem_string(domain_text, problem_text)
        except InputError:
            raise
        except Exception as exc:  # the reader raises several kinds, each with a position in its text
            # a problem is parsed only with a domain that parsed alone, so its errors are the problem's
            where = (problem_path, problem_text) if problem_path is not None else (domain_path, domain_text)
            raise _parse_error(exc, *where) from None

    def _check_kind(self, problem, path: str, text: str) -> None:
        features = set(problem.kind.features)
        for feature in sorted(features - ALLOWED_FEATURES):
            what, pattern = UNSUPPORTED.get(feature, (feature.lower().replace("_", " "), r"\(\s*define\b"))
            start = 0
            if feature == "FORALL_EFFECTS":
                m = re.search(r":effect\b", text, re.I)
                start = m.start() if m else 0
            raise InputError(f"unsupported PDDL: {what}", _find(path, text, pattern, start))

    # ------------------------------------------------------------------ domains
    def add_domain(self, domain, path: str) -> list:
        text = _read(path)
        check_requirements(path, text)
        problem = self._parse(path, text)
        self._check_kind(problem, path, text)
        name = problem.name
        m = re.search(r"\(\s*domain\s+([^\s()]+)", text, re.I)
        dname = m.group(1).lower() if m else name
        self.domains[dname] = (path, text)
        types = _TypePredicates(problem)
        costs = _costs(problem)
        added = []
        for action in problem.actions:
            aname = action.name.lower()
            pos = _find(path, text, rf"\(\s*:action\s+{re.escape(action.name)}(?![\w-])")
            if aname in domain.actions:
                raise InputError(f"action {aname} is defined twice (first at {domain.actions[aname][0].pos})", pos)
            ops = _action_ops(action, types, costs.get(action.name, 1), pos)
            domain.actions[aname] = ops
            added.append(aname)
        return added

    # ------------------------------------------------------------------ problems
    def state(self, path: str) -> tuple:
        text = _read(path)
        check_requirements(path, text)
        m = re.search(r"\(\s*:domain\s+([^\s()]+)\s*\)", text, re.I)
        if not m:
            raise InputError("not a PDDL problem: expected (define (problem NAME) (:domain NAME) …)", Pos(path, 1, 1))
        dname = m.group(1).lower()
        if dname not in self.domains:
            raise InputError(
                f"the problem's domain {dname} was not read: give its .pddl domain file among the domain files",
                _pos_at(path, text, m.start(1)),
            )
        dpath, dtext = self.domains[dname]
        problem = self._parse(dpath, dtext, path, text)
        self._check_kind(problem, path, text)
        types = _TypePredicates(problem)
        init_pos = _find(path, text, r"\(\s*:init\b")
        facts = []
        for obj in problem.all_objects:
            for t in types.of(obj.type):
                facts.append(Fact((t, obj.name.lower()), TRUE, init_pos))
        for fluent, value in problem.explicit_initial_values.items():
            if not fluent.type.is_bool_type():
                continue
            if value.is_true():
                key = (fluent.fluent().name.lower(),) + tuple(_term(a, {}) for a in fluent.args)
                facts.append(Fact(key, TRUE, init_pos))
        goals = [_formula(g, {}, types) for g in problem.goals]
        tasks = [conjunction(goals)] if goals else []
        return facts, tasks


class _TypePredicates:
    """The predicate of each type (the type's name, or NAME-type when a predicate has that name)."""

    def __init__(self, problem) -> None:
        fluents = {f.name.lower() for f in problem.fluents}
        self.names = {}
        for t in problem.user_types:
            n = t.name.lower()
            self.names[t.name] = n + "-type" if n in fluents else n
        self.root = "object-type" if "object" in fluents else "object"

    def name(self, t) -> str:
        return self.names.get(t.name, t.name.lower()) if t.is_user_type() else self.root

    def of(self, t) -> list:
        """The type predicates an object of type ``t`` has: its type, the ancestors, the root."""
        out = []
        while t is not None:
            n = self.name(t)
            if n != self.root:
                out.append(n)
            t = t.father
        return out + [self.root]


def _costs(problem) -> dict:
    from unified_planning.model.metrics import MinimizeActionCosts

    out = {}
    for metric in problem.quality_metrics:
        if isinstance(metric, MinimizeActionCosts):
            for action in problem.actions:
                c = metric.get_action_cost(action)
                if c is not None and c.is_constant():
                    out[action.name] = c.constant_value()
    return out


def _term(node, scope: dict):
    if node.is_parameter_exp():
        return scope.get(node.parameter().name) or Var("?" + node.parameter().name.lower())
    if node.is_variable_exp():
        return scope.get(node.variable().name) or Var("?" + node.variable().name.lower())
    if node.is_object_exp():
        return node.object().name.lower()
    raise InputError(f"PDDL: unsupported term {node}")


def _formula(node, scope: dict, types) -> object:
    if node.is_bool_constant():
        return TRUE_F if node.is_true() else FALSE_F
    if node.is_fluent_exp():
        return Lit((node.fluent().name.lower(),) + tuple(_term(a, scope) for a in node.args), TRUE)
    if node.is_not():
        return Not(_formula(node.arg(0), scope, types))
    if node.is_and():
        return And(_formula(a, scope, types) for a in node.args)
    if node.is_or():
        return Or(_formula(a, scope, types) for a in node.args)
    if node.is_implies():
        return Or((Not(_formula(node.arg(0), scope, types)), _formula(node.arg(1), scope, types)))
    if node.is_iff():
        a, b = _formula(node.arg(0), scope, types), _formula(node.arg(1), scope, types)
        return Or((And((a, b)), And((Not(a), Not(b)))))
    if node.is_equals():
        return Eq(_term(node.arg(0), scope), _term(node.arg(1), scope))
    if node.is_exists() or node.is_forall():
        vs = tuple(Var("?" + v.name.lower()) for v in node.variables())
        typing = tuple(Lit((types.name(v.type), Var("?" + v.name.lower())), TRUE) for v in node.variables())
        body = _formula(node.arg(0), scope, types)
        if node.is_exists():
            return Exists(vs, And(typing + (body,)))
        return Forall(vs, Or(tuple(Not(t) for t in typing) + (body,)))
    raise InputError(f"PDDL: unsupported condition {node}")


def _conjuncts(f) -> list:
    return [g for part in f[1] for g in _conjuncts(part)] if type(f) is And else [f]


def _action_ops(action, types, cost, pos) -> list:
    params = tuple(Var("?" + p.name.lower()) for p in action.parameters)
    parts = [g for c in action.preconditions for g in _conjuncts(_formula(c, {}, types))]
    generators = [f for f in parts if type(f) is Lit]
    bound = {v for f in generators for v in f[1][1:] if isinstance(v, Var)}
    precond = list(generators)
    for p, v in zip(action.parameters, params):
        t = Lit((types.name(p.type), v), TRUE)
        if v not in bound or types.name(p.type) != types.root:
            precond.append(t)  # binds the parameter over its type, or tests the type
    precond += [f for f in parts if type(f) is not Lit]
    plain, conditional = [], {}
    for e in action.effects:
        if e.is_forall():
            raise InputError("unsupported PDDL: universal effects (forall in :effect)", pos)
        if not e.value.is_bool_constant():
            raise InputError("unsupported PDDL: effects whose value is a fluent", pos)
        key = (e.fluent.fluent().name.lower(),) + tuple(_term(a, {}) for a in e.fluent.args)
        effect = (key, TRUE if e.value.is_true() else "f")
        if e.is_conditional():
            conditional.setdefault(e.condition, []).append(effect)
        else:
            plain.append(effect)
    conditions = list(conditional)
    if len(conditions) > MAX_CONDITIONS:
        raise InputError(
            f"action {action.name.lower()} has {len(conditions)} conditional effects; peisplan compiles "
            f"at most {MAX_CONDITIONS} (2^{MAX_CONDITIONS} alternatives)",
            pos,
        )
    ops = []
    for i, truth in enumerate(product((True, False), repeat=len(conditions))):
        extra = [(_formula(c, {}, types) if t else Not(_formula(c, {}, types))) for c, t in zip(conditions, truth)]
        effects = list(plain) + [eff for c, t in zip(conditions, truth) if t for eff in conditional[c]]
        # PDDL deletes before it adds; peisplan applies results in order, the later winning
        results = [x for x in effects if x[1] != TRUE] + [x for x in effects if x[1] == TRUE]
        ops.append(
            ActionOp(
                name=action.name.lower(),
                params=params,
                precond=tuple(precond + extra),
                results=tuple(results),
                execute=(),
                cost=cost,
                alternative=i,
                pos=pos,
            )
        )
    return ops


register(".pddl", PddlReader)
