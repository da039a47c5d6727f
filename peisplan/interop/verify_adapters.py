"""Task planners for ``peisplan verify --task-planner``: the loop of Figure 5.2 with a unified-planning
engine as its action planner, exactly as :func:`peisplan.verify.planners.configuration_plan` runs it
with the built-in one (every configuration per action, the condition of Theorem 5.8).

``peisplan verify --task-planner peisplan.interop.verify_adapters:fast_downward_opt`` checks the Chapter 5
properties — soundness, completeness and optimality within the bounds, against the brute force
over action sequences — with Fast Downward (A* + LM-cut) planning the actions, which exercises the
removed edges compiled into the problem (:mod:`peisplan.interop.up_problem`).
"""

from __future__ import annotations

from ..verify import planners as verify_planners
from .up_planner import factory


def _with_engine(engine: str):
    make = factory(engine)

    def configuration_plan(domain, state, task, *, max_length, max_functionalities=None):
        return verify_planners.configuration_plan(
            domain, state, task, max_length=max_length, max_functionalities=max_functionalities, action_planner=make
        )

    configuration_plan.__doc__ = f"The loop of Figure 5.2 with up:{engine} as the action planner."
    return configuration_plan


fast_downward_opt = _with_engine("fast-downward-opt")
pyperplan_opt = _with_engine("pyperplan-opt")
