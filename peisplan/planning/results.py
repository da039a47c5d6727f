"""What planning a task gives (Chapter 5): the steps, or a status and a reason why there are none.

Pure data. Callers branch on :class:`Status` and :class:`FailureKind`, never on the text of a
reason: the reasons are for people and may be reworded.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

from ..lang.formulas import Formula
from ..lang.model import Number, State
from .actions import GroundAction
from .budget import LimitValue
from .configuration import Configuration


class Status(StrEnum):
    """The outcome of :func:`peisplan.planning.config_plans.plan_task` (JSON ``"status"``).

    ``optimal``: a plan, cheapest by action cost as far as the coupling guarantees (its conditions
    are in :mod:`peisplan.planning.config_plans`); ``solved``: a plan, found with a heuristic or an
    action planner that promises no optimum. Every other status is a failure, with a reason.
    """

    OPTIMAL = "optimal"
    SOLVED = "solved"
    UNSOLVABLE = "unsolvable"  # no sequence of actions can make the task true
    BOUND_EXHAUSTED = "bound_exhausted"  # a bound stopped the search: plan length (no plan within it) or nodes
    NO_CONFIGURATION = "no_configuration"  # action plans exist, none has a configuration plan
    TIMEOUT = "timeout"  # the time limit stopped the search
    SCHEDULE_INCOMPLETE = "schedule_incomplete"  # the plan's merged schedule does not finish (--parallel)

    @property
    def solved(self) -> bool:
        return self in (Status.OPTIMAL, Status.SOLVED)


class FailureKind(StrEnum):
    """Why an action plan has no configuration plan (JSON ``"kind"`` of a failure)."""

    NO_CONFIGURATION = "no_configuration"  # the action has no admissible configuration in the predicted state
    TASK_FAILS = "task_fails"  # every action has one, but the task does not hold at the end


TASK_FAILS = "the task does not hold"


@dataclass(frozen=True)
class Step:
    """One step of a configuration plan: the action, its configuration and the state before it."""

    action: GroundAction
    configuration: Configuration | None  # None in independent mode
    alternatives: tuple[Configuration, ...]  # the other configurations generated for it, cost order
    state: State  # the state the configuration was generated for


@dataclass(frozen=True)
class Failure:
    """``P_max`` of one action plan: the furthest action without a configuration, 1-based."""

    action: GroundAction
    position: int
    reason: str
    plan: tuple[GroundAction, ...]  # the action plan's actions
    state: State | None = field(default=None, compare=False)  # the predicted state it failed in
    kind: FailureKind = FailureKind.NO_CONFIGURATION

    def describe(self) -> str:
        plan = " ".join(str(a) for a in self.plan)
        if self.kind is FailureKind.TASK_FAILS:
            return f"after {self.action} at position {self.position} of the action plan [{plan}], {self.reason}"
        return (
            f"no configuration for {self.action} at position {self.position} of the action plan [{plan}]: {self.reason}"
        )


@dataclass(frozen=True)
class Limit:
    """A bound that cut the search of a failed run: its name (a keyword of
    :func:`~peisplan.planning.config_plans.plan_task`, and with dashes a flag of ``peisplan plan``:
    ``timeout``, ``max_nodes``, ``max_length``, ``configs_per_action``, ``max_functionalities``)
    and its value (JSON ``"limits"``)."""

    name: str
    value: LimitValue

    def as_dict(self) -> dict[str, LimitValue]:
        return {"name": self.name, "value": self.value}


@dataclass
class TaskStats:
    action_plans: int = 0
    configurations_generated: int = 0
    configuration_calls: int = 0
    configuration_reuses: int = 0
    diverging_configurations: int = 0  # set state variables their action does not predict
    seconds: float = 0.0
    planner: dict[str, Any] = field(default_factory=dict)
    deepening: dict[str, int] | None = None
    nodes: int = 0  # search nodes generated, all searches (what --max-nodes bounds)
    configurations_cut: int = 0  # generations stopped at r configurations with more possible
    functionalities_pruned: int = 0  # generations where max_functionalities pruned partial configurations
    expansions_pruned: int = 0  # generations where the method-expansion bound pruned derivations
    configuration_expansions: int = 0  # partial configurations the configuration planner expanded, all calls
    configuration_calls_saved: int = 0  # generations taken from an earlier run's memory (GenerationMemory)
    configuration_expansions_saved: int = 0  # the expansions those generations had made


@dataclass
class TaskResult:
    """What :func:`peisplan.planning.config_plans.plan_task` found: the steps (empty when it failed),
    its status, and why it failed."""

    task: Formula
    mode: str
    steps: tuple[Step, ...]
    cost: Number | None
    stats: TaskStats
    failures: list[Failure] = field(default_factory=list)
    reason: str | None = None
    status: Status | None = None  # None only while planning
    limits: tuple[Limit, ...] = ()  # the bounds that cut a failed search; the first one stopped it

    @property
    def ok(self) -> bool:
        return self.status is not None and self.status.solved

    @property
    def timed_out(self) -> bool:
        return self.status is Status.TIMEOUT

    def succeed(self, steps: Iterable[Step], cost: Number, status: Status = Status.OPTIMAL) -> None:
        self.steps, self.cost, self.reason, self.status = tuple(steps), cost, None, status
        self.limits = ()

    def fail(self, status: Status, reason: str, limits: Iterable[Limit] = ()) -> None:
        self.steps, self.cost, self.reason, self.status = (), None, reason, status
        self.limits = tuple(limits)

    @property
    def actions(self) -> list[GroundAction]:
        return [s.action for s in self.steps]

    @property
    def configuration_cost(self) -> Number | None:
        configs = [s.configuration for s in self.steps if s.configuration is not None]
        if not self.steps or len(configs) < len(self.steps):
            return None
        total: Number = sum(c.cost for c in configs)
        return total
