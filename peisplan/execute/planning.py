"""Planning during execution, with the memory of what failed where (Sections 5.5 and 7.4.4).

A functionality that failed on its own (a tracker that lost its target, an object-tracker in the
dark) is excluded when configurations are generated *in the state it failed in*, and only there:
"the object-tracking functionality is not excluded ... since the state it failed in is different
from the state it is now considered for" (Experiment 6). A failure tuple set by the operator is
different: it stays in the acquired state as ``(failed R ID)`` (Experiment 5). The loosely coupled
loop of Figure 5.2 is run here with a configuration generator that applies those exclusions.

Every planning call here — a plan, a re-plan, the configurations of one action or goal — is
bounded by :class:`PlanningLimits` (``peisplan execute --timeout S --max-nodes N``): each call gets
a fresh :class:`~peisplan.planning.budget.Budget` of its own.

Incremental re-planning (issue 15): the calls of one run share a :class:`PlanningMemory`, and each
reuses what an earlier one computed where the state change allows it, so that it returns exactly
what the call would return from scratch:

* inside one plan or re-plan, each search of the loop of Figure 5.2 after a removal resumes the
  previous one (:class:`~peisplan.planning.action_planner.ActionPlanner`); a re-plan starts from
  the acquired state, a new root with a heuristic built for it, so it does not reuse the previous
  call's searches;
* every configuration generation of the run (plans, re-plans, the configurations of an action
  being verified) is kept, under the state with its failure markers
  (:class:`~peisplan.planning.config_plans.GenerationMemory`);
* a re-configuration — a goal's, or an action's that failed while running — continues the
  configuration search of the previous call for the same goal when the state it is asked in only
  adds failure markers to that search's state
  (:class:`~peisplan.planning.reconfiguration.ConfigurationStream`); otherwise it searches afresh
  (and keeps that search for the next failure).

:meth:`PlanningMemory.figures` says what the last call expanded and saved, for the ``plan``,
``replan`` and ``reconfigure`` events.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import partial

from ..lang.model import TRUE
from ..planning.action_planner import ActionPlanner
from ..planning.actions import state_key
from ..planning.budget import DEFAULT_MAX_NODES, DEFAULT_TIMEOUT, Budget
from ..planning.config_planner import SearchStats, plan_configurations
from ..planning.config_plans import DEFAULT_CONFIGS_PER_ACTION, ConfigurationGenerator, GenerationMemory
from ..planning.config_plans import plan_task as core_plan_task
from ..planning.merge import admissibility_reason, mark
from ..planning.reconfiguration import ConfigurationStream
from ..planning.results import TaskResult

PLANNING_TIMEOUT = DEFAULT_TIMEOUT


@dataclass(frozen=True)
class PlanningLimits:
    """Seconds and search nodes each planning call during execution may use (None: no limit)."""

    timeout: float | None = PLANNING_TIMEOUT
    max_nodes: int | None = DEFAULT_MAX_NODES

    def budget(self) -> Budget:
        return Budget(self.timeout, self.max_nodes)


class Exclusions:
    """Instances excluded in the (acquired) states they failed in."""

    def __init__(self) -> None:
        self._by_state: dict = {}

    def add(self, state, device: str, fid: str) -> None:
        self._by_state.setdefault(state_key(state), []).append((device, fid))

    def apply(self, state):
        """``state`` with ``(failed R ID)`` for what failed in exactly this state."""
        failed = self._by_state.get(state_key(state))
        if not failed:
            return state
        return state.updated([(("failed", d, i), TRUE) for d, i in failed])


class PlanningMemory:
    """What the planning calls of one run keep for the later ones (see the module docstring).

    ``incremental=False`` keeps nothing and the action planner searches from the root every time:
    every call plans from scratch (for the comparison of ``peisplan bench replan``). ``figures`` are
    the last call's counters: ``expanded`` — states the action planner expanded (a plan) or
    partial configurations the configuration planner expanded
    (a configuration call); ``nodes_saved`` — what a call from scratch would have expanded more
    (None when not known exactly: see
    :class:`~peisplan.planning.reconfiguration.ConfigurationStream`); for a plan also
    ``configuration_calls`` and ``configuration_calls_saved`` (generations answered from the
    memory), for a configuration call ``resumed`` (it continued an earlier search).
    """

    def __init__(self, domain, *, incremental: bool = True) -> None:
        self.domain = domain
        self.incremental = incremental
        self.generations = GenerationMemory(domain) if incremental else None
        self._streams: dict = {}  # (goals, fixed_post, require_terminating) -> ConfigurationStream
        self.figures: dict = {}

    def planned(self, result: TaskResult) -> dict:
        """The figures of a plan or re-plan (also kept as ``figures``)."""
        st = result.stats
        self.figures = {
            "expanded": int(st.planner.get("expanded", 0)),
            "nodes_saved": int(st.planner.get("expansions_reused", 0)),
            "configuration_calls": st.configuration_calls,
            "configuration_calls_saved": st.configuration_calls_saved,
        }
        return self.figures

    def configurations(
        self, state, goals, *, top: int, require_terminating: bool, fixed_post=None, budget: Budget | None = None
    ) -> list:
        """plan_configurations(domain, state, goals, top=…, …): from the stream kept for these goals
        when ``state`` only adds failure markers to its state, else from a new one (kept)."""
        if not self.incremental:
            stats = SearchStats()
            out = plan_configurations(
                self.domain,
                state,
                goals,
                top=top,
                require_terminating=require_terminating,
                fixed_post=fixed_post,
                stats=stats,
                budget=budget,
            )
            self.figures = {"expanded": stats.expanded, "nodes_saved": 0, "resumed": False}
            return out
        key = (tuple(goals), tuple(sorted((fixed_post or {}).items(), key=repr)), require_terminating)
        stream = self._streams.get(key)
        if stream is None or stream.failed_in(state) is None:
            stream = self._streams[key] = ConfigurationStream(
                self.domain,
                state,
                goals,
                require_terminating=require_terminating,
                fixed_post=fixed_post,
                budget=budget,
            )
        out = stream.take(top, state, budget)
        self.figures = {"expanded": stream.expanded, "nodes_saved": stream.nodes_saved, "resumed": stream.resumed}
        return out

    def stored(self) -> dict:
        """The figures of a re-configuration that a stored configuration answered (no search)."""
        self.figures = {"expanded": 0, "nodes_saved": 0, "resumed": False}
        return self.figures


class ExcludingGenerator(ConfigurationGenerator):
    """GENERATE-CONFIGURATIONS that honours :class:`Exclusions`."""

    def __init__(self, domain, exclusions: Exclusions, **options) -> None:
        super().__init__(domain, **options)
        self.exclusions = exclusions

    def __call__(self, action, state, *, key=None, **options):
        excluded = self.exclusions.apply(state)
        if excluded is not state:
            return super().__call__(action, excluded, **options)
        return super().__call__(action, state, key=key, **options)


def plan_task(
    domain,
    state,
    task,
    exclusions: Exclusions,
    *,
    timeout: float | None = PLANNING_TIMEOUT,
    limits: PlanningLimits | None = None,
    memory: PlanningMemory | None = None,
) -> TaskResult:
    """The loop of Figure 5.2 from ``state`` (:func:`peisplan.planning.config_plans.plan_task`), with the
    exclusions applied when configurations are generated; where an exclusion caused a failure,
    only that edge is removed. ``limits`` (default: ``timeout`` seconds, the default node limit)
    bound it; ``memory`` keeps the run's configuration generations."""
    limits = limits if limits is not None else PlanningLimits(timeout=timeout)
    generations = memory.generations if memory is not None else None
    from_scratch = memory is not None and not memory.incremental
    result = core_plan_task(
        domain,
        state,
        task,
        budget=limits.budget(),
        generator=partial(ExcludingGenerator, exclusions=exclusions, memory=generations),
        edge_only=lambda s: exclusions.apply(s) is not s,
        action_planner=partial(ActionPlanner, resume=False) if from_scratch else None,
    )
    if memory is not None:
        memory.planned(result)
    return result


def configurations_for(
    domain,
    action,
    state,
    exclusions: Exclusions,
    limits: PlanningLimits | None = None,
    memory: PlanningMemory | None = None,
) -> tuple:
    """Configurations for one ground action in the current state, cheapest first, and why there are
    none (Algorithm 5.3, step 3)."""
    generate = ExcludingGenerator(
        domain,
        exclusions,
        r=DEFAULT_CONFIGS_PER_ACTION,
        budget=(limits or PlanningLimits()).budget(),
        memory=memory.generations if memory is not None else None,
    )
    out = generate(action, state)
    if memory is not None:
        memory.figures = {
            "expanded": generate.stats.configuration_expansions,
            "nodes_saved": generate.stats.configuration_expansions_saved,
            "resumed": False,
        }
    return out


def continuing_configurations(
    domain,
    action,
    state,
    exclusions: Exclusions,
    limits: PlanningLimits | None = None,
    memory: PlanningMemory | None = None,
) -> list:
    """Configurations that can take over a *running* action (a re-configuration, Section 5.5.6): its
    start preconditions are not checked again — the goto that is half-way into the bedroom may go on
    — but it still needs a terminating functionality and must not contradict its results. With
    ``memory``, a later failure of the same action continues this search when it can."""
    options = {
        "top": DEFAULT_CONFIGS_PER_ACTION,
        "require_terminating": True,
        "fixed_post": dict(action.effects),
        "budget": (limits or PlanningLimits()).budget(),
    }
    configs = _configurations(domain, memory, exclusions.apply(state), list(action.execute), **options)
    return [replace(c, extra_postconditions=tuple(action.effects)) for c in configs]


def without_start_conditions(config):
    """A stored configuration as it would continue a running action (see above)."""
    return replace(config, extra_preconditions=())


def goal_configurations(
    domain,
    goal,
    state,
    exclusions: Exclusions,
    limits: PlanningLimits | None = None,
    memory: PlanningMemory | None = None,
) -> list:
    """Configurations for a configuration goal (Chapter 4) in the current state, cheapest first. With
    ``memory``, a re-configuration after a failure continues the previous search when it can."""
    budget = (limits or PlanningLimits()).budget()
    budget.doing = "searching configurations for the goal"
    return _configurations(
        domain,
        memory,
        exclusions.apply(state),
        [goal],
        top=DEFAULT_CONFIGS_PER_ACTION,
        require_terminating=True,
        budget=budget,
    )


def _configurations(domain, memory: PlanningMemory | None, state, goals: list, **options) -> list:
    """plan_configurations(domain, state, goals, …), through the run's memory when there is one."""
    if memory is not None:
        return memory.configurations(state, goals, **options)
    return plan_configurations(domain, state, goals, **options)


def inadmissible(config, key: str, state) -> str | None:
    """Why a configuration may not be deployed in ``state`` now (step 6, Section 5.5.4), or None."""
    return admissibility_reason(mark(config, key), state)
