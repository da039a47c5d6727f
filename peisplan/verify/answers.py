"""What the implementation under test answers on a stored counterexample (``verify --replay DIR --answer``).

A counterexample's ``replay.sh`` shows the answer that failed, so it must ask the implementation that
failed — ``--planner``, ``--task-planner`` or ``--merger``, a third party's as well as peisplan's —
with the call its property makes, and print it as ``peisplan plan --format text`` prints peisplan's:

* a planner property: the planner's configurations for the goal (``--top K`` for Theorem 4.3's
  top-K, the first for optimality, all of them otherwise);
* a task-planner property: its configuration plan within the stored bounds;
* a merge property: the configurations to merge (the cheapest of each goal, from peisplan's planner,
  as the property takes them) and what the merger makes of each pair;
* the schedule property: peisplan's configuration plan and the merged schedule the merger builds.

A property that uses no implementation (only the oracle and the checker) shows peisplan's planner.
"""

from __future__ import annotations

import json

from ..lang.terms import term_str
from .property import load, load_task

TOP_ONE = "theorem_4_3_optimality"
TOP_K = "theorem_4_3_top_k"
#: the properties whose answer is the first configuration, or the first K (also on fleets)
TOP_ONE_PROPERTIES = (TOP_ONE, TOP_ONE + "_fleets")
TOP_K_PROPERTIES = (TOP_K, TOP_K + "_fleets")


def top_of(prop_name: str, problem) -> int | None:
    """How many configurations the replay asks for: the K of top-K, 1 for optimality, else all (None)."""
    return asked_top(prop_name, problem.top_k)


def asked_top(prop_name: str, top_k: int) -> int | None:
    """``top_k`` for a top-K property, 1 for an optimality property, else None (all)."""
    if prop_name in TOP_K_PROPERTIES:
        return top_k
    return 1 if prop_name in TOP_ONE_PROPERTIES else None


def answer_text(prop, problem, implementation, spec: str) -> str:
    """The answer of ``implementation`` (named ``spec``) on ``problem``, as the property ``prop`` asks it."""
    head = f"# the answer of {spec}"
    try:
        if prop.uses == "task_planner":
            body = _task_plan(problem, implementation)
        elif prop.uses == "merger" and prop.kind == "merge":
            body = _merges(problem, implementation)
        elif prop.uses == "merger":
            body = _schedule(problem, implementation)
        else:
            body = _configurations(problem, implementation, top_of(prop.name, problem))
    except Exception as exc:  # the implementation under test crashed: that is its answer
        body = f"it raised {type(exc).__name__}: {exc}\n"
    return head + "\n" + body


def _config_text(c, index=None) -> str:
    from ..cli.render import configuration_text

    if hasattr(c, "functionalities") and hasattr(c, "channels"):
        return configuration_text(c, index)
    return (f"#{index} " if index is not None else "") + json.dumps(c, sort_keys=True, default=str)


def _configurations(problem, planner, top) -> str:
    domain, state, goal = load(problem)
    configs = list(planner(domain, state, goal, top=top, max_functionalities=problem.max_functionalities) or [])
    lines = [f"goal {term_str(goal)}: {len(configs)} configuration(s)"]
    lines += [_config_text(c, i) for i, c in enumerate(configs, 1)]
    return "\n".join(lines) + "\n"


def _task_plan(problem, task_planner) -> str:
    domain, state, task = load_task(problem)
    plan = task_planner(
        domain, state, task, max_length=problem.max_length, max_functionalities=problem.max_functionalities
    )
    if plan is None:
        return f"task {problem.goal_text}: no configuration plan within the bounds (None)\n"
    plan = list(plan)
    lines = [f"task {problem.goal_text}: {len(plan)} action(s)"]
    for i, (action, config) in enumerate(plan, 1):
        lines.append(f"{i}. {action if isinstance(action, str) else term_str(action)}")
        lines += ["   " + line for line in _config_text(config).splitlines()]
    return "\n".join(lines) + "\n"


def _merges(problem, merger) -> str:
    from .merge_properties import _inputs
    from .property import Context

    domain, state, pairs = _inputs(Context(planner=None), problem)
    lines = []
    for side, goal in (("a", problem.goal_text), ("b", problem.other_goal_text)):
        inputs = list(dict.fromkeys(p[0 if side == "a" else 1] for p in pairs))
        lines.append(
            f"goal {goal}: {len(inputs)} configuration(s) to merge, as action {side} (from peisplan's planner)"
        )
        lines += [_config_text(m.as_configuration(), i) for i, m in enumerate(inputs, 1)]
    for c1, c2 in pairs:
        result = merger(c1, c2, state)
        name = f"merge of a #{_index(pairs, c1, 0)} and b #{_index(pairs, c2, 1)}"
        if hasattr(result, "as_configuration"):
            lines.append(f"{name}: " + _config_text(result.as_configuration()))
        else:
            lines.append(f"{name}: refused: {getattr(result, 'reason', result)}")
    return "\n".join(lines) + "\n"


def _index(pairs, c, side) -> int:
    return list(dict.fromkeys(p[side] for p in pairs)).index(c) + 1


def _schedule(problem, merger) -> str:
    from ..cli.render import gantt_text
    from ..cli.task import result_text
    from ..planning.config_plans import plan_task
    from ..planning.parallel import actions_from_steps
    from ..planning.schedule import merged_schedule

    domain, state, task = load_task(problem)
    result = plan_task(
        domain,
        state,
        task,
        configs_per_action=None,
        max_length=problem.max_length,
        max_functionalities=problem.max_functionalities,
    )
    text = "# peisplan's configuration plan, merged by the merger under test\n" + result_text(result)
    if result.ok and result.steps:
        schedule = merged_schedule(actions_from_steps(result.steps), state, task=task, merger=merger)
        text += gantt_text(schedule)
        for i, phase in enumerate(schedule.phases, 1):
            text += f"phase {i} merged: " + _config_text(phase.configuration.as_configuration()) + "\n"
    return text
