"""h_max over an optimistic relaxation: the default heuristic of the action planner.

The relaxation keeps every value a state variable has ever had (a set of *atoms* ``(key, value)``,
plus "absent" for a variable the initial state does not mention) and evaluates conditions
optimistically: a literal holds once its atom is reached; ``(not (P … = V))`` holds once some other
value of the variable (or its absence) is reached; ``(= X Y)`` once a common value is reached;
``exists`` once some binding holds; any other negation and ``forall`` count as true. The ground
actions are found once, by a fixpoint from the initial state with bindings generated over the
relaxed atoms (a superset of every action applicable in any reachable state). For a state *s*,
``h(s)`` is computed by a Dijkstra-like sweep: atoms of *s* cost 0; an action fires at the cost
``c`` of the cheapest level at which its optimistic precondition holds and makes its result atoms
reachable at ``c + cost(a)``; ``h(s)`` is the level at which the task first holds optimistically.
With conjunctive preconditions this is exactly h_max [Bonet and Geffner 2001].

Why it is admissible: by induction on a real plan ``a1 … ak`` from *s* with prefix costs ``g_i``:
every atom of the state ``s_i`` (and every absence, since effects never remove variables) has
relaxed cost ``<= g_i`` — true for ``s_0 = s``; ``a_{i+1}``'s precondition holds in ``s_i``, and
the optimistic evaluation is true whenever the real one is on any state whose atoms are all
reached, so ``a_{i+1}`` fires at ``<= g_i`` and its results cost ``<= g_{i+1}``. The task holds in
``s_k``, so ``h(s) <= g_k``. Why it is consistent (``h(s) <= cost(a) + h(s')``): every atom of
``s'`` costs ``<= cost(a)`` from *s*, and the sweep is monotone, so each level ``L`` from ``s'`` is
contained in level ``cost(a) + L`` from *s*. Consistency is what lets A* close a state at its first
expansion and keeps the plans shortest. ``tests/test_action_planner.py`` checks both properties
against exact distances on random domains.

Why h_max: the thesis domains are chains of causal preconditions (a robot must be in the room,
docked, the door open …) where the critical path is most of the plan, and h_max is exact on such
chains; it needs no assumption on costs and stays admissible under the full formula language.
Goal-count variants are admissible only after dividing by the most goals one action can achieve,
which makes them weak exactly on these single-goal tasks.
"""

from __future__ import annotations

import heapq
from collections.abc import Iterable, Iterator, Sequence
from itertools import product
from typing import Any, TypeAlias

from ...lang.formulas import Eq, Formula, FormulaVisitor, Lit, precondition_steps
from ...lang.model import FALSE_VALUES, Domain, State
from ...lang.terms import Key, Substitution, Term, Var, atoms, is_ground, match, subst, variables
from ..actions import precondition_reads, resources_at_max
from ..search import INF


class _Absent:
    __slots__ = ()

    def __repr__(self) -> str:
        return "<absent>"


ABSENT = _Absent()

#: A relaxed condition: ``_T``, ``_F``, an atom ``("a", key, value)`` (compiled: ``("a", atom id)``),
#: a conjunction ``("&", (conditions …))`` or a disjunction ``("|", (conditions …))``.
Cond: TypeAlias = tuple[Any, ...]
_T: Cond = ("T",)
_F: Cond = ("F",)
AUXILIARY = -2
"""The group of the zero-cost relaxed actions that reach an auxiliary atom (a disjunction)."""


def _and(a: Cond, b: Cond) -> Cond:
    if a is _F or b is _F:
        return _F
    if a is _T:
        return b
    if b is _T:
        return a
    left = a[1] if a[0] == "&" else (a,)
    right = b[1] if b[0] == "&" else (b,)
    return ("&", left + right)


def _or(conds: Iterable[Cond]) -> Cond:
    out: list[Cond] = []
    for c in conds:
        if c is _T:
            return _T
        if c is _F:
            continue
        for x in c[1] if c[0] == "|" else (c,):
            if x not in out:
                out.append(x)
    if not out:
        return _F
    return out[0] if len(out) == 1 else ("|", tuple(out))


class _RelaxedAtoms:
    """Every value each state variable may take, as far as the relaxation has reached."""

    def __init__(self, state: State) -> None:
        self.s0_keys = set(state.values)
        self.vals: dict[Key, dict[Any, None]] = {}
        self.by_pred: dict[Term, list[tuple[Key, Any]]] = {}
        self.by_arg: dict[tuple[Term, int, Term], list[tuple[Key, Any]]] = {}  # (predicate, position, argument)
        self._universe: list[Term] | None = None
        for key, value in state.values.items():
            self.add(key, value)
        at_max = resources_at_max(state)
        for key in at_max.keys_of("re"):
            self.add(key, at_max.values[key])

    def add(self, key: Key, value: Any) -> bool:
        vs = self.vals.setdefault(key, {})
        if value in vs:
            return False
        vs[value] = None
        atom = (key, value)
        self.by_pred.setdefault(key[0], []).append(atom)
        by_arg, pred = self.by_arg, key[0]
        for i in range(1, len(key)):
            by_arg.setdefault((pred, i, key[i]), []).append(atom)
        self._universe = None
        return True

    def candidates(self, key: Key) -> list[tuple[Key, Any]]:
        """The atoms a pattern ``key`` can match: those of its predicate with its first ground
        argument (grounding binds variables over these, not over every atom of the predicate)."""
        pred = key[0]
        for i in range(1, len(key)):
            arg = key[i]
            if is_ground(arg):
                return self.by_arg.get((pred, i, arg), [])
        return self.by_pred.get(pred, [])

    def values_of(self, key: Key) -> dict[Any, None]:
        return self.vals.get(key, {})

    @property
    def universe(self) -> list[Term]:
        if self._universe is None:
            acc: list[Term] = []
            seen: set[Term] = set()
            for facts in self.by_pred.values():
                for key, value in facts:
                    for t in key[1:]:
                        atoms(t, acc, seen)
                    atoms(value, acc, seen)
            self._universe = acc
        return self._universe

    def lit(self, key: Key, value: Term) -> Cond:
        if key[0] == "re":
            return _T
        vs = self.values_of(key)
        if value in FALSE_VALUES:
            opts: list[Cond] = [("a", key, v) for v in FALSE_VALUES if v in vs]
            if key not in self.s0_keys:
                opts.append(("a", key, ABSENT))
            return _or(opts)
        return ("a", key, value) if value in vs else _F

    def not_lit(self, key: Key, value: Term) -> Cond:
        if key[0] == "re":
            return _T
        vs = self.values_of(key)
        if value in FALSE_VALUES:
            return _or([("a", key, v) for v in vs if v not in FALSE_VALUES])
        opts = [("a", key, v) for v in vs if v != value]
        if key not in self.s0_keys:
            opts.append(("a", key, ABSENT))
        return _or(opts)

    def term_values(self, t: Term) -> list[tuple[Any, Cond]]:
        """(value, condition) pairs for an ``=`` operand: a state variable's values, or the term itself."""
        if isinstance(t, tuple):
            if t and t[0] == "re":
                return []
            return [(v, ("a", t, v)) for v in self.values_of(t)]
        return [(t, _T)]


def _ground(f: Lit | Eq, sigma: Substitution) -> tuple[Term, Term, bool]:
    """A literal's or equality's two operands under ``sigma``, and whether both are ground."""
    x, y = subst(f[1], sigma), subst(f[2], sigma)
    return x, y, is_ground(x) and is_ground(y)


_Bound: TypeAlias = Iterator[tuple[Substitution, Cond]]


class _RelaxedSolver(FormulaVisitor[_Bound]):
    """``visit(f, sigma, R)`` yields ``(sigma', cond)``: optimistic bindings of ``f`` over the relaxed
    atoms ``R`` and the relaxed condition for each (the relaxation's reading of LANGUAGE.md 3)."""

    def lit(self, f: Lit, sigma: Substitution, R: _RelaxedAtoms) -> _Bound:
        key, value, ground = _ground(f, sigma)
        assert isinstance(key, tuple)
        if ground:
            c = R.lit(key, value)
            if c is not _F:
                yield sigma, c
            return
        pred_true = key[0] == "re"
        for k, v in R.candidates(key):
            s = match(key, k, sigma)
            if s is not None:
                s = match(value, v, s)
                if s is not None:
                    yield s, (_T if pred_true else ("a", k, v))

    def true(self, f: Formula, sigma: Substitution, R: _RelaxedAtoms) -> _Bound:
        yield sigma, _T

    def false(self, f: Formula, sigma: Substitution, R: _RelaxedAtoms) -> _Bound:
        return iter(())

    def and_(self, f: Any, sigma: Substitution, R: _RelaxedAtoms) -> _Bound:
        return self._all(f[1], 0, sigma, _T, R)

    def _all(self, fs: Sequence[Formula], i: int, sigma: Substitution, cond: Cond, R: _RelaxedAtoms) -> _Bound:
        if i == len(fs):
            yield sigma, cond
            return
        for s, c in self.visit(fs[i], sigma, R):
            nc = _and(cond, c)
            if nc is not _F:
                yield from self._all(fs, i + 1, s, nc, R)

    def or_(self, f: Any, sigma: Substitution, R: _RelaxedAtoms) -> _Bound:
        for g in f[1]:
            yield from self.visit(g, sigma, R)

    def not_(self, f: Any, sigma: Substitution, R: _RelaxedAtoms) -> _Bound:
        inner = f[1]
        kind = type(inner)
        if kind is Lit:
            key, value, ground = _ground(inner, sigma)
            if ground:
                assert isinstance(key, tuple)
                c = R.not_lit(key, value)
                if c is not _F:
                    yield sigma, c
                return
        elif kind is Eq:
            x, y, ground = _ground(inner, sigma)
            if ground and not isinstance(x, tuple) and not isinstance(y, tuple):
                if x != y:
                    yield sigma, _T
                return
        yield sigma, _T  # optimistic

    def eq(self, f: Eq, sigma: Substitution, R: _RelaxedAtoms) -> _Bound:
        x, y = subst(f[1], sigma), subst(f[2], sigma)
        if isinstance(x, Var) and not isinstance(y, Var) and is_ground(y):
            for v, c in R.term_values(y):
                yield {**sigma, x: v}, c
            return
        if isinstance(y, Var) and not isinstance(x, Var) and is_ground(x):
            for v, c in R.term_values(x):
                yield {**sigma, y: v}, c
            return
        unbound = sorted(variables(x) | variables(y), key=lambda v: v.name)
        candidates = (
            [{**sigma, **dict(zip(unbound, combo))} for combo in product(R.universe, repeat=len(unbound))]
            if unbound
            else [sigma]
        )
        for s in candidates:
            opts: list[Cond] = []
            for vx, cx in R.term_values(subst(f[1], s)):
                for vy, cy in R.term_values(subst(f[2], s)):
                    if vx == vy:
                        opts.append(_and(cx, cy))
            c = _or(opts)
            if c is not _F:
                yield s, c

    def exists(self, f: Any, sigma: Substitution, R: _RelaxedAtoms) -> _Bound:
        inner = {k: v for k, v in sigma.items() if k not in f[1]}
        c = _or([c for _, c in self.visit(f[2], inner, R)])
        if c is not _F:
            yield sigma, c

    def forall(self, f: Any, sigma: Substitution, R: _RelaxedAtoms) -> _Bound:
        yield sigma, _T


_csolve = _RelaxedSolver().visit


def _test(f: Formula, sigma: Substitution, R: _RelaxedAtoms) -> Cond:
    return _or([c for _, c in _csolve(f, sigma, R)])


def _cbind(
    steps: Sequence[tuple[Lit | None, Formula | None]], i: int, sigma: Substitution, cond: Cond, R: _RelaxedAtoms
) -> _Bound:
    """Relaxed bindings of a precondition list (as :func:`precondition_steps` reads it) and their conditions."""
    if i == len(steps):
        yield sigma, cond
        return
    gen, test = steps[i]
    if gen is None:
        nc = cond if test is None else _and(cond, _test(test, sigma, R))
        if nc is not _F:
            yield from _cbind(steps, i + 1, sigma, nc, R)
        return
    for s, c in _csolve(gen, sigma, R):
        nc = _and(cond, c)
        if test is not None:
            nc = _and(nc, _test(test, s, R))
        if nc is not _F:
            yield from _cbind(steps, i + 1, s, nc, R)


class HMax:
    """h_max over the optimistic relaxation (see the module docstring): admissible and consistent."""

    admissible = True

    def __init__(self, domain: Domain, state: State, task: Formula) -> None:
        R = _RelaxedAtoms(state)
        ops = [op for alts in domain.actions.values() for op in alts]
        reads: list[tuple[Term, ...] | None] = []
        for op in ops:
            preds, var_operand, whole = precondition_reads(op.precond)
            reads.append(None if (whole or var_operand) else tuple(sorted(preds, key=str)))
        steps = [tuple(precondition_steps(op.precond)) for op in ops]
        version: dict[Term, int] = {}  # predicate -> atoms added so far
        total = [0]
        done: dict[int, tuple[Any, dict[Any, Cond]]] = {}  # op index -> (snapshot, {(i, head, effects): cond})
        # Semi-naive fixpoint: re-bind only what can change. An operator is re-bound at once while
        # its own results change what it reads (a goto reaches the next room), so a chain of rooms
        # costs one pass over the others, not one pass per room.
        changed = True
        while changed:
            changed = False
            for i, op in enumerate(ops):
                read = reads[i]
                while True:
                    snap: Any = total[0] if read is None else tuple(version.get(p, 0) for p in read)
                    if i in done and done[i][0] == snap:
                        break
                    changed = True
                    found: dict[Any, Cond] = {}
                    for sigma, cond in _cbind(steps[i], 0, {}, _T, R):
                        head = subst(op.head, sigma)
                        effects = tuple((subst(k, sigma), subst(v, sigma)) for k, v in op.results)
                        if not is_ground(head) or not is_ground(effects):
                            continue
                        key = (i, head, effects)
                        found[key] = _or([found[key], cond]) if key in found else cond
                    done[i] = (snap, found)
                    for _, _, effects in found:
                        for k, v in effects:
                            if R.add(k, v):
                                version[k[0]] = version.get(k[0], 0) + 1
                                total[0] += 1
        relaxed: dict[Any, tuple[Cond, Any]] = {}
        for i in range(len(ops)):
            for key, cond in done[i][1].items():
                relaxed[(key[1], key[2], i)] = (cond, ops[i].cost)
        self._ids: dict[tuple[Key, Any], int] = {}
        self._absent: list[tuple[int, Key]] = []  # (atom id, key)
        pres: list[Cond] = []
        adds: list[tuple[int, ...]] = []
        costs: list[Any] = []
        for (_head, effects, _), (cond, cost) in relaxed.items():
            pres.append(self._compile(cond))
            adds.append(tuple(self._id((k, v)) for k, v in effects))
            costs.append(cost)
        self._goal = self._compile(_test(task, {}, R))
        # An action whose condition is a small disjunction of conjunctions becomes one relaxed
        # action per disjunct (same results and cost): h_max takes the cheapest anyway.
        split_pres: list[Cond] = []
        split_adds: list[tuple[int, ...]] = []
        split_costs: list[Any] = []
        self._group: list[int] = []  # the ground relaxed action of each relaxed action (AUXILIARY: an auxiliary one)
        for g, (pre, add, cost) in enumerate(zip(pres, adds, costs)):
            for conj in _dnf(pre) or [pre]:
                self._group.append(g)
                split_pres.append(conj)
                split_adds.append(add)
                split_costs.append(cost)
        pres, adds, costs = split_pres, split_adds, split_costs
        n = self._n = _auxiliary_atoms(pres, adds, costs, self._group, len(self._ids))
        # Every precondition is now a conjunction of atoms, counted down as its atoms are reached;
        # the goal may be any condition (evaluated when one of its atoms is reached).
        self._need: list[int] = []
        self._conj_watch: list[list[int]] = [[] for _ in range(n)]
        self._free: list[int] = []  # actions whose precondition is always true
        for j, pre in enumerate(pres):
            conj_ids = _conjunction(pre)
            assert conj_ids is not None
            if not conj_ids:
                self._free.append(j)
            self._need.append(len(conj_ids))
            for a in conj_ids:
                self._conj_watch[a].append(j)
        self._goal_conj = _conjunction(self._goal)
        goal_atoms: set[int] = set()
        _atoms_of(self._goal, goal_atoms)
        self._goal_atoms = goal_atoms
        self._pres, self._adds, self._costs = pres, adds, costs

    def _id(self, atom: tuple[Key, Any]) -> int:
        i = self._ids.get(atom)
        if i is None:
            i = self._ids[atom] = len(self._ids)
            if atom[1] is ABSENT:
                self._absent.append((i, atom[0]))
        return i

    def _compile(self, cond: Cond) -> Cond:
        if cond is _T or cond is _F:
            return cond
        if cond[0] == "a":
            return ("a", self._id((cond[1], cond[2])))
        return (cond[0], tuple(self._compile(c) for c in cond[1]))

    @property
    def unreachable(self) -> bool:
        """Even the relaxation cannot make the task true."""
        return self._goal is _F

    def __call__(self, state: State) -> float:
        goal = self._goal
        if goal is _T:
            return 0
        if goal is _F:
            return INF
        ids = self._ids
        final = bytearray(self._n)
        level0: list[int] = []
        for item in state.values.items():
            i = ids.get(item)
            if i is not None and not final[i]:
                final[i] = 1
                level0.append(i)
        values = state.values
        for i, key in self._absent:
            if key not in values and not final[i]:
                final[i] = 1
                level0.append(i)
        goal_conj = self._goal_conj
        if goal_conj is not None:
            goal_need = len(goal_conj)
            goal_set = set(goal_conj)
            for i in level0:
                if i in goal_set:
                    goal_need -= 1
            if goal_need == 0:
                return 0
        elif _eval(goal, final):
            return 0
        goal_atoms = self._goal_atoms
        need = self._need[:]
        conj_watch = self._conj_watch
        pres, adds, costs = self._pres, self._adds, self._costs
        fired = bytearray(len(pres))
        heap: list[tuple[float, int]] = []
        best: dict[int, float] = {}

        def fire(j: int, c: float) -> None:
            fired[j] = 1
            nc = c + costs[j]
            for b in adds[j]:
                if not final[b] and nc < best.get(b, INF):
                    best[b] = nc
                    heapq.heappush(heap, (nc, b))

        for j in self._free:
            fire(j, 0)

        def reach(a: int, c: float) -> None:
            for j in conj_watch[a]:
                need[j] -= 1
                if need[j] == 0 and not fired[j]:
                    fire(j, c)

        for a in level0:
            reach(a, 0)
        while heap:
            c, a = heapq.heappop(heap)
            if final[a]:
                continue
            final[a] = 1
            if a in goal_atoms:
                if goal_conj is not None:
                    goal_need -= 1
                    if goal_need == 0:
                        return c
                elif _eval(goal, final):
                    return c
            reach(a, c)
        return INF


def _auxiliary_atoms(pres: list[Cond], adds: list[tuple[int, ...]], costs: list[Any], group: list[int], n: int) -> int:
    """Rewrite, in place, every precondition that is not a conjunction of atoms into one: each
    disjunction inside becomes an auxiliary atom (one per distinct disjunction), reached by a
    zero-cost auxiliary action per disjunct (group :data:`AUXILIARY`). h_max of the auxiliary atom is the least
    of its disjuncts', so h_max is unchanged, and LM-cut sees through disjunctions instead of
    dropping them. Returns the number of atoms, auxiliary ones included."""
    aux: dict[Cond, int] = {}
    count = [n]

    def atoms_of(cond: Cond) -> tuple[int, ...] | None:
        """The atoms whose conjunction is ``cond`` (None: never true)."""
        if cond is _T:
            return ()
        if cond is _F:
            return None
        tag = cond[0]
        if tag == "a":
            return (cond[1],)
        if tag == "&":
            out: set[int] = set()
            for c in cond[1]:
                got = atoms_of(c)
                if got is None:
                    return None
                out.update(got)
            return tuple(sorted(out))
        d = aux.get(cond)
        if d is None:
            d = aux[cond] = count[0]
            count[0] += 1
            for c in cond[1]:
                got = atoms_of(c)
                if got is not None:
                    pres.append(_T if not got else ("&", tuple(("a", x) for x in got)))
                    adds.append((d,))
                    costs.append(0)
                    group.append(AUXILIARY)
        return (d,)

    for j in range(len(pres)):
        pre = pres[j]
        if _conjunction(pre) is None:
            got = atoms_of(pre)
            if got is None:  # never true: an atom nothing reaches
                got = (count[0],)
                count[0] += 1
            pres[j] = _T if not got else ("&", tuple(("a", x) for x in got))
    return count[0]


def _dnf(cond: Cond, limit: int = 16) -> list[Cond] | None:
    """A condition as a list of conjunctions (conditions), or None if that takes more than ``limit``."""
    if cond is _T or cond is _F or cond[0] == "a":
        return [cond]
    if cond[0] == "|":
        out: list[Cond] = []
        for c in cond[1]:
            d = _dnf(c, limit)
            if d is None:
                return None
            out.extend(d)
            if len(out) > limit:
                return None
        return out
    out = [_T]
    for c in cond[1]:
        d = _dnf(c, limit)
        if d is None or len(out) * len(d) > limit:
            return None
        out = [_and(x, y) for x in out for y in d]
    return out


def _conjunction(cond: Cond) -> tuple[int, ...] | None:
    """The atom ids of a condition that is a conjunction of atoms, else None."""
    if cond is _T:
        return ()
    if cond[0] == "a":
        return (cond[1],)
    if cond[0] == "&" and all(c[0] == "a" for c in cond[1]):
        return tuple(sorted({c[1] for c in cond[1]}))
    return None


def _atoms_of(cond: Cond, acc: set[int]) -> None:
    if cond is _T or cond is _F:
        return
    if cond[0] == "a":
        acc.add(cond[1])
    else:
        for c in cond[1]:
            _atoms_of(c, acc)


def _eval(cond: Cond, final: bytearray) -> bool:
    tag = cond[0]
    if tag == "a":
        return bool(final[cond[1]])
    if tag == "&":
        return all(_eval(c, final) for c in cond[1])
    if tag == "|":
        return any(_eval(c, final) for c in cond[1])
    return bool(tag == "T")
