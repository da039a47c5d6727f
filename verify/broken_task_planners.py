"""Deliberately broken task planners, to check the Chapter 5 checks
(``peisplan verify --task-planner verify.broken_task_planners:NAME``).

Each one wraps the real one, :func:`peisplan.verify.planners.configuration_plan` (the loop of
Figure 5.2 with every configuration per action), and breaks one guarantee. :data:`CAUGHT_BY`
names the property that must catch it (``tests/test_verify_task.py`` checks that it does). Run
from the repository root so that ``verify.broken_task_planners`` is importable.
"""

from __future__ import annotations

import copy

from peisplan.cli.render import configuration_to_json
from peisplan.planning.action_planner import ActionPlanner
from peisplan.planning.config_planner import plan_configurations
from peisplan.planning.config_plans import ConfigurationGenerator, generate_configuration_plan, plan_task
from peisplan.verify.planners import configuration_plan as _real


def drops_last_step(domain, state, task, *, max_length, max_functionalities=None):
    """Stops one action short: the task is not reached."""
    plan = _real(domain, state, task, max_length=max_length, max_functionalities=max_functionalities)
    return plan[:-1] if plan else plan


def plans_in_initial_state(domain, state, task, *, max_length, max_functionalities=None):
    """Every configuration is planned in the initial state, not in the state the plan predicts."""
    result = plan_task(
        domain, state, task, configs_per_action=None, max_length=max_length, max_functionalities=max_functionalities
    )
    if not result.ok:
        return None
    out = []
    for step in result.steps:
        a = step.action
        early = plan_configurations(
            domain,
            state,
            list(a.execute),
            top=1,
            max_functionalities=max_functionalities,
            require_terminating=True,
            fixed_post=dict(a.effects),
        )
        out.append((a.head, early[0] if early else step.configuration))
    return out


def ignores_action_costs(domain, state, task, *, max_length, max_functionalities=None):
    """Plans as if every action cost 1: the plan with the fewest actions, not the cheapest."""
    unit = copy.deepcopy(domain)
    for alternatives in unit.actions.values():
        for op in alternatives:
            op.cost = 1
    return _real(unit, state, task, max_length=max_length, max_functionalities=max_functionalities)


def accepts_non_terminating(domain, state, task, *, max_length, max_functionalities=None):
    """Takes every functionality for a terminating one: an action's configuration need not end
    in one (LANGUAGE.md Section 10)."""
    relaxed = copy.deepcopy(domain)
    for op in relaxed.functionalities.values():
        op.terminating = True
    plan = _real(relaxed, state, task, max_length=max_length, max_functionalities=max_functionalities)
    if plan is None:
        return None
    out = []
    for action, config in plan:  # as JSON, with the members' true flags
        data = configuration_to_json(config)
        for f in data["functionalities"]:
            f["terminating"] = domain.functionalities[f["type"]].terminating
        data["terminating"] = [f["label"] for f in data["functionalities"] if f["terminating"]]
        out.append((action, data))
    return out


def no_replanning(domain, state, task, *, max_length, max_functionalities=None):
    """Gives up when the first (cheapest) action plan has no configuration plan: no loop back to
    the action planner (step A of Figure 5.2)."""
    plan = ActionPlanner(domain, state, task, max_length=max_length).plan()
    if plan is None:
        return None
    generate = ConfigurationGenerator(domain, r=None, max_functionalities=max_functionalities)
    steps, _failure = generate_configuration_plan(plan.actions, plan.states[0], task, generate)
    return None if steps is None else [(s.action.head, s.configuration) for s in steps]


def overreaches(domain, state, task, *, max_length, max_functionalities=None):
    """When nothing fits the bounds, returns a plan beyond them (two more actions, any size)."""
    plan = _real(domain, state, task, max_length=max_length, max_functionalities=max_functionalities)
    if plan is None:
        plan = _real(domain, state, task, max_length=max_length + 2, max_functionalities=None)
    return plan


def one_short(domain, state, task, *, max_length, max_functionalities=None):
    """An off-by-one bound: plans of exactly ``max_length`` actions are never found."""
    return _real(domain, state, task, max_length=max_length - 1, max_functionalities=max_functionalities)


#: broken task planner -> the property that must catch it
CAUGHT_BY = {
    "drops_last_step": "theorem_5_7_soundness",
    "plans_in_initial_state": "theorem_5_7_soundness",
    "accepts_non_terminating": "theorem_5_7_soundness",
    "ignores_action_costs": "theorem_5_8_cheapest",
    "no_replanning": "theorem_5_8_completeness",
    "overreaches": "theorem_5_8_completeness",
    "one_short": "theorem_5_8_completeness",
}
