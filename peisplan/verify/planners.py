"""The implementations ``peisplan verify`` tests by default, behind the contracts third parties meet.

* ``--planner`` (Chapter 4): ``peisplan.plan_configurations(domain, state, goal, *, top=None,
  max_functionalities=None)`` -> configurations in cost order.
* ``--task-planner`` (Chapter 5): ``CALLABLE(domain, state, task, *, max_length,
  max_functionalities)`` -> a configuration plan as a list of ``(action, configuration)`` pairs --
  the ground action as a term (``("move", "o1", "l2")``) or its text, the configuration as an
  object or as the JSON ``peisplan plan`` writes -- or None when there is none within the bounds
  (``[]``: the task holds already). :func:`configuration_plan` is peisplan's.
* ``--merger`` (Chapter 6): ``peisplan.planning.merge.merge(c1, c2, state, *, share_producers=True)`` on
  :class:`peisplan.planning.merge.Merged` configurations -> ``Merged`` or ``MergeFailure``.
"""

from __future__ import annotations

from ..planning.config_plans import plan_task


def configuration_plan(domain, state, task, *, max_length, max_functionalities=None, action_planner=None):
    """The loosely coupled planner of Figure 5.2 with every configuration per action (``r`` = all,
    the condition of Theorem 5.8), as ``peisplan plan --task … --configs-per-action all``;
    ``action_planner``: the factory of another action planner (``plan_task``'s, default built-in)."""
    result = plan_task(
        domain,
        state,
        task,
        configs_per_action=None,
        max_length=max_length,
        max_functionalities=max_functionalities,
        timeout=None,
        action_planner=action_planner,
    )
    if not result.ok:
        return None
    return [(step.action.head, step.configuration) for step in result.steps]
