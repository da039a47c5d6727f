"""The independent admissibility checker: one test per kind of violation (peisplan.verify.checker)."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest

import peisplan
from peisplan.verify.checker import KINDS, check_configuration, check_plan_output, is_admissible

DATA = Path(__file__).parent / "data"
GOAL = peisplan.parse_term("(do-cross-door pippi door1)")


@pytest.fixture(scope="module")
def door():
    domain = peisplan.load_domain(DATA / "door.dom")
    state = peisplan.load_state(DATA / "door.state")
    configs = peisplan.plan_configurations(domain, state, GOAL)
    return domain, state, configs[0], peisplan.configuration_to_json(configs[0])


def kinds(violations):
    return sorted({v.kind for v in violations})


def member(config, name):
    return next(f for f in config["functionalities"] if f["name"] == name)


def label(config, name):
    return member(config, name)["label"]


def test_the_planners_optimum_is_admissible_as_object_and_as_json(door):
    domain, state, obj, js = door
    assert check_configuration(domain, state, obj) == []
    assert check_configuration(domain, state, js) == []
    assert is_admissible(domain, state, js)


def test_a_whole_plan_output_is_checked_configuration_by_configuration(door):
    domain, state, _, js = door
    bad = copy.deepcopy(js)
    bad["channels"].pop()
    results = check_plan_output(domain, state, {"goal": "(do-cross-door pippi door1)", "configurations": [js, bad]})
    assert [i for i, _ in results] == [1, 2]
    assert results[0][1] == [] and kinds(results[1][1]) == ["cost", "unconnected-input"]


def test_unconnected_input_names_the_functionality_and_the_port(door):
    domain, state, _, js = door
    c = copy.deepcopy(js)
    cam, md = label(c, "(camera emil ca1)"), label(c, "(measure-door emil md1 door1)")
    c["channels"] = [ch for ch in c["channels"] if not (ch["from"] == cam and ch["to"] == md)]
    c["cost"] -= 1
    v = check_configuration(domain, state, c)
    assert kinds(v) == ["unconnected-input"]
    assert v[0].member == md and "((image emil) image)" in v[0].message and "measure-door" in v[0].message


def test_channel_endpoint_that_is_no_member(door):
    domain, state, _, js = door
    c = copy.deepcopy(js)
    c["channels"].append({"from": "f1", "to": "f99", "desc": "(image emil)", "dom": "image"})
    c["cost"] += 1
    v = check_configuration(domain, state, c)
    assert kinds(v) == ["channel-endpoint"] and "f99" in v[0].message


def test_port_not_produced_and_port_not_consumed(door):
    domain, state, _, js = door
    c = copy.deepcopy(js)
    compass, md, cam = (
        label(c, "(compass emil co2)"),
        label(c, "(measure-door emil md1 door1)"),
        label(c, "(camera emil ca1)"),
    )
    c["channels"].append({"from": compass, "to": md, "desc": "(image emil)", "dom": "image"})
    c["cost"] += 1
    v = check_configuration(domain, state, c)
    assert kinds(v) == ["port-not-produced"] and v[0].member == compass
    c = copy.deepcopy(js)
    c["channels"].append({"from": cam, "to": compass, "desc": "(image emil)", "dom": "image"})
    c["cost"] += 1
    v = check_configuration(domain, state, c)
    assert kinds(v) == ["port-not-consumed"] and v[0].member == compass


def test_duplicate_channel_counts_once_in_the_cost(door):
    domain, state, _, js = door
    c = copy.deepcopy(js)
    c["channels"].append(dict(c["channels"][0]))
    v = check_configuration(domain, state, c)
    assert kinds(v) == ["duplicate-channel"]  # the listed cost (a set of channels) stays right


def test_precondition_failing_is_named(door):
    domain, _, _, js = door
    text = (DATA / "door.state").read_text().replace("(light room1)", "")
    state = peisplan.parse_state(text)
    v = check_configuration(domain, state, js)
    assert kinds(v) == ["precondition"]
    assert any("(light room1)" in x.message and "camera" in x.message for x in v)


def test_failed_instance_violates_the_implicit_precondition(door):
    domain, _, _, js = door
    text = (DATA / "door.state").read_text().replace("(state", "(state (failed emil ca1)", 1)
    v = check_configuration(domain, peisplan.parse_state(text), js)
    assert "precondition" in kinds(v)
    assert any("failed" in x.message and x.member == label(js, "(camera emil ca1)") for x in v)


def test_undeclared_instance_violates_the_implicit_funct(door):
    domain, state, _, js = door
    c = copy.deepcopy(js)
    member(c, "(camera emil ca1)")["name"] = "(camera emil ca9)"
    member(c, "(camera emil ca9)")["cost"] = 0
    v = check_configuration(domain, state, c)
    assert "precondition" in kinds(v)
    assert any("declares no (funct emil camera ca9)" in x.message for x in v)


def test_resource_exceeded_gives_needed_and_available(door):
    domain, _, _, js = door
    text = (DATA / "door.state").read_text().replace("(state", "(state (re cross-door pippi cd1 0 1)", 1)
    v = check_configuration(domain, peisplan.parse_state(text), js)
    assert kinds(v) == ["resource"]
    assert v[0].details == {"resource": "(cross-door pippi cd1)", "needed": 1, "available": 0}


def test_postcondition_mismatch_and_port_mismatch(door):
    domain, state, _, js = door
    c = copy.deepcopy(js)
    member(c, "(cross-door pippi cd1 door1)")["postconditions"] = ["(in pippi = room1)"]
    assert "postcondition-mismatch" in kinds(check_configuration(domain, state, c))
    c = copy.deepcopy(js)
    member(c, "(measure-door emil md1 door1)")["outputs"] = [{"desc": "(pos emil door1)", "dom": "real-coordinates"}]
    assert kinds(check_configuration(domain, state, c)) == ["port-mismatch"]


def test_listed_resources_and_terminating_flag_are_checked(door):
    domain, state, _, js = door
    c = copy.deepcopy(js)
    member(c, "(cross-door pippi cd1 door1)")["resources"] = []
    assert "resource-mismatch" in kinds(check_configuration(domain, state, c))
    c = copy.deepcopy(js)
    c["resources"] = [{"resource": "(cross-door pippi cd1)", "units": 2}]
    assert kinds(check_configuration(domain, state, c)) == ["resource-mismatch"]
    c = copy.deepcopy(js)
    member(c, "(camera emil ca1)")["terminating"] = True
    assert kinds(check_configuration(domain, state, c)) == ["terminating-mismatch"]


def test_unknown_functionality_and_a_method_as_member(door):
    domain, state, _, js = door
    c = copy.deepcopy(js)
    member(c, "(camera emil ca1)")["name"] = "(teleport emil ca1)"
    v = check_configuration(domain, state, c)
    assert "unknown-functionality" in kinds(v) and any("teleport" in x.message for x in v)
    c = copy.deepcopy(js)
    member(c, "(camera emil ca1)")["name"] = "(get-door-info emil door1)"
    assert any(
        x.kind == "unknown-functionality" and "method" in x.message for x in check_configuration(domain, state, c)
    )


def test_duplicate_label_and_duplicate_functionality(door):
    domain, state, _, js = door
    c = copy.deepcopy(js)
    c["functionalities"][1]["label"] = c["functionalities"][0]["label"]
    assert "duplicate-label" in kinds(check_configuration(domain, state, c))
    c = copy.deepcopy(js)
    again = dict(member(c, "(compass emil co2)"), label="f99")
    c["functionalities"].append(again)
    assert "duplicate-functionality" in kinds(check_configuration(domain, state, c))


def test_cost_mismatch_with_equation_3_2_and_per_member(door):
    domain, state, _, js = door
    c = copy.deepcopy(js)
    c["cost"] = 51
    v = check_configuration(domain, state, c)
    assert kinds(v) == ["cost"] and v[0].details == {"listed": 51, "expected": 52}
    assert "10 x 2 robots + 1 x 10 channels + 22" in v[0].message
    c = copy.deepcopy(js)
    member(c, "(camera emil ca1)")["cost"] = 4
    v = check_configuration(domain, state, c)
    assert kinds(v) == ["cost"] and "state's cost fact gives 3" in v[0].message


def test_robots_mismatch(door):
    domain, state, _, js = door
    c = copy.deepcopy(js)
    c["robots"] = ["pippi"]
    assert kinds(check_configuration(domain, state, c)) == ["robots-mismatch"]


CONFLICT_DOMAIN = """
(functionality :name (lamp ?r ?id) :output (((light ?r) lux)) :postcond ((mode ?r = bright)) :resource ((re cpu ?r)))
(functionality :name (dimmer ?r ?id) :output (((dark ?r) lux)) :postcond ((mode ?r = dim)) :resource ((re cpu ?r)))
(functionality :name (sink ?r ?id) :input (((light ?r) lux) ((dark ?r) lux)) :term t :cost 1)
"""
CONFLICT_STATE = (
    "(state (robot pippi) (funct pippi lamp l1) (funct pippi dimmer d1) (funct pippi sink s1) (re cpu pippi 1 2))"
)
CONFLICT_CONFIG = {
    "cost": 13,
    "robots": ["pippi"],
    "functionalities": [
        {"label": "f1", "name": "(sink pippi s1)"},
        {"label": "f2", "name": "(lamp pippi l1)"},
        {"label": "f3", "name": "(dimmer pippi d1)"},
    ],
    "channels": [
        {"from": "f2", "to": "f1", "desc": "(light pippi)", "dom": "lux"},
        {"from": "f3", "to": "f1", "desc": "(dark pippi)", "dom": "lux"},
    ],
}


def test_conflicting_postconditions_and_a_counted_resource():
    domain, state = peisplan.parse_domain(CONFLICT_DOMAIN), peisplan.parse_state(CONFLICT_STATE)
    v = check_configuration(domain, state, CONFLICT_CONFIG)
    assert kinds(v) == ["postcondition-conflict", "resource"]
    conflict = next(x for x in v if x.kind == "postcondition-conflict")
    assert "(mode pippi)" in conflict.message and "bright" in conflict.message and "dim" in conflict.message
    res = next(x for x in v if x.kind == "resource")
    assert res.details == {"resource": "(cpu pippi)", "needed": 2, "available": 1}


def test_action_results_and_required_terminating_functionality():
    domain, state = peisplan.parse_domain(CONFLICT_DOMAIN), peisplan.parse_state(CONFLICT_STATE.replace("1 2)", "2 2)"))
    c = copy.deepcopy(CONFLICT_CONFIG)
    c["functionalities"] = c["functionalities"][:2]
    c["functionalities"][0]["name"] = "(lamp pippi l1)"
    c["functionalities"][1] = {"label": "f2", "name": "(dimmer pippi d1)"}
    c["channels"], c["cost"] = [], 10
    v = check_configuration(domain, state, c, require_terminating=True)
    assert kinds(v) == ["no-terminating", "postcondition-conflict"]
    one = {"cost": 10, "functionalities": [{"label": "f1", "name": "(lamp pippi l1)"}], "channels": []}
    assert check_configuration(domain, state, one) == []
    v = check_configuration(domain, state, one, extra_postconditions=[(("mode", "pippi"), "dim")])
    assert kinds(v) == ["postcondition-conflict"] and "the action" in v[0].message


def test_a_member_that_stands_for_one_of_several_bindings():
    """cross-door's precondition binds the room it goes to: the listed postcondition picks the binding."""
    text = (
        (DATA / "door.state")
        .read_text()
        .replace(
            "(connects door1 room1 room2)", "(connects door1 room1 room2) (room room3) (connects door1 room1 room3)"
        )
    )
    domain, state = peisplan.load_domain(DATA / "door.dom"), peisplan.parse_state(text)
    configs = [peisplan.configuration_to_json(c) for c in peisplan.plan_configurations(domain, state, GOAL)]
    assert len(configs) == 2
    assert {tuple(c["postconditions"]) for c in configs} == {("(in pippi = room2)",), ("(in pippi = room3)",)}
    for c in configs:
        assert check_configuration(domain, state, c) == []
    bad = copy.deepcopy(configs[0])
    member(bad, "(cross-door pippi cd1 door1)")["postconditions"] = ["(in pippi = room1)"]
    v = check_configuration(domain, state, bad)
    assert "postcondition-mismatch" in kinds(v) and "room2" in v[0].message and "room3" in v[0].message


def test_every_kind_is_documented():
    assert set(KINDS) >= {
        "unconnected-input",
        "precondition",
        "resource",
        "postcondition-conflict",
        "channel-endpoint",
        "port-not-produced",
        "port-not-consumed",
        "unknown-functionality",
        "cost",
    }


def test_malformed_configuration_is_an_input_error(door):
    domain, state, _, js = door
    with pytest.raises(peisplan.InputError):
        check_configuration(domain, state, {"channels": []})
    c = copy.deepcopy(js)
    c["functionalities"][0]["name"] = "(camera emil"
    with pytest.raises(peisplan.InputError):
        check_configuration(domain, state, c)
    json.dumps(js)  # the fixture stays JSON
