"""Configuration plans (Chapter 5): Algorithm 5.2, the loop of Figure 5.2, the three couplings and
iterative deepening (Theorem 5.8).

Random domains: robots move over places and open doors; each action is performed by a
configuration (a localisation alternative feeding a navigator feeding wheels), localisation
instances can be failed, exclusive, or unavailable in the initial state (footnote 3), and in the
"divergent" variant a configuration may set a state variable its action does not (odometry
drift, which other functionalities read). Every returned plan is checked step by step against
Definition 5.2 by an independent checker, and costs are compared with a brute-force search over
every action plan and every configuration of each step.
"""

from types import SimpleNamespace

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from peisplan.lang.formulas import holds
from peisplan.lang.parser import parse_domain, parse_formula, parse_state
from peisplan.lang.reader import read_one
from peisplan.planning.action_planner import ActionPlanner
from peisplan.planning.actions import advance, applicable_actions, state_key
from peisplan.planning.config_planner import plan_configurations
from peisplan.planning.config_plans import ConfigurationGenerator, generate_configuration_plan, plan_task
from peisplan.planning.results import TaskStats
from peisplan.planning.search import INF

CONFIG_DOMAIN = """
(functionality :name (odo ?r ?id) :output (((pose ?r) pose)) :resource ((re odo ?r ?id)) :cost 30
  {odo_post})
(functionality :name (ceiling ?p ?id ?r) :output (((pose ?r) pose))
  :precond (((?pl) (loc ?r = ?pl) (covers ?p ?pl))) :resource ((re ceiling ?p ?id)) :cost 6)
(functionality :name (nav ?r ?id ?t) :input (((pose ?r) pose)) :output (((cmd ?r) cmd)) :cost 2
  {nav_pre})
(functionality :name (wheels ?r ?id ?t) :input (((cmd ?r) cmd)) :postcond ((loc ?r = ?t)) :term t :cost 4)
(functionality :name (motor ?p ?id ?d ?how) :precond ((door ?d)) :resource ((re motor ?p ?id)) :term t :cost 3)

(method :name (localize ?r) :out ((?f ((pose ?r) pose))) :body ((?f (ceiling ?p ?id ?r))))
(method :name (localize ?r) :out ((?f ((pose ?r) pose))) :body ((?f (odo ?r ?id))))
(method :name (m-move ?r ?t)
  :channels ((?l ?n ((pose ?r) pose)) (?n ?w ((cmd ?r) cmd)))
  :body ((?l (localize ?r)) (?n (nav ?r ?nid ?t)) (?w (wheels ?r ?wid ?t))))
(method :name (m-door ?d ?how) :body ((?m (motor ?p ?id ?d ?how))))

(action :name (move ?x ?t)
  :precond (((?x ?f) (loc ?x = ?f)) ((?t) (adj ?f ?t) (and {collide} (or (not (door ?t)) (open ?t)))))
  :results ((loc ?x = ?t)) :execute (m-move ?x ?t) :cost {c_move})
(action :name (open ?d)
  :precond (((?d) (door ?d) (not (open ?d))))
  :results ((open ?d)) :execute (m-door ?d open) :cost {c_open})
(action :name (close ?d)
  :precond (((?d) (open ?d) (forall (?z) (not (loc ?z = ?d)))))
  :results ((not (open ?d))) :execute (m-door ?d close) :cost {c_close})
"""


@st.composite
def config_problems(draw, divergent=False, costs=(1,)):
    n = draw(st.integers(3, 4))
    places = [f"l{i}" for i in range(1, n + 1)]
    adj = {(places[i], places[i + 1]) for i in range(n - 1)}
    adj |= set(draw(st.lists(st.tuples(st.sampled_from(places), st.sampled_from(places)), max_size=2)))
    if draw(st.booleans()):
        adj.add((places[-1], places[0]))
    facts = [f"(adj {a} {b})" for a, b in sorted(adj) if a != b] + [f"(adj {b} {a})" for a, b in sorted(adj) if a != b]
    p1, p2 = draw(st.lists(st.sampled_from(places), min_size=2, max_size=2, unique=True))
    facts += ["(obj o1)", "(obj o2)", f"(loc o1 = {p1})", f"(loc o2 = {p2})"]
    doors = draw(st.lists(st.sampled_from(places), max_size=1))
    facts += [f"(door {d})" for d in doors]
    if doors and draw(st.booleans()):
        facts.append("(funct hub motor m1)")
        if draw(st.booleans()):
            facts.append("(re motor hub m1 0 1)")  # busy now: only later steps may use it
    covered = draw(st.lists(st.sampled_from(places), min_size=1, max_size=n, unique=True))
    facts += [f"(covers cam {pl})" for pl in covered] + ["(funct cam ceiling c1)"]
    if draw(st.sampled_from([True, False, False])):
        facts.append("(re ceiling cam c1 0 1)")
    for r in ("o1", "o2"):
        odo = draw(st.sampled_from(["ok", "ok", "failed", "none"]))
        if odo != "none":
            facts.append(f"(funct {r} odo od{r})")
        if odo == "failed":
            facts.append(f"(failed {r} od{r})")
        facts += [f"(funct {r} nav nv{r})", f"(funct {r} wheels wh{r})"]
    domain_text = CONFIG_DOMAIN.format(
        collide="(not (exists (?z) (and (obj ?z) (loc ?z = ?t))))" if draw(st.booleans()) else "t",
        odo_post=":postcond ((drift ?r))" if divergent else "",
        nav_pre=":precond ((not (drift ?r)))" if divergent and draw(st.booleans()) else "",
        c_move=draw(st.sampled_from(costs)),
        c_open=draw(st.sampled_from(costs)),
        c_close=draw(st.sampled_from(costs)),
    )
    goals = [draw(st.sampled_from([f"(loc o1 = {places[-1]})", f"(loc o1 = {places[1]})", "t"]))]
    goals.append(draw(st.sampled_from([f"(loc o2 = {places[0]})", "(not (loc o2 = l2))", "t"])))
    if doors:
        goals.append(draw(st.sampled_from([f"(open {doors[0]})", f"(not (open {doors[0]}))", "t"])))
    task = "(and " + " ".join(goals) + ")"
    return (
        parse_domain(domain_text, "<config>"),
        parse_state("(state " + " ".join(facts) + ")"),
        parse_formula(read_one(task)),
    )


# --------------------------------------------------------------------------- oracles


def check_admissible_plan(domain, state, task, result):
    """Definition 5.2, step by step, independently of the planners."""
    s = state
    for i, step in enumerate(result.steps):
        assert step.state == s, f"step {i + 1} is not planned for the predicted state"
        a, c = step.action, step.configuration
        assert a in applicable_actions(domain, s)
        assert c.goals == tuple(a.execute)
        members = {f.label: f for f in c.functionalities}
        for ch in c.channels:  # information admissible
            assert ch.source in members and ch.target in members
            assert ch.port in members[ch.source].outputs and ch.port in members[ch.target].inputs
        for f in c.functionalities:
            for port in f.inputs:
                assert any(ch.target == f.label and ch.port == port for ch in c.channels)
            assert s.holds(("funct", f.robot, f.type, f.ident)) and not s.holds(("failed", f.robot, f.ident))
        for p in c.preconditions:  # causal admissible
            assert holds(parse_formula(p), {}, s), f"precondition {p} fails at step {i + 1}"
        post = {}
        for k, v in c.postconditions:
            assert post.get(k, v) == v, "two members set one state variable to different values"
            post[k] = v
        assert set(a.effects) <= set(c.postconditions) and all(p in c.preconditions for p in a.preconditions)
        for r, units in c.resources:  # resource admissible (MAX after step 1)
            assert units <= s.resource(r)[0]
        assert any(f.terminating for f in c.functionalities)
        s = advance(s, c.postconditions)
    assert holds(task, {}, s), "the task does not hold at the end"
    assert result.cost == sum(step.action.cost for step in result.steps)


def brute_force(domain, state, task, max_length, max_functionalities=None):
    """The cheapest configuration plan of at most max_length actions (every action, every configuration)."""
    states = {state_key(state): state}
    edges = {}
    frontier = [state]
    while frontier:
        s = frontier.pop()
        k = state_key(s)
        out = []
        for a in applicable_actions(domain, s):
            configs = plan_configurations(
                domain,
                s,
                list(a.execute),
                top=None,
                max_functionalities=max_functionalities,
                require_terminating=True,
                fixed_post=dict(a.effects),
            )
            for c in configs:
                t = advance(s, tuple(a.effects) + tuple(c.postconditions))
                tk = state_key(t)
                if tk == k:
                    continue
                out.append((a.cost, tk))
                if tk not in states:
                    states[tk] = t
                    frontier.append(t)
        edges[k] = out
    best = {k: (0 if holds(task, {}, s) else INF) for k, s in states.items()}
    for _ in range(max_length):
        best = {k: min([best[k]] + [c + best[t] for c, t in edges[k]]) for k in states}
    return best[state_key(state)]


# --------------------------------------------------------------------------- properties

M = 5


@settings(max_examples=30)
@given(config_problems(divergent=False, costs=(1,)))
def test_loose_loop_is_sound_and_finds_the_shortest_configuration_plan(problem):
    domain, state, task = problem
    expected = brute_force(domain, state, task, M)
    result = plan_task(domain, state, task, configs_per_action=None, max_length=M)
    if expected == INF:
        assert not result.ok and result.steps == () and result.reason
        return
    assert result.ok, result.reason
    check_admissible_plan(domain, state, task, result)
    assert result.cost == expected


@settings(max_examples=25)
@given(config_problems(divergent=False, costs=(1, 2)))
def test_integrated_coupling_is_optimal_and_loose_matches_it(problem):
    domain, state, task = problem
    expected = brute_force(domain, state, task, M)
    integrated = plan_task(domain, state, task, mode="integrated", configs_per_action=None, max_length=M)
    loose = plan_task(domain, state, task, configs_per_action=None, max_length=M)
    if expected == INF:
        assert not integrated.ok and not loose.ok
        return
    assert integrated.ok and loose.ok
    check_admissible_plan(domain, state, task, integrated)
    check_admissible_plan(domain, state, task, loose)
    assert integrated.cost == loose.cost == expected
    assert integrated.stats.configurations_generated >= loose.stats.configurations_generated or len(loose.failures) > 0


@settings(max_examples=25)
@given(config_problems(divergent=True, costs=(1,)), st.sampled_from([1, 2, None]))
def test_every_plan_is_admissible_even_when_configurations_diverge(problem, r):
    domain, state, task = problem
    result = plan_task(domain, state, task, configs_per_action=r, max_length=M)
    if result.ok:
        check_admissible_plan(domain, state, task, result)
    else:
        assert result.steps == () and result.reason


@settings(max_examples=20)
@given(config_problems(divergent=True, costs=(1, 2)))
def test_integrated_coupling_is_optimal_even_when_configurations_diverge(problem):
    domain, state, task = problem
    expected = brute_force(domain, state, task, 4)
    result = plan_task(domain, state, task, mode="integrated", configs_per_action=None, max_length=4)
    assert result.ok == (expected < INF), result.reason
    if result.ok:
        check_admissible_plan(domain, state, task, result)
        assert result.cost == expected


@settings(max_examples=20)
@given(config_problems(divergent=True, costs=(1,)))
def test_iterative_deepening_is_complete(problem):
    domain, state, task = problem
    expected = brute_force(domain, state, task, 4, max_functionalities=3)
    result = plan_task(
        domain,
        state,
        task,
        configs_per_action=1,
        max_length=4,
        max_functionalities=3,
        iterative_deepening=True,
        timeout=60,
    )
    assert result.ok == (expected < INF), result.reason
    if result.ok:
        check_admissible_plan(domain, state, task, result)
        deepening = result.stats.deepening
        if deepening is not None:  # optimal within the m and n it stopped at
            assert result.cost == brute_force(domain, state, task, deepening["m"], deepening["n"])


@settings(max_examples=20)
@given(config_problems(divergent=False))
def test_independent_mode_leaves_configurations_to_execution(problem):
    domain, state, task = problem
    result = plan_task(domain, state, task, mode="independent", max_length=M)
    plan = ActionPlanner(domain, state, task, max_length=M).plan()
    if plan is None:
        assert not result.ok
        return
    assert [s.action for s in result.steps] == list(plan.actions)
    assert all(s.configuration is None and s.alternatives == () for s in result.steps)
    assert [s.state for s in result.steps] == list(plan.states[:-1])
    assert result.stats.configurations_generated == 0


# --------------------------------------------------------------------------- Algorithm 5.2 in detail

TWO_STEPS = parse_domain("""
(action :name (a1) :precond ((not (done1))) :results ((done1)) :execute (g1))
(action :name (a2) :precond ((done1) (not (done2))) :results ((done2)) :execute (g2))
(action :name (a3) :precond ((done2)) :results ((done3)) :execute (g3))
(functionality :name (g1 ?r ?i) :term t)
(functionality :name (g2 ?r ?i) :term t)
(functionality :name (g3 ?r ?i) :term t)
""")


def _plan_of(task_text):
    state = parse_state("(state)")
    task = parse_formula(read_one(task_text))
    return state, task, ActionPlanner(TWO_STEPS, state, task).plan()


def fake(posts, cost=1):
    return SimpleNamespace(postconditions=list(posts), cost=cost)


def test_backtracking_skips_configurations_with_the_same_postconditions():
    state, task, plan = _plan_of("(done2)")
    a1, a2 = plan.actions
    e1, e2 = list(a1.effects), list(a2.effects)
    c1, c1b, c2, d1 = fake(e1 + [(("x",), "t")]), fake(e1 + [(("x",), "t")], 2), fake(e1 + [(("y",), "t")], 3), fake(e2)
    calls = []

    def generate(a, s, **_):
        calls.append((str(a), tuple(sorted(s.values))))
        if a == a1:
            return (c1, c1b, c2), None
        return ((d1,), None) if s.holds(("y",)) else ((), "needs y")

    steps, failure = generate_configuration_plan(plan.actions, state, task, generate)
    assert failure is None
    assert [s.configuration for s in steps] == [c2, d1]
    assert steps[0].alternatives == (c1, c1b)
    assert len(calls) == 3  # a1 once, a2 after c1, a2 after c2: c1b (same postconditions) skipped


def test_p_max_is_the_furthest_failing_action_and_its_position():
    state, task, plan = _plan_of("(done3)")
    a1, a2, a3 = plan.actions
    c1, c2 = fake(list(a1.effects) + [(("x",), "t")]), fake(list(a1.effects) + [(("y",), "t")])

    def generate(a, s, **_):
        if a == a1:
            return (c1, c2), None
        if a == a2:
            return ((fake(list(a2.effects)),), None) if s.holds(("x",)) else ((), "a2 needs x")
        return (), "a3 has no configuration"

    steps, failure = generate_configuration_plan(plan.actions, state, task, generate)
    assert steps is None
    assert (failure.action, failure.position, failure.reason) == (a3, 3, "a3 has no configuration")


def test_configurations_that_undo_the_task_fail_at_the_last_action():
    state, task, plan = _plan_of("(and (done2) (not (broken)))")

    def generate(a, s, **_):
        return (fake(list(a.effects) + [(("broken",), "t")]),), None

    steps, failure = generate_configuration_plan(plan.actions, state, task, generate)
    assert steps is None and failure.position == 2 and "task does not hold" in failure.reason


RESOURCES = parse_domain("""
(action :name (go ?t) :precond (((?f) (at r = ?f)) ((?t) (next ?f ?t))) :results ((at r = ?t)) :execute (m ?t))
(action :name (hop ?t) :precond (((?f) (at r = ?f)) ((?t) (teleport ?f ?t))) :results ((at r = ?t))
  :execute (beam r ?i ?t) :cost 2)
(functionality :name (driver ?r ?i ?t) :resource ((re driver ?r ?i)) :term t :cost 1)
(functionality :name (contradicts ?r ?i ?t) :postcond ((at r = nowhere)) :term t :cost 0)
(functionality :name (beam ?r ?i ?t) :term t :cost 1)
(method :name (m ?t) :body ((?d (contradicts ?r ?i ?t))))
(method :name (m ?t) :body ((?d (driver ?r ?i ?t))))
""")
DEVICES = "(funct r driver d1) (funct r contradicts x1) (funct r beam b1) (re driver r d1 0 1)"


def test_resources_are_assumed_free_after_the_first_step():
    task = parse_formula(read_one("(at r = c)"))
    # (go b) (go c): the first step needs the driver, which is busy now
    state = parse_state(f"(state (at r = a) (next a b) (next b c) {DEVICES})")
    result = plan_task(RESOURCES, state, task)
    assert not result.ok and result.failures[0].position == 1
    assert "resource (driver r d1) is exhausted" in result.failures[0].reason
    # (hop b) needs no driver; the second step may use it: resources are back at MAX (footnote 3)
    state = parse_state(f"(state (at r = a) (teleport a b) (next b c) {DEVICES})")
    result = plan_task(RESOURCES, state, task)
    assert result.ok and [str(a) for a in result.actions] == ["(hop b)", "(go c)"]
    assert result.steps[0].state.resource(("driver", "r", "d1")) == (0, 1)
    assert result.steps[1].state.resource(("driver", "r", "d1")) == (1, 1)
    check_admissible_plan(RESOURCES, state, task, result)


def test_configurations_carry_the_actions_preconditions_and_results():
    state = parse_state("(state (at r = a) (next a b) (funct r driver d1) (funct r contradicts x1))")
    result = plan_task(RESOURCES, state, parse_formula(read_one("(at r = b)")))
    assert result.ok, result.reason
    (step,) = result.steps
    c = step.configuration
    assert c.extra_postconditions == tuple(step.action.effects) == ((("at", "r"), "b"),)
    assert all(p in c.preconditions for p in step.action.preconditions)
    # the cheaper `contradicts` configuration sets (at r = nowhere): the action's results exclude it
    assert [f.type for f in c.functionalities] == ["driver"]


def test_configuration_generator_counts_and_reuses():
    state = parse_state("(state (at r = a) (next a b) (funct r driver d1) (funct r contradicts x1))")
    (a,) = applicable_actions(RESOURCES, state)
    stats = TaskStats()
    gen = ConfigurationGenerator(RESOURCES, r=3, stats=stats)
    first = gen(a, state)
    assert gen(a, state) is first
    assert stats.configuration_calls == 1 and stats.configuration_reuses == 1
    assert stats.configurations_generated == len(first[0]) == 1


# --------------------------------------------------------------------------- the loop on a small home


def _news(task_text, **kw):
    import os

    from conftest import DATA

    from peisplan import load_domain, load_state

    domain = load_domain(os.path.join(DATA, "task-news.dom"))
    state = load_state(os.path.join(DATA, "task-news.state"))
    task = parse_formula(read_one(task_text))
    return domain, state, task, plan_task(domain, state, task, **kw)


def test_the_loop_replans_when_an_action_has_no_configuration():
    domain, state, task, result = _news("(holding johanna paper)")
    assert result.ok
    assert result.failures[0].action.head == ("dock-to", "pippi", "bed") and result.failures[0].position == 4
    assert [str(a) for a in result.actions] == [
        "(goto astrid living)",
        "(dock-to astrid entrance)",
        "(take astrid paper)",
        "(goto astrid bedroom)",
        "(dock-to astrid bed)",
        "(deliver astrid paper johanna)",
    ]
    assert result.stats.action_plans == len(result.failures) + 1
    check_admissible_plan(domain, state, task, result)


def test_a_task_reachable_only_without_configurations_fails_with_the_place():
    _, _, _, result = _news("(at pippi = bed)")
    assert not result.ok and result.steps == ()
    assert "no configuration for (dock-to pippi bed) at position" in result.reason
    assert all(f.action.head == ("dock-to", "pippi", "bed") for f in result.failures)


def test_independent_mode_would_send_pippi():
    _, _, _, result = _news("(holding johanna paper)", mode="independent")
    assert result.ok and str(result.actions[0]) == "(dock-to pippi entrance)"
    assert all(s.configuration is None for s in result.steps)


def test_integrated_mode_finds_the_astrid_plan_directly():
    _, _, _, loose = _news("(holding johanna paper)")
    _, _, _, integrated = _news("(holding johanna paper)", mode="integrated")
    assert integrated.ok and integrated.cost == loose.cost and integrated.failures == []
    assert integrated.stats.configurations_generated > loose.stats.configurations_generated


def test_timeout_gives_a_reason_not_a_hang():
    _, _, _, result = _news("(holding johanna paper)", timeout=1e-9)
    assert not result.ok and result.timed_out and "timed out" in result.reason


def test_unknown_mode_is_rejected():
    with pytest.raises(ValueError):
        _news("(holding johanna paper)", mode="psychic")


def test_configuration_removal_skips_states_that_differ_only_in_what_configurations_ignore():
    import os

    from conftest import DATA

    from peisplan import load_state
    from peisplan.lang.parser import add_domain_forms
    from peisplan.lang.reader import read_text

    domain = parse_domain(open(os.path.join(DATA, "task-news.dom")).read())
    add_domain_forms(
        domain,
        read_text(
            "(action :name (radio ?x) :precond (((?x) (radio-mode ?x) (not (radio = ?x)))) "
            ":results ((radio = ?x)) :execute (gripper pippi ?g paper))",
            "<radio>",
        ),
        "<radio>",
    )
    state = load_state(os.path.join(DATA, "task-news.state"))
    state = state.updated([(("radio-mode", "on"), "t"), (("radio-mode", "off"), "t"), (("radio",), "off")])
    task = parse_formula(read_one("(at pippi = bed)"))
    edge = plan_task(domain, state, task, removal="edge", max_length=6)
    general = plan_task(domain, state, task, removal="configuration", max_length=6)
    assert not edge.ok and not general.ok
    assert general.stats.action_plans < edge.stats.action_plans
    assert {f.action for f in general.failures} == {f.action for f in edge.failures}
    paper = parse_formula(read_one("(holding johanna paper)"))
    a = plan_task(domain, state, paper, removal="edge")
    b = plan_task(domain, state, paper, removal="configuration")
    assert a.ok and b.ok and a.cost == b.cost and b.stats.action_plans <= a.stats.action_plans


# --------------------------------------------------------------------------- statuses, kinds, plug-ins


def test_results_carry_a_status_and_failures_a_kind():
    from peisplan.planning.results import FailureKind, Status

    _, _, _, result = _news("(holding johanna paper)")
    assert result.status is Status.OPTIMAL and result.ok
    assert {f.kind for f in result.failures} == {FailureKind.NO_CONFIGURATION}
    _, _, _, result = _news("(at pippi = bed)")
    assert result.status is Status.NO_CONFIGURATION and not result.ok and not result.timed_out
    for mode in ("loose", "independent"):
        assert _news("(holding johanna sofa)", mode=mode)[3].status is Status.UNSOLVABLE
        assert _news("(holding johanna paper)", mode=mode, max_length=3)[3].status is Status.BOUND_EXHAUSTED
    # here configurations set what actions read, so the integrated search cannot trust the relaxation
    integrated = _news("(holding johanna sofa)", mode="integrated", max_length=3)[3]
    assert integrated.status is Status.NO_CONFIGURATION and "dropped every action" in integrated.reason
    assert _news("(holding johanna paper)", mode="integrated")[3].status is Status.OPTIMAL
    assert _news("(holding johanna paper)", mode="independent")[3].status is Status.OPTIMAL
    result = _news("(holding johanna paper)", timeout=1e-9)[3]
    assert result.status is Status.TIMEOUT and result.timed_out


def test_a_plan_whose_configurations_undo_the_task_fails_with_the_task_fails_kind():
    from peisplan.planning.results import FailureKind

    state, task, plan = _plan_of("(and (done2) (not (broken)))")

    def generate(a, s, **_):
        return (fake(list(a.effects) + [(("broken",), "t")]),), None

    _, failure = generate_configuration_plan(plan.actions, state, task, generate)
    assert failure.kind is FailureKind.TASK_FAILS and failure.describe().startswith("after (a2) at position 2")


def test_an_inadmissible_heuristic_solves_but_does_not_claim_optimal(monkeypatch):
    from peisplan.planning import heuristics
    from peisplan.planning.results import Status

    class Pessimist:
        admissible = False

        def __init__(self, domain, state, task):
            self.task = task

        def __call__(self, state):
            return 0 if holds(self.task, {}, state) else 100

    monkeypatch.setattr(heuristics, "HEURISTICS", dict(heuristics.HEURISTICS))
    heuristics.register("pessimist", Pessimist)
    for mode in ("loose", "independent"):
        result = _news("(holding johanna paper)", mode=mode, heuristic="pessimist")[3]
        assert result.ok and result.status is Status.SOLVED


def test_heuristics_are_chosen_by_registered_name():
    from peisplan.errors import InputError
    from peisplan.planning import heuristics

    with pytest.raises(InputError, match="registered: hmax, blind"):
        _news("(holding johanna paper)", heuristic="psychic")
    with pytest.raises(TypeError):
        heuristics.register("undeclared", lambda domain, state, task: lambda s: 0)
    with pytest.raises(ValueError):
        heuristics.register("hmax", heuristics.HEURISTICS["blind"])


def test_the_loop_calls_the_action_planner_it_is_given():
    calls = []

    def factory(domain, state, task, **options):
        calls.append(sorted(options))
        return ActionPlanner(domain, state, task, **options)

    _, _, _, mine = _news("(holding johanna paper)", action_planner=factory)
    _, _, _, default = _news("(holding johanna paper)")
    assert calls == [["deadline", "heuristic", "max_length"]]
    assert mine.actions == default.actions and mine.stats.planner == default.stats.planner
    with pytest.raises(ValueError, match="integrated"):
        _news("(holding johanna paper)", mode="integrated", action_planner=factory)


def test_iterative_deepening_needs_a_planner_that_enumerates():
    class NoEnumeration:
        def __init__(self, domain, state, task, **options):
            self._planner = ActionPlanner(domain, state, task, **options)
            self.stats, self.optimal = self._planner.stats, True
            self.plan, self.remove = self._planner.plan, self._planner.remove

        def remove_where(self, state, action, predicates):
            self.remove(state, action)

        @property
        def unreachable(self):
            return self._planner.unreachable

    with pytest.raises(ValueError, match="iter_plans"):
        _news("(at pippi = bed)", action_planner=NoEnumeration, iterative_deepening=True, max_length=5)
