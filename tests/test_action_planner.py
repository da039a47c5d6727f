"""The action planner (Section 5.4.2): cheapest plans, the h_max relaxation, the kept transition
graph with edge removal (Figures 5.5-5.6), the length bound and plan enumeration.

Random domains use the whole precondition language (binding groups, negation, equality of state
variables, exists, forall, or) and multi-valued state variables; an explicit breadth-first
enumeration of the reachable states is the oracle for optimal costs, the heuristic's
admissibility and consistency, bounded plans, removal and enumeration.
"""

import heapq
import time

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from peisplan.errors import InputError
from peisplan.lang.formulas import holds
from peisplan.lang.model import Domain
from peisplan.lang.parser import parse_domain, parse_formula, parse_state
from peisplan.lang.reader import read_one
from peisplan.planning.action_planner import ActionPlanner
from peisplan.planning.actions import Successors, advance, applicable_actions, resources_at_max, state_key
from peisplan.planning.heuristics import admissible_heuristics, make_heuristic
from peisplan.planning.heuristics.hmax import HMax
from peisplan.planning.search import INF, PlanningTimeout

# --------------------------------------------------------------------------- random domains

TESTS = [
    "(p ?x)",
    "(not (p ?y))",
    "(q ?x ?y)",
    "(not (q ?y ?x))",
    "(loc ?x = l1)",
    "(not (loc ?y = l3))",
    "(= (loc ?x) (loc ?y))",
    "(not (= ?x ?y))",
    "(= ?l l2)",
    "(not (= ?l l1))",
    "(exists (?z) (and (obj ?z) (p ?z) (not (= ?z ?x))))",
    "(or (p ?y) (q ?x ?x))",
    "(forall (?z) (or (not (obj ?z)) (not (loc ?z = l3))))",
    "(not (flag))",
    "(flag)",
    "(mode = m2)",
    "(not (mode = m1))",
    "(cl-user::exists (?z) (q ?z ?y))",
]
EFFECTS = [
    "(p ?x)",
    "(not (p ?x))",
    "(p ?y)",
    "(not (p ?y))",
    "(q ?x ?y)",
    "(not (q ?x ?y))",
    "(loc ?x = l1)",
    "(loc ?x = l2)",
    "(loc ?y = l3)",
    "(loc ?x = ?l)",
    "(flag)",
    "(not (flag))",
    "(mode = m2)",
    "(mode = m3)",
]
GOALS = [
    "(p o1)",
    "(not (p o2))",
    "(q o1 o2)",
    "(q o2 o2)",
    "(loc o2 = l3)",
    "(loc o1 = l2)",
    "(flag)",
    "(mode = m3)",
    "(exists (?z) (and (obj ?z) (p ?z) (loc ?z = l1)))",
    "(or (q o2 o1) (mode = m2))",
    "(= (loc o1) (loc o2))",
]


@st.composite
def action_problems(draw, max_actions=6, costs=(1,)):
    n = draw(st.integers(2, max_actions))
    forms = []
    for k in range(n):
        t1 = draw(st.sampled_from(["", "", "", *TESTS[:4], "(flag)", "(not (flag))"]))
        tests = draw(st.lists(st.sampled_from(TESTS + [""] * 6), max_size=2).map(lambda ts: [t for t in ts if t]))
        t2 = tests[0] if len(tests) == 1 else ("(and " + " ".join(tests) + ")" if tests else "")
        t1 = t1.replace("?y", "?x").replace("?l", "?x")
        effects = draw(st.lists(st.sampled_from(EFFECTS), min_size=1, max_size=3, unique=True))
        cost = draw(st.sampled_from(costs))
        forms.append(
            f"(action :name (a{k} ?x ?y)\n"
            f"  :precond (((?x) (obj ?x) {t1}) ((?y ?l) (loc ?y = ?l) {t2}))\n"
            f"  :results ({' '.join(effects)})\n  :cost {cost})"
        )
    facts = [
        "(obj o1)",
        "(obj o2)",
        f"(loc o1 = {draw(st.sampled_from(['l1', 'l2', 'l3']))})",
        f"(loc o2 = {draw(st.sampled_from(['l1', 'l2', 'l3']))})",
        "(mode = m1)",
    ]
    for fact in ["(p o1)", "(p o2)", "(q o1 o2)", "(q o2 o1)", "(flag)", "(flag = f)"]:
        if draw(st.booleans()):
            if fact == "(flag = f)" and "(flag)" in facts:
                continue
            facts.append(fact)
    produced = sorted(
        {
            e.replace("?x", o).replace("?y", o).replace("?l", "l2")
            for f in forms
            for e in EFFECTS
            if e in f
            for o in ("o1", "o2")
        }
    )
    goals = draw(st.lists(st.sampled_from(GOALS + produced * 3), min_size=1, max_size=3, unique=True))
    task = goals[0] if len(goals) == 1 else "(and " + " ".join(goals) + ")"
    domain = parse_domain("\n".join(forms), "<random>")
    state = parse_state("(state " + " ".join(facts) + ")", "<random>")
    return domain, state, parse_formula(read_one(task)), task


@st.composite
def chain_problems(draw, costs=(1,)):
    """Robots on a random graph of places with doors: deeper plans whose deletes matter."""
    n = draw(st.integers(3, 5))
    places = [f"l{i}" for i in range(1, n + 1)]
    adj = {(places[i], places[i + 1]) for i in range(n - 1)}
    adj |= set(draw(st.lists(st.tuples(st.sampled_from(places), st.sampled_from(places)), max_size=3)))
    facts = [f"(adj {a} {b})" for a, b in sorted(adj) if a != b] + [f"(adj {b} {a})" for a, b in sorted(adj) if a != b]
    facts += [
        "(obj o1)",
        "(obj o2)",
        f"(loc o1 = {draw(st.sampled_from(places))})",
        f"(loc o2 = {draw(st.sampled_from(places))})",
    ]
    doors = draw(st.lists(st.sampled_from(places), max_size=2, unique=True))
    facts += [f"(door {d})" for d in doors]
    collide = draw(st.booleans())
    test = "(not (exists (?z) (and (obj ?z) (loc ?z = ?t))))" if collide else "t"
    c1, c2, c3 = (draw(st.sampled_from(costs)) for _ in range(3))
    domain = f"""
(action :name (move ?x ?t)
  :precond (((?x ?f) (loc ?x = ?f)) ((?t) (adj ?f ?t) (and {test} (or (not (door ?t)) (open ?t)))))
  :results ((loc ?x = ?t)) :cost {c1})
(action :name (open ?d)
  :precond (((?d) (door ?d) (and (not (open ?d)) (exists (?z ?f) (and (loc ?z = ?f) (adj ?f ?d))))))
  :results ((open ?d)) :cost {c2})
(action :name (close ?d)
  :precond (((?d) (open ?d) (forall (?z) (not (loc ?z = ?d)))))
  :results ((not (open ?d))) :cost {c3})
"""
    goals = draw(
        st.lists(
            st.sampled_from(
                [
                    f"(loc o1 = {places[-1]})",
                    f"(loc o2 = {places[0]})",
                    "(= (loc o1) (loc o2))",
                    f"(not (open {doors[0]}))" if doors else "t",
                    f"(loc o2 = {places[-1]})",
                ]
            ),
            min_size=1,
            max_size=3,
            unique=True,
        )
    )
    task = "(and " + " ".join(goals) + ")"
    return (
        parse_domain(domain, "<chain>"),
        parse_state("(state " + " ".join(facts) + ")"),
        parse_formula(read_one(task)),
        task,
    )


def any_problems(costs=(1,)):
    return st.one_of(action_problems(costs=costs), chain_problems(costs=costs))


def explore(domain, state, limit=20000):
    """Every reachable state (by key) and its edges, by plain applicable_actions (no memo)."""
    states = {state_key(state): state}
    edges = {}
    frontier = [state]
    while frontier:
        s = frontier.pop()
        k = state_key(s)
        out = []
        for a in applicable_actions(domain, s):
            t = advance(s, a.effects)
            tk = state_key(t)
            if tk == k:
                continue
            out.append((a, tk))
            if tk not in states:
                states[tk] = t
                frontier.append(t)
                assert len(states) < limit
        edges[k] = out
    return states, edges


def cost_to_go(states, edges, task, removed=()):
    """Exact optimal cost from every state to a task state (reverse Dijkstra)."""
    rev = {k: [] for k in states}
    for k, out in edges.items():
        for a, t in out:
            if (k, a) not in removed:
                rev[t].append((k, a.cost))
    dist = {k: 0 for k, s in states.items() if holds(task, {}, s)}
    heap = [(0, k) for k in dist]
    heapq.heapify(heap)
    done = set()
    while heap:
        d, k = heapq.heappop(heap)
        if k in done:
            continue
        done.add(k)
        for p, c in rev[k]:
            if d + c < dist.get(p, INF):
                dist[p] = d + c
                heapq.heappush(heap, (d + c, p))
    return dist


def bounded_cost(states, edges, task, root, m):
    """Cheapest cost with at most m actions from root (dynamic programming over steps)."""
    best = {k: (0 if holds(task, {}, s) else INF) for k, s in states.items()}
    for _ in range(m):
        best = {k: min([best[k]] + [a.cost + best[t] for a, t in edges[k]]) for k in states}
    return best[root]


def check_plan(domain, state, task, plan):
    s = state
    assert plan.states[0] == state
    for a, before in zip(plan.actions, plan.states):
        assert before == s
        assert a in applicable_actions(domain, s)
        s = advance(s, a.effects)
    assert s == plan.states[-1]
    assert holds(task, {}, s)
    assert plan.cost == sum(a.cost for a in plan.actions)


# --------------------------------------------------------------------------- properties


@pytest.mark.parametrize("heuristic", admissible_heuristics())
@settings(max_examples=50)
@given(any_problems(costs=(1,)))
def test_unit_cost_plans_are_shortest_and_h_is_admissible_and_consistent(heuristic, problem):
    domain, state, task, _ = problem
    states, edges = explore(domain, state)
    dist = cost_to_go(states, edges, task)
    h = make_heuristic(heuristic, domain, state, task)
    for k, s in states.items():
        hs = h(s)
        assert hs <= dist.get(k, INF), "h_max overestimates"
        for a, t in edges[k]:
            assert hs <= a.cost + h(states[t]), "h_max is not consistent"
    planner = ActionPlanner(domain, state, task, max_length=len(states), heuristic=heuristic)
    plan = planner.plan()
    root = state_key(state)
    if root not in dist:
        assert plan is None
        return
    assert plan is not None and plan.cost == dist[root]
    check_plan(domain, state, task, plan)


@settings(max_examples=40)
@given(any_problems(costs=(0, 1, 2, 3)), st.integers(0, 6))
def test_cheapest_plan_within_the_length_bound(problem, m):
    domain, state, task, _ = problem
    states, edges = explore(domain, state)
    expected = bounded_cost(states, edges, task, state_key(state), m)
    plan = ActionPlanner(domain, state, task, max_length=m).plan()
    if expected == INF:
        assert plan is None
    else:
        assert plan is not None and plan.cost == expected and len(plan) <= m
        check_plan(domain, state, task, plan)


@settings(max_examples=40)
@given(any_problems(costs=(1, 2)), st.integers(0, 5))
def test_removing_an_edge_gives_the_cheapest_plan_avoiding_exactly_that_edge(problem, pick):
    domain, state, task, _ = problem
    states, edges = explore(domain, state)
    planner = ActionPlanner(domain, state, task, max_length=len(states))
    removed = set()
    for _ in range(3):
        plan = planner.plan()
        dist = cost_to_go(states, edges, task, removed)
        if plan is None:
            assert state_key(state) not in dist
            return
        assert plan.cost == dist[state_key(state)]
        check_plan(domain, state, task, plan)
        assert not any((state_key(s), a) in removed for s, a in zip(plan.states, plan.actions))
        if not plan.actions:
            return
        i = pick % len(plan.actions)
        planner.remove(plan.states[i], plan.actions[i])
        removed.add((state_key(plan.states[i]), plan.actions[i]))


@settings(max_examples=30)
@given(action_problems(max_actions=3, costs=(1, 2)), st.integers(0, 3))
def test_iter_plans_enumerates_every_plan_within_the_bound_cheapest_first(problem, m):
    domain, state, task, _ = problem
    states, edges = explore(domain, state)
    expected = []

    def paths(k, depth, acc, cost):
        if holds(task, {}, states[k]):
            expected.append((cost, tuple(str(a) for a in acc)))
        if depth == m:
            return
        for a, t in edges[k]:
            paths(t, depth + 1, acc + [a], cost + a.cost)

    paths(state_key(state), 0, [], 0)
    planner = ActionPlanner(domain, state, task, max_length=m)
    got = [(p.cost, tuple(p.texts())) for p in planner.iter_plans(m)]
    assert sorted(got) == sorted(expected)
    assert [c for c, _ in got] == sorted(c for c, _ in got)


@settings(max_examples=30)
@given(action_problems())
def test_memoised_successors_equal_plain_applicability(problem):
    domain, state, task, _ = problem
    states, _ = explore(domain, state)
    succ = Successors(domain, state)
    for s in states.values():
        assert succ(domain, s) == applicable_actions(domain, s)


@settings(max_examples=30)
@given(action_problems())
def test_infinite_heuristic_means_unreachable(problem):
    domain, state, task, _ = problem
    h = HMax(domain, state, task)
    if h(state) == INF:
        states, edges = explore(domain, state)
        assert not cost_to_go(states, edges, task)


# --------------------------------------------------------------------------- the thesis's figures

FIGURE_5_5 = """
(action :name (move ?n) :precond (((?n ?f ?t) (edge ?n ?f ?t) (pos r = ?f))) :results ((pos r = ?t)))
"""
# The transition graph of Figures 5.5 and 5.6 as edges ``(edge NAME FROM TO)``; a6 is listed before
# a5, so the first plan is <a1, a6, a7>; without a6 in s1 it is <a1, a5, a8>.
FIGURE_5_5_STATE = """(state (pos r = s0)
  (edge a1 s0 s1) (edge a3 s0 s2) (edge a6 s0 s3)
  (edge a6 s1 s4) (edge a5 s1 s6) (edge a3 s3 s7) (edge a6 s2 s7)
  (edge a7 s4 g) (edge a8 s6 g) (edge a2 s7 s8) (edge a4 s8 g))"""


def test_figures_5_5_and_5_6_remove_an_action_in_one_state_only():
    domain = parse_domain(FIGURE_5_5)
    state = parse_state(FIGURE_5_5_STATE)
    task = parse_formula(read_one("(pos r = g)"))
    planner = ActionPlanner(domain, state, task)
    first = planner.plan()
    assert first.texts() == ["(move a1)", "(move a6)", "(move a7)"]
    planner.remove(first.states[1], first.actions[1])  # a6 in s1
    second = planner.plan()
    assert second.texts() == ["(move a1)", "(move a5)", "(move a8)"]
    planner.remove(second.states[1], second.actions[1])  # a5 in s1
    third = planner.plan()  # a6 is still usable in s0 and s2
    assert third.cost == 4 and "(move a6)" in third.texts()
    assert planner.stats.removed_edges == 2


def test_the_transition_graph_is_kept_between_searches():
    domain = parse_domain(FIGURE_5_5)
    state = parse_state(FIGURE_5_5_STATE)
    planner = ActionPlanner(domain, state, parse_formula(read_one("(pos r = g)")))
    plan = planner.plan()
    known = len(planner.graph)
    planner.remove(plan.states[1], plan.actions[1])
    planner.plan()
    assert planner.stats.states <= len(planner.graph) and len(planner.graph) >= known
    evaluations = planner.stats.heuristic_evaluations
    planner.plan()
    assert planner.stats.heuristic_evaluations == evaluations  # nothing recomputed


def test_resources_are_back_at_their_maximum_after_the_first_step():
    domain = parse_domain("(action :name (go ?x) :precond (((?x) (room ?x) (not (in r = ?x)))) :results ((in r = ?x)))")
    state = parse_state("(state (room a) (room b) (in r = a) (re laser r l1 0 1) (re cam r c1 1 2))")
    plan = ActionPlanner(domain, state, parse_formula(read_one("(in r = b)"))).plan()
    assert plan.states[0].resource(("laser", "r", "l1")) == (0, 1)
    assert plan.states[1].resource(("laser", "r", "l1")) == (1, 1)
    assert plan.states[1].resource(("cam", "r", "c1")) == (2, 2)
    assert resources_at_max(plan.states[1]) is plan.states[1]


def test_an_action_that_changes_nothing_is_never_planned():
    domain = parse_domain(
        "(action :name (stay) :results ((in r = a)))\n"
        "(action :name (go) :precond ((in r = a)) :results ((in r = b)) :cost 5)"
    )
    state = parse_state("(state (in r = a))")
    plan = ActionPlanner(domain, state, parse_formula(read_one("(in r = b)"))).plan()
    assert plan.texts() == ["(go)"] and plan.cost == 5


def test_task_already_true_gives_the_empty_plan():
    domain = parse_domain(FIGURE_5_5)
    state = parse_state(FIGURE_5_5_STATE)
    plan = ActionPlanner(domain, state, parse_formula(read_one("(pos r = s0)"))).plan()
    assert plan.actions == () and plan.cost == 0 and plan.states == (state,)


def test_unreachable_task_is_found_without_search():
    domain = parse_domain(FIGURE_5_5)
    state = parse_state(FIGURE_5_5_STATE)
    planner = ActionPlanner(domain, state, parse_formula(read_one("(pos r = nowhere)")))
    assert planner.unreachable and planner.plan() is None and planner.stats.expanded == 0


def test_no_action_operators_is_an_input_error():
    with pytest.raises(InputError, match="no action operators"):
        ActionPlanner(Domain(), parse_state("(state (a))"), parse_formula(read_one("(a)")))


def test_deadline_stops_a_large_search():
    toggles = "\n".join(
        f"(action :name (flip{i}) :precond ((not (b{i}))) :results ((b{i})))\n"
        f"(action :name (unflip{i}) :precond ((b{i})) :results ((not (b{i}))))"
        for i in range(10)
    )
    domain = parse_domain(toggles)
    task = parse_formula(read_one("(and (b0) (not (b0)))"))  # never true, but not in the relaxation
    planner = ActionPlanner(domain, parse_state("(state)"), task, max_length=30, deadline=time.monotonic() - 1)
    assert not planner.unreachable
    with pytest.raises(PlanningTimeout):
        planner.plan()
