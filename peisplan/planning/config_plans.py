"""Configuration plans (Chapter 5): from a task to a sequence of configurations.

Pure: no I/O. The entry point is :func:`plan_task`; the three couplings of Section 5.3 are its
``mode``:

``loose`` (the default, Section 5.4 and Figure 5.2)
    1. the action planner (:mod:`peisplan.planning.action_planner`) gives its cheapest action plan;
    2. :func:`generate_configuration_plan` (Algorithm 5.2) turns it into a configuration plan or
       reports ``P_max``, the furthest action that had no configuration, and its position;
    A. that action is removed from the planner's transition graph *in the state it was planned
       in* (Section 5.4.4), and the loop goes back to 1 — until a configuration plan is found or
       the action planner has no plan left within its bound. By default (``removal=
       "configuration"``) the action is removed in every state that agrees with that one on all
       the facts configuration planning for it can read (:class:`ConfigurationReads`): they have
       no configuration either, so the loop need not try them one by one; ``removal="edge"``
       removes the one edge, as the thesis does.
``independent`` (Section 5.3.1)
    plans actions only; configurations are left to execution time, so every step carries
    ``configuration = None``.
``integrated`` (Section 5.3.2)
    one A* search over configuration plans: the configuration planner is called for every action
    the action planner considers (every applicable action of every expanded state), an action
    without configurations is no edge, and a successor state is the state after the
    configuration's postconditions. It returns a plan cheapest in action cost and, among those,
    in total configuration cost (lexicographic A*; the action planner's heuristic is admissible
    for the first component, zero for the second). Actions are applicable in the state the
    configurations predict. When functionalities' postconditions set predicates that action
    preconditions or the task read, the action-only relaxation is no bound there and the search
    runs without a heuristic (uniform cost), so this coupling stays optimal.

Algorithm 5.2 as implemented: for each action, in the predicted state ``s``, up to ``r``
configurations are generated in cost order (``r = None``: all of them, bounded by ``n`` =
``max_functionalities``; by default as many as needed, see Bounds below). A configuration for an
action carries the action's ground preconditions and results (LANGUAGE.md 9): its members may not
contradict the results (``fixed_post``), it must hold a terminating functionality, and the action's
own preconditions must hold in ``s`` (they do in the action planner's states; they are re-checked because configurations
may set more than the action predicts). The successor state applies the configuration's
postconditions — the action's results plus its members' — and then returns every resource to its
maximum (footnote 3: for every step after the first, ``AVAIL = MAX``). When the rest of the plan
fails after configuration ``c``, every configuration with the same postconditions as ``c`` is
dropped (REMOVE-CONFS-WITH-EQUAL-POSTCONDS: it would lead to the same state). Configurations are
generated once per (state, action) and kept; ``configurations_generated`` counts generations, not
re-uses.

Guarantees. Every returned plan is admissible step by step (Definition 5.2: each configuration is
information, causal and resource admissible in the state it will run in, resources at MAX after
the first step) and achieves the task in its final state (Theorem 5.7). Completeness up to the
bounds ``m`` (plan length) and ``n`` (functionalities per configuration) is Theorem 5.8: the
default loop is complete when ``r`` is unbounded (all, or as needed: the default) and
configurations set no state variable beyond
their action's results — then the state the action planner predicts is the state the
configurations run in, so removing an edge removes only plans without configurations. (The
thesis's algorithm has this limitation: when a configuration sets more than its action predicts,
two plans can reach the same planner state with different predicted states, and the removal made
for one loses the other; the reason then says so. ``tests/test_config_plans.py`` has such a case.)
Within these conditions the loop's plan is also a cheapest one (by action cost) among all
admissible configuration plans of at most ``m`` actions. With ``iterative_deepening`` the search does not
stop there: when the loop gives up, every action plan of at most ``m`` actions is tried with every
configuration of at most ``n`` functionalities, for ``m + n = 1, 2, …`` up to the bounds, which is
complete without that assumption.

Bounds. ``m`` (``max_length``) and ``n`` (``max_functionalities``) are None by default: no bound on
plan length or configuration size. What bounds a run is its :class:`~peisplan.planning.budget.Budget`
(``timeout`` seconds, ``max_nodes`` search nodes, or a ``budget`` shared by several runs), charged
inside every search: the action planner's A*, each configuration-planner call, the configurations
Algorithm 5.2 tries, the integrated A*. ``r`` (``configs_per_action``) is by default
:data:`AS_NEEDED`: the first :data:`DEFAULT_CONFIGS_PER_ACTION` (3) configurations of an action are
generated, as in the thesis's experiments (Section 5.4.3), and when Algorithm 5.2 has tried them
all without a plan, the next ones (twice as many each time) — so the configurations tried, in their
order, are those of ``r`` = all (Theorem 5.8's condition), while a plan whose first configurations
work generates no more than the thesis's three (the alternatives a step carries, which execution
falls back on, are the configurations generated for it). The integrated coupling, which needs every
edge up front, generates every configuration of each action it considers. When a run fails, the
reason names every bound that cut its search, and ``TaskResult.limits`` lists them (the first one
stopped it): a spent budget
(status ``timeout`` or ``bound_exhausted``, with the deepest plan length searched and the furthest
action reached), ``max_length`` (``bound_exhausted`` when no action plan fits), ``r`` when a
generation stopped at ``r`` configurations with more possible, ``n`` when it pruned larger ones.
Without a length bound, an action planner that finds no plan has searched every reachable state,
so the status is ``unsolvable``.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable, Hashable, Iterable, Iterator, Sequence
from dataclasses import replace
from enum import StrEnum
from typing import Final, Literal, Protocol, TypeAlias, TypeVar, cast

from ..lang.formulas import Formula, Precondition, holds
from ..lang.model import FALSE_VALUES, ActionOp, Domain, Effect, State
from ..lang.terms import Term, term_str
from .action_planner import (
    DEFAULT_MAX_LENGTH,
    ActionPlanner,
    ActionPlannerProtocol,
    PlannerCounters,
    PlannerStats,
    check_bounds,
)
from .actions import (
    UNIVERSE,
    GroundAction,
    Successors,
    advance,
    dynamic_predicates,
    has_compound_terms,
    precondition_reads,
    state_key,
)
from .budget import Budget, BudgetExceeded, PlanningTimeout
from .config_planner import SearchStats, plan_configurations
from .configuration import Configuration
from .heuristics import DEFAULT_HEURISTIC, make_heuristic
from .heuristics.blind import Blind
from .results import TASK_FAILS, Failure, FailureKind, Limit, Status, Step, TaskResult, TaskStats
from .search import INF, Lexicographic, astar

_Edge: TypeAlias = tuple[GroundAction, Configuration, tuple[Configuration, ...]]
"""An edge of the integrated search: the action, the configuration taken, and all generated for it."""


class Mode(StrEnum):
    """The coupling of action and configuration planning (Section 5.3)."""

    LOOSE = "loose"
    INDEPENDENT = "independent"
    INTEGRATED = "integrated"


class Removal(StrEnum):
    """What step A of the loop removes when an action has no configuration."""

    EDGE = "edge"  # that action in that state (Section 5.4.4)
    CONFIGURATION = "configuration"  # that action in every state configuration planning cannot tell apart


MODES = tuple(m.value for m in Mode)
#: ``r`` of Algorithm 5.2 by default: as many configurations as the plan needs (see the module docstring).
AS_NEEDED: Final = "as-needed"
#: The configurations generated for an action at first (the thesis's experiments generate a few), and
#: the alternatives execution falls back on.
DEFAULT_CONFIGS_PER_ACTION = 3
#: Kept for importers; iterative deepening no longer stops at a default n (it stops where configurations
#: stop growing, or when the budget is spent).
DEFAULT_DEEPENING_FUNCTIONALITIES = 12

ConfigsPerAction: TypeAlias = int | Literal["as-needed"] | None
"""``r`` of Algorithm 5.2: a number, None (every configuration) or :data:`AS_NEEDED`."""

_Default: TypeAlias = Literal["default"]
"""The ``r`` of a call that takes the generator's own."""

Generation: TypeAlias = tuple[tuple[Configuration, ...], str | None]
"""What GENERATE-CONFIGURATIONS gives: the configurations (cost order), and why there are none."""

_GenerationKey: TypeAlias = tuple[Hashable, GroundAction, int | None, int | None]  # (state key, action, n, r)
_EveryKey: TypeAlias = tuple[Hashable, GroundAction, int | None]  # (state key, action, n)

_E = TypeVar("_E", bound=StrEnum)

StepsOrFailure: TypeAlias = tuple[tuple[Step, ...] | None, "Failure | None"]
"""Algorithm 5.2's answer: ``(steps, None)``, or ``(None, P_max)`` (``(None, None)``: the task fails
where no action is left to blame, which only an empty action plan whose task does not hold gives)."""


class _More(Protocol):
    """:meth:`ConfigurationGenerator.more`: the configurations after the first ``have``."""

    def __call__(
        self, action: GroundAction, state: State, have: int, *, max_functionalities: int | None = None
    ) -> tuple[Configuration, ...]: ...


class GeneratorFactory(Protocol):
    """Builds the configuration generator of a run (:class:`ConfigurationGenerator` is one)."""

    def __call__(
        self, domain: Domain, *, r: ConfigsPerAction, max_functionalities: int | None, stats: TaskStats, budget: Budget
    ) -> ConfigurationGenerator: ...


class ActionPlannerFactory(Protocol):
    """Builds the action planner of a run (:class:`~peisplan.planning.action_planner.ActionPlanner` is one)."""

    def __call__(
        self, domain: Domain, state: State, task: Formula, *, max_length: int | None, heuristic: str, deadline: Budget
    ) -> ActionPlannerProtocol: ...


# --------------------------------------------------------------------------- configurations per action

_Counts: TypeAlias = tuple[int, ...]
"""What one generation adds to the :class:`TaskStats` counters named in :data:`_COUNTED`."""
_COUNTED: Final = (
    "configuration_calls",
    "configuration_expansions",
    "configurations_generated",
    "configurations_cut",
    "functionalities_pruned",
    "expansions_pruned",
    "diverging_configurations",
)
#: The counters of work a recalled generation did not do again: added to their ``_saved`` counterparts.
_SAVED: Final = {
    "configuration_calls": "configuration_calls_saved",
    "configuration_expansions": "configuration_expansions_saved",
}


class GenerationMemory:
    """Generations kept across the planning runs of one domain (execution's plan and re-plans).

    GENERATE-CONFIGURATIONS(a, s, n, r) is a function of the domain and of its arguments — the
    state with every fact, failure markers included, so an instance excluded in a state gives that
    state another key — so a run may take a generation an earlier run made instead of calling the
    configuration planner again: the same configurations in the same order. The counters the
    generation added to the earlier run's statistics come with it and are added to the later
    run's (a failed run's reason reads them), so the later run's result is exactly the one it would
    have computed; only the work counters are lower: ``configuration_calls`` by
    ``configuration_calls_saved``, ``configuration_expansions`` by ``configuration_expansions_saved``. A
    generation stopped by the budget is not kept. A :class:`ConfigurationGenerator` given a memory
    looks there before it calls the configuration planner, and keeps what it computes there.
    """

    def __init__(self, domain: Domain) -> None:
        self.domain = domain
        self._made: dict[_GenerationKey, tuple[Generation, bool, bool, _Counts]] = {}
        # (state key, action, n, r) -> (generation, pruned by n, complete, counters)
        self._every: dict[_EveryKey, _GenerationKey] = {}  # the complete generations, by (state key, action, n)

    def __len__(self) -> int:
        return len(self._made)

    def recall(self, ck: _GenerationKey) -> tuple[Generation, bool, bool, _Counts] | None:
        """What generating ``ck`` gives, if an earlier run generated it — or generated every
        configuration there is for that action and state, fewer than both its ``r`` and ``ck``'s
        (then neither search was cut by its ``r``: they are the same search, with the same counters)."""
        made = self._made.get(ck)
        if made is not None:
            return made
        sk, action, n, r = ck
        every = self._every.get((sk, action, n))
        if every is None:
            return None
        made = self._made[every]
        found = len(made[0][0])
        if (r is None or found < r) and (every[3] is None or found < every[3]):
            return made
        return None

    def keep(self, ck: _GenerationKey, generation: Generation, pruned: bool, complete: bool, counts: _Counts) -> None:
        self._made[ck] = (generation, pruned, complete, counts)
        if complete:
            key = (ck[0], ck[1], ck[2])
            prev = self._every.get(key)
            if prev is None or (prev[3] is not None and (ck[3] is None or ck[3] > prev[3])):
                self._every[key] = ck  # the one asked for the most: the widest recall


class ConfigurationGenerator:
    """GENERATE-CONFIGURATIONS(a, s, D, r): cached, counted calls of the configuration planner.

    ``r`` is a number, None (every configuration) or :data:`AS_NEEDED` (the default): the first
    :data:`DEFAULT_CONFIGS_PER_ACTION` configurations, and :meth:`more` when Algorithm 5.2 has
    tried them all. ``budget`` (a :class:`~peisplan.planning.budget.Budget`) bounds every call;
    ``deadline`` (a ``time.monotonic()`` time) is the older way to give a time limit. ``pruned`` is
    set when a call (or the cached call it re-uses) had partial configurations pruned by the
    functionality bound. ``memory`` (a :class:`GenerationMemory` of the same domain) keeps
    generations across runs.
    """

    def __init__(
        self,
        domain: Domain,
        *,
        r: ConfigsPerAction = AS_NEEDED,
        max_functionalities: int | None = None,
        stats: TaskStats | None = None,
        deadline: float | None = None,
        budget: Budget | None = None,
        memory: GenerationMemory | None = None,
    ) -> None:
        if memory is not None and memory.domain is not domain:
            raise ValueError("a generation memory serves the runs of one domain")
        self.domain = domain
        self.memory = memory
        self.r = r
        self.max_functionalities = max_functionalities
        self.stats = stats if stats is not None else TaskStats()
        self.budget = budget if budget is not None else Budget.of(deadline)
        self.pruned = False
        self._cache: dict[_GenerationKey, Generation] = {}
        self._pruned: set[_GenerationKey] = set()  # cache keys of the calls the functionality bound pruned
        self._every: dict[_EveryKey, Generation] = {}  # (state key, action, n) -> every configuration there is

    def __call__(
        self,
        action: GroundAction,
        state: State,
        *,
        key: Hashable | None = None,
        max_functionalities: int | None = None,
        r: ConfigsPerAction | _Default = "default",
    ) -> Generation:
        """``(configurations, reason)``; reason says why there are none."""
        n = self.max_functionalities if max_functionalities is None else max_functionalities
        r = self.r if r == "default" else r
        fixed = r is not None and r != AS_NEEDED  # a bound the user gave
        if r == AS_NEEDED:
            r = DEFAULT_CONFIGS_PER_ACTION
        sk = key if key is not None else state_key(state)
        ck = (sk, action, n, r)
        hit = self._cache.get(ck)
        if hit is None:
            every = self._every.get((sk, action, n))
            if every is not None and (r is None or len(every[0]) < r):
                hit = every  # fewer than asked exist: all of them
        if hit is not None:
            self.stats.configuration_reuses += 1
            if ck in self._pruned:
                self.pruned = True
            return hit
        self.budget.check()
        recalled = self.memory.recall(ck) if self.memory is not None else None
        if recalled is not None:
            out, pruned, complete, counts = recalled
            for name, added in zip(_COUNTED, counts):
                if name != "configurations_cut":
                    name = _SAVED.get(name, name)
                    setattr(self.stats, name, getattr(self.stats, name) + added)
            self.stats.configurations_cut += fixed and not complete  # as _generate counts it, for this r
        else:
            out, pruned, complete = self._generate(ck, action, state, fixed)
        if pruned:
            self.pruned = True
            self._pruned.add(ck)
        if complete:
            self._every[(sk, action, n)] = out
        self._cache[ck] = out
        return out

    def _generate(
        self, ck: _GenerationKey, action: GroundAction, state: State, fixed: bool
    ) -> tuple[Generation, bool, bool]:
        """Call the configuration planner for ``ck = (state key, action, n, r)``: ``(generation, pruned
        by n, complete)``, counted in ``stats`` (and kept in the memory, if any)."""
        n, r = ck[2], ck[3]
        before = tuple(getattr(self.stats, name) for name in _COUNTED)
        pruned, complete = False, True
        out: Generation
        if not action.execute:
            out = ((), "the action has no :execute goal, so no configuration can perform it")
        elif not action.holds_in(state):
            out = ((), "its preconditions do not hold in the state the configuration plan predicts")
        else:
            self.stats.configuration_calls += 1
            s = SearchStats()
            configs = tuple(
                plan_configurations(
                    self.domain,
                    state,
                    list(action.execute),
                    top=r,
                    max_functionalities=n,
                    require_terminating=True,
                    fixed_post=dict(action.effects),
                    stats=s,
                    budget=self.budget,
                )
            )
            self.stats.configurations_generated += len(configs)
            self.stats.configuration_expansions += s.expanded
            complete = not s.stopped_at_top
            self.stats.configurations_cut += fixed and not complete
            pruned = bool(s.pruned_functionalities)
            self.stats.functionalities_pruned += pruned
            self.stats.expansions_pruned += bool(s.pruned_expansions)
            predicted = state.updated(action.effects)
            self.stats.diverging_configurations += sum(
                any(not _same_value(predicted.value(k), v) for k, v in c.postconditions) for c in configs
            )
            configs = tuple(
                replace(c, extra_preconditions=action.preconditions, extra_postconditions=tuple(action.effects))
                for c in configs
            )
            goal = " ".join(term_str(g) for g in action.execute)
            out = (configs, None if configs else f"no admissible configuration for {goal}: {s.reason}")
        if self.memory is not None:
            counts = cast(_Counts, tuple(getattr(self.stats, name) - b for name, b in zip(_COUNTED, before)))
            self.memory.keep(ck, out, pruned, complete, counts)
        return out, pruned, complete

    def more(
        self,
        action: GroundAction,
        state: State,
        have: int,
        *,
        key: Hashable | None = None,
        max_functionalities: int | None = None,
    ) -> tuple[Configuration, ...]:
        """With ``r`` as needed: the configurations after the first ``have`` (cost order), generating
        twice as many (the configuration planner's order does not depend on how many it is asked
        for); () when there are no more, or when ``r`` is fixed."""
        if self.r != AS_NEEDED:
            return ()
        n = self.max_functionalities if max_functionalities is None else max_functionalities
        every = self._every.get((key if key is not None else state_key(state), action, n))
        if every is not None:
            return every[0][have:]
        configs, _ = self(
            action, state, key=key, max_functionalities=max_functionalities, r=max(2 * have, DEFAULT_CONFIGS_PER_ACTION)
        )
        return configs[have:]


def _same_value(actual: Term | None, value: Term) -> bool:
    if value in FALSE_VALUES:
        return actual is None or actual in FALSE_VALUES
    return actual == value


def _posts(c: Configuration) -> frozenset[Effect]:
    return frozenset(c.postconditions)


# --------------------------------------------------------------------------- Algorithm 5.2


def generate_configuration_plan(
    actions: Iterable[GroundAction],
    state: State,
    task: Formula,
    generate: ConfigurationGenerator,
    *,
    max_functionalities: int | None = None,
    r: ConfigsPerAction | _Default = "default",
    budget: Budget | None = None,
) -> StepsOrFailure:
    """Algorithm 5.2 on an action plan: ``(steps, None)`` on success, ``(None, Failure)`` otherwise
    (``(None, None)`` when ``actions`` is empty and the task does not hold in ``state``).

    ``generate`` is a :class:`ConfigurationGenerator`; ``state`` is the initial state ``s_0``.
    ``budget`` is charged one node per configuration tried (the backtracking of lines 15-25 can
    try many configurations without generating new ones). When the generator has ``more`` (``r``
    as needed), an action whose configurations all failed asks it for the next ones: the
    configurations tried, and their order, are those of ``r`` = all.
    """
    plan = tuple(actions)
    more: _More | None = getattr(generate, "more", None) if r == "default" else None

    def gcp(i: int, s: State) -> StepsOrFailure:
        if i == len(plan):
            return (() if holds(task, {}, s) else None), None
        a = plan[i]
        pmax = Failure(
            a,
            i + 1,
            TASK_FAILS + " in the state the configurations' postconditions predict",
            plan,
            s,
            FailureKind.TASK_FAILS,
        )
        if budget is not None:
            budget.doing = (
                "generating configurations for",
                a,
                "at position",
                i + 1,
                "of a plan of",
                len(plan),
                "actions",
            )
        configs, reason = generate(a, s, max_functionalities=max_functionalities, r=r)
        if not configs:
            assert reason is not None, "a generator says why there are no configurations"
            return None, Failure(a, i + 1, reason, plan, s)
        generated, pending = list(configs), list(configs)
        failed: set[frozenset[Effect]] = set()
        while pending:
            if budget is not None:
                budget.spend(1)
            c = pending.pop(0)
            rest, failure = gcp(i + 1, advance(s, c.postconditions))
            if rest is not None:
                alternatives = tuple(x for x in generated if x is not c)
                return (Step(a, c, alternatives, s),) + rest, None
            failed.add(_posts(c))
            pending = [x for x in pending if _posts(x) != _posts(c)]
            if failure is not None and failure.position > pmax.position:
                pmax = failure
            if not pending and more is not None:  # r as needed: the next configurations, if any
                extra = more(a, s, len(generated), max_functionalities=max_functionalities)
                generated += extra
                pending = [x for x in extra if _posts(x) not in failed]
        return None, pmax

    return gcp(0, state)


# --------------------------------------------------------------------------- the couplings


def plan_task(
    domain: Domain,
    state: State,
    task: Formula,
    *,
    mode: Mode | str = Mode.LOOSE,
    configs_per_action: ConfigsPerAction = AS_NEEDED,
    max_length: int | None = DEFAULT_MAX_LENGTH,
    max_functionalities: int | None = None,
    iterative_deepening: bool = False,
    timeout: float | None = None,
    heuristic: str = DEFAULT_HEURISTIC,
    removal: Removal | str = Removal.CONFIGURATION,
    generator: GeneratorFactory | None = None,
    edge_only: Callable[[State], bool] | None = None,
    action_planner: ActionPlannerFactory | None = None,
    max_nodes: int | None = None,
    budget: Budget | None = None,
) -> TaskResult:
    """A configuration plan for ``task`` (a formula) from ``state`` (Figure 5.2 and Section 5.3).

    ``configs_per_action`` is ``r``: a number, None (all, bounded by ``max_functionalities``) or
    :data:`AS_NEEDED` (the default: a few at first, more when Algorithm 5.2 needs them; every one
    in the integrated coupling), bounded by the budget. ``removal`` is
    what step A of the loop removes when an action has no configuration: ``"edge"`` — that action
    in that state only (Section 5.4.4); ``"configuration"`` (default) — that action in every state
    that agrees with it on everything configuration planning for it reads (see
    :class:`ConfigurationReads`), which removes only edges that would fail the same way.
    ``heuristic`` names a registered heuristic (:mod:`peisplan.planning.heuristics`).

    The run is bounded by ``timeout`` seconds and ``max_nodes`` search nodes (None: no limit), or
    by ``budget``, a :class:`~peisplan.planning.budget.Budget` shared with other runs (then
    ``timeout`` and ``max_nodes`` are ignored); ``max_length`` (None: none) bounds plan length.

    ``action_planner`` is the factory of the action planner the loop calls (loose and independent
    modes; default :class:`peisplan.planning.action_planner.ActionPlanner`), called as
    ``action_planner(domain, state, task, max_length=…, heuristic=…, deadline=…)`` (``deadline`` is
    the run's budget); what it must provide is
    :class:`peisplan.planning.action_planner.ActionPlannerProtocol`. The integrated coupling
    searches configuration plans itself and takes none.

    Execution plugs in two hooks: ``generator`` builds the configuration generator (default
    :class:`ConfigurationGenerator`, called with the same keywords), and ``edge_only(state)`` says
    that a failure in ``state`` is particular to it (an instance excluded there), so only that edge
    is removed.
    """
    mode, removal = _option(Mode, mode, "mode"), _option(Removal, removal, "removal")
    if action_planner is not None and mode is Mode.INTEGRATED:
        raise ValueError(
            "the integrated coupling searches configuration plans itself: an action planner plugs "
            "into the loose and independent couplings"
        )
    start = time.monotonic()
    if budget is None:
        budget = Budget(timeout, max_nodes, start=start)
    spent_before = budget.nodes
    stats = TaskStats()
    result = TaskResult(task=task, mode=mode, steps=(), cost=None, stats=stats)
    planner_stats: PlannerCounters | None = None
    bounds = _Bounds(configs_per_action, max_length, max_functionalities)
    try:
        generate = (generator or ConfigurationGenerator)(
            domain, r=configs_per_action, max_functionalities=max_functionalities, stats=stats, budget=budget
        )
        if mode is Mode.INTEGRATED:
            planner_stats = PlannerStats()
            _integrated(domain, state, generate, result, max_length, heuristic, budget, planner_stats)
        else:
            planner = (action_planner or ActionPlanner)(
                domain, state, task, max_length=max_length, heuristic=heuristic, deadline=budget
            )
            planner_stats = planner.stats
            if mode is Mode.INDEPENDENT:
                _independent(planner, result, max_length)
            else:
                reads = ConfigurationReads(domain, state) if removal is Removal.CONFIGURATION else None
                _loose(planner, generate, result, max_length, reads, edge_only, budget)
                if not result.ok and iterative_deepening:
                    _deepening(planner, generate, result, max_length, max_functionalities, budget)
                elif not result.ok and stats.diverging_configurations and result.failures:
                    assert result.reason is not None, "a failed run has a reason"
                    result.reason += (
                        "; note: some configurations set state variables their actions do not "
                        "predict, so removing an action in the planner's state may have lost a plan "
                        "(--iterative-deepening searches without that assumption)"
                    )
        if not result.ok:
            bounds.name_cuts(result)
    except BudgetExceeded as exc:
        bounds.stopped(result, exc, planner_stats)
    if planner_stats is not None:
        stats.planner = planner_stats.as_dict()
    stats.nodes = budget.nodes - spent_before
    stats.seconds = time.monotonic() - start
    return result


class _Bounds:
    """The bounds of one run, and the words a failed run's reason uses for the ones that cut it."""

    def __init__(self, r: ConfigsPerAction, max_length: int | None, max_functionalities: int | None) -> None:
        self.r, self.max_length, self.n = r, max_length, max_functionalities

    def cuts(self, result: TaskResult) -> tuple[list[Limit], list[str]]:
        """The bounds (other than the budget) that cut the search, and a clause for each."""
        st = result.stats
        limits: list[Limit] = []
        notes: list[str] = []
        if self.max_length is not None and result.status in (Status.BOUND_EXHAUSTED, Status.NO_CONFIGURATION):
            limits.append(Limit("max_length", self.max_length))
        if st.configurations_cut and self.r is not None:
            limits.append(Limit("configs_per_action", self.r))
            notes.append(
                f"the bound of {self.r} configuration(s) per action (--configs-per-action {self.r}) "
                f"stopped {st.configurations_cut} generation(s) with more configurations possible "
                "(--configs-per-action all generates every one)"
            )
        if st.functionalities_pruned and self.n is not None:
            limits.append(Limit("max_functionalities", self.n))
            notes.append(
                f"the bound of {self.n} functionalities per configuration (--max-functionalities {self.n}) "
                f"pruned partial configurations in {st.functionalities_pruned} generation(s)"
            )
        return limits, notes

    def name_cuts(self, result: TaskResult) -> None:
        """A failed run: name the bounds that cut its search in its reason and its ``limits``."""
        if result.status not in (Status.BOUND_EXHAUSTED, Status.NO_CONFIGURATION):
            return
        limits, notes = self.cuts(result)
        result.limits = tuple(limits)
        if notes:
            result.reason = f"{result.reason}; " + "; ".join(notes)

    def stopped(self, result: TaskResult, exc: BudgetExceeded, planner_stats: PlannerCounters | None) -> None:
        """The budget stopped the run: say which limit, what the run was doing and how far it got."""
        parts = [str(exc)]
        deepest = getattr(planner_stats, "deepest", None) if planner_stats is not None else None
        if deepest is not None:
            expanded = getattr(planner_stats, "expanded", 0)
            parts.append(
                f"the action planner had searched plans of up to {deepest} action(s) ({expanded} state(s) expanded)"
            )
        if result.stats.deepening is not None:
            d = result.stats.deepening
            parts.append(
                f"iterative deepening had reached m = {d['m']} action(s), n = {d['n']} functionalities "
                f"({d['action_plans']} action plan(s) tried)"
            )
        if result.failures:
            furthest = max(result.failures, key=lambda f: f.position)
            parts.append(
                f"the furthest action the configuration plans reached: {furthest.action} at position "
                f"{furthest.position} of {len(furthest.plan)}"
            )
            parts.append(f"the last failure: {result.failures[-1].describe()}")
        limits, notes = self.cuts(result)
        status = Status.TIMEOUT if isinstance(exc, PlanningTimeout) else Status.BOUND_EXHAUSTED
        result.fail(status, "; ".join(parts + notes), [Limit(exc.limit, exc.value)] + limits)


def _option(kind: type[_E], value: _E | str, what: str) -> _E:
    try:
        return kind(value)
    except ValueError:
        raise ValueError(f"unknown {what} {value!r}") from None


class ConfigurationReads:
    """The dynamic predicates configuration planning for an action can read.

    GENERATE-CONFIGURATIONS(a, s) depends on ``s`` only through the facts of the predicates that
    the preconditions of the methods and functionalities reachable from ``a``'s ``:execute``
    goals read, the action's own preconditions, ``cost`` and ``re`` — and of those only the ones
    some action writes (plus ``re``, which footnote 3 rewrites) differ between states — and, when
    a precondition may enumerate the universe of terms (a negation or equality over unbound
    variables, ``forall``), on the universe. So when ``a`` has no configuration in ``s``, it has
    none in any state with the same facts of these predicates (and the same universe). None when
    an equality could read a state variable through a variable bound to a compound term.
    """

    def __init__(self, domain: Domain, state: State) -> None:
        self.domain = domain
        self.written: set[str] = dynamic_predicates(domain)
        self.compound: bool = has_compound_terms(domain, state)
        self._cache: dict[tuple[Precondition, tuple[str, ...]], tuple[str, ...] | None] = {}

    def __call__(self, action: GroundAction) -> tuple[str, ...] | None:
        key = (_operator(action).precond, tuple(g[0] for g in action.execute))  # all that _compute reads of it
        if key not in self._cache:
            self._cache[key] = self._compute(action)
        return self._cache[key]

    def _compute(self, action: GroundAction) -> tuple[str, ...] | None:
        preds = {"cost", "re", "funct", "failed"}
        todo: list[str] = [g[0] for g in action.execute]
        seen: set[str] = set()
        preconds = [_operator(action).precond]
        while todo:
            name = todo.pop()
            if name in seen:
                continue
            seen.add(name)
            if name in self.domain.functionalities:
                preconds.append(self.domain.functionalities[name].precond)
            for m in self.domain.methods.get(name, ()):
                preconds.append(m.precond)
                todo.extend(t[0] for _, t in m.body)
        universe = False
        for pre in preconds:
            read, var_operand, whole = precondition_reads(pre)
            if var_operand and self.compound:
                return None
            universe |= whole
            preds |= read
        return tuple(sorted(preds & self.written)) + ((UNIVERSE,) if universe else ())


def _operator(action: GroundAction) -> ActionOp:
    """The operator a ground action was made from (:func:`~peisplan.planning.actions.ground_action` always sets it;
    ``GroundAction.op`` is declared ``object`` in :mod:`peisplan.planning.actions`)."""
    return cast(ActionOp, action.op)


def _no_plan(
    unreachable: bool, max_length: int | None, failures: Sequence[Failure], states: int | None = None
) -> tuple[Status, str]:
    """``(status, reason)`` when the action planner has no (more) plans."""
    if unreachable:
        return Status.UNSOLVABLE, (
            "the task is unreachable: no sequence of actions can make it true, even ignoring what actions undo"
        )
    within = "" if max_length is None else f" of at most {max_length} actions"
    if not failures:
        if max_length is None:
            searched = f" (the action planner searched all {states} reachable states)" if states else ""
            return Status.UNSOLVABLE, f"no sequence of actions achieves the task{searched}"
        return Status.BOUND_EXHAUSTED, (
            f"no action plan{within} achieves the task (--max-length {max_length}; "
            f"without it the search is bounded by time and nodes only)"
        )
    return Status.NO_CONFIGURATION, (
        f"no configuration plan: {len(failures)} action plan(s) had an action without configurations and the "
        f"action planner has no other plan{within}; the last failure: {failures[-1].describe()}"
    )


def _states(planner: object) -> int | None:
    states = getattr(getattr(planner, "stats", None), "states", None)
    return states if isinstance(states, int) else None


def _found(planner: ActionPlannerProtocol) -> Status:
    return Status.OPTIMAL if planner.optimal else Status.SOLVED


def _independent(planner: ActionPlannerProtocol, result: TaskResult, max_length: int | None) -> None:
    plan = planner.plan()
    result.stats.action_plans = int(plan is not None)
    if plan is None:
        result.fail(*_no_plan(planner.unreachable, max_length, [], _states(planner)))
        return
    result.succeed((Step(a, None, (), s) for a, s in zip(plan.actions, plan.states)), plan.cost, _found(planner))


def _loose(
    planner: ActionPlannerProtocol,
    generate: ConfigurationGenerator,
    result: TaskResult,
    max_length: int | None,
    reads: ConfigurationReads | None = None,
    edge_only: Callable[[State], bool] | None = None,
    budget: Budget | None = None,
) -> None:
    """The loop of Figure 5.2 (steps 1, 2, A)."""
    while True:
        plan = planner.plan()
        if plan is None:
            result.fail(*_no_plan(planner.unreachable, max_length, result.failures, _states(planner)))
            return
        result.stats.action_plans += 1
        steps, failure = generate_configuration_plan(plan.actions, plan.states[0], result.task, generate, budget=budget)
        if steps is not None:
            result.succeed(steps, plan.cost, _found(planner))
            return
        assert failure is not None, "a plan the action planner returns reaches the task, so it is not empty"
        result.failures.append(failure)
        k = failure.position - 1
        s, a = plan.states[k], plan.actions[k]
        if (
            reads is not None
            and failure.state is not None
            and failure.kind is FailureKind.NO_CONFIGURATION
            and state_key(failure.state) == state_key(s)
            and not (edge_only and edge_only(s))
        ):
            planner.remove_where(s, a, reads(a))
        else:
            planner.remove(s, a)


def _deepening(
    planner: ActionPlannerProtocol,
    generate: ConfigurationGenerator,
    result: TaskResult,
    max_length: int | None,
    max_functionalities: int | None,
    budget: Budget | None = None,
) -> None:
    """Theorem 5.8: every plan of at most m actions with configurations of at most n functionalities,
    for m + n = 1, 2, … (all configurations per action, no edge removal).

    Without a bound on n, a plan length m is not tried with more functionalities once a round with
    m actions saw no configuration pruned by size (larger bounds give the same configurations);
    without a bound on m the deepening ends with a plan or when the budget is spent.
    """
    if not hasattr(planner, "iter_plans"):
        raise ValueError("iterative deepening needs an action planner that enumerates plans (iter_plans)")
    m_max = INF if max_length is None else max_length
    n_max = INF if max_functionalities is None else max_functionalities
    saturated: dict[int, float] = {}  # m -> the n beyond which configurations do not grow
    tracks = max_functionalities is None and hasattr(generate, "pruned")
    tried, m_hi, n_hi = 0, 0, 0
    for total in itertools.count(1):
        if total > m_max + n_max:
            break
        rounds = 0
        for m in range(int(max(0, total - n_max)), int(min(m_max, total - 1)) + 1):
            n = total - m
            if n > saturated.get(m, INF):
                continue
            rounds += 1
            m_hi, n_hi = max(m_hi, m), max(n_hi, n)
            result.stats.deepening = {"m": m, "n": n, "action_plans": tried}
            if tracks:
                generate.pruned = False
            for plan in planner.iter_plans(m):
                tried += 1
                result.stats.action_plans += 1
                result.stats.deepening["action_plans"] = tried
                steps, failure = generate_configuration_plan(
                    plan.actions, plan.states[0], result.task, generate, max_functionalities=n, r=None, budget=budget
                )
                if steps is not None:
                    result.succeed(steps, plan.cost, _found(planner))
                    return
            if tracks and not generate.pruned:
                saturated[m] = n
        if rounds == 0:
            break  # every m up to the bound is saturated: nothing more to try
    m_text = "any number of" if max_length is None else f"at most {max_length}"
    n_text = (
        f"{max_functionalities} functionalities per configuration"
        if max_functionalities is not None
        else f"configurations of any size (none has more than {max(saturated.values(), default=0)} functionalities)"
    )
    result.stats.deepening = {"m": m_hi, "n": n_hi, "action_plans": tried}
    result.reason = (
        f"{result.reason}; iterative deepening found no configuration plan with {m_text} actions and {n_text}"
    )


def _configurations_write_what_actions_read(domain: Domain, task: Formula) -> bool:
    """Do functionality postconditions set predicates that action preconditions or the task read?"""
    written = {k[0] for op in domain.functionalities.values() for k, _ in op.postcond}
    if not written:
        return False
    read = set(precondition_reads((task,))[0])
    for alts in domain.actions.values():
        for op in alts:
            read |= precondition_reads(op.precond)[0]
    return bool(written & read)


def _integrated(
    domain: Domain,
    state: State,
    generate: ConfigurationGenerator,
    result: TaskResult,
    max_length: int | None,
    heuristic: str,
    budget: Budget,
    stats: PlannerStats,
) -> None:
    """Section 5.3.2: A* directly over configuration plans, lexicographic in (action cost, configuration
    cost); ``stats`` are the search's :class:`PlannerStats`."""
    check_bounds(domain, max_length)
    task = result.task
    h_actions = make_heuristic(heuristic, domain, state, task)
    h = h_actions
    if _configurations_write_what_actions_read(domain, task):
        h = Blind(domain, state, task)  # the action-only relaxation would not be a bound
    successors_of = Successors(domain, state)
    root: Hashable = state_key(state)
    h0 = h(state)
    nodes: dict[Hashable, tuple[State, float, bool]] = {root: (state, h0, holds(task, {}, state))}
    stats.states, stats.heuristic_evaluations = 1, 1
    if h0 == INF:
        result.fail(*_no_plan(True, max_length, []))
        return
    first_without: list[tuple[GroundAction, str | None]] = []  # an action without configurations, and why

    r: None | _Default = None if getattr(generate, "r", None) == AS_NEEDED else "default"  # as needed: every one

    def successors(key: Hashable) -> Iterator[tuple[_Edge, Hashable, Lexicographic, Lexicographic]]:
        s = nodes[key][0]
        for a in successors_of(domain, s, key):
            budget.doing = ("searching configuration plans (integrated), generating configurations for", a)
            configs, reason = generate(a, s, key=key, r=r)
            if not configs:
                if not first_without:
                    first_without.append((a, reason))
                continue
            seen: set[frozenset[Effect]] = set()
            for c in configs:
                posts = _posts(c)
                if posts in seen:
                    continue
                seen.add(posts)
                succ = advance(s, c.postconditions)
                skey = state_key(succ)
                if skey == key:
                    continue
                if skey not in nodes:
                    nodes[skey] = (succ, h(succ), holds(task, {}, succ))
                    stats.heuristic_evaluations += 1
                sh = nodes[skey][1]
                if sh != INF:
                    yield (a, c, configs), skey, Lexicographic((a.cost, c.cost)), Lexicographic((sh, 0))

    def is_goal(key: Hashable) -> bool:
        stats.states = len(nodes)  # the states known when the last one was taken
        return nodes[key][2]

    found = next(
        astar(
            root,
            Lexicographic((h0, 0)),
            successors,
            is_goal,
            max_depth=max_length,
            zero=Lexicographic((0, 0)),
            budget=budget,
            counts=stats,
        ),
        None,
    )
    if found is not None:
        stats.expanded += 1  # the goal state, taken from the queue
        steps = [
            Step(a, c, tuple(x for x in configs if x is not c), nodes[k][0])
            for k, (a, c, configs) in zip(found.keys, found.labels)
        ]
        result.succeed(steps, found.cost[0], Status.OPTIMAL if h.admissible else Status.SOLVED)
        result.stats.action_plans = 1
        return
    result.stats.action_plans = 0
    if not first_without:
        result.fail(*_no_plan(h_actions(state) == INF, max_length, [], len(nodes)))
    else:
        a, reason = first_without[0]
        within = "" if max_length is None else f" of at most {max_length} actions"
        result.fail(
            Status.NO_CONFIGURATION,
            f"no configuration plan{within} achieves the task (the integrated "
            f"search dropped every action without configurations, e.g. {a}: {reason})",
        )
