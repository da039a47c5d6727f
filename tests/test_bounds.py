"""Bounded work (issues 13 and 20): one budget — seconds and search nodes — checked inside every search,
no default bound on plan length, and a failed run that names each bound that cut its search.

No timing asserts: a time limit is tested by the status it gives and by the run having ended."""

import json
import os
import subprocess
import sys
import time

import pytest
from conftest import DATA, ROOT, run_cli

from peisplan.lang.files import load_domain, load_state, read_task
from peisplan.lang.parser import parse_domain, parse_formula, parse_state
from peisplan.lang.reader import read_one
from peisplan.planning.action_planner import ActionPlanner
from peisplan.planning.budget import Budget, BudgetExceeded, NodeLimitReached, PlanningTimeout
from peisplan.planning.config_planner import SearchStats, plan_configurations
from peisplan.planning.config_plans import plan_task
from peisplan.planning.results import Limit, Status
from peisplan.planning.search import astar

BOOM = ["--domain", os.path.join(DATA, "boom.dom"), "--state", os.path.join(DATA, "boom.state")]
NEWS = ["--domain", os.path.join(DATA, "task-news.dom"), "--state", os.path.join(DATA, "task-news.state")]
DOOR = ["--domain", os.path.join(DATA, "door.dom"), "--state", os.path.join(DATA, "door.state")]
SCENARIOS = os.path.join(ROOT, "scenarios")


def plan_json(capsys, *args, code=0):
    got, out, err = run_cli(capsys, "plan", *args)
    assert got == code, err
    assert err.count("\n") == (0 if code == 0 else 1)
    return json.loads(out), err


def limits(d):
    return [(x["name"], x["value"]) for x in d["limits"]]


# --------------------------------------------------------------------------- the budget


def test_the_node_limit_is_exact_and_named():
    budget = Budget(max_nodes=10)
    budget.spend(4)
    budget.spend(6)
    with pytest.raises(NodeLimitReached) as exc:
        budget.spend(1)
    assert exc.value.limit == "max_nodes" and exc.value.value == 10
    assert "limit of 10 search nodes (--max-nodes 10)" in str(exc.value)
    assert isinstance(exc.value, BudgetExceeded) and budget.nodes == 11


def test_a_spent_time_limit_is_named_with_what_was_being_done():
    budget = Budget(timeout=1, start=time.monotonic() - 10, every=4)  # started ten seconds ago
    budget.doing = ("generating configurations for", "(goto a b)")
    budget.spend(3)
    with pytest.raises(PlanningTimeout) as exc:
        budget.spend(1)
    assert exc.value.limit == "timeout" and exc.value.value == 1
    assert str(exc.value) == "timed out after 1 s (--timeout 1) while generating configurations for (goto a b)"


def test_no_limits_never_stop_and_bad_limits_are_refused():
    budget = Budget()
    budget.spend(10**9)
    assert not budget.limited
    for bad in (
        {"timeout": 0},
        {"timeout": float("nan")},
        {"timeout": float("inf")},
        {"max_nodes": 0},
        {"max_nodes": 2.5},
    ):
        with pytest.raises(ValueError):
            Budget(**bad)


def test_astar_charges_the_nodes_it_queues_and_says_how_deep_it_got():
    class Counts:
        expanded = 0
        deepest = 0

    def successors(i):
        yield "next", i + 1, 1, 0

    counts, budget = Counts(), Budget(max_nodes=30)
    with pytest.raises(NodeLimitReached):
        next(astar(0, 0, successors, lambda i: i == 100, max_depth=None, budget=budget, counts=counts))
    assert budget.nodes == 31 and counts.deepest == 30


# --------------------------------------------------------------------------- issue 20: no default length cap


def chain_domain(n):
    """(step i) moves a token from p_i to p_{i+1}: the only plan has n actions."""
    domain = parse_domain(
        "(action :name (step ?a ?b) :precond (((?a) (at ?a)) ((?b) (next ?a ?b))) :results ((at ?b) (not (at ?a))))"
    )
    state = parse_state("(state (at p0) " + " ".join(f"(next p{i} p{i + 1})" for i in range(n)) + ")")
    return domain, state, parse_formula(read_one(f"(at p{n})"))


def test_plans_longer_than_the_old_default_of_twelve_are_found():
    domain, state, task = chain_domain(20)
    plan = ActionPlanner(domain, state, task).plan()
    assert plan is not None and len(plan) == 20
    assert ActionPlanner(domain, state, task, max_length=12).plan() is None
    result = plan_task(domain, state, task, mode="independent")
    assert result.ok and len(result.steps) == 20


def test_without_a_length_bound_an_exhausted_search_is_unsolvable():
    flips = "\n".join(
        f"(action :name (flip{i}) :precond ((not (b{i}))) :results ((b{i})))\n"
        f"(action :name (unflip{i}) :precond ((b{i})) :results ((not (b{i}))))"
        for i in range(4)
    )
    task = parse_formula(read_one("(and (b0) (not (b0)))"))  # never true, but not in the relaxation
    result = plan_task(parse_domain(flips), parse_state("(state)"), task, mode="independent")
    # every b_i unset, true or false: 3^4 states
    assert result.status is Status.UNSOLVABLE and "searched all 81 reachable states" in result.reason
    bounded = plan_task(parse_domain(flips), parse_state("(state)"), task, mode="independent", max_length=2)
    assert bounded.status is Status.BOUND_EXHAUSTED and bounded.limits == (Limit("max_length", 2),)


def test_max_length_is_named_when_it_stops_the_search(capsys):
    d, err = plan_json(capsys, *NEWS, "--task", "(holding johanna paper)", "--max-length", "3", code=1)
    assert d["status"] == "bound_exhausted" and limits(d) == [("max_length", 3)]
    assert "at most 3 actions" in d["reason"] and "--max-length 3" in d["reason"] and "--max-length 3" in err


# --------------------------------------------------------------------------- issue 13's reproducer


def test_the_reproducer_goal_stops_at_the_timeout(capsys):
    d, err = plan_json(capsys, *BOOM, "--goal", "(boom r)", "--timeout", "0.3", code=1)
    assert d["status"] == "timeout" and limits(d) == [("timeout", 0.3)] and d["configurations"] == []
    assert "timed out after 0.3 s (--timeout 0.3) while searching configurations for (boom r)" in d["reason"]
    assert err.startswith("peisplan: timed out")


def test_the_reproducer_task_stops_at_the_timeout_inside_configuration_planning(capsys):
    d, _ = plan_json(capsys, *BOOM, "--task", "(boomed r)", "--timeout", "0.3", code=1)
    assert d["status"] == "timeout" and limits(d) == [("timeout", 0.3)] and d["steps"] == []
    assert "while generating configurations for (explode r) at position 1" in d["reason"]
    assert "searched plans of up to 1 action(s)" in d["reason"]


@pytest.mark.parametrize(
    "form",
    [
        ["--goal", "(boom r)"],
        ["--goal", "(boom r)", "--top", "3"],
        ["--task", "(boomed r)"],
        ["--task", "(boomed r)", "--parallel"],
        ["--task", "(boomed r)", "--mode", "integrated"],
    ],
)
def test_the_reproducer_stops_at_the_node_limit_which_bounds_memory(capsys, form):
    d, _ = plan_json(capsys, *BOOM, *form, "--max-nodes", "500", code=1)
    assert d["status"] == "bound_exhausted" and limits(d) == [("max_nodes", 500)]
    assert "limit of 500 search nodes (--max-nodes 500)" in d["reason"]
    assert 500 < d["stats"]["nodes"] <= 500 + 10  # one expansion's children past the limit at most


def test_the_library_call_is_bounded_too():
    domain, state = load_domain([os.path.join(DATA, "boom.dom")]), load_state([os.path.join(DATA, "boom.state")])
    result = plan_task(domain, state, read_task("(boomed r)"), timeout=0.2)
    assert result.status is Status.TIMEOUT and result.limits[0] == Limit("timeout", 0.2)
    with pytest.raises(NodeLimitReached) as exc:
        plan_configurations(domain, state, ("boom", "r"), budget=Budget(max_nodes=100))
    assert exc.value.found == ()


def test_configurations_found_before_the_limit_stay_in_the_json(capsys):
    every, _ = plan_json(capsys, os.path.join(SCENARIOS, "sec3.6-cross-door-all.toml"), "--all")
    assert [c["cost"] for c in every["configurations"]] == [23, 37, 52, 55]
    d, _ = plan_json(
        capsys, os.path.join(SCENARIOS, "sec3.6-cross-door-all.toml"), "--all", "--max-nodes", "20", code=1
    )
    assert d["status"] == "bound_exhausted" and limits(d) == [("max_nodes", 20)]
    assert d["configurations"] == every["configurations"][:2]  # the cheapest, in cost order
    assert "the 2 cheapest found so far are listed" in d["reason"]


def test_timeout_is_accepted_with_a_goal_and_changes_nothing_when_not_reached(capsys):
    plain = run_cli(capsys, "plan", *DOOR, "--goal", "(do-cross-door pippi door1)")
    bounded = run_cli(
        capsys, "plan", *DOOR, "--goal", "(do-cross-door pippi door1)", "--timeout", "30", "--max-nodes", "100000"
    )
    assert plain[0] == bounded[0] == 0 and plain[1] == bounded[1]


def test_several_tasks_share_one_budget(capsys):
    one, _ = plan_json(capsys, *NEWS, "--task", "(holding johanna paper)")
    d, _ = plan_json(
        capsys,
        *NEWS,
        "--task",
        "(holding johanna paper)",
        "--task",
        "(at pippi = bed)",
        "--max-nodes",
        str(one["stats"]["nodes"] + 50),
        code=1,
    )
    assert d["status"] == "bound_exhausted" and limits(d) == [("max_nodes", one["stats"]["nodes"] + 50)]
    assert d["tasks"][0]["status"] == "optimal" and d["tasks"][1]["status"] == "bound_exhausted"


def test_the_merge_into_a_schedule_is_bounded_by_the_same_budget(capsys):
    exp8 = os.path.join(SCENARIOS, "exp8-get-milk.toml")
    planned, _ = plan_json(capsys, exp8, "--parallel")
    nodes = planned["stats"]["nodes"]
    d, _ = plan_json(capsys, exp8, "--parallel", "--max-nodes", str(nodes + 1), code=1)
    assert d["status"] == "bound_exhausted" and limits(d) == [("max_nodes", nodes + 1)]
    assert "while merging the plan into a parallel schedule" in d["reason"]
    assert d["actions"] == planned["actions"] and "schedule" not in d


def test_iterative_deepening_without_bounds_runs_until_the_budget(capsys):
    d, _ = plan_json(
        capsys, *NEWS, "--task", "(at pippi = bed)", "--iterative-deepening", "--max-nodes", "20000", code=1
    )
    assert d["status"] == "bound_exhausted" and "iterative deepening had reached m = " in d["reason"]


def test_iterative_deepening_with_a_length_bound_ends_where_configurations_stop_growing(capsys):
    d, _ = plan_json(capsys, *NEWS, "--task", "(at pippi = bed)", "--iterative-deepening", "--max-length", "3", code=1)
    assert d["status"] == "no_configuration" and limits(d) == [("max_length", 3)]
    assert (
        "iterative deepening found no configuration plan with at most 3 actions and configurations of any size"
        in d["reason"]
    )


# --------------------------------------------------------------------------- configurations per action

# (prep r) has five configurations: four cheap ones that leave the robot rough, one dear one that
# leaves it smooth; (finish r) needs it smooth. The fifth configuration is the only way.
PREP = """
(functionality :name (cheap ?r ?id) :postcond ((mode ?r = rough)) :term t :cost 1)
(functionality :name (dear ?r ?id) :postcond ((mode ?r = smooth)) :term t :cost 5)
(functionality :name (finisher ?r ?id) :precond ((mode ?r = smooth)) :term t :cost 1)
(functionality :name (helper ?r ?id) :cost 1)
(method :name (prepare ?r) :body ((?f (cheap ?r ?id))))
(method :name (prepare ?r) :body ((?f (cheap ?r ?id)) (?h (helper ?r ?hid))))
(method :name (prepare ?r) :body ((?f (dear ?r ?id))))
(action :name (prep ?r) :precond (((?r) (robot ?r)) (not (prepared ?r))) :results ((prepared ?r))
  :execute (prepare ?r))
(action :name (finish ?r) :precond (((?r) (robot ?r)) (prepared ?r)) :results ((finished ?r))
  :execute (finisher ?r ?id))
"""
PREP_STATE = (
    "(state (robot r) (mode r = rough) (funct r cheap c1) (funct r cheap c2) (funct r helper h1) "
    "(funct r dear d1) (funct r finisher f1))"
)


@pytest.fixture
def prep(tmp_path):
    (tmp_path / "prep.dom").write_text(PREP)
    (tmp_path / "prep.state").write_text(PREP_STATE)
    return ["--domain", str(tmp_path / "prep.dom"), "--state", str(tmp_path / "prep.state"), "--task", "(finished r)"]


def test_configurations_per_action_grow_as_needed_by_default(capsys, prep):
    default, _ = plan_json(capsys, *prep)
    every, _ = plan_json(capsys, *prep, "--configs-per-action", "all")
    assert default["status"] == every["status"] == "optimal"
    assert default["actions"] == every["actions"] == ["(prep r)", "(finish r)"]
    chosen = [f["name"] for f in default["steps"][0]["configuration"]["functionalities"]]
    assert chosen == ["(dear r d1)"] and default["steps"] == every["steps"]
    assert default["stats"]["configuration_planner_calls"] > every["stats"]["configuration_planner_calls"]


def test_configs_per_action_is_named_when_it_cut_the_search(capsys, prep):
    d, _ = plan_json(capsys, *prep, "--configs-per-action", "3", code=1)
    assert d["status"] == "no_configuration" and limits(d) == [("configs_per_action", 3)]
    assert "(--configs-per-action 3) stopped 1 generation(s) with more configurations possible" in d["reason"]


def test_configuration_order_does_not_depend_on_how_many_are_asked_for():
    domain = load_domain([os.path.join(ROOT, "domains", "cross-door.dom")])
    state = load_state([os.path.join(SCENARIOS, "sec3.6-cross-door-all.state")])
    goal = ("do-cross-door", "pippi", "door1")
    every = plan_configurations(domain, state, goal)
    for k in range(1, len(every) + 1):
        stats = SearchStats()
        top = plan_configurations(domain, state, goal, top=k, stats=stats)
        assert [c.signature() for c in top] == [c.signature() for c in every[:k]]
        assert stats.stopped_at_top == (k < len(every))


# --------------------------------------------------------------------------- functionalities per configuration


def test_max_functionalities_is_named_for_a_goal(capsys):
    d, err = plan_json(capsys, *DOOR, "--goal", "(do-cross-door pippi door1)", "--max-functionalities", "3", code=1)
    assert d["status"] == "bound_exhausted" and limits(d) == [("max_functionalities", 3)]
    assert "(--max-functionalities 3) pruned" in d["reason"] and "--max-functionalities 3" in err


def test_max_functionalities_is_named_for_a_task(capsys):
    d, _ = plan_json(capsys, *NEWS, "--task", "(holding johanna paper)", "--max-functionalities", "1", code=1)
    assert d["status"] == "no_configuration" and ("max_functionalities", 1) in limits(d)
    assert "(--max-functionalities 1) pruned partial configurations" in d["reason"]


# --------------------------------------------------------------------------- planning inside execute


def peisplan(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "peisplan.cli", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=300,
        env=dict(os.environ, PYTHONPATH=ROOT),
    )


def test_execute_passes_the_limits_to_its_planning(tmp_path):
    proc = peisplan(
        "execute",
        os.path.join(SCENARIOS, "exp5-reconfigure.toml"),
        "--json",
        "--max-nodes",
        "5",
        "--trace",
        str(tmp_path / "t.mcap"),
    )
    assert proc.returncode == 1, proc.stderr
    out = json.loads(proc.stdout)
    assert out["outcome"] == "failure" and "(--max-nodes 5)" in out["reason"]
    proc = peisplan(
        "execute",
        os.path.join(SCENARIOS, "exp1-cross-door.toml"),
        "--json",
        "--max-nodes",
        "5",
        "--trace",
        str(tmp_path / "g.mcap"),
    )
    assert proc.returncode == 1 and "(--max-nodes 5) while searching configurations for the goal" in proc.stdout
    proc = peisplan("execute", os.path.join(SCENARIOS, "exp5-reconfigure.toml"), "--timeout", "0")
    assert proc.returncode == 2 and "--timeout" in proc.stderr
