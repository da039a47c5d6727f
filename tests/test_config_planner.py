"""The configuration planner (Algorithm 4.2, best-first branch-and-bound)."""

import os

import pytest
from conftest import DATA

import peisplan
from peisplan.errors import InputError
from peisplan.lang.parser import parse_domain, parse_state, parse_term
from peisplan.planning.config_planner import ConfigurationPlanner, SearchStats

DOOR = peisplan.load_domain(os.path.join(DATA, "door.dom"))
DOOR_STATE = peisplan.load_state(os.path.join(DATA, "door.state"))
GOAL = peisplan.parse_term("(do-cross-door pippi door1)")


def names(c):
    return sorted(f["name"] for f in peisplan.configuration_to_json(c)["functionalities"])


def test_section_4_7_optimum():
    [c] = peisplan.plan_configurations(DOOR, DOOR_STATE, GOAL, top=1)
    j = peisplan.configuration_to_json(c)
    assert j["cost"] == 52
    assert j["robots"] == ["emil", "pippi"]
    assert len(j["channels"]) == 10 and len(j["functionalities"]) == 8
    assert names(c) == sorted(
        [
            "(camera emil ca1)",
            "(measure-door emil md1 door1)",
            "(compass emil co2)",
            "(compass pippi co4)",
            "(measure-robot-orient-compass emil mroc3 pippi)",
            "(measure-robot-pos emil mrp6 pippi)",
            "(transform-info emil ti1 pippi door1)",
            "(cross-door pippi cd1 door1)",
        ]
    )
    assert j["postconditions"] == ["(in pippi = room2)"]
    assert [f["label"] for f in j["functionalities"] if f["terminating"]] == j["terminating"]


def test_identical_instance_is_added_once_and_feeds_both_consumers():
    [c] = peisplan.plan_configurations(DOOR, DOOR_STATE, GOAL, top=1)
    j = peisplan.configuration_to_json(c)
    cams = [f["label"] for f in j["functionalities"] if f["type"] == "camera"]
    assert len(cams) == 1
    assert sorted(ch["to"] for ch in j["channels"] if ch["from"] == cams[0]) == sorted(
        f["label"] for f in j["functionalities"] if f["type"] in ("measure-door", "measure-robot-pos")
    )


def test_pippi_alone_when_it_sees_the_door():
    state = DOOR_STATE.updated([(("visible", "pippi", "door1"), "t")])
    configs = peisplan.plan_configurations(DOOR, state, GOAL)
    assert [c.cost for c in configs] == [23, 52]  # 10 + 3 channels + 3+2+5, then the helper
    assert names(configs[0]) == ["(camera pippi ca1)", "(cross-door pippi cd1 door1)", "(measure-door pippi md1 door1)"]


def test_failed_instance_is_never_used():
    state = peisplan.parse_state(
        open(os.path.join(DATA, "door.state"))
        .read()
        .replace("(re camera emil ca1 10 10))", "(re camera emil ca1 10 10) (failed emil co2))")
    )
    assert peisplan.plan_configurations(DOOR, state, GOAL) == []


def test_cost_override_changes_the_optimum_cost():
    text = open(os.path.join(DATA, "door.state")).read().replace("(cost emil md1 2 on)", "(cost emil md1 40 on)")
    [c] = peisplan.plan_configurations(DOOR, peisplan.parse_state(text), GOAL, top=1)
    assert c.cost == 52 - 2 + 40


# ----------------------------------------------------------------- small synthetic domains

SENSORS = """
(functionality :name (sensor ?r ?id) :output (((data ?r) raw)) :resource ((re sensor ?r ?id)) :cost 1)
(functionality :name (filter ?h ?id ?r) :input (((data ?h) raw)) :output (((clean ?r) raw))
  :resource ((re filter ?h ?id)) :cost 2)
(functionality :name (user ?r ?id) :input (((clean ?r) raw)) :postcond ((busy ?r = ?id)) :term t :cost 1)
(method :name (use ?r)
  :precond (((?u) (funct ?r user ?u)) ((?h) (robot ?h)) ((?s) (funct ?h sensor ?s)) ((?f) (funct ?h filter ?f)))
  :channels ((?s1 ?f1 ((data ?h) raw)) (?f1 ?u1 ((clean ?r) raw)))
  :body ((?s1 (sensor ?h ?s)) (?f1 (filter ?h ?f ?r)) (?u1 (user ?r ?u))))
(method :name (two ?a ?b)
  :body ((?x (use ?a)) (?y (use ?b))))
"""


def sensor_state(extra=""):
    return parse_state(f"""(state (robot a) (robot b) (robot c)
      (funct a user u1) (funct b user u2) (funct a sensor s1) (funct c sensor s3)
      (funct a filter f1) (funct c filter f3) (cost c s3 0 on) {extra})""")


def test_ties_come_in_binding_order_and_costs_ascend():
    domain = parse_domain(SENSORS)
    configs = peisplan.plan_configurations(domain, sensor_state(), parse_term("(use a)"))
    assert [c.cost for c in configs] == [16, 25]  # own sensor (1 robot) before the helper c (2 robots)
    configs = peisplan.plan_configurations(domain, sensor_state(), parse_term("(use b)"))
    # helper c is cheaper than a: c's sensor is free by the state's cost fact
    assert [c.cost for c in configs] == [25, 26]
    assert [c.robots for c in configs] == [["b", "c"], ["a", "b"]]


def helpers(c):
    j = peisplan.configuration_to_json(c)
    return sorted(f["robot"] for f in j["functionalities"] if f["type"] == "filter")


def test_exclusive_resource_forbids_a_second_user_and_counted_allows_it():
    domain = parse_domain(SENSORS)
    goal = parse_term("(two a b)")
    exclusive = peisplan.plan_configurations(domain, sensor_state(), goal)
    # a filter instance per user: one helper cannot filter for both users with a single unit
    assert sorted(helpers(c) for c in exclusive) == [["a", "c"], ["a", "c"]]
    counted = peisplan.plan_configurations(domain, sensor_state("(re filter a f1 2 2) (re filter c f3 2 2)"), goal)
    assert sorted(helpers(c) for c in counted) == [["a", "a"], ["a", "c"], ["a", "c"], ["c", "c"]]
    for c in counted:  # the shared sensor is one instance, one unit
        sensors = [f.name for f in c.functionalities if f.type == "sensor"]
        assert len(sensors) == len(set(sensors))


def test_postcondition_conflict_is_refused():
    domain = parse_domain(
        SENSORS
        + """
(functionality :name (user2 ?r ?id) :input (((clean ?r) raw)) :postcond ((busy ?r = other)) :term t)
(method :name (clash ?r) :precond (((?u) (funct ?r user ?u)) ((?v) (funct ?r user2 ?v)) ((?s) (funct ?r sensor ?s))
   ((?f) (funct ?r filter ?f)))
  :channels ((?s1 ?f1 ((data ?r) raw)) (?f1 ?u1 ((clean ?r) raw)) (?f1 ?u2 ((clean ?r) raw)))
  :body ((?s1 (sensor ?r ?s)) (?f1 (filter ?r ?f ?r)) (?u1 (user ?r ?u)) (?u2 (user2 ?r ?v))))"""
    )
    state = sensor_state("(funct a user2 v1)")
    stats = SearchStats()
    assert peisplan.plan_configurations(domain, state, parse_term("(clash a)"), stats=stats) == []
    assert "conflict" in stats.reason


def test_top_k_is_a_prefix_of_all_and_bound_never_exceeds_a_completion():
    class Recording(ConfigurationPlanner):
        def _bound(self, node):
            b = super()._bound(node)
            self.bounds[node.path] = b
            return b

    state = DOOR_STATE.updated([(("visible", "pippi", "door1"), "t"), (("visible", "pippi", "emil"), "t")])
    planner = Recording(DOOR, state)
    planner.bounds = {}
    everything = planner.plan([GOAL])
    assert len(everything) >= 2
    for c in everything:
        for i in range(len(c.choices) + 1):
            assert planner.bounds[c.choices[:i]] <= c.cost
    for k in range(1, len(everything) + 1):
        top = peisplan.plan_configurations(DOOR, state, GOAL, top=k)
        assert [x.signature() for x in top] == [x.signature() for x in everything[:k]]


RECURSIVE = """
(functionality :name (src ?r ?id) :output (((v ?r) num)) :cost 1)
(functionality :name (relay ?r ?id ?n) :input (((v ?r) num)) :output (((v ?r) num)) :cost 1)
(method :name (chain ?r) :precond (((?s) (funct ?r src ?s))) :out ((?a ((v ?r) num))) :body ((?a (src ?r ?s))))
(method :name (chain ?r) :precond (((?s) (funct ?r relay ?s)) ((?n) (level ?n)))
  :out ((?b ((v ?r) num))) :channels ((?a ?b ((v ?r) num))) :body ((?b (relay ?r ?s ?n)) (?a (chain ?r))))
"""
RECURSIVE_STATE = "(state (robot a) (funct a src s) (funct a relay y) (level 1) (level 2) (level 3))"


def test_front_recursion_is_a_static_error():
    domain = peisplan.parse_domain(
        RECURSIVE.replace("(?b (relay ?r ?s ?n)) (?a (chain ?r))", "(?a (chain ?r)) (?b (relay ?r ?s ?n))")
    )
    from peisplan.lang.lint import check_domain

    assert [f.code for f in check_domain(domain) if f.severity == "error"] == ["front-recursion"]


def test_recursion_is_bounded_by_max_functionalities():
    domain = peisplan.parse_domain(RECURSIVE)
    from peisplan.lang.lint import check_domain, is_recursive

    assert is_recursive(domain) and not [f for f in check_domain(domain) if f.severity == "error"]
    state = parse_state(RECURSIVE_STATE)
    configs = peisplan.plan_configurations(domain, state, parse_term("(chain a)"), max_functionalities=3)
    costs = [c.cost for c in configs]
    assert costs == sorted(costs) and costs[0] == 11  # the source alone
    assert max(len(c.functionalities) for c in configs) == 3
    sizes = {len(c.functionalities) for c in configs}
    assert sizes == {1, 2, 3}
    for c in configs:
        fed = {(ch.target, ch.port) for ch in c.channels}
        assert all((f.label, p) in fed for f in c.functionalities for p in f.inputs)
    more = peisplan.plan_configurations(domain, state, parse_term("(chain a)"), max_functionalities=4)
    assert len(more) > len(configs)


def test_goal_naming_nothing_is_an_input_error():
    with pytest.raises(InputError, match="names no functionality or method"):
        peisplan.plan_configurations(DOOR, DOOR_STATE, parse_term("(fly pippi)"))
    with pytest.raises(InputError, match="takes 2"):
        peisplan.plan_configurations(DOOR, DOOR_STATE, parse_term("(do-cross-door pippi)"))


def test_channel_from_a_method_element_to_itself_reconnects_both_ends():
    """Found by peisplan verify (verify/counterexamples/method-self-loop): Section 4.4 clause (4)."""
    here = os.path.join(os.path.dirname(DATA), "..", "verify", "counterexamples", "method-self-loop")
    domain = peisplan.load_domain(os.path.join(here, "domain.dom"))
    state = peisplan.load_state(os.path.join(here, "state.state"))
    [c] = peisplan.plan_configurations(domain, state, parse_term("(task pippi)"))
    assert c.cost == 18
    assert sorted((ch.source, ch.target) for ch in c.channels) == [("f2", "f1"), ("f2", "f2")]


class _Expansions(ConfigurationPlanner):
    """Records the bound and choice path of every node it expands."""

    def _expand(self, node):
        self.expanded_at.append((node.bound, node.path))
        return super()._expand(node)


def _expanded_for_the_optimum(domain, state, goal):
    planner = _Expansions(domain, state)
    planner.expanded_at = []
    [best] = planner.plan([goal], top=1)
    return best, planner.expanded_at


def test_equal_bounds_are_searched_depth_first_so_the_optimum_comes_before_its_later_siblings():
    """Ties go by choice path, which is depth first: at the optimum's cost only nodes on its own path
    or before it are expanded, and with N interchangeable helpers it takes the same expansions for
    every N (the helpers after the first wait behind it)."""
    from peisplan.cli.bench.configurations import CROSS_DOOR, ecology_state

    domain = peisplan.load_domain(CROSS_DOOR)
    goal = parse_term("(do-cross-door r1 door1)")
    counts = []
    for n in (4, 64):
        best, expanded = _expanded_for_the_optimum(domain, parse_state(ecology_state(n)), goal)
        at_cost = [path for bound, path in expanded if bound == best.cost]
        assert at_cost and all(best.choices[: len(p)] == p or p < best.choices for p in at_cost)
        counts.append(len(expanded))
    assert counts[0] == counts[1]
    state = DOOR_STATE.updated([(("visible", "pippi", "emil"), "t")])
    best, expanded = _expanded_for_the_optimum(DOOR, state, GOAL)
    assert all(path <= best.choices for bound, path in expanded if bound == best.cost)
