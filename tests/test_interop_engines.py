"""unified-planning engines as the action planner of the loop of Figure 5.2 (peisplan.interop.up_planner).

The removed edges are compiled into the problem (peisplan.interop.up_problem); these tests check that
the engine then plans exactly what the built-in planner plans after the same removals — the same
cheapest cost, never a removed edge — and that every bundled task plans identically.
"""

from __future__ import annotations

import os

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from interop_helpers import needs_fd, task_scenarios
from schemas import assert_matches

import peisplan
from peisplan.cli import main
from peisplan.lang.files import read_task
from peisplan.lang.parser import parse_domain, parse_state
from peisplan.planning.action_planner import ActionPlanner
from peisplan.planning.actions import state_key
from peisplan.planning.config_plans import plan_task
from peisplan.verify.task_strategies import task_problems

pytestmark = needs_fd

#: Equal-cost optimal plans the two planners break ties between differently (see docs/interop.md).
TIES = {"sec5.4.5-newspaper.toml"}


def _factory():
    from peisplan.interop.up_planner import factory

    return factory("fast-downward-opt")


@pytest.mark.parametrize("path", [p for p in task_scenarios() if os.path.basename(p) not in TIES], ids=os.path.basename)
def test_every_bundled_task_plans_identically_with_fast_downward(path):
    sc = peisplan.load_scenario(path)
    ours = plan_task(sc.domain, sc.state, sc.tasks[0])
    theirs = plan_task(sc.domain, sc.state, sc.tasks[0], action_planner=_factory())
    assert theirs.status == ours.status == "optimal"
    assert [str(a) for a in theirs.actions] == [str(a) for a in ours.actions]
    assert theirs.configuration_cost == ours.configuration_cost


@pytest.mark.slow
def test_the_newspaper_task_plans_as_cheaply_with_fast_downward():
    sc = peisplan.load_scenario(os.path.join(os.path.dirname(__file__), "..", "scenarios", "sec5.4.5-newspaper.toml"))
    ours = plan_task(sc.domain, sc.state, sc.tasks[0])
    theirs = plan_task(sc.domain, sc.state, sc.tasks[0], action_planner=_factory())
    assert theirs.status == ours.status == "optimal" and theirs.cost == ours.cost
    assert theirs.stats.action_plans == ours.stats.action_plans  # the same ten removals, one by one


def _true_facts(state) -> frozenset:
    """A state as PDDL sees it: its true facts (a fact set false is no fact)."""
    return frozenset((k, v) for k, v in state.values.items() if v not in ("f", "nil"))


def _cheapest(domain, state, task, max_length, removed):
    """The oracle: uniform-cost search over (true facts, depth) within the bound, avoiding the removed
    (true facts, action) edges; the cheapest cost, or None."""
    import heapq
    import itertools

    from peisplan.lang.formulas import holds
    from peisplan.planning.actions import Successors, advance

    successors = Successors(domain, state)
    tie = itertools.count()
    queue = [(0, next(tie), 0, state)]
    best = {}
    while queue:
        cost, _, depth, s = heapq.heappop(queue)
        if holds(task, {}, s):
            return cost
        key = (_true_facts(s), depth)
        if key in best:
            continue
        best[key] = cost
        if depth == max_length:
            continue
        for a in successors(domain, s, state_key(s)):
            t = advance(s, a.effects)
            if _true_facts(t) != _true_facts(s) and (_true_facts(s), a) not in removed:
                heapq.heappush(queue, (cost + a.cost, next(tie), depth + 1, t))
    return None


def _agree_after_removals(domain, state, task, max_length, removals):
    """After each removal (an edge of the engine's last plan) the engine's plan costs what the oracle says,
    and uses no removed edge. (A removal is of the action in every state with the same true facts: the
    built-in planner's graph also keeps apart states that differ only in facts set false.)"""
    from peisplan.interop.up_planner import UPActionPlanner

    engine = UPActionPlanner(domain, state, task, engine="fast-downward-opt", max_length=max_length)
    removed = set()
    for pick in [None] + list(removals):
        theirs = engine.plan()
        expected = _cheapest(domain, state, task, max_length, removed)
        assert (theirs is None) == (expected is None), (engine.last_status, engine.last_log[-3000:])
        if theirs is None:
            return
        assert theirs.cost == expected
        for s, a in zip(theirs.states, theirs.actions):
            assert (_true_facts(s), a) not in removed
        if not theirs.actions:
            return
        k = (pick or 0) % len(theirs.actions)
        s, a = theirs.states[k], theirs.actions[k]
        engine.remove(s, a)
        removed.add((_true_facts(s), a))
    builtin = ActionPlanner(domain, state, task, max_length=max_length)
    assert builtin.plan().cost <= (expected if expected is not None else float("inf"))


def test_removing_edges_keeps_the_engine_exact_on_the_logistics_task():
    from peisplan.cli.formats import register_formats

    register_formats()
    sc = peisplan.load_scenario(os.path.join(os.path.dirname(__file__), "data", "logistics", "logistics.toml"))
    _agree_after_removals(sc.domain, sc.state, sc.tasks[0], 12, [1, 0, 4])


@pytest.mark.slow
@settings(max_examples=12, deadline=None, suppress_health_check=list(HealthCheck), database=None)
@given(problem=task_problems(), picks=st.lists(st.integers(0, 5), min_size=1, max_size=4))
def test_removing_edges_keeps_the_engine_exact_on_generated_problems(problem, picks):
    domain = parse_domain(problem.domain_text, "gen.dom")
    state = parse_state(problem.state_text, "gen.state")
    task = read_task(problem.goal_text)
    _agree_after_removals(domain, state, task, problem.max_length, picks)


def _refused(argv, capsys) -> str:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    return err


def test_engine_names_are_checked(capsys):
    err = _refused(["plan", "scenarios/exp4-smell-fridge-astrid.toml", "--action-planner", "up:nope"], capsys)
    assert err.startswith(
        "peisplan: error: --action-planner:1:1: the unified-planning engine 'nope' is not installed "
        "(installed: builtin, up:fast-downward"
    )
    err = _refused(["plan", "scenarios/exp4-smell-fridge-astrid.toml", "--action-planner", "fd"], capsys)
    assert "unknown action planner 'fd': give builtin or up:ENGINE" in err
    err = _refused(
        [
            "plan",
            "scenarios/exp4-smell-fridge-astrid.toml",
            "--action-planner",
            "up:fast-downward-opt",
            "--mode",
            "integrated",
        ],
        capsys,
    )
    assert "--mode integrated searches configuration plans itself" in err
    err = _refused(
        [
            "plan",
            "scenarios/exp4-smell-fridge-astrid.toml",
            "--action-planner",
            "up:fast-downward-opt",
            "--iterative-deepening",
        ],
        capsys,
    )
    assert "--iterative-deepening enumerates plans with the built-in planner" in err


def test_plan_with_an_engine_reports_its_calls(capsys):
    import json

    main(["plan", "scenarios/sec6.2.3-vacuum.toml", "--action-planner", "up:fast-downward-opt"])
    out = json.loads(capsys.readouterr().out)
    assert out["status"] == "optimal" and out["actions"] == ["(vacuum pippi bedroom)", "(vacuum astrid kitchen)"]
    assert out["stats"]["action_plans"] == 1


def test_bench_planners_reports_every_planner_with_ratios(monkeypatch):
    from peisplan.cli.bench import planners as bench

    vacuum = os.path.join(bench.ROOT, "scenarios", "sec6.2.3-vacuum.toml")
    monkeypatch.setattr(bench, "_tasks", lambda: [vacuum])
    from peisplan.interop import engines

    monkeypatch.setattr(engines, "action_planner_names", lambda: ["builtin", "up:fast-downward-opt", "up:pyperplan"])
    report = bench.bench_planners(repeat=1)
    [row] = report["tasks"]
    assert row["task"] == os.path.join("scenarios", "sec6.2.3-vacuum.toml")
    assert set(row["planners"]) == {"builtin", "up:fast-downward-opt", "up:pyperplan"}
    for name, got in row["planners"].items():
        assert got["valid"] and got["cost"] == 2 and got["status"] in ("optimal", "solved"), (name, got)
    fd = row["planners"]["up:fast-downward-opt"]
    assert fd["same_actions_as_builtin"] and fd["ratio_to_builtin"]["seconds"] > 0 and fd["engine_calls"] == 1
    assert_matches(report, "bench-planners.json")
