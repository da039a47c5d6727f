"""The configurations of the thesis (Ch. 3, 4 and Section 7.3) come out of the scenario files.

Each test loads a scenario from ``scenarios/``, plans through the Python API and checks the
concrete figures the thesis reports (or, where it reports none, those documented in the
scenario's comments).
"""
import os

import pytest

import peisplan

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENARIOS = os.path.join(ROOT, "scenarios")


def plan(name, top=None):
    sc = peisplan.load_scenario(os.path.join(SCENARIOS, name + ".toml"))
    assert sc.name == name
    configs = peisplan.plan_configurations(sc.domain, sc.state, sc.goal, top=top)
    return [peisplan.configuration_to_json(c) for c in configs]


def names(cj):
    return sorted(f["name"] for f in cj["functionalities"])


def channels(cj):
    """Channels as (sender name, receiver name, desc, dom), independent of labels."""
    by_label = {f["label"]: f["name"] for f in cj["functionalities"]}
    return sorted((by_label[ch["from"]], by_label[ch["to"]], ch["desc"], ch["dom"]) for ch in cj["channels"])


# --------------------------------------------------------------------- Section 4.7, Figure 4.11

FIG_4_11 = sorted([
    "(cross-door pippi cd1 door1)",
    "(transform-info emil ti1 pippi door1)",
    "(measure-robot-pos emil mrp6 pippi)",
    "(measure-robot-orient-compass emil mroc3 pippi)",
    "(compass emil co2)",
    "(compass pippi co4)",
    "(measure-door emil md1 door1)",
    "(camera emil ca1)",
])


def test_sec47_optimum_is_figure_4_11():
    best = plan("sec4.7-cross-door", top=1)[0]
    assert best["cost"] == 52
    assert sorted(best["robots"]) == ["emil", "pippi"]
    assert len(best["channels"]) == 10
    assert len(best["functionalities"]) == 8
    assert names(best) == FIG_4_11
    terminating = [f["name"] for f in best["functionalities"] if f["terminating"]]
    assert terminating == ["(cross-door pippi cd1 door1)"]
    assert "(in pippi = room2)" in best["postconditions"]


def test_sec47_camera_feeds_two_functionalities_and_is_added_once():
    best = plan("sec4.7-cross-door", top=1)[0]
    assert names(best).count("(camera emil ca1)") == 1
    from_camera = [c for c in channels(best) if c[0] == "(camera emil ca1)"]
    assert {c[1] for c in from_camera} == {"(measure-door emil md1 door1)", "(measure-robot-pos emil mrp6 pippi)"}
    assert all(c[2:] == ("(image emil)", "image") for c in from_camera)


def test_sec47_channels_of_figure_4_11():
    best = plan("sec4.7-cross-door", top=1)[0]
    ti = "(transform-info emil ti1 pippi door1)"
    md = "(measure-door emil md1 door1)"
    mroc = "(measure-robot-orient-compass emil mroc3 pippi)"
    mrp = "(measure-robot-pos emil mrp6 pippi)"
    cd = "(cross-door pippi cd1 door1)"
    assert channels(best) == sorted([
        ("(camera emil ca1)", mrp, "(image emil)", "image"),
        ("(camera emil ca1)", md, "(image emil)", "image"),
        (md, ti, "(pos emil door1)", "real-coordinates"),
        (md, ti, "(orient emil door1)", "radians"),
        (mroc, ti, "(orient emil pippi)", "radians"),
        (mrp, ti, "(pos emil pippi)", "real-coordinates"),
        (ti, cd, "(pos pippi door1)", "real-coordinates"),
        (ti, cd, "(orient pippi door1)", "radians"),
        ("(compass pippi co4)", mroc, "(orient pippi)", "radians"),
        ("(compass emil co2)", mroc, "(orient emil)", "radians"),
    ])


def test_sec47_single_robot_alternative_is_not_admissible():
    # Pippi does not see the door (Node 3 of Section 4.7): the only configuration uses Emil.
    configs = plan("sec4.7-cross-door")
    assert len(configs) == 1
    assert all(len(c["robots"]) == 2 for c in configs)


# ------------------------------------------------------------------ Section 3.6, Figure 3.2

def test_sec36_all_four_configurations_of_figure_3_2_in_cost_order():
    configs = plan("sec3.6-cross-door-all")
    assert [c["cost"] for c in configs] == [23, 37, 52, 55]
    a, b, c, d = configs
    # (a) A alone
    assert a["robots"] == ["pippi"]
    assert names(a) == sorted(["(camera pippi ca1)", "(measure-door pippi md1 door1)", "(cross-door pippi cd1 door1)"])
    # (b) the camera on the door
    assert sorted(b["robots"]) == ["doorcam1", "pippi"]
    assert "(door-camera doorcam1 dc1)" in names(b)
    assert not any(n.startswith("(camera ") for n in names(b))
    # (c) helper B with compasses
    assert sorted(c["robots"]) == ["emil", "pippi"]
    assert {"(compass emil co2)", "(compass pippi co1)"} <= set(names(c))
    assert not any("bearing" in n for n in names(c))
    # (d) helper B with bearings
    assert sorted(d["robots"]) == ["emil", "pippi"]
    assert {"(measure-bearing emil mb2 pippi)", "(measure-bearing pippi mb1 emil)",
            "(measure-robot-orient-camera emil mrocam2 pippi)"} <= set(names(d))
    assert not any(n.startswith("(compass ") for n in names(d))


# --------------------------------------------------------------- Experiment 1 (Section 7.3.1)

def test_exp1_emil_guides_pippi_with_compasses():
    configs = plan("exp1-cross-door")
    best = configs[0]
    assert best["cost"] == 52
    assert sorted(best["robots"]) == ["emil", "pippi"]
    assert names(best) == sorted([
        "(cross-door pippi id19 door1)", "(transform-info emil id28 pippi door1)",
        "(measure-robot-pos emil id24 pippi)", "(measure-robot-orient-compass emil id26 pippi)",
        "(compass emil id22)", "(compass pippi id12)", "(measure-door emil id23 door1)",
        "(camera emil id21)",
    ])
    assert [c["cost"] for c in configs] == [52, 55]


def test_exp1_roles_exchanged_pippi_guides_emil():
    best = plan("exp1-cross-door-emil", top=1)[0]
    assert best["cost"] == 52
    assert "(cross-door emil id29 door1)" in names(best)
    assert "(transform-info pippi id18 emil door1)" in names(best)
    assert {"(compass emil id22)", "(compass pippi id12)"} <= set(names(best))


def test_exp1_compass_failed_uses_bearing_configuration_of_figure_7_11_bottom():
    configs = plan("exp1-cross-door-compass-failed")
    assert len(configs) == 1
    best = configs[0]
    assert best["cost"] == 55
    assert sorted(best["robots"]) == ["emil", "pippi"]
    assert len(best["channels"]) == 12
    assert names(best) == sorted([
        "(cross-door emil id29 door1)", "(transform-info pippi id18 emil door1)",
        "(measure-robot-pos pippi id14 emil)", "(measure-door pippi id13 door1)",
        "(camera pippi id11)", "(camera emil id21)",
        "(measure-bearing pippi id15 emil)", "(measure-bearing emil id25 pippi)",
        "(measure-robot-orient-camera pippi id17 emil)",
    ])
    assert not any(n.startswith("(compass ") for n in names(best))


# --------------------------------------------------------------- Experiment 2 (Section 7.3.2)

def test_exp2_laser_configuration_costs_33():
    configs = plan("exp2-carry-bar")
    assert [c["cost"] for c in configs] == [33, 45, 45]
    best = configs[0]
    assert sorted(best["robots"]) == ["emil", "pippi"]
    assert "(laser emil id22)" in names(best)
    assert "(measure-robot-laser emil id28 pippi)" in names(best)
    assert "(follow-robot emil id26 pippi)" in names(best)
    assert "(lead-robot pippi id16 emil)" in names(best)


@pytest.mark.parametrize("scenario", ["exp2-carry-bar", "exp2-carry-bar-laser-failed"])
def test_exp2_global_localization_pair_in_method_order(scenario):
    configs = [c for c in plan(scenario) if c["cost"] == 45]
    assert len(configs) == 2
    first, second = configs
    # Top method version 1 (the helper follows) comes first: Emil follows Pippi ...
    assert "(follow-robot emil id26 pippi)" in names(first)
    assert "(lead-robot pippi id16 emil)" in names(first)
    assert "(relative-pose emil id24 pippi)" in names(first)
    # ... then version 2: Pippi follows Emil.
    assert "(follow-robot pippi id15 emil)" in names(second)
    assert "(lead-robot emil id27 pippi)" in names(second)
    for c in configs:
        assert len(c["channels"]) == 11
        assert not any(n.startswith("(laser ") for n in names(c))


def test_exp2_laser_failed_leaves_only_the_two_expensive_configurations():
    configs = plan("exp2-carry-bar-laser-failed")
    assert [c["cost"] for c in configs] == [45, 45]
    assert "(follow-robot emil id26 pippi)" in names(plan("exp2-carry-bar-laser-failed", top=1)[0])
