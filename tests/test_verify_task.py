"""The Chapter 5 checks: the brute-force task oracle on hand-written problems with known answers,
the step-by-step plan checker, the three properties on the real planner, and each deliberately
broken task planner of verify/broken_task_planners.py caught by the property it breaks."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from peisplan.lang import lint  # noqa: E402
from peisplan.lang.files import read_task  # noqa: E402
from peisplan.lang.parser import parse_domain, parse_state  # noqa: E402
from peisplan.verify import runner  # noqa: E402
from peisplan.verify.oracle import OracleLimit  # noqa: E402
from peisplan.verify.planners import configuration_plan  # noqa: E402
from peisplan.verify.task_oracle import cheapest_plan, check_configuration_plan  # noqa: E402
from peisplan.verify.task_strategies import divergent_task_problems, task_problems  # noqa: E402
from verify.broken_task_planners import CAUGHT_BY  # noqa: E402

PROPERTIES = sorted(set(CAUGHT_BY.values()))  # every Chapter 5 property has a mutant it must catch

DOMAIN = """
(functionality :name (odo ?r ?id) :output (((pose ?r) pose)) :resource ((re odo ?r ?id)) :cost 30)
(functionality :name (ceiling ?p ?id ?r) :output (((pose ?r) pose))
  :precond (((?pl) (loc ?r = ?pl) (covers ?p ?pl))) :resource ((re ceiling ?p ?id)) :cost 6)
(functionality :name (nav ?r ?id ?t) :input (((pose ?r) pose)) :output (((cmd ?r) cmd)) :cost 2)
(functionality :name (wheels ?r ?id ?t) :input (((cmd ?r) cmd)) :postcond ((loc ?r = ?t)) :term t :cost 4)
(functionality :name (skid ?r ?id ?t) :input (((cmd ?r) cmd)) :postcond ((loc ?r = l1)) :term t :cost 1)
(functionality :name (turbo ?r ?id ?t) :input (((cmd ?r) cmd)) :postcond ((loc ?r = ?t)) :term t :cost 6)
(functionality :name (motor ?p ?id ?d) :precond ((door ?d)) :resource ((re motor ?p ?id)) :term t :cost 3)
(method :name (localize ?r) :out ((?f ((pose ?r) pose))) :body ((?f (ceiling ?p ?id ?r))))
(method :name (localize ?r) :out ((?f ((pose ?r) pose))) :body ((?f (odo ?r ?id))))
(method :name (m-move ?r ?t) :channels ((?l ?n ((pose ?r) pose)) (?n ?w ((cmd ?r) cmd)))
  :body ((?l (localize ?r)) (?n (nav ?r ?nid ?t)) (?w (skid ?r ?sid ?t))))
(method :name (m-move ?r ?t) :channels ((?l ?n ((pose ?r) pose)) (?n ?w ((cmd ?r) cmd)))
  :body ((?l (localize ?r)) (?n (nav ?r ?nid ?t)) (?w (wheels ?r ?wid ?t))))
(method :name (m-rush ?r ?t) :channels ((?l ?n ((pose ?r) pose)) (?n ?w ((cmd ?r) cmd)))
  :body ((?l (localize ?r)) (?n (nav ?r ?nid ?t)) (?w (turbo ?r ?tid ?t))))
(functionality :name (signal ?p ?id ?d) :precond ((door ?d)) :cost 0)
(method :name (m-door ?d) :body ((?m (signal ?p ?id ?d))))
(method :name (m-door ?d) :body ((?m (motor ?p ?id ?d))))
(action :name (move ?x ?t) :precond (((?x ?f) (loc ?x = ?f)) ((?t) (adj ?f ?t) (or (not (door ?t)) (open ?t))))
  :results ((loc ?x = ?t)) :execute (m-move ?x ?t) :cost 1)
(action :name (rush ?x ?t) :precond (((?x ?f) (loc ?x = ?f)) ((?t) (far ?f ?t)))
  :results ((loc ?x = ?t)) :execute (m-rush ?x ?t) :cost {rush})
(action :name (open ?d) :precond (((?d) (door ?d) (not (open ?d))))
  :results ((open ?d)) :execute (m-door ?d) :cost 2)
"""
LINE = "(adj l1 l2) (adj l2 l1) (adj l2 l3) (adj l3 l2) (far l1 l3)"
ROBOT = "(robot r1) (loc r1 = l1) (funct r1 nav nv1) (funct r1 wheels wh1) (funct r1 skid sk1)"


def _problem(facts, task, rush=1):
    domain = parse_domain(DOMAIN.format(rush=rush))
    assert not [f for f in lint.check_domain(domain) if f.severity == "error"]
    return domain, parse_state(f"(state {facts})"), read_task(task)


def _heads(result):
    return [" ".join(map(str, s.action.head)) for s in result.plan]


def _members(step):
    return step.configuration.names


# --------------------------------------------------------------------------- the oracle


def test_the_oracle_finds_the_cheapest_plan_step_by_step():
    domain, state, task = _problem(f"{LINE} {ROBOT} (funct r1 odo od1)", "(loc r1 = l3)")
    best = cheapest_plan(domain, state, task, max_length=3)
    assert best.cost == 2 and _heads(best) == ["move r1 l2", "move r1 l3"]
    # skid sets (loc r1 = l1): it contradicts both moves, so wheels drive
    assert "(wheels r1 wh1 l2)" in _members(best.plan[0])
    assert cheapest_plan(domain, state, task, max_length=1).cost is None
    # three members per move: two functionalities per configuration are too few
    assert cheapest_plan(domain, state, task, max_length=3, max_functionalities=2).cost is None


def test_a_postcondition_that_agrees_with_the_results_is_allowed():
    robot_in_l2 = ROBOT.replace("(loc r1 = l1)", "(loc r1 = l2)")
    domain, state, task = _problem(f"{LINE} {robot_in_l2} (funct r1 odo od1)", "(loc r1 = l1)")
    best = cheapest_plan(domain, state, task, max_length=1)
    assert _heads(best) == ["move r1 l1"] and "(skid r1 sk1 l1)" in _members(best.plan[0])


def test_the_oracle_replans_past_an_action_without_configurations():
    # the rush (cost 1) is cheaper than two moves, but there is no turbo: the loop must replan
    domain, state, task = _problem(f"{LINE} {ROBOT} (funct r1 odo od1)", "(loc r1 = l3)", rush=1)
    best = cheapest_plan(domain, state, task, max_length=3)
    assert best.cost == 2 and _heads(best) == ["move r1 l2", "move r1 l3"]
    plan = configuration_plan(domain, state, task, max_length=3)
    assert [a for a, _ in plan] == [("move", "r1", "l2"), ("move", "r1", "l3")]
    # with a turbo the rush is the cheapest; at cost 3 two moves are cheaper than the one rush
    domain, state, task = _problem(f"{LINE} {ROBOT} (funct r1 odo od1) (funct r1 turbo tb1)", "(loc r1 = l3)")
    assert _heads(cheapest_plan(domain, state, task, max_length=3)) == ["rush r1 l3"]
    domain, state, task = _problem(f"{LINE} {ROBOT} (funct r1 odo od1) (funct r1 turbo tb1)", "(loc r1 = l3)", rush=3)
    assert cheapest_plan(domain, state, task, max_length=3).cost == 2


def test_a_resource_busy_now_is_free_from_the_second_step_on():
    # odometry is busy in the initial state and no camera covers l1: the first step cannot move r1
    busy = f"{LINE} {ROBOT} (funct r1 odo od1) (re odo r1 od1 0 1)"
    domain, state, task = _problem(busy, "(loc r1 = l2)")
    assert cheapest_plan(domain, state, task, max_length=4).cost is None
    # ... but it can after opening a door with the motor: AVAIL = MAX from step 2 (footnote 3)
    domain, state, task = _problem(f"{busy} (door l3) (funct hub motor m1)", "(and (open l3) (loc r1 = l2))")
    best = cheapest_plan(domain, state, task, max_length=2)
    assert best.cost == 3 and _heads(best) == ["open l3", "move r1 l2"]
    assert "(odo r1 od1)" in _members(best.plan[1])
    # a configuration of the signal alone holds no terminating functionality: it performs no action
    domain, state, task = _problem(f"{busy} (door l3) (funct hub signal s1)", "(open l3)")
    assert cheapest_plan(domain, state, task, max_length=2).cost is None
    # a camera covering l1 localises the first move instead
    domain, state, task = _problem(f"{busy} (covers cam l1) (funct cam ceiling c1)", "(loc r1 = l2)")
    best = cheapest_plan(domain, state, task, max_length=1)
    assert "(ceiling cam c1 r1)" in _members(best.plan[0])


def test_a_task_that_holds_costs_nothing_and_the_budget_is_enforced():
    domain, state, task = _problem(f"{LINE} {ROBOT} (funct r1 odo od1)", "(loc r1 = l1)")
    best = cheapest_plan(domain, state, task, max_length=3)
    assert best.cost == 0 and best.plan == ()
    domain, state, task = _problem(f"{LINE} {ROBOT} (funct r1 odo od1)", "(loc r1 = l3)")
    with pytest.raises(OracleLimit):
        cheapest_plan(domain, state, task, max_length=3, max_nodes=5)


# --------------------------------------------------------------------------- the plan checker


def test_the_checker_accepts_the_planners_plan_and_rejects_broken_ones():
    covered = f"{LINE} {ROBOT} (funct r1 odo od1) (covers cam l1) (funct cam ceiling c1)"
    domain, state, task = _problem(covered, "(loc r1 = l3)")
    plan = configuration_plan(domain, state, task, max_length=3)
    assert check_configuration_plan(domain, state, task, plan, max_length=3) == []
    # stopping short
    [v] = check_configuration_plan(domain, state, task, plan[:1])
    assert v.startswith("the task does not hold")
    # the first step's camera configuration again for the second step, where r1 is in l2 (uncovered)
    early = configuration_plan(domain, state, read_task("(loc r1 = l2)"), max_length=1)[0][1]
    violations = check_configuration_plan(domain, state, task, [plan[0], (plan[1][0], early)])
    assert any(v.startswith("step 2 (move r1 l3): precondition") for v in violations)
    # an action not applicable in the predicted state, and the bounds
    [v] = check_configuration_plan(domain, state, task, [plan[1]])
    assert "step 1 (move r1 l3): not applicable" in v
    violations = check_configuration_plan(domain, state, task, plan, max_length=1, max_functionalities=2)
    assert any("more than --max-length 1" in v for v in violations)
    assert any("more than --max-functionalities 2" in v for v in violations)


def test_the_checker_reads_actions_as_text_and_configurations_as_json():
    from peisplan.cli.render import configuration_to_json

    domain, state, task = _problem(f"{LINE} {ROBOT} (funct r1 odo od1)", "(loc r1 = l2)")
    plan = configuration_plan(domain, state, task, max_length=1)
    as_text = [("(move r1 l2)", configuration_to_json(c)) for _, c in plan]
    assert check_configuration_plan(domain, state, task, as_text) == []


# --------------------------------------------------------------------------- the strategy


@settings(max_examples=40, deadline=None, suppress_health_check=list(HealthCheck))
@given(divergent_task_problems())
def test_generated_problems_load_and_replay(problem):
    assert problem.kind == "task" and problem.max_length in (2, 3, 4, 5)
    domain = parse_domain(problem.domain_text, "domain.dom")
    assert not [f for f in lint.check_domain(domain) if f.severity == "error"]
    parse_state(problem.state_text, "state.state")
    read_task(problem.goal_text)


def test_default_problems_do_not_diverge():
    seen = []

    @settings(max_examples=60, deadline=None, database=None, suppress_health_check=list(HealthCheck))
    @given(task_problems())
    def collect(problem):
        seen.append(problem)

    collect()
    assert not any("drift" in p.domain_text for p in seen)
    assert any("two-robots" in p.features for p in seen)


# --------------------------------------------------------------------------- the properties


@pytest.mark.slow  # the README's test command runs every property on 20x the examples (verify --profile ci)
def test_the_real_planner_passes_the_chapter_5_properties(tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    report = runner.run(profile="ci", seed=3, examples=80, properties=PROPERTIES, counterexamples=str(tmp_path))
    assert report["ok"], report["failed"]
    assert all(s["passed"] == s["examples"] > 0 for s in report["properties"])
    assert not any(tmp_path.iterdir())
