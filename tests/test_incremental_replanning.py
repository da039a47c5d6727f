"""Incremental re-planning gives exactly what planning from scratch gives.

The A* of peisplan.planning.search resumed from a SearchLog, the action planner that resumes its
previous search after a removal (the loop of Figure 5.2), the configuration generations kept across
the planning calls of a run, and the configuration search continued after a failure: each is
compared with a fresh computation on randomised inputs — the same plans, costs and
configurations, in the same order — and the work it says it saved is what the fresh computation
did more.
"""

import dataclasses
import json
import os
import random

import pytest
from conftest import ROOT, run_cli
from hypothesis import given, settings
from hypothesis import strategies as st
from test_action_planner import any_problems, check_plan

from peisplan.cli.bench.households import load_household
from peisplan.execute.run import execute
from peisplan.execute.scenario import load_execution
from peisplan.lang.files import load_domain, load_state, read_goal
from peisplan.lang.model import TRUE
from peisplan.lang.parser import parse_domain, parse_state
from peisplan.planning.action_planner import ActionPlanner
from peisplan.planning.actions import dynamic_predicates
from peisplan.planning.config_planner import SearchStats, plan_configurations
from peisplan.planning.reconfiguration import ConfigurationStream, uses
from peisplan.planning.search import SearchLog, astar
from peisplan.verify.strategies import problems as config_problems

# --------------------------------------------------------------------------- the A* and its log


@st.composite
def graphs(draw):
    """A random directed graph with costs and goals (the search runs with h = 0, which is consistent)."""
    n = draw(st.integers(3, 12))
    edges = {}
    for u in range(n):
        out = []
        for _ in range(draw(st.integers(0, 4))):
            v = draw(st.integers(0, n - 1))
            if v != u:
                out.append((f"{u}-{v}-{len(out)}", v, draw(st.sampled_from([1, 1, 2, 3]))))
        edges[u] = out
    goals = set(draw(st.lists(st.integers(1, n - 1), min_size=1, max_size=2)))
    return edges, goals


def run(edges, goals, removed, *, log=None, resume=0, max_depth=None):
    class Counts:
        expanded = 0
        deepest = -1

    counts = Counts()

    def successors(key):
        for label, child, cost in edges.get(key, ()):
            if (key, label) not in removed:
                yield label, child, cost, 0

    found = next(
        astar(0, 0, successors, lambda k: k in goals, max_depth=max_depth, counts=counts, log=log, resume=resume),
        None,
    )
    return found, counts.expanded


def divergence(log, edges, newly_removed):
    """The first expansion of a node an edge of which was removed (the caller's job in the planner)."""
    point = log.complete
    for key, label in newly_removed:
        i = log.first_expansion(key)
        if i is not None and i < point and any(lb == label for lb, _, _ in edges.get(key, ())):
            point = i
    return point


@settings(max_examples=80)
@given(graphs(), st.randoms(use_true_random=False), st.sampled_from([None, 2, 4]))
def test_a_resumed_search_is_the_search_from_the_root(graph, rnd, max_depth):
    edges, goals = graph
    all_edges = [(u, label) for u, out in edges.items() for label, _, _ in out]
    removed: set = set()
    log = SearchLog()
    found, _ = run(edges, goals, removed, log=log, max_depth=max_depth)
    for _ in range(4):
        if found is not None and found.labels:
            i = rnd.randrange(len(found.labels))  # as the loop does: an edge of the last plan
            new = {(found.keys[i], found.labels[i])}
        else:
            new = set(rnd.sample(all_edges, min(2, len(all_edges))))
        removed |= new
        point = divergence(log, edges, new)
        saved = log.expansions_before(point)
        fresh, fresh_expanded = run(edges, goals, removed, max_depth=max_depth)
        found, expanded = run(edges, goals, removed, log=log, resume=point, max_depth=max_depth)
        assert found == fresh
        assert expanded + saved == fresh_expanded
        assert log.complete <= len(log)


def test_a_search_resumed_after_a_late_removal_expands_only_what_changed():
    # a chain 0 - 1 - ... - 9 (goal) with a detour 7 -> 10 -> 9; removing 7 -> 8 changes only node 7
    edges = {i: [(f"n{i}", i + 1, 1)] for i in range(9)}
    edges[7].append(("detour", 10, 1))
    edges[10] = [("back", 9, 1)]
    log = SearchLog()
    found, expanded = run(edges, {9}, set(), log=log)
    assert found.labels[7] == "n7" and expanded == 10  # 0 … 8, and 10 (as cheap as 8)
    point = divergence(log, edges, {(7, "n7")})
    found, expanded = run(edges, {9}, {(7, "n7")}, log=log, resume=point)
    assert found.labels[-2:] == ("detour", "back")
    assert log.expansions_before(point) == 7 and expanded == 2  # 7 and 10 (the goal is not expanded)


def test_resuming_needs_a_complete_prefix():
    log = SearchLog()
    run({0: [("a", 1, 1)]}, {1}, set(), log=log)
    assert log.complete == 1 and len(log) == 2  # the goal the run stopped at is open
    try:
        log.state_at(2, True)
    except ValueError as exc:
        assert "complete" in str(exc)
    else:
        raise AssertionError("state_at beyond the complete entries must refuse")


# --------------------------------------------------------------------------- the action planner


def same_plan(a, b):
    if a is None or b is None:
        return a is b
    return a.actions == b.actions and a.states == b.states and a.cost == b.cost


@settings(max_examples=60)
@given(any_problems(costs=(1, 2)), st.randoms(use_true_random=False), st.sampled_from([None, 3, 6]), st.booleans())
def test_the_planner_resuming_after_removals_plans_what_a_fresh_search_plans(problem, rnd, max_length, symmetry):
    domain, state, task, _ = problem
    incremental = ActionPlanner(domain, state, task, max_length=max_length, symmetry=symmetry)
    fresh = ActionPlanner(domain, state, task, max_length=max_length, symmetry=symmetry, resume=False)
    predicates = sorted(dynamic_predicates(domain))
    for _ in range(5):
        plan, expected = incremental.plan(), fresh.plan()
        assert same_plan(plan, expected)
        assert incremental.stats.expanded + incremental.stats.expansions_reused == fresh.stats.expanded
        if plan is None or not plan.actions:
            return
        check_plan(domain, state, task, plan)
        i = rnd.randrange(len(plan.actions) // 2, len(plan.actions))  # late in the plan, as P_max usually is
        s, a = plan.states[i], plan.actions[i]
        if rnd.random() < 0.5:
            incremental.remove(s, a)
            fresh.remove(s, a)
        else:  # the loop's removal in every state that agrees on some facts
            chosen = rnd.sample(predicates, rnd.randrange(len(predicates) + 1))
            incremental.remove_where(s, a, chosen)
            fresh.remove_where(s, a, chosen)
    assert fresh.stats.expansions_reused == 0


def test_a_brand_new_planner_with_the_removals_plans_the_same():
    """The resumed search is the search from the root of a planner that never saw the earlier plans."""
    rnd = random.Random(7)
    domain, state, task = load_household(rooms=4)
    planner = ActionPlanner(domain, state, task)
    removals = []
    for _ in range(4):
        plan = planner.plan()
        again = ActionPlanner(domain, state, task)
        for s, a in removals:
            again.remove(s, a)
        assert same_plan(plan, again.plan())
        i = rnd.randrange(len(plan.actions))
        removals.append((plan.states[i], plan.actions[i]))
        planner.remove(*removals[-1])
    assert planner.stats.expansions_reused > 0


# --------------------------------------------------------------------------- configurations after a failure


def instances(configs):
    return sorted({(f.robot, f.ident) for c in configs for f in c.functionalities}, key=str)


def fail(state, failed):
    return state.updated([(("failed", r, i), TRUE) for r, i in failed])


@settings(max_examples=80)
@given(config_problems(), st.randoms(use_true_random=False), st.booleans())
def test_a_continued_configuration_search_gives_what_a_fresh_search_gives(problem, rnd, symmetry):
    domain = parse_domain(problem.domain_text, "<domain>")
    state = parse_state(problem.state_text, "<state>")
    goal = read_goal(problem.goal_text)
    top, mf = problem.top_k, problem.max_functionalities
    options = {"require_terminating": True, "use_symmetry": symmetry, "max_functionalities": mf}
    stream = ConfigurationStream(domain, state, goal, **options)
    assert stream.take(top) == plan_configurations(domain, state, goal, top=top, **options)
    assert not stream.resumed
    failed: set = set()
    now = state
    for _ in range(3):
        pool = instances(stream.found) or instances(plan_configurations(domain, now, goal, top=2, **options))
        if not pool:
            return
        failed |= set(rnd.sample(pool, min(len(pool), rnd.randint(1, 2))))
        now = fail(state, failed)
        assert stream.failed_in(now) == frozenset(failed)
        searched = SearchStats()
        expected = plan_configurations(domain, now, goal, top=top, stats=searched, **options)
        got = stream.take(top, now)
        assert got == expected and [c.cost for c in got] == [c.cost for c in expected]
        assert stream.resumed
        if stream.nodes_saved is not None:  # no interchangeable devices: the saving is exact
            assert stream.expanded + stream.nodes_saved == searched.expanded
        else:
            assert symmetry


def test_a_stream_refuses_a_state_that_changed_otherwise():
    domain = load_domain([os.path.join(ROOT, "domains", "cross-door.dom")])
    state = load_state(
        [os.path.join(ROOT, "scenarios", s) for s in ("exp1-cross-door-static.state", "exp1-cross-door.state")]
    )
    stream = ConfigurationStream(domain, state, ("do-cross-door", "pippi", "door1"), require_terminating=True)
    first = stream.take(3)
    assert first == plan_configurations(
        domain, state, ("do-cross-door", "pippi", "door1"), top=3, require_terminating=True
    )
    moved = state.updated([(("in", "pippi"), "room2")])
    assert stream.failed_in(moved) is None
    with pytest.raises(ValueError, match="failure markers"):
        stream.take(3, moved)
    compass = fail(state, [("emil", "id22")])
    assert stream.failed_in(compass) == {("emil", "id22")}
    expected = plan_configurations(
        domain, compass, ("do-cross-door", "pippi", "door1"), top=3, require_terminating=True
    )
    assert stream.take(3, compass) == expected and stream.resumed
    assert expected[0] == next(c for c in first if not uses(c, [("emil", "id22")]))
    assert stream.failed_in(state) is None  # fewer failures than a take dropped: the search lost those


# --------------------------------------------------------------------------- execution's events

FIGURES = ("expanded", "nodes_saved", "configuration_calls", "configuration_calls_saved", "resumed")


def executed(name, *, incremental=True, parallel=True):
    execution = dataclasses.replace(load_execution(os.path.join(ROOT, name)), incremental=incremental)
    return execute(execution, parallel=parallel)


def without_figures(events):
    return [{k: v for k, v in e.items() if k not in FIGURES} for e in events]


def test_a_goal_re_configured_after_a_failure_continues_its_search_and_says_so():
    inc, fresh = (
        executed("scenarios/exp1-cross-door.toml"),
        executed("scenarios/exp1-cross-door.toml", incremental=False),
    )
    assert without_figures(inc["events"]) == without_figures(fresh["events"])  # the same run, event for event
    [event] = inc["reconfigurations"]
    [scratch] = fresh["reconfigurations"]
    assert event["resumed"] and not scratch["resumed"] and scratch["nodes_saved"] == 0
    assert event["expanded"] + event["nodes_saved"] == scratch["expanded"] > 0
    goal_plans = [e for e in inc["events"] if e["type"] == "plan"]
    assert all({"expanded", "nodes_saved", "resumed"} <= set(e) for e in goal_plans)


def test_a_replan_carries_what_its_searches_expanded_and_saved():
    inc, fresh = executed("scenarios/exp6-replan.toml"), executed("scenarios/exp6-replan.toml", incremental=False)
    assert without_figures(inc["events"]) == without_figures(fresh["events"])
    [replan], [scratch] = inc["replans"], fresh["replans"]
    for e in (replan, scratch):
        assert {"expanded", "nodes_saved", "configuration_calls", "configuration_calls_saved"} <= set(e)
    assert replan["expanded"] + replan["nodes_saved"] == scratch["expanded"]
    assert replan["configuration_calls"] + replan["configuration_calls_saved"] == scratch["configuration_calls"]
    assert replan["configuration_calls_saved"] > 0  # the dark kitchen's generations of the first plan
    plans = [e for e in inc["events"] if e["type"] == "plan"]
    assert len(plans) == 2 and all("configuration_calls" in e for e in plans)


def test_a_stored_alternative_taking_over_searches_nothing(tmp_path, capsys):
    code, out, _ = run_cli(
        capsys, "execute", os.path.join(ROOT, "examples", "warehouse", "warehouse.toml"), "--sequential", "--json",
        "--trace", str(tmp_path / "w.mcap"),
    )  # fmt: skip
    assert code == 0
    [event] = json.loads(out)["reconfigurations"]
    assert (event["expanded"], event["nodes_saved"], event["resumed"]) == (0, 0, False)
