"""``peisplan plan --task``: the command-line adapter for configuration plans (Chapter 5).

It reads the task (``--task`` or the scenario's ``task``), calls
:func:`peisplan.planning.config_plans.plan_task` and prints the plan as JSON (default), text or dot. The
JSON (keys fixed by the configuration-plan issue; extra keys added)::

    {"task", "mode", "actions": ["(goto pippi kitchen)", …],
     "steps": [{"action", "configuration": CONFIG | null, "alternatives": [CONFIG…],
                "state": [facts before the step]}],
     "cost", "configuration_cost", "failures": [{"action", "position", "plan", "reason", "kind"}],
     "stats": {"action_plans", "configurations_generated", "seconds", "nodes", "deepest_length", …},
     "status",
     "reason",                                   # only when there is no configuration plan
     "limits": [{"name", "value"}]}              # only then: the bounds that cut the search

``status`` is one of :class:`peisplan.planning.results.Status` (``optimal``, ``unsolvable``,
``bound_exhausted``, ``no_configuration``, ``timeout`` …), a failure's ``kind`` one of
:class:`peisplan.planning.results.FailureKind`; ``reason`` is the text for people. ``limits``
names the bounds that cut a failed search, the one that stopped it first: ``timeout`` and
``max_nodes`` (the budget: status ``timeout`` or ``bound_exhausted``), ``max_length``,
``configs_per_action``, ``max_functionalities`` (each the flag of that name). ``stats.nodes`` is
what ``--max-nodes`` counts, ``stats.deepest_length`` the most actions of a state the action
planner searched.

One budget (``--timeout`` seconds, ``--max-nodes`` nodes; :mod:`peisplan.planning.budget`) bounds
the whole command: every task of several, and the merge into a parallel schedule.

``cost`` is the action plan's cost (the sum of the actions' ``:cost``), ``configuration_cost`` the
sum of the chosen configurations' costs. ``state`` is the state the step's configuration was
generated for: after the first step, resources are at their maximum (footnote 3 of Algorithm 5.2).
Everything except ``stats.seconds`` is byte-for-byte deterministic.
"""

from __future__ import annotations

import math

from ..errors import InputError, Pos, UnsolvableError
from ..lang.files import read_task
from ..lang.formulas import conjunction, formula_term
from ..lang.terms import term_str
from ..planning.action_planner import DEFAULT_MAX_LENGTH
from ..planning.actions import advance
from ..planning.budget import DEFAULT_MAX_NODES, Budget, BudgetExceeded, PlanningTimeout
from ..planning.budget import DEFAULT_TIMEOUT as _DEFAULT_TIMEOUT
from ..planning.config_plans import AS_NEEDED, MODES, Mode, plan_task
from ..planning.heuristics import DEFAULT_HEURISTIC
from ..planning.parallel import DEFAULT_MAX_ALTERNATIVES, actions_from_steps
from ..planning.results import Status
from ..planning.schedule import merged_schedule
from .progress import Watch
from .render import (
    _num,
    configuration_dot,
    configuration_to_json,
    configurations_dot,
    dumps,
    gantt_text,
    schedule_to_json,
)

DEFAULT_TIMEOUT = _DEFAULT_TIMEOUT


def parse_configs_per_action(value):
    """``r``: a positive integer, or ``all`` (every configuration, bounded by --max-functionalities);
    not given: as many as the plan needs (:data:`peisplan.planning.config_plans.AS_NEEDED`)."""
    if value is None:
        return AS_NEEDED
    text = str(value).strip().lower()
    if text == "all":
        return None
    try:
        r = int(text)
    except ValueError:
        raise InputError(f"--configs-per-action takes a positive integer or 'all', got {value!r}") from None
    if r < 1:
        raise InputError(f"--configs-per-action takes a positive integer or 'all', got {value!r}")
    return r


def read_tasks(sc, tasks) -> list:
    """The task formulas with their texts: from --task, else from the scenario."""
    if tasks:
        return [(read_task(t, "--task"), t) for t in tasks]
    return list(zip(sc.tasks, sc.task_texts))


def run_task(
    sc,
    domain,
    state,
    tasks,
    *,
    mode=None,
    configs_per_action=None,
    max_length=None,
    max_functionalities=None,
    iterative_deepening=False,
    timeout=None,
    parallel=False,
    heuristic=None,
    action_planner=None,
    fmt="json",
    emit,
    out=None,
    max_nodes=None,
) -> None:
    """Plan the task(s) and print the result; raise :class:`UnsolvableError` when there is no plan.

    Several tasks are planned one after the other, each from the state the previous plans reach,
    and always merged into one parallel schedule (Chapter 6; the thesis's limitation of 8.2.1).
    """
    found = read_tasks(sc, tasks)
    if not found:
        raise InputError("no task: give --task FORMULA or a scenario with a task")
    if not domain.actions:
        where = Pos("--task", 1, 1) if tasks else (sc.task_pos if sc is not None else None)
        files = ", ".join(domain.sources) or "the domain"
        raise InputError(f"the domain has no action operators: a task needs (action …) forms (read: {files})", where)
    mode = mode or Mode.LOOSE
    if mode not in MODES:
        raise InputError(f"--mode must be one of {', '.join(MODES)}, got {mode!r}")
    mode = Mode(mode)
    parallel = parallel or len(found) > 1
    if parallel and mode is Mode.INDEPENDENT:
        raise InputError(
            "a parallel schedule merges configurations: --mode independent leaves them to "
            "execution time (use loose or integrated)"
        )
    r = parse_configs_per_action(configs_per_action)
    if r is None and max_functionalities is None and _recursive(domain):
        raise InputError("the domain's methods recurse: --configs-per-action all needs --max-functionalities N")
    m = DEFAULT_MAX_LENGTH if max_length is None else max_length
    limit = DEFAULT_TIMEOUT if timeout is None else timeout
    if not (isinstance(limit, (int, float)) and limit > 0 and math.isfinite(limit)):
        raise InputError(f"--timeout must be a positive number of seconds, got {timeout!r}")
    nodes = DEFAULT_MAX_NODES if max_nodes is None else max_nodes
    if not (isinstance(nodes, int) and nodes >= 1):
        raise InputError(f"--max-nodes must be a positive integer, got {max_nodes!r}")
    budget = Budget(limit, nodes)
    factory = _action_planner(action_planner, mode, iterative_deepening)
    with Watch("peisplan plan: search nodes", lambda: (budget.nodes, budget.activity)):
        results, current = [], state
        for task, _ in found:
            result = plan_task(
                domain,
                current,
                task,
                mode=mode,
                configs_per_action=r,
                max_length=m,
                max_functionalities=max_functionalities,
                iterative_deepening=iterative_deepening,
                heuristic=heuristic or DEFAULT_HEURISTIC,
                budget=budget,
                action_planner=factory,
            )
            results.append(result)
            if not result.ok:
                break
            for step in result.steps:
                current = advance(current, step.action.effects)
        ok = all(res.ok for res in results)
        output = result_to_json(results[0]) if len(results) == 1 else _several_to_json(results, mode)
        text = result_text(results[0]) if len(results) == 1 else "".join(result_text(res) for res in results)
        reason = next((res.reason for res in results if not res.ok), None)
        schedule = None
        if parallel and ok:
            steps = [step for res in results for step in res.steps]
            goal = conjunction(t for t, _ in found)
            budget.doing = "merging the plan into a parallel schedule"
            try:
                schedule = merged_schedule(
                    actions_from_steps(steps),
                    state,
                    task=goal,
                    max_alternatives=r if isinstance(r, int) else DEFAULT_MAX_ALTERNATIVES,
                    limits=budget,
                )
            except BudgetExceeded as exc:
                schedule, ok, reason = None, False, str(exc)
                status = Status.TIMEOUT if isinstance(exc, PlanningTimeout) else Status.BOUND_EXHAUSTED
                output["status"], output["reason"] = status.value, reason
                output["limits"] = [{"name": exc.limit, "value": exc.value}]
                text += reason + "\n"
            if schedule is not None:
                output["schedule"] = schedule_to_json(schedule)
                text += gantt_text(schedule)
            if schedule is not None and (not schedule.complete or schedule.task_reached is False):
                ok, reason = False, f"the merged schedule does not finish: {schedule.reason}"
                output["status"], output["reason"] = Status.SCHEDULE_INCOMPLETE.value, reason
    if fmt == "json":
        emit(dumps(output), out)
    elif fmt == "text":
        emit(text, out)
    else:
        emit(plan_dot(results, schedule), out)
    if not ok:
        raise UnsolvableError(reason)


def _action_planner(name, mode, iterative_deepening):
    """The factory for ``--action-planner NAME`` (None: the built-in planner)."""
    if name is None or name == "builtin":
        return None
    where = Pos("--action-planner", 1, 1)
    if mode is Mode.INTEGRATED:
        raise InputError(
            "--mode integrated searches configuration plans itself: --action-planner applies to the "
            "loose and independent couplings",
            where,
        )
    if iterative_deepening:
        raise InputError(
            "--iterative-deepening enumerates plans with the built-in planner: it does not combine "
            "with --action-planner",
            where,
        )
    from ..interop.engines import action_planner_factory

    return action_planner_factory(name, where)


def _several_to_json(results, mode) -> dict:
    """Several tasks: the concatenated plan at the top (same keys as one task), each task's own in ``tasks``."""
    parts = [result_to_json(res) for res in results]
    stats = {"action_plans": 0, "configurations_generated": 0, "seconds": 0.0, "nodes": 0}
    for p in parts:
        for k in stats:
            stats[k] += p["stats"][k]
    stats["seconds"] = round(stats["seconds"], 4)
    out = {
        "task": "(and " + " ".join(p["task"] for p in parts) + ")",
        "mode": mode,
        "actions": [a for p in parts for a in p["actions"]],
        "steps": [s for p in parts for s in p["steps"]],
        "cost": _num(sum(p["cost"] for p in parts)) if all(p["cost"] is not None for p in parts) else None,
        "stats": stats,
        "status": _combined_status(Status(p["status"]) for p in parts).value,
        "tasks": parts,
    }
    failed = [p for p in parts if "reason" in p]
    if failed:
        out["steps"] = []
        out["reason"] = failed[0]["reason"]
        out["limits"] = failed[0]["limits"]
    return out


def _combined_status(statuses) -> Status:
    """The first failure's status; else optimal only if every part is."""
    statuses = list(statuses)
    failed = [s for s in statuses if not s.solved]
    if failed:
        return failed[0]
    return Status.OPTIMAL if all(s is Status.OPTIMAL for s in statuses) else Status.SOLVED


def _recursive(domain) -> bool:
    from ..lang.lint import is_recursive

    return is_recursive(domain)


def task_text(task) -> str:
    return term_str(formula_term(task))


def result_to_json(result) -> dict:
    """The JSON object of a :class:`peisplan.planning.config_plans.TaskResult`."""
    steps = [
        {
            "action": str(s.action),
            "configuration": configuration_to_json(s.configuration) if s.configuration is not None else None,
            "alternatives": [configuration_to_json(c) for c in s.alternatives],
            "state": [str(f) for f in s.state.facts],
        }
        for s in result.steps
    ]
    st = result.stats
    stats = {
        "action_plans": st.action_plans,
        "configurations_generated": st.configurations_generated,
        "seconds": round(st.seconds, 4),
        "configuration_planner_calls": st.configuration_calls,
        "configuration_reuses": st.configuration_reuses,
        "states_expanded": st.planner.get("expanded", 0),
        "states": st.planner.get("states", 0),
        "removed_edges": st.planner.get("removed_edges", 0),
        "nodes": st.nodes,
        "deepest_length": st.planner.get("deepest", 0),
    }
    if st.deepening is not None:
        stats["iterative_deepening"] = st.deepening
    out = {
        "task": task_text(result.task),
        "mode": str(result.mode),
        "actions": [str(a) for a in result.actions],
        "steps": steps,
        "cost": _num(result.cost) if result.cost is not None else None,
        "configuration_cost": _num(result.configuration_cost) if result.configuration_cost is not None else None,
        "failures": [
            {
                "action": str(f.action),
                "position": f.position,
                "plan": [str(a) for a in f.plan],
                "reason": f.reason,
                "kind": f.kind.value,
            }
            for f in result.failures
        ],
        "stats": stats,
        "status": result.status.value,
    }
    if not result.ok:
        out["reason"] = result.reason
        out["limits"] = [limit.as_dict() for limit in result.limits]
    return out


def result_text(result) -> str:
    st = result.stats
    head = f"task {task_text(result.task)} ({result.mode}): "
    summary = (
        f"{st.action_plans} action plan(s) tried, {st.configurations_generated} configuration(s) generated, "
        f"{st.seconds:.3f} s"
    )
    if not result.ok:
        lines = [head + "no configuration plan", "  " + result.reason]
        lines += _failure_lines(result.failures, "failed")
        lines.append("  " + summary)
        return "\n".join(lines) + "\n"
    cc = result.configuration_cost
    lines = [
        head
        + f"{len(result.steps)} action(s), cost {_num(result.cost)}"
        + (f", configuration cost {_num(cc)}" if cc is not None else "")
    ]
    lines.append("  " + summary)
    lines += _failure_lines(result.failures, "re-planned after")
    for i, s in enumerate(result.steps, 1):
        c = s.configuration
        if c is None:
            lines.append(f"{i}. {s.action}  (configuration left to execution time)")
            continue
        alts = f", {len(s.alternatives)} alternative(s)" if s.alternatives else ""
        lines.append(f"{i}. {s.action}  configuration cost {_num(c.cost)}{alts}")
        for f in c.functionalities:
            mark = "  [terminating]" if f.terminating else ""
            lines.append(f"     {f.label:>4}  {term_str(f.name)}{mark}")
    return "\n".join(lines) + "\n"


def _failure_lines(failures, what, limit: int = 5) -> list:
    lines = [f"  {what}: {f.describe()}" for f in failures[:limit]]
    if len(failures) > limit:
        lines.append(f"  … and {len(failures) - limit} more action plan(s) without configurations (see the JSON)")
    return lines


def plan_dot(results, schedule=None) -> str:
    """One Graphviz graph of the plan: a cluster per step's configuration, then (``--parallel``) one per
    phase's merged configuration (Figure 7.26); a plan of one configuration is that configuration's graph."""
    parts = [
        (f"step {i}: {s.action}, cost {_num(s.configuration.cost)}", s.configuration)
        for i, s in enumerate((s for res in results for s in res.steps), 1)
        if s.configuration is not None
    ]
    for i, p in enumerate(schedule.phases if schedule else (), 1):
        if p.running:
            parts.append(
                (
                    f"phase {i}, {_num(p.start, 6)}-{_num(p.end, 6)} s: {' '.join(p.running)}, merged cost "
                    f"{_num(p.configuration.cost)}",
                    p.configuration,
                )
            )
    if not parts:
        return ""
    if len(parts) == 1:
        return configuration_dot(parts[0][1], parts[0][0])
    return configurations_dot(parts, f"task {' '.join(task_text(res.task) for res in results)}")
