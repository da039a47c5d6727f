"""State acquisition: the start state of the PEIS-Home as planner facts, their shapes and their order."""

import math

import pytest

from peisplan.sim import World, acquire_facts, fact_key, load_world_spec


@pytest.fixture
def world():
    w = World(load_world_spec({"base": "peis-home"}), step=0.1)
    yield w
    w.close()


def test_start_state_facts(world):
    facts = acquire_facts(world)
    expected = [
        "(robot pippi)",
        "(peis pippi)",
        "(peis fridge)",
        "(room kitchen)",
        "(door door1)",
        "(connects door1 kitchen living-room)",
        "(connects door2 living-room bedroom)",
        "(conn kitchen living-room)",
        "(conn living-room kitchen)",
        "(place fridge kitchen)",
        "(place charger living-room)",
        "(object milk)",
        "(person alex)",
        "(funct pippi camera id10)",
        "(cost pippi id10 40 on)",
        "(cost astrid id42 100 off)",
        "(funct tracker tracking-system id32)",
        "(funct lamp-kitchen lamp id51)",
        "(in pippi = living-room)",
        "(at pippi = entrance)",
        "(in astrid = living-room)",
        "(at astrid = charger)",
        "(docked astrid charger)",
        "(in milk = kitchen)",
        "(at milk = fridge)",
        "(at fridge = fridge)",
        "(at alex = sofa)",
        "(in book1 = kitchen)",
        "(at book1 = table)",
        "(light kitchen)",
        "(light living-room)",
        "(light bedroom)",
        "(visible tracker pippi)",
        "(visible emil door1)",
    ]
    missing = [f for f in expected if f not in facts]
    assert not missing
    assert "(open fridge)" not in facts and "(at emil = " not in " ".join(facts)
    assert not any(f.startswith("(re ") for f in facts)  # every resource has the default 1 of 1
    assert facts == sorted(facts, key=fact_key) and len(facts) == len(set(facts))
    assert all(f == f.lower() and "  " not in f for f in facts)


def test_visibility_is_line_of_sight_within_range(world):
    world.set_pose("pippi", 4.8, 1.5, 0.0)  # bedroom
    facts = acquire_facts(world)
    assert "(visible pippi door2)" in facts and "(visible pippi door1)" not in facts
    assert "(visible tracker pippi)" not in facts  # the tracker does not cover the bedroom
    assert "(visible astrid pippi)" not in facts and "(visible emil pippi)" not in facts


def test_resources_and_at_room_option():
    w = World(
        load_world_spec(
            {
                "base": "peis-home",
                "at_room": True,
                "robots": {"emil": {"functionalities": {"id22": {"units": 2, "free": 1}}}},
            }
        )
    )
    try:
        facts = acquire_facts(w)
        assert "(re laser emil id22 1 2)" in facts
        assert "(at emil = living-room)" in facts  # Appendix A's goto leaves (at ?r = ?room)
        assert "(at pippi = entrance)" in facts
    finally:
        w.close()


def test_facts_follow_the_world(world):
    world.set_pose("pippi", 5.0, 3.0, math.pi / 2)
    world.set_lamp("lamp-kitchen", False)
    facts = acquire_facts(world, visibility=False)
    assert "(in pippi = kitchen)" in facts and "(at pippi = entrance)" not in facts
    assert "(light kitchen)" not in facts and not any(f.startswith("(visible") for f in facts)


def test_fact_key_orders_by_predicate_then_text():
    facts = ["(visible a b)", "(in a = k)", "(robot b)", "(robot a)", "(funct a laser l1)", "(zzz)"]
    assert sorted(facts, key=fact_key) == [
        "(robot a)",
        "(robot b)",
        "(funct a laser l1)",
        "(in a = k)",
        "(visible a b)",
        "(zzz)",
    ]
