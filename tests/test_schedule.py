"""The merged schedule (thesis Section 6.5): Experiment 8, Section 6.2.3, and random plans."""

import json
import random
from dataclasses import replace

from hypothesis import given
from hypothesis import strategies as st
from parallel_checks import planned, runs_in_order, violations

from peisplan.cli.bench.parallel import random_plan
from peisplan.cli.render import dumps, gantt_text, schedule_to_json
from peisplan.lang.files import read_task
from peisplan.lang.formulas import And
from peisplan.planning.config_plans import plan_task
from peisplan.planning.merge import dependent_actions
from peisplan.planning.parallel import actions_from_steps, associated_configurations, unique_keys
from peisplan.planning.schedule import Options, advance, complete, fail, initial, merged_schedule

GOTO_K, OPEN, DOCK, PICK = (
    "(goto astrid kitchen)",
    "(open fridge door)",
    "(dock-to astrid fridge)",
    "(pick-up fridge milk)",
)
DELIVER, UNDOCK, CLOSE, GOTO_L = (
    "(deliver fridge milk)",
    "(undock astrid fridge)",
    "(close fridge door)",
    "(goto astrid living-room)",
)


def check_phases(domain, actions, schedule):
    """Every phase configuration is admissible in its state and holds each running action's
    terminating functionality; a phase lasts until the next finish."""
    ends = {k: e for k, _, e in schedule.intervals}
    for p in schedule.phases:
        assert violations(domain, p.state, p.configuration) == []
        assert set(p.configuration.actions) == set(p.running)
        for key in p.running:
            assert p.configuration.terminating(key), key
        assert p.end == min(ends[k] for k in p.running)
        assert set(p.finished) == {k for k in p.running if ends[k] == p.end}
    for a, b in zip(schedule.phases, schedule.phases[1:]):
        assert a.end == b.start


def test_experiment_8_runs_as_in_section_7_5_1():
    sc, actions = planned("exp8-get-milk")
    s = merged_schedule(actions, sc.state, task=sc.tasks[0])
    assert s.complete and s.task_reached
    assert (s.makespan, s.sequential_makespan) == (230, 270)  # the thesis measured 230 s and 270 s
    assert [p.running for p in s.phases] == [
        (GOTO_K, OPEN, PICK),
        (GOTO_K, PICK),
        (GOTO_K,),
        (DOCK,),
        (DELIVER,),
        (UNDOCK,),
        (CLOSE, GOTO_L),
        (GOTO_L,),
    ]
    assert [p.finished for p in s.phases] == [
        (OPEN,),
        (PICK,),
        (GOTO_K,),
        (DOCK,),
        (DELIVER,),
        (UNDOCK,),
        (CLOSE,),
        (GOTO_L,),
    ]
    assert s.phases[0].started == (GOTO_K, OPEN, PICK) and s.phases[6].started == (CLOSE, GOTO_L)
    check_phases(sc.domain, actions, s)
    ok, reached = runs_in_order(actions, s.order, sc.state, sc.tasks[0], s.effects)
    assert ok is True and reached is True


def test_experiment_8_first_merged_configuration_is_figure_7_26():
    sc, actions = planned("exp8-get-milk")
    s = merged_schedule(actions, sc.state, task=sc.tasks[0])
    m = s.phases[0].configuration
    chosen = {a.key: associated_configurations(a, sc.state)[0][0] for a in actions if a.key in (GOTO_K, OPEN, PICK)}
    assert {f.name for f in m.functionalities} == {f.name for c in chosen.values() for f in c.functionalities}
    assert all(len(marks) == 1 for marks in m.marks)  # they share no functionality
    assert {f.name for f in m.functionalities if f.terminating} >= {
        ("door", "fridge", "id21", "open"),
        ("manipulator", "fridge", "id23", "pickup-inside", "milk"),
    }
    after_open = s.phases[1].configuration  # reduced when (open fridge door) finished
    assert {f.name for f in after_open.functionalities} == {
        f.name for k in (GOTO_K, PICK) for f in chosen[k].functionalities
    }


def test_schedule_json_has_the_contract_keys():
    sc, actions = planned("exp8-get-milk")
    j = schedule_to_json(merged_schedule(actions, sc.state, task=sc.tasks[0]))
    assert {"phases", "makespan", "sequential_makespan"} <= set(j)
    assert (j["makespan"], j["sequential_makespan"], j["complete"], j["task_reached"]) == (230, 270, True, True)
    p = j["phases"][0]
    assert {"start", "end", "running", "started", "finished", "configuration"} <= set(p)
    assert (p["start"], p["end"]) == (0, 10)
    assert {tuple(f["actions"]) for f in p["configuration"]["functionalities"]} == {(GOTO_K,), (OPEN,), (PICK,)}
    assert p["configuration"]["actions"] == [GOTO_K, OPEN, PICK]
    assert p["configuration"]["cost"] > j["phases"][1]["configuration"]["cost"]  # reduced after the door
    assert j["order"] == [GOTO_K, OPEN, PICK, DOCK, DELIVER, UNDOCK, CLOSE, GOTO_L]


def test_vacuum_cleaning_runs_in_one_merged_phase():
    sc, actions = planned("sec6.2.3-vacuum")
    s = merged_schedule(actions, sc.state, task=sc.tasks[0])
    assert (s.makespan, s.sequential_makespan, len(s.phases)) == (120, 240, 1)
    [p] = s.phases
    assert p.configuration.cost == 104 and p.deferred == ()
    assert sum(len(marks) == 2 for marks in p.configuration.marks) == 5  # the tracker and four cameras
    check_phases(sc.domain, actions, s)


def test_vacuum_with_robot_tracking_runs_in_sequence_and_says_why():
    sc, actions = planned("sec6.2.3-vacuum-track-robots")
    s = merged_schedule(actions, sc.state, task=sc.tasks[0])
    assert s.complete and s.task_reached
    assert (s.makespan, s.sequential_makespan) == (240, 240)
    assert [p.running for p in s.phases] == [("(vacuum pippi bedroom)",), ("(vacuum astrid kitchen)",)]
    [(key, reason)] = s.phases[0].deferred
    assert key == "(vacuum astrid kitchen)"
    assert "resource (tracker pt1) is exhausted" in reason and "(persontracker tracker pt1 astrid)" in reason
    check_phases(sc.domain, actions, s)
    text = gantt_text(s)
    assert "not with them: (vacuum astrid kitchen): merge failed" in text


def test_gantt_text_draws_one_bar_per_action():
    sc, actions = planned("exp8-get-milk")
    text = gantt_text(merged_schedule(actions, sc.state, task=sc.tasks[0]), width=46)
    lines = text.splitlines()
    assert lines[0] == "parallel schedule: makespan 230 s, sequential 270 s (ratio 0.85)"
    bars = {line.split("|")[0].strip(): line.split("|")[1] for line in lines[1:9]}
    assert bars[GOTO_K] == "#" * 12 + " " * 34  # 0-60 of 230 s on 46 columns
    assert bars[GOTO_L] == " " * 34 + "#" * 12
    assert bars[OPEN].startswith("##") and not bars[OPEN].startswith("###")
    assert "  phase 7: 170-180 s" in text


# --------------------------------------------------------------------------- the event interface


def test_a_failed_action_is_reduced_away_and_started_again():
    sc, actions = planned("exp8-get-milk")
    options = Options(task=sc.tasks[0])
    progress, step = advance(initial(actions, sc.state), sc.state, options)
    assert step.started == (GOTO_K, OPEN, PICK)
    door = next(f.name for f in progress.merged.functionalities if f.type == "door")
    assert dependent_actions(progress.merged, door) == {OPEN}
    progress = fail(progress, [OPEN], sc.state)
    assert progress.running == (GOTO_K, PICK) and OPEN not in progress.started
    assert {f.type for f in progress.merged.functionalities}.isdisjoint({"door"})
    progress, step = advance(progress, sc.state, options)  # running: look for parallel actions
    assert step.started == (OPEN,) and progress.running == (GOTO_K, PICK, OPEN)


def test_completing_predicts_the_effects_and_reduces():
    sc, actions = planned("exp8-get-milk")
    options = Options(task=sc.tasks[0])
    progress, _ = advance(initial(actions, sc.state), sc.state, options)
    progress, effects = complete(progress, [OPEN])
    assert effects == ((("open", "fridge"), "t"),)
    assert progress.finished == (OPEN,) and progress.running == (GOTO_K, PICK)
    assert progress.merged.actions == (GOTO_K, PICK)
    progress, step = advance(progress, sc.state.updated(effects), options)
    assert step.started == () and step.merged is progress.merged  # nothing else can join yet


# --------------------------------------------------------------------------- properties


@given(st.randoms(use_true_random=False), st.integers(2, 12))
def test_random_plans_schedule_soundly(rng, n):
    plan = random_plan(rng, n, alternatives=rng.randint(1, 3), robots=rng.randint(1, 4))
    s = merged_schedule(plan.actions, plan.state, task=plan.task)
    assert s.complete and s.task_reached, s.reason
    assert sorted(s.order) == sorted(a.key for a in plan.actions)
    check_phases(plan.domain, plan.actions, s)
    ok, reached = runs_in_order(plan.actions, s.order, plan.state, plan.task, s.effects)
    assert ok is True and reached is True
    starts = {k: a for k, a, _ in s.intervals}
    assert [starts[k] for k in s.order] == sorted(starts[k] for k in s.order)  # the order is phase order
    assert s.makespan <= s.sequential_makespan
    assert s.final_state.values == _run(plan, s).values  # parallel and sequential end alike


def _run(plan, s):
    state = plan.state
    for key in s.order:
        state = state.updated(s.effects[key])
    return state


def test_random_plans_do_run_actions_in_parallel():
    ratios = []
    for seed in range(10):
        plan = random_plan(random.Random(seed), 10)
        s = merged_schedule(plan.actions, plan.state, task=plan.task)
        ratios.append(s.makespan / s.sequential_makespan)
    assert max(ratios) <= 1 and min(ratios) < 0.7


def test_two_tasks_planned_apart_share_one_schedule():
    sc, _ = planned("sec6.2.3-vacuum")
    actions = []
    for text in ("(cleaned bedroom)", "(cleaned kitchen)"):
        result = plan_task(sc.domain, sc.state, read_task(text))
        actions += actions_from_steps(result.steps)
    both = And(read_task(t) for t in ("(cleaned bedroom)", "(cleaned kitchen)"))
    s = merged_schedule(unique_keys(actions), sc.state, task=both)
    assert [p.running for p in s.phases] == [("(vacuum pippi bedroom)", "(vacuum astrid kitchen)")]
    assert s.phases[0].configuration.cost == 104 and s.task_reached


def test_schedule_json_is_plain_and_stable():
    sc, actions = planned("exp8-get-milk")
    texts = {dumps(schedule_to_json(merged_schedule(actions, sc.state, task=sc.tasks[0]))) for _ in range(2)}
    assert len(texts) == 1
    assert json.loads(texts.pop())["phases"][6]["running"] == [CLOSE, GOTO_L]


def test_configure_supplies_configurations_when_none_stored_is_admissible():
    sc, actions = planned("exp8-get-milk")
    stored = {a.key: a.configurations for a in actions}
    bare = [replace(a, configurations=()) if a.key == DOCK else a for a in actions]
    asked = []

    def configure(action, state):
        asked.append((action.key, state.value(("in", "astrid"))))
        return stored[action.key]

    s = merged_schedule(bare, sc.state, task=sc.tasks[0], configure=configure)
    assert asked == [(DOCK, "kitchen")] and s.complete and s.makespan == 230
    stuck = merged_schedule(bare, sc.state, task=sc.tasks[0])
    assert not stuck.complete and stuck.reason.startswith(f"no configuration of {DOCK} is admissible")
    assert [p.finished for p in stuck.phases][-1] == (GOTO_K,)
