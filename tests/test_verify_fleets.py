"""The fleet strategies (peisplan.verify.fleet_strategies): valid problems whose states hold classes of
interchangeable helpers, near copies that are in none of them, and the property that compares the
search with and without symmetry."""

from __future__ import annotations

from hypothesis import HealthCheck, given, seed, settings

import peisplan
from peisplan.lang.lint import check_domain
from peisplan.planning.symmetry import constants, domain_constants, symmetry
from peisplan.verify.fleet_strategies import fleet_problems
from peisplan.verify.properties import PROPERTIES, Context, PropertyFailure, load

FAST = settings(max_examples=40, deadline=None, database=None, suppress_health_check=list(HealthCheck))


def _sample(n: int, at: int) -> list:
    out = []

    @seed(at)
    @settings(max_examples=n, deadline=None, database=None, suppress_health_check=list(HealthCheck))
    @given(fleet_problems())
    def collect(problem):
        out.append(problem)

    collect()
    return out


def _classes(problem):
    domain, state, goal = load(problem)
    fixed = set(domain_constants(domain))
    constants(goal, fixed)
    return symmetry(state, fixed).classes


@FAST
@given(fleet_problems())
def test_generated_fleet_problems_load_and_lint_without_errors(problem):
    domain = peisplan.parse_domain(problem.domain_text)
    assert not [f for f in check_domain(domain) if f.severity == "error"]
    state = peisplan.parse_state(problem.state_text)
    assert ("robot", "pippi") in state.values and problem.goal_text == "(task pippi)"


def test_most_fleet_problems_hold_a_class_of_three_or_more_and_near_copies_stay_out():
    problems = _sample(80, 7)
    with_fleet = 0
    for problem in problems:
        near = {f.split(":")[2]: f.split(":")[1] for f in problem.features if f.startswith("near:")}
        classes = _classes(problem)
        with_fleet += any(len(c.members) >= 3 for c in classes)
        for c in classes:
            kinds = {near.get(d) for d in c.members}
            # a near copy is interchangeable at most with near copies that differ in the same way
            assert len(kinds) == 1, (c.members, near, problem)
    assert with_fleet >= len(problems) // 2, with_fleet
    assert any(f.startswith("near:") for p in problems for f in p.features)


def _ties_reversed(domain, state, goal, *, top=None, max_functionalities=None):
    configs = peisplan.plan_configurations(domain, state, goal, max_functionalities=max_functionalities)
    groups: dict = {}
    for c in configs:
        groups.setdefault(c.cost, []).append(c)
    out = [c for cost in sorted(groups) for c in reversed(groups[cost])]
    return out if top is None else out[:top]


def test_the_order_property_catches_ties_listed_out_of_order():
    name = "section_10_interchangeable_devices"
    ctx = Context(planner=_ties_reversed)
    caught = 0
    for problem in _sample(30, 3):
        try:
            PROPERTIES[name].check(ctx, problem)
        except PropertyFailure as exc:
            assert "differs from the search without symmetry" in exc.message
            caught += 1
    assert caught
    ctx = Context(planner=peisplan.plan_configurations)
    for problem in _sample(10, 3):
        PROPERTIES[name].check(ctx, problem)
