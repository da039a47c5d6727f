"""The oracle (exhaustive Pi(G, D, s) of Section 4.4) against the planner, and on the cases it must get right."""

from __future__ import annotations

from pathlib import Path

import peisplan
from peisplan.verify import canonical, enumerate_configurations, explore
from peisplan.verify.checker import check_configuration

DATA = Path(__file__).parent / "data"


def same(domain, state, goal, **kw):
    oracle = enumerate_configurations(domain, state, goal, **kw)
    planner = peisplan.plan_configurations(domain, state, goal, **kw)
    assert [c.cost for c in oracle] == sorted(c.cost for c in planner)
    assert set(oracle) == {canonical(c) for c in planner}
    return oracle


def test_door_oracle_equals_planner_and_finds_the_optimum_52():
    domain, state = peisplan.load_domain(DATA / "door.dom"), peisplan.load_state(DATA / "door.state")
    goal = peisplan.parse_term("(do-cross-door pippi door1)")
    oracle = same(domain, state, goal)
    assert [c.cost for c in oracle] == [52]
    best = oracle[0]
    assert len(best.members) == 8 and len(best.channels) == 10 and best.robots == ["emil", "pippi"]
    assert check_configuration(domain, state, best.to_json()) == []


def test_door_variants_more_robots_and_bounds():
    domain = peisplan.load_domain(DATA / "door.dom")
    text = (DATA / "door.state").read_text()
    # Pippi gets its own measure-door and a visible door: the one-robot configuration appears
    state = peisplan.parse_state(text.replace("(visible emil door1)", "(visible emil door1) (visible pippi door1)"))
    goal = peisplan.parse_term("(do-cross-door pippi door1)")
    oracle = same(domain, state, goal)
    assert [c.cost for c in oracle] == [23, 52]
    assert same(domain, state, goal, max_functionalities=3)[0].cost == 23
    assert same(domain, state, goal, max_functionalities=2) == []


REUSE = """
(functionality :name (camera ?r ?id) :output (((image ?r) image)) :cost 3)
(functionality :name (edges ?r ?id) :input (((image ?r) image)) :output (((edges ?r) lines)) :cost 1)
(functionality :name (act ?r ?id) :input (((image ?r) image) ((edges ?r) lines)) :term t :cost 1)
(method :name (top ?r)
  :precond (((?a) (funct ?r act ?a)) ((?c) (funct ?r camera ?c)) ((?e) (funct ?r edges ?e)))
  :channels ((?c1 ?x ((image ?r) image)) (?c2 ?x ((image ?r) image)) (?c3 ?e ((image ?r) image))
             (?e ?x ((edges ?r) lines)))
  :body ((?x (act ?r ?a)) (?c1 (camera ?r ?c)) (?c2 (camera ?r ?c)) (?c3 (camera ?r ?c)) (?e (edges ?r ?e))))
"""
REUSE_STATE = "(state (robot pippi) (funct pippi act a1) (funct pippi camera c1) (funct pippi edges e1))"


def test_same_id_is_reused_and_identical_channels_count_once():
    domain, state = peisplan.parse_domain(REUSE), peisplan.parse_state(REUSE_STATE)
    [c] = same(domain, state, peisplan.parse_term("(top pippi)"))
    assert len(c.members) == 3  # one camera for three body elements
    assert len(c.channels) == 3  # camera->act twice is one channel
    assert c.cost == 10 + 3 + 3 + 1 + 1


RESOURCES = """
(functionality :name (arm ?r ?id) :output (((grip ?r) force)) :resource ((re hand ?r)) :cost 1)
(functionality :name (cam ?r ?id) :output (((image ?r) image)) :resource ((re cpu ?r)) :cost 1)
(functionality :name (pick ?r ?id) :input (((grip ?r) force) ((image ?r) image)) :resource ((re cpu ?r)) :term t)
(method :name (top ?r) :precond (((?p) (funct ?r pick ?p)))
  :channels ((?a ?k ((grip ?r) force)) (?c ?k ((image ?r) image)))
  :body ((?k (pick ?r ?p)) (?a (arm ?r ?x)) (?c (cam ?r ?y))))
"""


def test_exclusive_and_counted_resources():
    domain = peisplan.parse_domain(RESOURCES)
    base = "(robot pippi) (funct pippi pick p1) (funct pippi arm a1) (funct pippi arm a2) (funct pippi cam c1)"
    goal = peisplan.parse_term("(top pippi)")
    # cpu absent: 1 of 1, but pick and cam both need it
    assert same(domain, peisplan.parse_state(f"(state {base})"), goal) == []
    # two arms share the exclusive (hand pippi): still one arm per configuration, two configurations
    two = same(domain, peisplan.parse_state(f"(state {base} (re cpu pippi 2 4))"), goal)
    assert len(two) == 2
    assert same(domain, peisplan.parse_state(f"(state {base} (re cpu pippi 2 4) (re hand pippi 0 1))"), goal) == []


def test_cost_override_failed_instance_and_costs_form():
    domain = peisplan.parse_domain("(costs :robot 3 :channel 0)\n" + RESOURCES)
    base = (
        "(robot pippi) (funct pippi pick p1) (funct pippi arm a1) (funct pippi arm a2) (funct pippi cam c1) "
        "(re cpu pippi 2 2)"
    )
    goal = peisplan.parse_term("(top pippi)")
    got = same(domain, peisplan.parse_state(f"(state {base} (cost pippi a2 7 on) (failed pippi a1))"), goal)
    assert [c.cost for c in got] == [3 + 0 + 7 + 1 + 0]


RECURSIVE = """
(functionality :name (beacon ?r ?id) :output (((pos ?r) xy)) :cost 1)
(functionality :name (relay ?r ?id ?x) :input (((pos ?x) xy)) :output (((pos ?r) xy)) :precond ((link ?x ?r)) :cost 1)
(functionality :name (go ?r ?id) :input (((pos ?r) xy)) :term t :cost 1)
(method :name (top ?r) :precond (((?g) (funct ?r go ?g))) :channels ((?p ?m ((pos ?r) xy)))
  :body ((?m (go ?r ?g)) (?p (get-pos ?r))))
(method :name (get-pos ?r) :precond (((?b) (funct ?r beacon ?b))) :out ((?f ((pos ?r) xy))) :body ((?f (beacon ?r ?b))))
(method :name (get-pos ?r) :precond (((?x) (link ?x ?r))) :out ((?f ((pos ?r) xy))) :channels ((?g ?f ((pos ?x) xy)))
  :body ((?f (relay ?r ?id ?x)) (?g (get-pos ?x))))
"""


def test_recursion_bounded_by_the_state_and_by_max_functionalities():
    domain = peisplan.parse_domain(RECURSIVE)
    robots = ["a", "b", "c", "d"]
    facts = [f"(robot {r}) (funct {r} relay r1)" for r in robots]
    facts += ["(funct d go g1) (funct a beacon b1) (link a b) (link b c) (link c d)"]
    state = peisplan.parse_state("(state " + " ".join(facts) + ")")
    goal = peisplan.parse_term("(top d)")
    [c] = same(domain, state, goal, max_functionalities=10)
    assert len(c.members) == 5 and len(c.robots) == 4
    assert same(domain, state, goal, max_functionalities=4) == []
    result = explore(domain, state, goal, max_functionalities=4)
    assert result.size_limited and not result.truncated


def test_recursion_through_reused_instances_ends():
    """A recursion that only reuses instances never ends by itself; the oracle sees that it comes back
    to a node it has already expanded (the planner stops at its expansion bound)."""
    domain = peisplan.parse_domain(RECURSIVE)
    state = peisplan.parse_state(
        "(state (robot a) (robot b) (funct a relay r1) (funct b relay r1) (funct b go g1) "
        "(funct a beacon b1) (link a b) (link b a))"
    )
    goal = peisplan.parse_term("(top b)")
    result = explore(domain, state, goal, max_depth=12)
    assert not result.truncated
    assert [c.cost for c in result.configurations] == [25, 28]  # the second one feeds a cycle of relays
    assert set(result.configurations) == {canonical(c) for c in peisplan.plan_configurations(domain, state, goal)}


def test_goal_list_and_unknown_goal():
    domain, state = peisplan.parse_domain(REUSE), peisplan.parse_state(REUSE_STATE)
    got = enumerate_configurations(
        domain, state, [peisplan.parse_term("(camera pippi c1)"), peisplan.parse_term("(camera pippi ?c)")]
    )
    assert [c.cost for c in got] == [13]
    try:
        enumerate_configurations(domain, state, peisplan.parse_term("(fly pippi)"))
    except peisplan.InputError as exc:
        assert "fly" in str(exc)
    else:
        raise AssertionError("an unknown goal must be refused")


def test_depth_bound_is_reported():
    domain = peisplan.parse_domain(RECURSIVE)
    robots = ["a", "b", "c", "d"]
    facts = [f"(robot {r}) (funct {r} relay r1)" for r in robots]
    facts += ["(funct d go g1) (funct a beacon b1) (link a b) (link b c) (link c d)"]
    state = peisplan.parse_state("(state " + " ".join(facts) + ")")
    result = explore(domain, state, peisplan.parse_term("(top d)"), max_depth=3)
    assert result.truncated and result.configurations == []
    assert len(explore(domain, state, peisplan.parse_term("(top d)"), max_depth=5).configurations) == 1


def test_the_judges_import_none_of_the_planners():
    """The checker, the oracles and the verifier's semantics are written from the definitions: a bug
    in a planner module must not be copied into the code that judges it."""
    import ast
    import pathlib

    planners = {
        "config_planner",
        "configuration",
        "formulas",
        "action_planner",
        "config_plans",
        "merge",
        "parallel",
        "schedule",
        "search",
        "actions",
        "heuristics",
        "planning",
    }
    folder = pathlib.Path(__file__).resolve().parents[1] / "peisplan" / "verify"
    for name in ("semantics", "checker", "oracle", "task_oracle", "canon"):
        tree = ast.parse((folder / f"{name}.py").read_text())
        imported = set()
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.level >= 2 and node.module:
                imported |= set(node.module.split("."))
            elif isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("peisplan."):
                imported |= set(node.module.split(".")[1:])
            elif isinstance(node, ast.Import):
                imported |= {
                    part for a in node.names if a.name.startswith("peisplan.") for part in a.name.split(".")[1:]
                }
        assert not imported & planners, f"peisplan/verify/{name}.py imports {sorted(imported & planners)}"
