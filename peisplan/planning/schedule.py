"""The merged schedule: the parallel top-level process of Section 6.5, event by event.

The process is a pure state machine over :class:`Progress`, driven by events:
:func:`advance` (steps 4-9 of Figure 6.7: next action, find parallel actions,
combine, select), :func:`complete` (step 11: reduce after actions finished) and
:func:`fail` (reduce after actions failed). The executor feeds it observed
states and real events; :func:`merged_schedule` feeds it duration estimates
(action ``:duration``, default 1 s) and the states the effects predict, so the
schedule it returns is the one execution follows if the estimates hold. Like the
configuration plan it comes from (footnote 3 of Chapter 5, Algorithm 5.2), the
prediction takes every resource to be back at its maximum once an action has
finished; only the first phase sees the state's AVAIL.

Linearisation: effects are predicted at finish, but the checks of
:mod:`peisplan.planning.parallel` keep a second state, that after every *started* action
in start order. Executing the actions one by one in start order (``order``) is
therefore a valid sequential plan that reaches the task, and because running
actions never set a variable differently, it ends in the same state as the
parallel run.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import TypeAlias

from ..lang.formulas import Formula, holds
from ..lang.model import Effect, State
from .actions import resources_at_max
from .budget import Budget
from .configuration import Configuration
from .merge import NIL, ActionKey, Merged, Merger, admissibility_reason, mark, merge, reduce
from .parallel import (
    DEFAULT_COMBINATION_BUDGET,
    DEFAULT_MAX_ALTERNATIVES,
    PlanAction,
    associated_configurations,
    best_combination,
    find_parallel_actions,
    keeps_plan_valid,
    next_action,
)

EPS = 1e-9

Configure: TypeAlias = Callable[[PlanAction, State], Iterable[Configuration] | None]
"""Configurations for an action in a state, when none of those it stores is admissible there."""


@dataclass(frozen=True)
class Options:
    """Bounds and switches of the combination step."""

    task: Formula | None = None  # formula the plan must reach
    share_producers: bool = True
    max_alternatives: int | None = DEFAULT_MAX_ALTERNATIVES
    budget: int = DEFAULT_COMBINATION_BUDGET
    configure: Configure | None = None  # (action, state) -> [Configuration], when none stored is admissible
    merger: Merger = merge  # MERGE-CONFIGURATIONS (another one only when verifying it)
    limits: Budget | None = None  # a planning Budget charged one node per merge (None: none)


@dataclass(frozen=True)
class Progress:
    """Where the process stands: which actions run, which finished, and the running configuration."""

    seq: tuple[PlanAction, ...]  # plan order
    running: tuple[ActionKey, ...] = ()  # start order
    finished: tuple[ActionKey, ...] = ()  # finish order
    started: tuple[ActionKey, ...] = ()  # start order (running and finished)
    started_state: State | None = None  # state after every started action in start order (initial sets it)
    merged: Merged = NIL


@dataclass(frozen=True)
class Step:
    """What :func:`advance` decided: start ``started`` and run ``merged`` (or the task is done, or stuck)."""

    started: tuple[ActionKey, ...] = ()
    merged: Merged = NIL
    deferred: tuple[tuple[ActionKey, str], ...] = ()  # (key, reason): parallel actions left for later
    merges: int = 0
    exhausted: bool = False
    done: bool = False
    stuck: str | None = None


def initial(actions: Iterable[PlanAction], state: State) -> Progress:
    return Progress(seq=tuple(actions), started_state=state)


def _started_state(progress: Progress) -> State:
    """The state after the started actions, which a :class:`Progress` from :func:`initial` always has."""
    if progress.started_state is None:
        raise ValueError("the progress has no started_state: build it with initial()")
    return progress.started_state


def advance(
    progress: Progress, state: State, options: Options = Options(), *, failed: ActionKey | None = None
) -> tuple[Progress, Step]:
    """Steps 4-9 of Figure 6.7 in ``state``: returns the new progress and the :class:`Step` taken."""
    seq = progress.seq
    by_key = {a.key: a for a in seq}
    running = [by_key[k] for k in progress.running]
    current = next_action(
        seq, running, set(progress.finished), failed=by_key.get(failed) if failed is not None else None
    )
    if current is None:
        return progress, Step(done=True)
    if running:
        base = [progress.merged]
    else:
        base, why = associated_configurations(current[0], state, limit=options.max_alternatives)
        if not base and options.configure is not None:
            extra = options.configure(current[0], state) or ()
            marked = [
                mark(c, current[0].key, preconditions=current[0].precondition_terms, results=current[0].results)
                for c in extra
            ]
            base = [m for m in marked if admissibility_reason(m, state) is None][: options.max_alternatives]
        if not base:
            why = why or "it has no configurations"
            return progress, Step(stuck=f"no configuration of {current[0].key} is admissible: {why}")
    started = set(progress.started)
    running_effects = {a.key: progress.merged.effects(a.key) for a in running}
    par = find_parallel_actions(
        current,
        progress.finished,
        seq,
        state,
        effects=running_effects,
        started=started,
        started_state=progress.started_state,
        task=options.task,
    )
    current_keys = {a.key for a in current}
    others = [
        (a, associated_configurations(a, state, limit=options.max_alternatives)[0])
        for a in par
        if a.key not in current_keys
    ]

    def accept(m: Merged) -> str | None:
        new = [a for a in seq if a.key in m.actions and a.key not in progress.running]
        if not new:
            return None
        return keeps_plan_valid(
            new,
            seq,
            started,
            _started_state(progress),
            effects={a.key: m.effects(a.key) for a in new},
            task=options.task,
        )

    combo = best_combination(
        base,
        others,
        state,
        accept=accept,
        share_producers=options.share_producers,
        budget=options.budget,
        merger=options.merger,
        limits=options.limits,
    )
    merged = combo.merged
    if merged is None:  # only when idle and the plan itself is not valid from here
        merged = base[0]
    new = [a for a in seq if a.key in merged.actions and a.key not in progress.running]
    s_hat = progress.started_state
    if new:
        s_hat = _started_state(progress)
        for a in new:
            s_hat = s_hat.updated(merged.effects(a.key))
    keys = tuple(a.key for a in new)
    nxt = Progress(
        seq=seq,
        running=progress.running + keys,
        finished=progress.finished,
        started=progress.started + keys,
        started_state=s_hat,
        merged=merged,
    )
    return nxt, Step(
        started=keys, merged=merged, deferred=combo.deferred, merges=combo.merges, exhausted=combo.exhausted
    )


def complete(progress: Progress, keys: Iterable[ActionKey]) -> tuple[Progress, tuple[Effect, ...]]:
    """Step 11 after ``keys`` finished: (new progress, the effects their finishing predicts, in plan order)."""
    given = set(keys)
    done = [a.key for a in progress.seq if a.key in given]
    effects: list[Effect] = []
    for k in done:
        effects.extend(progress.merged.effects(k))
    nxt = Progress(
        seq=progress.seq,
        running=tuple(k for k in progress.running if k not in done),
        finished=progress.finished + tuple(done),
        started=progress.started,
        started_state=progress.started_state,
        merged=reduce(progress.merged, done),
    )
    return nxt, tuple(effects)


def fail(progress: Progress, keys: Iterable[ActionKey], state: State) -> Progress:
    """Step 11 after ``keys`` failed (use :func:`peisplan.planning.merge.dependent_actions` for a failed
    functionality): they are removed and count as not started; the others keep running."""
    failed = set(keys)
    running = tuple(k for k in progress.running if k not in failed)
    merged = reduce(progress.merged, failed)
    s_hat = state
    for k in running:
        s_hat = s_hat.updated(merged.effects(k))
    return Progress(
        seq=progress.seq,
        running=running,
        finished=progress.finished,
        started=tuple(k for k in progress.started if k not in failed),
        started_state=s_hat,
        merged=merged,
    )


# --------------------------------------------------------------------------- planning-time schedule


@dataclass(frozen=True)
class Phase:
    """From one event to the next finish: what runs, and the merged configuration running it."""

    start: float
    end: float
    running: tuple[ActionKey, ...]
    started: tuple[ActionKey, ...]
    finished: tuple[ActionKey, ...]
    configuration: Merged
    state: State  # the predicted state while the phase runs
    deferred: tuple[tuple[ActionKey, str], ...] = ()


@dataclass(frozen=True)
class Schedule:
    phases: tuple[Phase, ...]
    makespan: float
    sequential_makespan: float
    order: tuple[ActionKey, ...]  # keys in start order: the sequential linearisation
    intervals: tuple[tuple[ActionKey, float, float], ...]  # (key, start, end)
    complete: bool
    reason: str | None = None
    task_reached: bool | None = None
    final_state: State | None = None
    merges: int = 0
    exhausted: bool = False
    effects: dict[ActionKey, tuple[Effect, ...]] = field(default_factory=dict)  # predicted at its finish


def merged_schedule(
    actions: Iterable[PlanAction],
    state: State,
    *,
    task: Formula | None = None,
    share_producers: bool = True,
    max_alternatives: int | None = DEFAULT_MAX_ALTERNATIVES,
    budget: int = DEFAULT_COMBINATION_BUDGET,
    configure: Configure | None = None,
    durations: Mapping[ActionKey, float] | None = None,
    merger: Merger = merge,
    limits: Budget | None = None,
) -> Schedule:
    """Run the process of Section 6.5 on duration estimates (``durations`` overrides by key).

    ``budget`` is the merges per combination step; ``limits`` a planning
    :class:`~peisplan.planning.budget.Budget` (time, nodes) that bounds the whole schedule and raises
    :class:`~peisplan.planning.budget.BudgetExceeded` when spent.
    """
    options = Options(
        task=task,
        share_producers=share_producers,
        max_alternatives=max_alternatives,
        budget=budget,
        configure=configure,
        merger=merger,
        limits=limits,
    )
    estimates = dict(durations or {})
    progress = initial(actions, state)
    order_of = {a.key: i for i, a in enumerate(progress.seq)}
    dur = {a.key: float(estimates.get(a.key, a.duration)) for a in progress.seq}
    t, reason = 0.0, None
    starts: dict[ActionKey, float] = {}
    ends: dict[ActionKey, float] = {}
    phases: list[Phase] = []
    merges, exhausted = 0, False
    predicted: dict[ActionKey, tuple[Effect, ...]] = {}
    while True:
        progress, step = advance(progress, state, options)
        merges += step.merges
        exhausted = exhausted or step.exhausted
        if step.done:
            break
        if step.stuck:
            reason = step.stuck
            break
        for k in step.started:
            starts[k], ends[k] = t, t + dur[k]
        end = min(ends[k] for k in progress.running)
        done = sorted((k for k in progress.running if ends[k] <= end + EPS), key=order_of.__getitem__)
        phases.append(
            Phase(
                start=t,
                end=end,
                running=tuple(sorted(progress.running, key=order_of.__getitem__)),
                started=step.started,
                finished=tuple(done),
                configuration=step.merged,
                state=state,
                deferred=step.deferred,
            )
        )
        for k in done:
            predicted[k] = progress.merged.effects(k)
        progress, effects = complete(progress, done)
        state = resources_at_max(state.updated(effects))
        t = end
    complete_run = reason is None and len(progress.finished) == len(progress.seq)
    return Schedule(
        phases=tuple(phases),
        makespan=t,
        sequential_makespan=sum(dur.values()),
        order=progress.started,
        intervals=tuple((k, starts[k], ends[k]) for k in progress.started),
        complete=complete_run,
        reason=reason,
        task_reached=None if task is None else holds(task, {}, state),
        final_state=state,
        merges=merges,
        exhausted=exhausted,
        effects=predicted,
    )
