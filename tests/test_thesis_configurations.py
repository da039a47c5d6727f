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

FIG_4_11 = sorted(
    [
        "(cross-door pippi cd1 door1)",
        "(transform-info emil ti1 pippi door1)",
        "(measure-robot-pos emil mrp6 pippi)",
        "(measure-robot-orient-compass emil mroc3 pippi)",
        "(compass emil co2)",
        "(compass pippi co4)",
        "(measure-door emil md1 door1)",
        "(camera emil ca1)",
    ]
)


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
    assert channels(best) == sorted(
        [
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
        ]
    )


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
    assert {
        "(measure-bearing emil mb2 pippi)",
        "(measure-bearing pippi mb1 emil)",
        "(measure-robot-orient-camera emil mrocam2 pippi)",
    } <= set(names(d))
    assert not any(n.startswith("(compass ") for n in names(d))


# --------------------------------------------------------------- Experiment 1 (Section 7.3.1)


def test_exp1_emil_guides_pippi_with_compasses():
    configs = plan("exp1-cross-door")
    best = configs[0]
    assert best["cost"] == 52
    assert sorted(best["robots"]) == ["emil", "pippi"]
    assert names(best) == sorted(
        [
            "(cross-door pippi id19 door1)",
            "(transform-info emil id28 pippi door1)",
            "(measure-robot-pos emil id24 pippi)",
            "(measure-robot-orient-compass emil id26 pippi)",
            "(compass emil id22)",
            "(compass pippi id12)",
            "(measure-door emil id23 door1)",
            "(camera emil id21)",
        ]
    )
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
    assert names(best) == sorted(
        [
            "(cross-door emil id29 door1)",
            "(transform-info pippi id18 emil door1)",
            "(measure-robot-pos pippi id14 emil)",
            "(measure-door pippi id13 door1)",
            "(camera pippi id11)",
            "(camera emil id21)",
            "(measure-bearing pippi id15 emil)",
            "(measure-bearing emil id25 pippi)",
            "(measure-robot-orient-camera pippi id17 emil)",
        ]
    )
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


# ------------------------------------------- PEIS-Home (Sections 5.4.5, 7.4, 7.5): single actions
#
# The configuration for an action is the configuration for its :execute goal.  These check the
# configuration choices the thesis reports, in the scenario states (updated where the action
# happens later in the plan).


def configs_for(name, goal, *updates):
    sc = peisplan.load_scenario(os.path.join(SCENARIOS, name + ".toml"))
    state = sc.state
    if updates:
        extra = peisplan.parse_state("(state " + " ".join(updates) + ")")
        state = state.updated([(f.key, f.value) for f in extra.facts])
    goal_term = peisplan.read_goal(goal)
    configs = peisplan.plan_configurations(sc.domain, state, goal_term, require_terminating=True)
    return [peisplan.configuration_to_json(c) for c in configs]


def test_exp3_goto_uses_the_tracker_cheapest_of_three_localizations():
    configs = configs_for("exp3-smell-fridge", "(move-to-room pippi kitchen)")
    assert [c["cost"] for c in configs] == [245, 435, 595]
    tracker, astrid, odometry = configs
    assert "(tracking-system tracker id32 pippi)" in names(tracker)
    assert "(object-tracker astrid id45 pippi world)" in names(astrid)
    assert "(odometry-localization pippi id17)" in names(odometry)


def test_exp4_astrid_goto_uses_laser_scan_matching():
    configs = configs_for("exp4-smell-fridge-astrid", "(move-to-room astrid kitchen)", "(docked astrid charger = f)")
    assert [c["cost"] for c in configs] == [141, 150]
    assert {"(laser astrid id42)", "(self-localization astrid id46)"} <= set(names(configs[0]))
    assert not any("pippi" in n for c in configs for n in names(c))


def test_exp5_tracker_failed_astrid_localizes_pippi():
    configs = configs_for("exp5-reconfigure", "(move-to-room pippi kitchen)")
    assert [c["cost"] for c in configs] == [435, 595]
    assert sorted(configs[0]["robots"]) == ["astrid", "pippi"]
    assert "(object-tracker astrid id45 pippi world)" in names(configs[0])


def test_exp6_no_docking_configuration_in_the_dark_until_the_lamp_is_on():
    assert configs_for("exp6-replan", "(dock-to-place pippi fridge)") == []
    configs = configs_for("exp6-replan", "(dock-to-place pippi fridge)", "(light kitchen)")
    assert len(configs) == 1
    assert "(object-tracker pippi id11 fridge pippi)" in names(configs[0])


def test_exp7_tracker_in_covered_rooms_laser_in_the_bedroom():
    covered = configs_for("exp7-fetch-book", "(move-to-room astrid kitchen)")
    assert [c["cost"] for c in covered] == [150, 221]
    assert "(tracking-system tracker id32 astrid)" in names(covered[0])
    bedroom = configs_for(
        "exp7-fetch-book", "(move-to-place astrid bed)", "(in astrid = bedroom)", "(at astrid = bedroom)"
    )
    assert len(bedroom) == 1
    assert "(self-localization astrid id46)" in names(bedroom[0])


def test_newspaper_pippi_cannot_dock_to_the_bed_astrid_can():
    after = ("(in pippi = bedroom)", "(at pippi = bedroom)", "(in astrid = bedroom)", "(at astrid = bedroom)")
    assert configs_for("sec5.4.5-newspaper", "(dock-to-place pippi bed)", *after[:2]) == []
    astrid = configs_for("sec5.4.5-newspaper", "(dock-to-place astrid bed)", *after[2:])
    assert len(astrid) == 1 and "(laser astrid id47)" in names(astrid[0])


def test_exp8_durations_give_270_s_sequential_and_230_s_parallel():
    sc = peisplan.load_scenario(os.path.join(SCENARIOS, "exp8-get-milk.toml"))
    d = {name: ops[0].duration for name, ops in sc.domain.actions.items()}
    plan = ["goto", "open", "dock-to", "pick-up", "deliver", "undock", "close", "goto"]
    assert sum(d[a] for a in plan) == 270
    parallel = (
        max(d["goto"], d["open"], d["pick-up"]) + d["dock-to"] + d["deliver"] + d["undock"] + max(d["close"], d["goto"])
    )
    assert parallel == 230
    assert d["open"] < d["pick-up"] < d["goto"]  # open finishes first, then pick-up (7.5.1 f, g)


# --------------------------------- PEIS-Home action plans and configuration plans (Chapter 5, 7)

from peisplan.lang.terms import term_str  # noqa: E402
from peisplan.planning.config_plans import plan_task  # noqa: E402
from tests.thesis_plans import EXPECTED_PLANS  # noqa: E402


def task_result(name):
    sc = peisplan.load_scenario(os.path.join(SCENARIOS, name + ".toml"))
    assert sc.name == name and len(sc.tasks) == 1
    return plan_task(sc.domain, sc.state, sc.tasks[0], timeout=60)


def step_names(step):
    return sorted(term_str(f.name) for f in step.configuration.functionalities)


@pytest.mark.parametrize("name", sorted(EXPECTED_PLANS))
def test_action_plan_of_the_thesis(name):
    result = task_result(name)
    assert result.ok, result.reason
    assert [term_str(s.action.head) for s in result.steps] == EXPECTED_PLANS[name]


def test_exp3_configuration_plan():
    steps = task_result("exp3-smell-fridge").steps
    assert [s.configuration.cost for s in steps] == [245, 50, 365, 147]
    assert "(tracking-system tracker id32 pippi)" in step_names(steps[0])
    assert step_names(steps[1]) == ["(door fridge id21 open)"]
    assert "(object-tracker pippi id11 fridge pippi)" in step_names(steps[2])
    assert "(rfid-reader fridge id22 fridge)" in step_names(steps[3])


def test_exp4_goto_with_laser_scan_matching():
    steps = task_result("exp4-smell-fridge-astrid").steps
    assert "(self-localization astrid id46)" in step_names(steps[1])


def test_exp5_goto_with_astrid_tracking_pippi():
    steps = task_result("exp5-reconfigure").steps
    assert "(object-tracker astrid id45 pippi world)" in step_names(steps[0])


def test_exp6_first_plan_fails_on_dock_to():
    result = task_result("exp6-replan")
    assert result.failures
    assert term_str(result.failures[0].action.head) == "(dock-to pippi fridge)"


def test_newspaper_first_plan_fails_on_pippi_docking_to_the_bed():
    result = task_result("sec5.4.5-newspaper")
    first = result.failures[0]
    assert term_str(first.action.head) == "(dock-to pippi bed)"
    assert [term_str(a.head) for a in first.plan] == [
        "(dock-to pippi entrance)",
        "(take pippi newspaper)",
        "(undock pippi entrance)",
        "(goto pippi bedroom)",
        "(dock-to pippi bed)",
        "(wake-up pippi johanna)",
    ]
    assert "(laser astrid id47)" in step_names(result.steps[5])


def test_exp7_tracker_then_laser_in_the_bedroom():
    steps = task_result("exp7-fetch-book").steps
    assert "(tracking-system tracker id32 astrid)" in step_names(steps[1])
    assert "(rfid-reader table id61 book1)" in step_names(steps[3])
    assert "(self-localization astrid id46)" in step_names(steps[7])


def test_exp8_parallel_schedule_230_s_against_270_s():
    from peisplan.planning.parallel import actions_from_steps
    from peisplan.planning.schedule import merged_schedule

    sc = peisplan.load_scenario(os.path.join(SCENARIOS, "exp8-get-milk.toml"))
    result = plan_task(sc.domain, sc.state, sc.tasks[0], timeout=60)
    s = merged_schedule(actions_from_steps(result.steps), sc.state, task=sc.tasks[0])
    assert s.complete and s.task_reached
    assert (s.makespan, s.sequential_makespan) == (230, 270)
    first = {k if isinstance(k, str) else term_str(k) for k in s.phases[0].running}
    assert first == {"(goto astrid kitchen)", "(open fridge door)", "(pick-up fridge milk)"}
