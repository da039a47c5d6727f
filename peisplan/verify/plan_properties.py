"""Chapter 5 properties (configuration plans), checked against the brute force of :mod:`.task_oracle`.

* ``theorem_5_7_soundness`` -- every plan the task planner returns is admissible step by step
  (Definition 5.2) and achieves the task, within the bounds m and n; also on problems whose
  configurations set state their actions do not predict;
* ``theorem_5_8_completeness`` -- the planner returns a plan exactly when the brute force finds
  an admissible configuration plan of at most m actions with at most n functionalities per
  configuration;
* ``theorem_5_8_cheapest`` -- a returned plan costs (in action cost) the brute-force minimum: no
  cheaper admissible configuration plan exists within the bounds (config_plans: the loop's plan
  is a cheapest one when ``r`` is unbounded and configurations follow their actions' results).
"""

from __future__ import annotations

from ..errors import InputError
from .oracle import OracleLimit
from .property import PropertyFailure, Unverifiable, _num, load_task, register
from .task_oracle import cheapest_plan, plan_text, replay_plan
from .task_strategies import divergent_task_problems, task_problems


def _bounds(problem) -> dict:
    return {"max_length": problem.max_length, "max_functionalities": problem.max_functionalities}


def _bounds_text(problem) -> str:
    n = problem.max_functionalities
    return f"at most {problem.max_length} actions" + (f", {n} functionalities per configuration" if n else "")


def run_task_planner(ctx, domain, state, task, problem):
    """The plan of the task planner under test (a list of steps) or None."""
    try:
        plan = ctx.task_planner(domain, state, task, **_bounds(problem))
    except Exception as exc:  # the planner under test crashed: that is a failure of every property
        raise PropertyFailure(
            f"the task planner raised {type(exc).__name__}: {exc}",
            expected="a configuration plan or None",
            got=f"{type(exc).__name__}: {exc}",
        ) from None
    return None if plan is None else list(plan)


def brute_force(ctx, problem, domain, state, task):
    key = ("task-oracle", problem)
    if key not in ctx.cache:
        try:
            ctx.cache.clear()
            ctx.cache[key] = cheapest_plan(
                domain, state, task, max_depth=ctx.max_depth, max_nodes=ctx.max_nodes, **_bounds(problem)
            )
        except OracleLimit as exc:
            raise Unverifiable(str(exc)) from None
    return ctx.cache[key]


def _check(ctx, domain, state, task, plan, problem):
    try:
        return replay_plan(
            domain, state, task, plan, max_depth=ctx.max_depth, max_nodes=ctx.max_nodes, **_bounds(problem)
        )
    except OracleLimit as exc:
        raise Unverifiable(str(exc)) from None
    except InputError as exc:
        raise PropertyFailure(
            f"the plan cannot be read: {exc}", expected="(action, configuration) pairs", got=repr(plan)[:200]
        ) from None


def _fail_if_inadmissible(check, plan, problem):
    if check.violations:
        text = "\n".join(f"  {v}" for v in check.violations)
        raise PropertyFailure(
            f"the plan for {problem.goal_text} is not an admissible configuration plan "
            f"achieving the task:\n{text}\nplan:\n{plan_text(plan)}",
            expected="no violation",
            got=check.violations,
        )


@register(
    "theorem_5_7_soundness",
    "Theorem 5.7 (Soundness)",
    "every returned plan is admissible step by step (Definition 5.2) and achieves the task",
    strategy=divergent_task_problems,
    uses="task_planner",
    kind="task",
    share=1.0,
)
def theorem_5_7_soundness(ctx, problem):
    domain, state, task = load_task(problem)
    plan = run_task_planner(ctx, domain, state, task, problem)
    if plan is not None:
        _fail_if_inadmissible(_check(ctx, domain, state, task, plan, problem), plan, problem)


@register(
    "theorem_5_8_completeness",
    "Theorem 5.8 (Completeness)",
    "a plan is returned iff the brute force finds an admissible configuration plan within m and n",
    strategy=task_problems,
    uses="task_planner",
    kind="task",
    share=1.0,
)
def theorem_5_8_completeness(ctx, problem):
    domain, state, task = load_task(problem)
    best = brute_force(ctx, problem, domain, state, task)
    plan = run_task_planner(ctx, domain, state, task, problem)
    if best.found and plan is None:
        raise PropertyFailure(
            f"the planner found no plan for {problem.goal_text} with {_bounds_text(problem)}; "
            f"the brute force finds one of cost {_num(best.cost)}:\n{plan_text(best.plan)}",
            expected=f"a plan (cost {_num(best.cost)})",
            got="None",
        )
    if not best.found and plan is not None:
        check = _check(ctx, domain, state, task, plan, problem)
        why = (
            "\n".join(f"  {v}" for v in check.violations)
            or "  (the checker finds no violation: the oracle or the checker is wrong)"
        )
        raise PropertyFailure(
            f"the planner returned a plan for {problem.goal_text} where the brute force finds "
            f"no admissible configuration plan with {_bounds_text(problem)}:\n{plan_text(plan)}\n"
            f"{why}",
            expected="None",
            got=f"a plan of {len(plan)} step(s)",
        )


@register(
    "theorem_5_8_cheapest",
    "Theorem 5.8 (Completeness: a cheapest plan)",
    "a returned plan's action cost is the brute-force minimum within m and n",
    strategy=task_problems,
    uses="task_planner",
    kind="task",
    share=1.0,
)
def theorem_5_8_cheapest(ctx, problem):
    domain, state, task = load_task(problem)
    plan = run_task_planner(ctx, domain, state, task, problem)
    if plan is None:
        return  # nothing returned, nothing too expensive
    check = _check(ctx, domain, state, task, plan, problem)
    _fail_if_inadmissible(check, plan, problem)
    best = brute_force(ctx, problem, domain, state, task)
    if not best.found:
        raise PropertyFailure(
            f"the plan is admissible but the brute force finds none with {_bounds_text(problem)} "
            f"(the oracle is wrong):\n{plan_text(plan)}",
            expected="None",
            got=_num(check.cost),
        )
    if abs(check.cost - best.cost) > 1e-9:
        raise PropertyFailure(
            f"the plan for {problem.goal_text} costs {_num(check.cost)}; the cheapest admissible "
            f"configuration plan with {_bounds_text(problem)} costs {_num(best.cost)}\n"
            f"planner:\n{plan_text(plan)}\ncheapest:\n{plan_text(best.plan)}",
            expected=_num(best.cost),
            got=_num(check.cost),
        )
