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
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import partial

from ..lang.model import TRUE
from ..planning.actions import state_key
from ..planning.budget import DEFAULT_MAX_NODES, DEFAULT_TIMEOUT, Budget
from ..planning.config_planner import plan_configurations
from ..planning.config_plans import DEFAULT_CONFIGS_PER_ACTION, ConfigurationGenerator
from ..planning.config_plans import plan_task as core_plan_task
from ..planning.merge import admissibility_reason, mark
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
) -> TaskResult:
    """The loop of Figure 5.2 from ``state`` (:func:`peisplan.planning.config_plans.plan_task`), with the
    exclusions applied when configurations are generated; where an exclusion caused a failure,
    only that edge is removed. ``limits`` (default: ``timeout`` seconds, the default node limit)
    bound it."""
    limits = limits if limits is not None else PlanningLimits(timeout=timeout)
    return core_plan_task(
        domain,
        state,
        task,
        budget=limits.budget(),
        generator=partial(ExcludingGenerator, exclusions=exclusions),
        edge_only=lambda s: exclusions.apply(s) is not s,
    )


def configurations_for(domain, action, state, exclusions: Exclusions, limits: PlanningLimits | None = None) -> tuple:
    """Configurations for one ground action in the current state, cheapest first, and why there are
    none (Algorithm 5.3, step 3)."""
    generate = ExcludingGenerator(
        domain, exclusions, r=DEFAULT_CONFIGS_PER_ACTION, budget=(limits or PlanningLimits()).budget()
    )
    return generate(action, state)


def continuing_configurations(
    domain, action, state, exclusions: Exclusions, limits: PlanningLimits | None = None
) -> list:
    """Configurations that can take over a *running* action (a re-configuration, Section 5.5.6): its
    start preconditions are not checked again — the goto that is half-way into the bedroom may go on
    — but it still needs a terminating functionality and must not contradict its results."""
    configs = plan_configurations(
        domain,
        exclusions.apply(state),
        list(action.execute),
        top=DEFAULT_CONFIGS_PER_ACTION,
        require_terminating=True,
        fixed_post=dict(action.effects),
        budget=(limits or PlanningLimits()).budget(),
    )
    return [replace(c, extra_postconditions=tuple(action.effects)) for c in configs]


def without_start_conditions(config):
    """A stored configuration as it would continue a running action (see above)."""
    return replace(config, extra_preconditions=())


def goal_configurations(domain, goal, state, exclusions: Exclusions, limits: PlanningLimits | None = None) -> list:
    """Configurations for a configuration goal (Chapter 4) in the current state, cheapest first."""
    budget = (limits or PlanningLimits()).budget()
    budget.doing = "searching configurations for the goal"
    return plan_configurations(
        domain, exclusions.apply(state), goal, top=DEFAULT_CONFIGS_PER_ACTION, require_terminating=True, budget=budget
    )


def inadmissible(config, key: str, state) -> str | None:
    """Why a configuration may not be deployed in ``state`` now (step 6, Section 5.5.4), or None."""
    return admissibility_reason(mark(config, key), state)
