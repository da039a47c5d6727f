"""Planning on the state acquired from the simulated world gives the plans of the hand-written states.

The scenario files keep hand-written states for ``peisplan plan`` (tests/test_thesis_configurations.py);
``peisplan execute`` plans on what it acquires from its ``[world]`` (plus ``[simulation]`` static
facts). For each experiment both must lead to the same action plan and the same configurations.
"""

import math
import os

import pytest

import peisplan
from peisplan.execute.scenario import load_execution
from peisplan.execute.session import Session
from peisplan.lang.terms import term_str
from peisplan.planning.config_plans import plan_task

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def scenario(name):
    return load_execution(os.path.join(ROOT, "scenarios", name + ".toml"))


def acquired(name, setup=None):
    session = Session(scenario(name))
    try:
        if setup:
            setup(session)
        return session.acquire(record=False)
    finally:
        session.close()


def configuration_plan(domain, state, task):
    result = plan_task(domain, state, task, timeout=60)
    assert result.ok, result.reason
    return [
        (term_str(s.action.head), sorted(term_str(f.name) for f in s.configuration.functionalities))
        for s in result.steps
    ]


@pytest.mark.parametrize("name", ["exp3-smell-fridge", "exp4-smell-fridge-astrid", "exp7-fetch-book", "exp8-get-milk"])
def test_same_configuration_plan_from_the_world(name):
    x = scenario(name)
    sc = x.scenario
    assert configuration_plan(sc.domain, acquired(name), sc.tasks[0]) == configuration_plan(
        sc.domain, sc.state, sc.tasks[0]
    )


@pytest.mark.parametrize("name", ["exp5-reconfigure", "exp6-replan"])
def test_executed_variants_start_as_experiment_3(name):
    sc3 = scenario("exp3-smell-fridge").scenario
    assert configuration_plan(sc3.domain, acquired(name), sc3.tasks[0]) == configuration_plan(
        sc3.domain, sc3.state, sc3.tasks[0]
    )


def test_exp5_failure_tuple_in_the_acquired_state_gives_the_astrid_configuration():
    sc = scenario("exp5-reconfigure").scenario
    state = acquired("exp5-reconfigure", lambda s: s.failed.update({("tracker", "id32"): "test"}))
    assert configuration_plan(sc.domain, state, sc.tasks[0]) == configuration_plan(sc.domain, sc.state, sc.tasks[0])


def test_exp6_state_of_step_g_gives_the_replanned_plan():
    sc = scenario("exp6-replan").scenario

    def step_g(s):
        s.world.set_pose("pippi", 5.0, 2.55, math.radians(30))
        s.world.fridge_door("fridge", "open")
        s.world.step(60)
        s.world.set_lamp("lamp", False)

    state = acquired("exp6-replan", step_g)
    assert state.holds(("open", "fridge")) and not state.holds(("light", "kitchen"))
    assert configuration_plan(sc.domain, state, sc.tasks[0]) == configuration_plan(sc.domain, sc.state, sc.tasks[0])


@pytest.mark.parametrize("name,hand", [("exp1-cross-door", "exp1-cross-door"), ("exp2-carry-bar", "exp2-carry-bar")])
def test_same_configurations_for_the_goal(name, hand):
    sc = scenario(name).scenario
    mine = peisplan.plan_configurations(sc.domain, acquired(name), sc.goal, top=3)
    theirs = peisplan.plan_configurations(sc.domain, sc.state, sc.goal, top=3)
    assert [(c.cost, sorted(term_str(f.name) for f in c.functionalities)) for c in mine] == [
        (c.cost, sorted(term_str(f.name) for f in c.functionalities)) for c in theirs
    ]


def test_exp1_step_c_state_gives_pippi_guiding_emil():
    sc = scenario("exp1-cross-door").scenario
    emil = peisplan.load_scenario(os.path.join(ROOT, "scenarios", "exp1-cross-door-emil.toml"))

    def step_c(s):
        s.world.set_pose("pippi", 5.7, 1.5, math.pi)
        s.world.set_pose("emil", 1.4, 1.5, 0.0)

    state = acquired("exp1-cross-door", step_c)
    mine = peisplan.plan_configurations(sc.domain, state, emil.goal, top=2)
    theirs = peisplan.plan_configurations(emil.domain, emil.state, emil.goal, top=2)
    assert [(c.cost, sorted(term_str(f.name) for f in c.functionalities)) for c in mine] == [
        (c.cost, sorted(term_str(f.name) for f in c.functionalities)) for c in theirs
    ]


def test_acquired_facts_come_from_the_world_and_the_devices():
    state = acquired("exp3-smell-fridge")
    for fact in [
        "(in pippi = living-room)",
        "(at pippi = entrance)",
        "(docked astrid charger)",
        "(light kitchen)",
        "(covers tracker kitchen)",
        "(has-door fridge door)",
        "(dockable fridge)",
        "(at milk = fridge)",
        "(funct pippi odometry-localization id17)",
        "(funct pippi rfid-reader id18)",
        "(cost astrid id42 20 on)",
        "(funct lamp lamp id51)",
        "(object fridge)",
    ]:
        assert fact in {str(f) for f in state.facts}, fact
    assert not any(str(f).startswith("(funct emil") for f in state.facts)
