"""The landmarks of LM-cut, found once, counted in every state: admissible, consistent, and much
stronger than h_max where plans are long chains of actions h_max sees in parallel.

LM-cut [Helmert and Domshlak 2009] finds *action landmarks* of the optimistic relaxation of
:mod:`peisplan.planning.heuristics.hmax` — sets ``L_i`` of ground actions every relaxed plan from
the initial state must use one of — together with a *cost partitioning*: each ``L_i`` gets a cost
``c_i`` so that no action's costs over the landmarks it is in exceed its own cost. Its value,
``sum c_i``, is a lower bound that often equals the cost of an optimal relaxed plan.

Computed anew in every state (as Fast Downward does), LM-cut is admissible but not consistent,
and the A* of :mod:`peisplan.planning.search` needs consistency to close states at their first
expansion. So here the landmarks and their costs are found once, in the initial state, and a
state is charged the costs of the landmarks that are *still landmarks there*:

    h(s) = sum of c_i over the L_i such that no relaxed plan from s avoids L_i  (inf: dead end)

Why it is admissible: every plan from s uses an action of each such L_i, and an action pays at
most its cost over all the landmarks it is in. Why it is consistent (``h(s) <= cost(a) + h(s')``
for an action a from s to s'): if L_i is a landmark in s but not in s', some relaxed plan from s'
avoids L_i; every atom of s' is an atom of s or a result of a, and a is relaxed-applicable in s,
so a followed by that plan is a relaxed plan from s — which must use L_i, so a is in L_i. The
landmarks s has and s' has not are landmarks of a, whose costs sum to at most cost(a).

In the initial state h equals LM-cut. Which of the landmarks a state still has is found by one
forward propagation over the relaxation, like h_max's, that carries for every atom the set (a
bit set) of landmarks every relaxed way to it goes through [Zhu and Givan 2003, Keyder et al.
2010]; the goal's set is the state's landmarks. ``tests/test_action_planner.py`` checks both
properties against exact distances, as for every registered admissible heuristic.

Where the task's condition has no small disjunctive normal form, no landmarks are found and
h is h_max.
"""

from __future__ import annotations

import heapq
from typing import Any

from ...lang.model import Domain, State
from ..actions import dynamic_predicates
from ..search import INF
from .hmax import _F, _T, HMax, _conjunction, _dnf

_NONE = object()


class LMCut:
    """LM-cut's landmarks and costs from the initial state, charged while a state still has them
    (see the module docstring): admissible and consistent."""

    admissible = True

    def __init__(self, domain: Domain, state: State, task: Any) -> None:
        self.relax = relax = HMax(domain, state, task)
        self.landmarks: list[frozenset[int]] = []  # ground relaxed actions, by index
        self.costs: list[float] = []
        goals = _goal_conjunctions(relax._goal)
        if goals is None or relax._goal is _F:
            return
        group_cost: dict[int, float] = {}
        for j, g in enumerate(relax._group):
            group_cost[g] = relax._costs[j]
        self.landmarks, self.costs = _lm_cut(relax, _level0(relax, state), goals, group_cost)
        own: list[int] = [0] * len(relax._pres)
        for i, groups in enumerate(self.landmarks):
            bit = 1 << i
            for j, g in enumerate(relax._group):
                if g in groups:
                    own[j] |= bit
        self._own = own
        self._missing = 1 << len(self.landmarks)  # the bit of "cannot be reached"
        self._all = (self._missing << 1) - 1  # every landmark and that bit: an unreachable atom
        self._conj = [(_conjunction(p) or ()) for p in relax._pres]
        self._dynamic = tuple(dynamic_predicates(domain))
        dynamic = set(self._dynamic)
        self._static0 = [
            i
            for item, i in relax._ids.items()
            if item[0][0] not in dynamic and state.values.get(item[0], _NONE) == item[1]
        ]
        self._count0, self._fire0 = self._static_start()

    @property
    def value(self) -> float:
        """LM-cut in the initial state."""
        return sum(self.costs)

    def __call__(self, state: State) -> float:
        relax = self.relax
        if not self.landmarks:
            return relax(state)
        goal = relax._goal
        if goal is _T:
            return 0
        need = self._propagate(state)
        got = _need_of(goal, need, self._all)
        if got & self._missing:
            return INF
        total = 0.0
        costs = self.costs
        while got:
            low = got & -got
            total += costs[low.bit_length() - 1]
            got ^= low
        return total

    def _dynamic_level0(self, state: State) -> list[int]:
        """The atoms of a state that are not those of the facts no action writes (which are the
        initial state's, found once): its dynamic facts' atoms and the absences it has."""
        relax = self.relax
        ids, values = relax._ids, state.values
        out = []
        for p in self._dynamic:
            for key in state.keys_of(p):
                i = ids.get((key, values[key]))
                if i is not None:
                    out.append(i)
        for i, key in relax._absent:
            if key not in values:
                out.append(i)
        return out

    def _static_start(self) -> tuple[list[int], list[tuple[int, int]]]:
        """What the propagation of every state starts from, found once: the relaxed actions'
        precondition counts with the static atoms reached, and the actions that then fire (those
        with no precondition or only static ones), each with its own landmarks."""
        relax = self.relax
        count = relax._need[:]
        for a in self._static0:
            for j in relax._conj_watch[a]:
                count[j] -= 1
        fire = [(j, self._own[j]) for j, c in enumerate(count) if c == 0]
        return count, fire

    def _propagate(self, state: State) -> list[int | None]:
        """For every atom the landmarks every relaxed way to it from ``state`` goes through (None:
        unreachable), by forward propagation to the fixpoint (a relaxed action fires when its last
        precondition is reached, and again whenever the set of one of them shrinks). Static atoms
        are reached with no landmark in every state: they start as reached, their counts taken."""
        relax = self.relax
        adds, own, pres_conj = relax._adds, self._own, self._conj
        conj_watch = relax._conj_watch
        need: list[int | None] = [None] * relax._n
        reached = bytearray(relax._n)
        for a in self._static0:
            need[a] = 0
            reached[a] = 1
        count = self._count0[:]
        fired = bytearray(len(adds))
        queue: list[int] = []
        push = queue.append
        for a in self._dynamic_level0(state):
            if need[a] is None:
                need[a] = 0
                push(a)
        fire = self._fire0
        head = 0
        while True:
            for j, through in fire:  # the relaxed actions that fired, and through what
                fired[j] = 1
                for b in adds[j]:
                    old = need[b]
                    if old is None:
                        need[b] = through
                        push(b)
                    elif old & through != old:
                        need[b] = old & through
                        push(b)
            if head == len(queue):
                return need
            a = queue[head]
            head += 1
            fire = []
            first = not reached[a]
            reached[a] = 1
            for j in conj_watch[a]:
                if first:
                    count[j] -= 1
                    if count[j]:
                        continue
                elif not fired[j]:
                    continue
                x = own[j]
                for q in pres_conj[j]:
                    x |= need[q]  # type: ignore[operator]
                fire.append((j, x))


def _need_of(cond: Any, need: list[int | None], everything: int) -> int:
    """The landmarks every relaxed way to make a compiled condition true goes through;
    ``everything`` (every landmark and the bit "cannot be reached") when there is none."""
    if cond is _T:
        return 0
    if cond is _F:
        return everything
    tag = cond[0]
    if tag == "a":
        x = need[cond[1]]
        return everything if x is None else x
    if tag == "&":
        out = 0
        for c in cond[1]:
            out |= _need_of(c, need, everything)
        return out
    out = everything
    for c in cond[1]:
        out &= _need_of(c, need, everything)
    return out


def _level0(relax: HMax, state: State) -> list[int]:
    """The atoms of a state in the relaxation (its values and the absence of variables it lacks)."""
    ids = relax._ids
    out = []
    for item in state.values.items():
        i = ids.get(item)
        if i is not None:
            out.append(i)
    values = state.values
    for i, key in relax._absent:
        if key not in values:
            out.append(i)
    return out


def _goal_conjunctions(goal: Any) -> list[tuple[int, ...]] | None:
    """The task's compiled condition as a disjunction of conjunctions of atoms, or None."""
    if goal is _T or goal is _F:
        return []
    dnf = _dnf(goal)
    if dnf is None:
        return None
    out = []
    for d in dnf:
        c = _conjunction(d)
        if c is None:
            return None
        out.append(c)
    return out


def _lm_cut(
    relax: HMax, level0: list[int], goals: list[tuple[int, ...]], group_cost: dict[int, float]
) -> tuple[list[frozenset[int]], list[float]]:
    """LM-cut's landmarks (sets of ground relaxed actions) and their costs in the state whose atoms
    are ``level0``. Relaxed actions with a condition that is not a conjunction count as having
    none (a further relaxation: fewer landmarks, still landmarks)."""
    n = relax._n
    init, goal_atom = n, n + 1  # an atom true everywhere, and the goal's
    pres: list[tuple[int, ...]] = []
    adds: list[tuple[int, ...]] = []
    group: list[int] = []
    for j, pre in enumerate(relax._pres):
        conj = _conjunction(pre)
        pres.append(conj if conj else (init,))
        adds.append(relax._adds[j])
        group.append(relax._group[j])
    goal_group = -1
    for conj in goals:
        pres.append(conj if conj else (init,))
        adds.append((goal_atom,))
        group.append(goal_group)
    residual = dict(group_cost)
    residual[goal_group] = 0
    watch: list[list[int]] = [[] for _ in range(n + 2)]
    for j, pre in enumerate(pres):
        for a in pre:
            watch[a].append(j)
    start = list(dict.fromkeys(level0 + [init]))
    landmarks: list[frozenset[int]] = []
    costs: list[float] = []
    for _ in range(10_000):
        hm, pcf = _hmax(pres, adds, group, residual, watch, start, n + 2)
        if hm[goal_atom] == INF or hm[goal_atom] == 0:
            break
        # the goal zone: atoms from which the goal is reached over zero-cost justification edges
        into: list[list[int]] = [[] for _ in range(n + 2)]
        for j, p in enumerate(pcf):
            if p >= 0:
                for b in adds[j]:
                    into[b].append(j)
        goal_zone = {goal_atom}
        todo = [goal_atom]
        while todo:
            b = todo.pop()
            for j in into[b]:
                if residual[group[j]] == 0 and pcf[j] not in goal_zone:
                    goal_zone.add(pcf[j])
                    todo.append(pcf[j])
        # the atoms reached from the state without entering the goal zone
        before = set(start)
        todo = list(start)
        cut: set[int] = set()
        while todo:
            a = todo.pop()
            for j in watch[a]:
                if pcf[j] != a:
                    continue
                for b in adds[j]:
                    if b in goal_zone:
                        cut.add(group[j])
                    elif b not in before:
                        before.add(b)
                        todo.append(b)
        cut.discard(goal_group)
        if not cut:
            break
        m = min(residual[g] for g in cut)
        if m <= 0:
            break
        for g in cut:
            residual[g] -= m
        landmarks.append(frozenset(cut))
        costs.append(m)
    return landmarks, costs


def _hmax(
    pres: list[tuple[int, ...]],
    adds: list[tuple[int, ...]],
    group: list[int],
    residual: dict[int, float],
    watch: list[list[int]],
    start: list[int],
    size: int,
) -> tuple[list[float], list[int]]:
    """h_max of every atom under the residual costs, and each action's precondition choice (the
    precondition of greatest h_max, the first such; -1: never applicable)."""
    hm = [INF] * size
    count = [len(p) for p in pres]
    pcf = [-1] * len(pres)
    heap = [(0.0, a) for a in start]
    for a in start:
        hm[a] = 0.0
    heapq.heapify(heap)
    done = bytearray(size)
    while heap:
        c, a = heapq.heappop(heap)
        if done[a]:
            continue
        done[a] = 1
        for j in watch[a]:
            count[j] -= 1
            if count[j] == 0:
                pre = pres[j]
                best = pre[0]
                for q in pre:
                    if hm[q] > hm[best]:
                        best = q
                pcf[j] = best
                nc = hm[best] + residual[group[j]]
                for b in adds[j]:
                    if nc < hm[b]:
                        hm[b] = nc
                        heapq.heappush(heap, (nc, b))
    return hm, pcf
