"""Parallel actions in a configuration plan (Section 6.4 and Algorithm 6.4 of the thesis).

The steps of Figure 6.5: find the actions that may run beside the current ones
(Algorithm 6.2 with PREV-PRECONDS-HOLD), combine their alternative
configurations with nil-configurations (Algorithm 6.3), select the merged
configuration with most actions and then lowest cost (6.4.3), and pick the
next action when one finishes or fails (Algorithm 6.4).

Two checks go beyond the thesis, so that what is started together can also
finish in any order:

* the rest of the plan must stay executable and still reach the task when the
  chosen actions run early (:func:`keeps_plan_valid`): PREV-PRECONDS-HOLD only
  looks at the actions before the candidate, so an early action could otherwise
  be overwritten by, or undo, a later one;
* no action's effects may falsify a precondition another running action still
  needs (:func:`interference`), so every configuration left after a finish
  stays admissible in the new state.

Combination is exponential in the alternatives per action (the thesis warns).
:func:`combine_actions` is the literal algorithm; :func:`best_combination`
finds the same selection by a depth-first search that tries configurations
before leaving an action out, prunes by the number of actions still
reachable and by :func:`peisplan.planning.merge.cost_lower_bound`, caps alternatives
per action and stops after a budget of merges.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import TypeAlias

from ..lang.formulas import Formula, StateView, formula_term, holds, term_formula
from ..lang.model import Effect, Number, State
from ..lang.terms import Goal, Key, Term, term_str
from .budget import Budget
from .configuration import Configuration, InstanceId
from .merge import (
    NIL,
    ActionKey,
    Merged,
    MergeFailure,
    Merger,
    admissibility_reason,
    cost_lower_bound,
    kept_parts,
    keys_read,
    mark,
    merge,
    postcondition_conflict,
    term_holds,
)
from .results import Step

DEFAULT_MAX_ALTERNATIVES = 3  # configurations per action considered when combining
DEFAULT_COMBINATION_BUDGET = 500  # merges per combination step

EffectsByKey: TypeAlias = Mapping[ActionKey, tuple[Effect, ...]]
"""The effects an action is taken to have, by key, where they differ from :attr:`PlanAction.effects`."""

Alternatives: TypeAlias = tuple["PlanAction", Sequence[Merged]]
"""A parallel action and its alternative (marked) configurations."""


@dataclass(frozen=True)
class PlanAction:
    """One step of a configuration plan as plain data: a ground action and its configurations."""

    key: ActionKey  # unique within the plan (the term text; "#2" on repeats)
    term: Goal  # ground action term
    preconditions: tuple[Formula, ...] = ()  # ground formulas (see peisplan.lang.formulas)
    results: tuple[Effect, ...] = ()  # ground (key, value) effects
    configurations: tuple[Configuration, ...] = ()  # alternatives, the plan's choice first
    duration: float = 1.0  # estimate, seconds

    @property
    def precondition_terms(self) -> tuple[Term, ...]:
        return tuple(formula_term(f) for f in self.preconditions)

    @property
    def effects(self) -> tuple[Effect, ...]:
        """Results plus the postconditions of the plan's configuration (Section 5.4.3)."""
        out = list(self.results)
        if self.configurations:
            for f in self.configurations[0].functionalities:
                out.extend(e for e in f.postconditions if e not in out)
        return tuple(out)


def actions_from_steps(steps: Iterable[Step]) -> list[PlanAction]:
    """Adapter: the steps of a :class:`peisplan.planning.config_plans.TaskResult` as PlanActions.

    Each step's chosen configuration comes first, then its alternatives (cost
    order); an action without ``:duration`` takes 1 s.
    """
    out = []
    for step in steps:
        a = step.action
        configs = ((step.configuration,) if step.configuration is not None else ()) + tuple(step.alternatives)
        duration = getattr(a.op, "duration", None)
        out.append(
            PlanAction(
                key=term_str(a.head),
                term=a.head,
                preconditions=tuple(term_formula(t) for t in a.preconditions),
                results=tuple(a.effects),
                configurations=configs,
                duration=float(duration) if duration is not None else 1.0,
            )
        )
    return unique_keys(out)


def unique_keys(actions: Iterable[PlanAction]) -> list[PlanAction]:
    """The same actions, a repeated term getting the key ``"TERM #k"`` for its k-th occurrence."""
    seen: dict[ActionKey, int] = {}
    out = []
    for a in actions:
        n = seen.get(a.key, 0) + 1
        seen[a.key] = n
        out.append(
            a
            if n == 1
            else PlanAction(f"{a.key} #{n}", a.term, a.preconditions, a.results, a.configurations, a.duration)
        )
    return out


def preconds_hold(action: PlanAction, state: StateView) -> bool:
    """PRECONDS-HOLD(Pr_a, s)."""
    return all(holds(f, {}, state) for f in action.preconditions)


def _effects_of(effects: EffectsByKey | None) -> Callable[[PlanAction], tuple[Effect, ...]]:
    known: EffectsByKey = effects or {}
    return lambda a: known.get(a.key, a.effects)


# --------------------------------------------------------------------------- Algorithm 6.2


def prev_preconds_hold(
    finished: Collection[ActionKey],
    seq: Iterable[PlanAction],
    stop: PlanAction,
    state: State,
    *,
    effects: EffectsByKey | None = None,
) -> bool:
    """PREV-PRECONDS-HOLD: the unfinished actions before ``stop`` still run, in order, from ``state``.

    Finished actions are skipped entirely: their effects are already in the state
    (the thesis re-applies them, which could undo a later action's effects).
    """
    eff = _effects_of(effects)
    for a in seq:
        if a.key == stop.key:
            return True
        if a.key in finished:
            continue
        if not preconds_hold(a, state):
            return False
        state = state.updated(eff(a))
    return True


def keeps_plan_valid(
    new: Iterable[PlanAction],
    seq: Sequence[PlanAction],
    started: Collection[ActionKey],
    started_state: State,
    *,
    effects: EffectsByKey | None = None,
    task: Formula | None = None,
) -> str | None:
    """Why starting ``new`` now would break the plan, or None.

    ``started_state`` is the state after every started action in start order (the
    order the schedule's linearisation uses). The new actions run there in plan
    order, then the unstarted rest of ``seq``; the task must hold at the end.
    """
    eff = _effects_of(effects)
    new_keys = {a.key for a in new}
    dynamic = {k for a in seq for k, _ in eff(a)}
    for a in seq:
        for c in a.configurations:
            dynamic.update(k for f in c.functionalities for k, _ in f.postconditions)
    state = started_state
    for a in seq:
        if a.key in new_keys:
            if not preconds_hold(a, state):
                return f"{a.key} would start where its preconditions do not hold after the running actions"
            state = state.updated(eff(a))
    for a in seq:
        if a.key in new_keys or a.key in started:
            continue
        if not preconds_hold(a, state):
            return f"running it now would leave {a.key} inexecutable"
        if a.configurations and not any(_still_admissible(c, state, dynamic) for c in a.configurations):
            return f"running it now would leave no admissible configuration for {a.key}"
        state = state.updated(a.effects)
    if task is not None and not holds(task, {}, state):
        return "running it now would leave the task unreached"
    return None


def _still_admissible(config: Configuration, state: StateView, dynamic: set[Key]) -> bool:
    """A stored configuration's preconditions on variables the plan writes still hold (the rest are
    as they were when it was planned; its resources are only contended while others run)."""
    for term in config.preconditions:
        reads = keys_read(term)
        if (reads is None or reads & dynamic) and not term_holds(term, state):
            return False
    return True


def find_parallel_actions(
    current: Iterable[PlanAction],
    finished: Iterable[ActionKey],
    seq: Sequence[PlanAction],
    state: State,
    *,
    effects: EffectsByKey | None = None,
    started: Collection[ActionKey] | None = None,
    started_state: State | None = None,
    task: Formula | None = None,
) -> list[PlanAction]:
    """FIND-PARALLEL-ACTIONS(A_current, A_finished, A_seq, s0): ``current`` and the actions that may join it.

    Without ``started_state`` this is Algorithm 6.2. With it (and ``started``,
    the keys already started), a candidate is also kept only if
    :func:`keeps_plan_valid` accepts it together with the candidates before it.
    """
    eff = _effects_of(effects)
    done = set(finished)
    par = list(current)
    keys = {a.key for a in par}
    po = [(e, frozenset([a.key])) for a in par for e in eff(a)]
    for a in seq:
        if a.key in done or a.key in keys:
            continue
        mine = [(e, frozenset([a.key])) for e in eff(a)]
        if not preconds_hold(a, state):
            continue
        if not prev_preconds_hold(done, seq, a, state.updated(eff(a)), effects=effects):
            continue
        if postcondition_conflict(po, mine):
            continue
        if started_state is not None:
            new = [x for x in par if x.key not in (started or ())] + [a]
            if keeps_plan_valid(new, seq, set(started or ()), started_state, effects=effects, task=task):
                continue
        par.append(a)
        keys.add(a.key)
        po.extend(mine)
    return par


# --------------------------------------------------------------------------- Algorithm 6.3


def associated_configurations(
    action: PlanAction, state: State, *, limit: int | None = None
) -> tuple[list[Merged], str | None]:
    """GET-ASSOCIATED-CONFIGURATIONS: (the action's configurations admissible in ``state``, marked;
    the reason the first inadmissible one fails, if any)."""
    out: list[Merged] = []
    reason: str | None = None
    for c in action.configurations:
        m = mark(c, action.key, preconditions=action.precondition_terms, results=action.results)
        why = admissibility_reason(m, state)
        if why is None:
            out.append(m)
            if limit is not None and len(out) >= limit:
                break
        elif reason is None:
            reason = why
    return out, reason


def interference(
    m: Merged,
    state: State,
    cache: dict[tuple[ActionKey, tuple[Effect, ...]], State] | None = None,
    *,
    new: ActionKey | None = None,
) -> str | None:
    """Why one of ``m``'s actions finishing would falsify a precondition another still needs, or None.

    Checked for each action's effects alone; for preconditions that are
    conjunctions of literals this covers every finishing order. With ``new``
    (the action just merged into a configuration that had no interference),
    only the checks that involve it are made.
    """
    cache = {} if cache is None else cache
    pre = m.preconditions
    for key in m.actions:
        eff = m.effects(key)
        if not eff:
            continue
        written = {k for k, _ in eff}
        after: State | None = None
        for term, keys in pre:
            rest = keys - {key}
            if not rest or (new is not None and key != new and new not in keys):
                continue
            reads = keys_read(term)
            if reads is not None and not reads & written:
                continue  # it holds in ``state`` (m is admissible there) and nothing it reads changes
            if after is None:
                after = cache.get((key, eff))
                if after is None:
                    after = cache[(key, eff)] = state.updated(eff)
            if not term_holds(term, after):
                return f"when {key} finishes, {term_str(term)} no longer holds for {', '.join(sorted(rest))}"
    return None


def combine_actions(
    base: Iterable[Merged],
    others: Iterable[Alternatives],
    state: State,
    *,
    share_producers: bool = True,
    merger: Merger = merge,
) -> list[Merged]:
    """COMBINE-ACTIONS (Algorithm 6.3): every merged configuration of ``base`` with each other
    action's configurations or its nil-configuration, in the algorithm's order (``merger``: the
    MERGE-CONFIGURATIONS to use, :func:`peisplan.planning.merge.merge` unless verifying another one)."""
    combined = list(base)
    for _, alternatives in others:
        nxt: list[Merged] = []
        for x in combined:
            for y in list(alternatives) + [NIL]:
                r = merger(x, y, state, share_producers=share_producers)
                if not isinstance(r, MergeFailure):
                    nxt.append(r)
        combined = nxt
    return combined


def select_merged(candidates: Iterable[Merged]) -> Merged | None:
    """6.4.3: most actions first, then lowest cost; the first of equals."""
    ranked = sorted(candidates, key=lambda m: (-len(m.actions), m.cost))
    return ranked[0] if ranked else None


@dataclass(frozen=True)
class Combination:
    """The selected merged configuration and why the other parallel actions were left out."""

    merged: Merged | None
    deferred: tuple[tuple[ActionKey, str], ...]  # (action key, reason), in the order of ``others``
    merges: int  # MERGE-CONFIGURATIONS calls made
    exhausted: bool  # the budget ran out before the search was complete


def best_combination(
    base: Sequence[Merged],
    others: Sequence[Alternatives],
    state: State,
    *,
    accept: Callable[[Merged], str | None] | None = None,
    share_producers: bool = True,
    check_interference: bool = True,
    budget: int = DEFAULT_COMBINATION_BUDGET,
    merger: Merger = merge,
    limits: Budget | None = None,
) -> Combination:
    """The configuration :func:`select_merged` would pick from :func:`combine_actions`, found by
    branch and bound.

    ``base`` are the alternatives of the current actions (the running merged
    configuration, or the next action's configurations); ``others`` pairs each
    parallel action with its alternatives. ``accept(merged)`` may veto a
    complete combination with a reason. ``budget`` is the number of merges
    tried; ``limits``, a planning :class:`~peisplan.planning.budget.Budget`, is
    charged one node per merge (it raises when the run's time or nodes are spent).
    """
    reasons: dict[ActionKey, str] = {}
    best: Merged | None = None
    best_key: tuple[int, Number] | None = None  # (-actions, cost) of ``best``
    merges, exhausted = 0, False
    cache: dict[tuple[ActionKey, tuple[Effect, ...]], State] = {}
    n = len(others)
    floor = _remaining_floor(base, others)
    joinable = [0] * (n + 1)
    for i in range(n - 1, -1, -1):
        joinable[i] = joinable[i + 1] + (1 if others[i][1] else 0)

    def better(m: Merged) -> bool:
        key = (-len(m.actions), m.cost)
        return best_key is None or key < best_key

    def hopeless(m: Merged, i: int) -> bool:
        if best_key is None:
            return False
        reachable = len(m.actions) + joinable[i]
        if reachable != -best_key[0]:
            return reachable < -best_key[0]
        # every remaining action must join to tie on count: their unshared kept parts add up
        return cost_lower_bound(m) + floor[i] >= best_key[1]

    def dfs(i: int, m: Merged) -> None:
        nonlocal best, best_key, merges, exhausted
        if hopeless(m, i):
            return
        if i == n:
            if better(m):
                why = accept(m) if accept is not None else None
                if why is None:
                    best, best_key = m, (-len(m.actions), m.cost)
                else:
                    for a, _ in others:
                        if a.key in m.actions:
                            reasons.setdefault(a.key, why)
            return
        action, alternatives = others[i]
        for c in alternatives:
            if merges >= budget:  # out of merges: leaving actions out costs none
                exhausted = True
                break
            merges += 1
            if limits is not None:
                limits.spend(1)
            r = merger(m, c, state, share_producers=share_producers)
            if isinstance(r, MergeFailure):
                reasons.setdefault(action.key, f"merge failed: {r.reason}")
                continue
            if check_interference:
                why = interference(r, state, cache, new=action.key)
                if why:
                    reasons.setdefault(action.key, why)
                    continue
            dfs(i + 1, r)
        dfs(i + 1, m)

    for b in base:
        dfs(0, b)
    chosen = best
    deferred = []
    for a, alternatives in others:
        if chosen is not None and a.key in chosen.actions:
            continue
        if not alternatives:
            why = "no configuration is admissible in the current state"
        else:
            why = reasons.get(
                a.key,
                "the combination budget ran out before it was tried"
                if exhausted
                else "a combination without it ranked first",
            )
        deferred.append((a.key, why))
    return Combination(chosen, tuple(deferred), merges, exhausted)


def _remaining_floor(base: Sequence[Merged], others: Sequence[Alternatives]) -> list[Number]:
    """floor[i]: a lower bound on what actions i.. add to any merge that includes all of them.

    Only terminating or world-changing functionalities count (merging never drops
    them), and only those whose name occurs for no other action or base, so no
    two actions can share them; robots are not counted (they may be shared).
    """
    seen: dict[InstanceId, set[ActionKey | None]] = {}
    for m in base:
        for name in kept_parts(m):
            seen.setdefault(name, set()).add(None)
    parts = []
    for a, alternatives in others:
        alts = [kept_parts(c) for c in alternatives]
        for kp in alts:
            for name in kp:
                seen.setdefault(name, set()).add(a.key)
        parts.append(alts)
    floor: list[Number] = [0] * (len(others) + 1)
    for i in range(len(others) - 1, -1, -1):
        alts = parts[i]
        channel_cost = base[0].channel_cost if base else 1
        least = min(
            (sum(c + channel_cost * k for name, (c, k) in kp.items() if len(seen[name]) == 1) for kp in alts), default=0
        )
        floor[i] = floor[i + 1] + least
    return floor


# --------------------------------------------------------------------------- Algorithm 6.4


def next_action(
    seq: Iterable[PlanAction],
    running: Iterable[PlanAction],
    finished: Collection[ActionKey],
    *,
    failed: PlanAction | None = None,
) -> list[PlanAction] | None:
    """GET-NEXT-ACTION: the actions to find parallel actions for, or None when the task has finished.

    After a completion (or at the start), the running actions if any, else the
    first action of the plan not yet finished. After ``failed`` failed, the
    running actions if any, else the failed action itself.
    """
    now = list(running)
    if now:
        return now
    if failed is not None:
        return [failed]
    for a in seq:
        if a.key not in finished:
            return [a]
    return None
