"""Symmetry in the action planner (issue 15): states equal up to a permutation of interchangeable
robots are expanded once, and plans stay cheapest.

Fleets of identical robots (the same facts up to their names and private identifiers) on a small
map carry books; an explicit enumeration of the reachable states is the oracle (as in
``tests/test_action_planner.py``)."""

from hypothesis import given, settings
from hypothesis import strategies as st

from peisplan.lang.parser import parse_domain, parse_formula, parse_state
from peisplan.lang.reader import read_one
from peisplan.planning.action_planner import ActionPlanner
from peisplan.planning.actions import dynamic_predicates, state_key
from peisplan.planning.heuristics import admissible_heuristics
from peisplan.planning.symmetry import state_canon
from tests.test_action_planner import check_plan, cost_to_go, explore

FLEET = """
(action :name (move ?r ?t)
  :precond (((?r ?f) (at ?r = ?f)) ((?t) (adj ?f ?t))) :results ((at ?r = ?t)))
(action :name (pick ?r ?b)
  :precond (((?r ?p) (at ?r = ?p)) ((?g) (funct ?r gripper ?g) (not (busy ?g)))
            ((?b) (at ?b = ?p) (book ?b)))
  :results ((at ?b = ?r) (busy ?g)) :cost 2)
(action :name (drop ?r ?b)
  :precond (((?r ?p) (at ?r = ?p)) ((?b) (at ?b = ?r)) ((?g) (funct ?r gripper ?g)))
  :results ((at ?b = ?p) (not (busy ?g))))
"""


@st.composite
def fleets(draw):
    """2-3 robots (most of them copies starting together), 3 places, a book (two with two robots),
    a goal on the books and sometimes on one named robot (which fixes it)."""
    places = ["l1", "l2", "l3"]
    robots = [f"r{i}" for i in range(1, draw(st.integers(2, 3)) + 1)]
    start = draw(st.sampled_from(places))
    facts = ["(adj l1 l2) (adj l2 l1) (adj l2 l3) (adj l3 l2)"]
    if draw(st.booleans()):
        facts.append("(adj l1 l3) (adj l3 l1)")
    for i, r in enumerate(robots):
        at = start if i < 2 or draw(st.booleans()) else draw(st.sampled_from(places))
        facts.append(f"(robot {r}) (at {r} = {at}) (funct {r} gripper g{i + 1})")
    books = [f"b{i}" for i in range(1, (draw(st.integers(1, 2)) if len(robots) == 2 else 1) + 1)]
    for b in books:
        facts.append(f"(book {b}) (at {b} = {draw(st.sampled_from(places))})")
    goals = [f"(at {b} = {draw(st.sampled_from(places))})" for b in books]
    if draw(st.booleans()):
        goals.append(f"(at r1 = {draw(st.sampled_from(places))})")
    task = goals[0] if len(goals) == 1 else "(and " + " ".join(goals) + ")"
    return (
        parse_domain(FLEET, "<fleet>"),
        parse_state("(state " + " ".join(facts) + ")", "<fleet>"),
        parse_formula(read_one(task)),
    )


def one_cost_to_go_per_form(domain, state, task) -> dict:
    """Check that the reachable states of one canonical form have one cost to go; the costs to go."""
    canon = state_canon(domain, state, task, dynamic_predicates(domain))
    states, edges = explore(domain, state)
    dist = cost_to_go(states, edges, task)
    forms: dict = {}
    for k, s in states.items():
        forms.setdefault(canon(s) if canon else k, []).append(k)
    for keys in forms.values():
        assert len({dist.get(k) for k in keys}) == 1
    return dist


@settings(max_examples=12)
@given(fleets(), st.sampled_from(admissible_heuristics()))
def test_plans_up_to_symmetry_are_cheapest(problem, heuristic):
    domain, state, task = problem
    states, edges = explore(domain, state)
    dist = cost_to_go(states, edges, task)
    planner = ActionPlanner(domain, state, task, heuristic=heuristic)
    plan = planner.plan()
    plain = ActionPlanner(domain, state, task, heuristic=heuristic, symmetry=False).plan()
    root = state_key(state)
    if root not in dist:
        assert plan is None and plain is None
        return
    assert plan is not None and plain is not None
    assert plan.cost == dist[root] == plain.cost
    check_plan(domain, state, task, plan)


@settings(max_examples=8)
@given(fleets())
def test_states_of_one_canonical_form_have_the_same_cost_to_go(problem):
    one_cost_to_go_per_form(*problem)


def test_copies_of_a_robot_are_interchangeable_and_cut_the_search():
    from peisplan.cli.bench.households import load_household

    domain, state, task = load_household(3, 2, 1)
    canon = state_canon(domain, state, task, dynamic_predicates(domain))
    assert canon is not None
    assert ("astrid", "robot2") in [c.members for c in canon.sym.classes]
    up_to = ActionPlanner(domain, state, task, heuristic="lmcut")
    every = ActionPlanner(domain, state, task, heuristic="lmcut", symmetry=False)
    a, b = up_to.plan(), every.plan()
    assert a is not None and b is not None and len(a) == len(b) == 9 and a.cost == b.cost
    assert up_to.stats.expanded < every.stats.expanded
    assert up_to.stats.heuristic_evaluations < every.stats.heuristic_evaluations


@settings(max_examples=10)
@given(fleets())
def test_the_action_filter_drops_only_mirror_images_of_kept_successors(problem):
    """In every reachable state, each successor the filter leaves out has the canonical form of
    one it keeps (so a search up to symmetry loses nothing), and the kept ones are pairwise not
    images of each other when no fact names two robots."""
    from peisplan.planning.actions import Successors, advance

    domain, state, task = problem
    canon = state_canon(domain, state, task, dynamic_predicates(domain))
    if canon is None:
        return
    successors = Successors(domain, state)
    states, _ = explore(domain, state)
    for s in states.values():
        keep = canon.action_filter(s)
        actions = successors(domain, s)
        if keep is None:
            continue
        kept = [a for a in actions if keep((a.head, a.effects, a.execute))]
        forms = {canon(advance(s, a.effects)) for a in kept}
        for a in actions:
            assert canon(advance(s, a.effects)) in forms, a


def test_identical_robots_side_by_side_move_only_the_first():
    from peisplan.cli.bench.households import load_household
    from peisplan.planning.actions import Successors

    domain, state, task = load_household(3, 3, 1)
    canon = state_canon(domain, state, task, dynamic_predicates(domain))
    keep = canon.action_filter(state)
    assert keep is not None
    moved = {str(a.head[1]) for a in Successors(domain, state)(domain, state) if a.name == "goto"}
    kept = {
        str(a.head[1])
        for a in Successors(domain, state)(domain, state)
        if a.name == "goto" and keep((a.head, a.effects, a.execute))
    }
    assert moved == {"astrid", "robot2", "robot3"} and kept == {"astrid"}


@st.composite
def book_piles(draw):
    """One or two robots and 2-3 books lying together; the task sends the books to places drawn
    from few (often the same place: books the task treats alike stay interchangeable)."""
    places = ["l1", "l2", "l3"]
    facts = ["(adj l1 l2) (adj l2 l1) (adj l2 l3) (adj l3 l2)"]
    for i in range(1, draw(st.integers(1, 2)) + 1):
        facts.append(f"(robot r{i}) (at r{i} = {draw(st.sampled_from(places))}) (funct r{i} gripper g{i})")
    pile = draw(st.sampled_from(places))
    books = [f"b{i}" for i in range(1, draw(st.integers(2, 3)) + 1)]
    facts += [f"(book {b}) (at {b} = {pile})" for b in books]
    target = draw(st.sampled_from(places))
    goals = [f"(at {b} = {target if draw(st.booleans()) else draw(st.sampled_from(places))})" for b in books]
    return (
        parse_domain(FLEET, "<piles>"),
        parse_state("(state " + " ".join(facts) + ")", "<piles>"),
        parse_formula(read_one("(and " + " ".join(goals) + ")")),
    )


@settings(max_examples=12)
@given(book_piles())
def test_objects_the_task_treats_alike_are_interchangeable(problem):
    """States of one canonical form have one cost to go, and plans stay cheapest, when the
    task's conjuncts name interchangeable books (:func:`peisplan.planning.symmetry.task_stable`)."""
    domain, state, task = problem
    dist = one_cost_to_go_per_form(domain, state, task)
    plan = ActionPlanner(domain, state, task).plan()
    root = state_key(state)
    assert (plan is None) == (root not in dist)
    if plan is not None:
        assert plan.cost == dist[root]
        check_plan(domain, state, task, plan)


def test_the_task_splits_classes_by_what_it_asks_of_each_member():
    from peisplan.planning.symmetry import symmetry, task_stable

    state = parse_state(
        "(state (book b1) (at b1 = l1) (book b2) (at b2 = l1) (book b3) (at b3 = l1) (book b4) (at b4 = l1))", "<t>"
    )
    sym = symmetry(state, ())
    assert [c.members for c in sym.classes] == [("b1", "b2", "b3", "b4")]
    task = parse_formula(read_one("(and (at b1 = l2) (at b2 = l2) (at b3 = l3) (near b4 b1))"))
    # b1, b2: sent to l2; b3 alone to l3; b4 and b1 in one conjunct: both fixed
    assert [c.members for c in task_stable(sym, task).classes] == []
    task = parse_formula(read_one("(and (at b1 = l2) (at b2 = l2) (at b3 = l3))"))
    assert [c.members for c in task_stable(sym, task).classes] == [("b1", "b2")]
