"""The exported task compiled for a one-shot planner, removed edges and the length bound included.

:func:`compile_task` takes the engine form of the export (:func:`peisplan.interop.pddl_export.export_task`
with ``engine=True``) and returns a new :class:`peisplan.interop.pddl_task.Task` in which

* **removed edges** (Section 5.4.4) are part of the problem. An edge is a ground action ``a``
  (an action schema ``A`` with the values ``ā`` of its identifying parameters) in a state ``s``.
  ``C_s`` — "the current state has the dynamic facts of ``s``" (of the predicates a
  :meth:`remove_where` names, or all) — is, per dynamic predicate ``P``, "every atom of ``P`` true
  in ``s`` is true, and no other is": its negation is the disjunction of ``(not t)`` for those atoms
  and of ``(exists (x̄) (and (P x̄) (not (L x̄))))``, where the static predicate ``L`` lists the
  atoms. ``A`` keeps its instances other than the removed ``ā`` (``(not (removed-A ?params))``,
  a static predicate), and each removed ``ā`` gets a copy of ``A`` with its parameters fixed and
  the precondition ``pre(ā) ∧ ¬(C_s1 ∨ … ∨ C_sk)`` — false exactly in the states removed for it —
  written as a disjunction of short conjunctions (:meth:`Compiler.exclusion_cases`), so that an
  engine splitting disjunctions makes about as many operators as there are atoms in the states.
  When the initial state has resources below their maximum (footnote 3: no later state has), a
  marker ``(peisplan-initial)`` that every action deletes tells the initial state apart.
* **quantifiers under negation** are expanded over the objects, and static atoms evaluated against
  the initial state, so Fast Downward needs no axioms (its optimal heuristics refuse them); the
  negation of "two state variables have the same value" is written with the single-value
  constraint, ``(exists (v w) (and (p a v) (q b w) (not (= v w))))`` or either has no value;
* a goal that is not a conjunction of literals is reached by a goal action (cost 0 with action
  costs, else 1 for every plan alike), and
* optionally a **step counter** bounds plan length (``max_length``), for when the cheapest plan
  is longer than the bound and a costlier shorter one may exist.
"""

from __future__ import annotations

from dataclasses import replace

from ..errors import PeisplanError
from ..planning.actions import _has_short_resources
from .pddl_task import FALSE, ROOT_TYPE, TRUE, Action, Task, conj, disj, substitute, substitute_effects

MARKER = "peisplan-initial"
GOAL = "peisplan-goal"
EXPANSION_LIMIT = 200_000


class CompileError(PeisplanError):
    """The problem cannot be compiled for an engine (e.g. a quantifier expands too far)."""


class Compiler:
    """Compiles the engine form of an exported task again for each call of the planner."""

    def __init__(self, task: Task, domain, root_state) -> None:
        self.task = task
        self.domain = domain
        self.written = {k[0] for alts in domain.actions.values() for op in alts for k, _ in op.results}
        self.sigs = {}  # pddl predicate -> (peisplan predicate, key length, valued)
        names = task.names
        for (kind, term), name in names.to_pddl.items():
            if kind == "pred":
                self.sigs[name] = term
        self.static = {p for p, sig in self.sigs.items() if sig[0] not in self.written}
        self.init = set((a[1], a[2]) for a in task.init)
        self.objects = list(task.objects)
        self.root_key = frozenset(root_state.values.items())
        self.marker = _has_short_resources(root_state)  # resources below their maximum at the start
        self.valued_names = {name for name in self.sigs if len(task.predicates.get(name, ())) > self.sigs[name][1]}

    # ------------------------------------------------------------------ state conditions
    def _true_atoms(self, state, pred_name) -> list:
        p, n = self.sigs[pred_name]
        names = self.task.names
        valued = pred_name in self.valued_names
        out = []
        for fact in state.by_pred.get(p, ()):
            if len(fact.key) - 1 != n:
                continue
            if valued:
                if fact.value in ("f", "nil"):
                    continue
                args = fact.key[1:] + (fact.value,)
            elif fact.value == "t":
                args = fact.key[1:]
            else:
                continue
            try:
                out.append(tuple(names.to_pddl[("obj", t)] for t in args))
            except KeyError:
                continue  # a term the problem does not have: no action reads it
        return out

    def exclusion_cases(self, states, predicates, statics: dict, init: list) -> list:
        """Conjunctions whose disjunction is "the current state is none of ``states``" (on the dynamic
        facts of ``predicates``; None: all of them).

        Let ``U`` be the atoms true in some of the states. The current state is none of them iff an
        atom outside ``U`` is true (one case per predicate: ``(exists (x̄) (and (P x̄) (not (L x̄))))``,
        ``L`` a static predicate listing ``U``'s atoms of ``P``), or an atom all of them have is false
        (one case each), or its truth values on the other atoms of ``U`` are none of the states' —
        the leaves of a decision tree over those atoms that no state reaches. No disjunction is left
        for the engine to multiply out: removing an action in ``k`` states that differ in a few atoms
        costs about ``|U| + k`` copies of it, each with a short precondition.
        """
        names = []
        for name in sorted(self.task.predicates):
            sig = self.sigs.get(name)
            if sig is not None and sig[0] in self.written and (predicates is None or sig[0] in predicates):
                names.append(name)
        truths = [{(name, args) for name in names for args in self._true_atoms(s, name)} for s in states]
        union = sorted(set().union(*truths))
        shared = [a for a in union if all(a in t for t in truths)]
        differ = [a for a in union if a not in shared]
        # an atom every state has: false now is enough (the cases may overlap: they are a disjunction)
        cases = [[("not", ("atom", name, args))] for name, args in shared]
        variables = [("atom", name, args) for name, args in differ]
        rows = [tuple(atom in t for atom in differ) for t in truths]
        if self.marker and (predicates is None or "re" in predicates):
            variables.append(("atom", MARKER, ()))
            rows = [r + (self._initial(s),) for r, s in zip(rows, states)]
        patterns = set(rows)
        for name in names:
            arity = len(self.task.predicates[name])
            xs = tuple((f"?peisplan-x{i}", ROOT_TYPE) for i in range(1, arity + 1))
            some = ("atom", name, tuple(v for v, _ in xs))
            listed = [args for n, args in union if n == name]
            if listed:
                table = f"peisplan-state-{len(statics) + 1}"
                statics[table] = xs
                init += [("atom", table, args) for args in listed]
                cases.append([("exists", xs, conj([some, ("not", ("atom", table, some[2]))]))])
            else:
                cases.append([("exists", xs, some)])

        def tree(remaining, i, path):
            if not remaining:
                cases.append(path)
                return
            if i == len(variables):
                return
            u = variables[i]
            tree({p for p in remaining if p[i]}, i + 1, path + [u])
            tree({p for p in remaining if not p[i]}, i + 1, path + [("not", u)])

        tree(patterns, 0, [])
        return cases

    def agree(self, x, s, predicates) -> bool:
        """Does state ``x`` have ``s``'s dynamic facts of ``predicates`` (what a removal compares)?"""
        for name in self.task.predicates:
            sig = self.sigs.get(name)
            if sig is not None and sig[0] in self.written and (predicates is None or sig[0] in predicates):
                if set(self._true_atoms(x, name)) != set(self._true_atoms(s, name)):
                    return False
        if self.marker and (predicates is None or "re" in predicates):
            return self._initial(x) == self._initial(s)
        return True

    def _initial(self, state) -> bool:
        return frozenset(state.values.items()) == self.root_key or _has_short_resources(state)

    # ------------------------------------------------------------------ the task for one call
    def compile(self, removals, *, max_length: int | None = None) -> Task:
        t = self.task
        statics: dict = {}
        init = list(t.init)
        groups: dict = {}  # (action name, identity values) -> {predicates: [states]}
        by_op: dict = {}
        for a in t.actions:
            by_op.setdefault(id(a.op), []).append(a)
        for ground, state, predicates in removals:
            binding = ground.binding()
            for a in by_op.get(id(ground.op), ()):
                try:
                    values = tuple(t.names.to_pddl[("obj", binding[var])] for var in a.identity.values())
                except KeyError:
                    continue
                key = None if predicates is None else tuple(sorted(predicates))
                groups.setdefault((a.name, values), {}).setdefault(key, []).append(state)
        actions = []
        for a in t.actions:
            mine = sorted((values, by_preds) for (name, values), by_preds in groups.items() if name == a.name)
            if not mine:
                actions.append(a)
                continue
            ids = tuple(a.identity)
            removed = f"peisplan-removed-{len(statics) + 1}"
            statics[removed] = tuple((v, ROOT_TYPE) for v in ids)
            init += [("atom", removed, values) for values, _ in mine]
            actions.append(replace(a, pre=conj([a.pre, ("not", ("atom", removed, ids))])))
            for k, (values, by_preds) in enumerate(mine, 1):
                sigma = dict(zip(ids, values))
                base = substitute(a.pre, sigma)
                if base == FALSE:
                    continue
                fixed = {var: t.names.term("obj", sigma[pv]) for pv, var in a.identity.items()}
                combos = [[]]
                for preds, states in sorted(by_preds.items(), key=lambda kv: (kv[0] is not None, kv[0] or ())):
                    cases = self.exclusion_cases(states, None if preds is None else set(preds), statics, init)
                    combos = [c + case for c in combos for case in cases]
                actions.append(
                    replace(
                        a,
                        name=f"{a.name}-removed-{k}",
                        params=tuple(p for p in a.params if p[0] not in sigma),
                        pre=conj([base, disj(conj(case) for case in combos)]),
                        effects=substitute_effects(a.effects, sigma),
                        identity={},
                        fixed=fixed,
                    )
                )
        predicates = dict(t.predicates)
        predicates.update(statics)
        static = self.static | set(statics)
        goal = t.goal
        if not _literals(goal):
            predicates[GOAL] = ()
            actions.append(
                Action(
                    name=GOAL,
                    params=(),
                    pre=goal,
                    effects=(("add", ("atom", GOAL, ())),),
                    cost=0 if t.costs else 1,
                    goal_action=True,
                )
            )
            goal = ("atom", GOAL, ())
        objects = dict(t.objects)
        if self.marker:
            predicates[MARKER] = ()
            init.append(("atom", MARKER, ()))
            actions = [replace(a, effects=a.effects + (("del", ("atom", MARKER, ())),)) for a in actions]
        if max_length is not None:
            steps = [f"peisplan-step-{i}" for i in range(max_length + 1)]
            for s in steps:
                objects[s] = ROOT_TYPE
            predicates["peisplan-at-step"] = (("?s", ROOT_TYPE),)
            predicates["peisplan-next"] = (("?s", ROOT_TYPE), ("?s2", ROOT_TYPE))
            static.add("peisplan-next")
            init.append(("atom", "peisplan-at-step", (steps[0],)))
            init += [("atom", "peisplan-next", (a, b)) for a, b in zip(steps, steps[1:])]
            counted = []
            for a in actions:
                if a.goal_action:
                    counted.append(a)
                    continue
                s1, s2 = "?peisplan-s1", "?peisplan-s2"
                counted.append(
                    replace(
                        a,
                        params=a.params + ((s1, ROOT_TYPE), (s2, ROOT_TYPE)),
                        pre=conj([a.pre, ("atom", "peisplan-at-step", (s1,)), ("atom", "peisplan-next", (s1, s2))]),
                        effects=a.effects
                        + (("del", ("atom", "peisplan-at-step", (s1,))), ("add", ("atom", "peisplan-at-step", (s2,)))),
                    )
                )
            actions = counted
        truth = {(a[1], a[2]) for a in init}
        expander = _Expander(list(objects), static, truth, position_domains(actions, init, list(objects)))
        actions = [replace(a, pre=expander(a.pre)) for a in actions]
        actions = [a for a in actions if a.pre != FALSE]
        return replace(
            t,
            actions=actions,
            predicates=predicates,
            objects=objects,
            init=init,
            goal=expander(goal),
            types={},
            constants=tuple(objects),
        )


def _literals(f) -> bool:
    if f[0] == "and":
        return all(_literals(g) for g in f[1])
    return f[0] == "atom" or f == TRUE or (f[0] == "not" and f[1][0] == "atom")


class _Expander:
    """Negation normal form; quantifiers under negation expanded over the objects; static ground
    atoms evaluated against the initial state."""

    def __init__(self, objects, static, truth, domains) -> None:
        self.objects, self.static, self.truth, self.domains = objects, static, truth, domains
        self.size = 0

    def __call__(self, f) -> tuple:
        self.size = 0
        return self.nnf(f, True)

    def _count(self) -> None:
        self.size += 1
        if self.size > EXPANSION_LIMIT:
            raise CompileError(
                f"a negated quantifier expands to more than {EXPANSION_LIMIT} conditions over the objects"
            )

    def nnf(self, f, positive: bool) -> tuple:
        tag = f[0]
        self._count()
        if tag == "atom":
            if f[1] in self.static and not any(x.startswith("?") for x in f[2]):
                value = (f[1], f[2]) in self.truth
                return TRUE if value == positive else FALSE
            return f if positive else ("not", f)
        if tag == "=":
            if not f[1].startswith("?") and not f[2].startswith("?"):
                return TRUE if (f[1] == f[2]) == positive else FALSE
            return f if positive else ("not", f)
        if tag == "not":
            return self.nnf(f[1], not positive)
        if tag in ("and", "or"):
            conjunctive = (tag == "and") == positive
            absorbing = FALSE if conjunctive else TRUE
            parts = []
            for g in sorted(f[1], key=lambda g: g[0] not in ("atom", "=")):  # cheap static tests first
                h = self.nnf(g, positive)
                if h == absorbing:
                    return absorbing
                parts.append(h)
            return conj(parts) if conjunctive else disj(parts)
        if tag == "true":
            return TRUE if positive else FALSE
        if tag == "false":
            return FALSE if positive else TRUE
        if tag == "eqv":
            (p, a), (q, b), v = f[1], f[2], f[3]
            if positive:
                return self.nnf(
                    ("exists", ((v, ROOT_TYPE),), conj([("atom", p, a + (v,)), ("atom", q, b + (v,))])), True
                )
            w = v + "-2"
            differ = (
                "exists",
                ((v, ROOT_TYPE), (w, ROOT_TYPE)),
                conj([("atom", p, a + (v,)), ("atom", q, b + (w,)), ("not", ("=", v, w))]),
            )
            unset_p = ("not", ("exists", ((v, ROOT_TYPE),), ("atom", p, a + (v,))))
            unset_q = ("not", ("exists", ((v, ROOT_TYPE),), ("atom", q, b + (v,))))
            return disj([self.nnf(differ, True), self.nnf(unset_p, True), self.nnf(unset_q, True)])
        # quantifiers
        existential = (tag == "exists") == positive
        if existential:
            body = self.nnf(f[2], positive)
            return body if body in (TRUE, FALSE) else ("exists", f[1], body)
        return self._expand(f[1], f[2], positive)

    def _expand(self, params, body, positive) -> tuple:
        """``forall params: body`` (or ``not exists``) as a conjunction over the objects."""
        (v, _), rest = params[0], params[1:]
        parts = []
        candidates = self.objects
        for pred, i in _required(body, v, True):
            known = self.domains.get((pred, i), ())
            candidates = [o for o in candidates if o in known]
        for o in candidates:
            inner = substitute(body, {v: o})
            g = self._expand(rest, inner, positive) if rest else self.nnf(inner, positive)
            if g == FALSE:
                return FALSE
            parts.append(g)
        return conj(parts)


def _required(f, v, positive) -> list:
    """The atom positions ``(pred, i)`` holding ``v`` that ``f`` (read with ``positive``) requires true."""
    tag = f[0]
    if tag == "atom" and positive:
        return [(f[1], i) for i, x in enumerate(f[2]) if x == v]
    if tag == "not":
        return _required(f[1], v, not positive)
    if (tag == "and" and positive) or (tag == "or" and not positive):
        return [r for g in f[1] for r in _required(g, v, positive)]
    if tag == "exists" and positive and v not in {x for x, _ in f[1]}:
        return _required(f[2], v, True)
    return []


def position_domains(actions, init, objects) -> dict:
    """The objects each argument position of each predicate can ever hold (a relaxed reachability
    fixpoint: the initial atoms, then every add effect with its variables ranging over what the
    positive atoms of its precondition allow)."""
    doms: dict = {}
    for atom in init:
        for i, x in enumerate(atom[2]):
            doms.setdefault((atom[1], i), set()).add(x)
    everything = set(objects)
    changed = True
    while changed:
        changed = False
        for a in actions:
            ranges = {}
            for v, _ in a.params:
                allowed = everything
                for pos in _required(a.pre, v, True):
                    allowed = allowed & doms.get(pos, set())
                ranges[v] = allowed
            for e in a.effects:
                if e[0] != "add":
                    continue
                for i, x in enumerate(e[1][2]):
                    values = ranges.get(x, everything) if x.startswith("?") else {x}
                    dom = doms.setdefault((e[1][1], i), set())
                    if not values <= dom:
                        dom |= values
                        changed = True
    return doms
