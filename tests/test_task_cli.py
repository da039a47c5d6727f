"""``peisplan plan --task``: the JSON contract, text and dot output, exit statuses, and the thesis's
planning outcomes on the PEIS-Home scenarios (Experiments 3-8, Section 5.4.5)."""

import json
import os

import pytest
from conftest import DATA, ROOT, run_cli

from tests.thesis_plans import EXPECTED_PLANS

NEWS = ["--domain", os.path.join(DATA, "task-news.dom"), "--state", os.path.join(DATA, "task-news.state")]
SCENARIOS = os.path.join(ROOT, "scenarios")


run = run_cli


def plan_json(capsys, *args, code=0):
    got, out, err = run(capsys, "plan", *args)
    assert got == code, err
    return json.loads(out), err


def scenario(name):
    path = os.path.join(SCENARIOS, name)
    if not os.path.exists(path):
        pytest.skip(f"{name} is not there yet")
    return path


def names(config):
    return [f["name"] for f in config["functionalities"]]


# --------------------------------------------------------------------------- the contract


def test_task_json_shape(capsys):
    d, _ = plan_json(capsys, *NEWS, "--task", "(holding johanna paper)")
    assert list(d)[:4] == ["task", "mode", "actions", "steps"]
    assert {"cost", "stats"} <= set(d) and "reason" not in d
    assert d["task"] == "(holding johanna paper)" and d["mode"] == "loose"
    assert d["actions"][0] == "(goto astrid living)" and len(d["steps"]) == len(d["actions"]) == 6
    step = d["steps"][0]
    assert list(step) == ["action", "configuration", "alternatives", "state"]
    assert step["action"] == d["actions"][0]
    assert {"cost", "robots", "functionalities", "channels", "preconditions", "postconditions", "resources"} <= set(
        step["configuration"]
    )
    assert "(in astrid = kitchen)" in step["state"]
    assert "(in astrid = living)" in d["steps"][1]["state"]
    assert "(in astrid = living)" in step["configuration"]["postconditions"]  # the action's results
    assert {"action_plans", "configurations_generated", "seconds"} <= set(d["stats"])
    assert d["stats"]["action_plans"] == len(d["failures"]) + 1 and d["cost"] == 6
    assert d["failures"][0]["action"] == "(dock-to pippi bed)" and d["failures"][0]["position"] == 4


def test_task_output_is_deterministic_except_for_seconds(capsys):
    first, _ = plan_json(capsys, *NEWS, "--task", "(holding johanna paper)")
    second, _ = plan_json(capsys, *NEWS, "--task", "(holding johanna paper)")
    first["stats"].pop("seconds"), second["stats"].pop("seconds")
    assert json.dumps(first) == json.dumps(second)


def test_no_configuration_plan_exits_1_with_the_failing_action(capsys):
    d, err = plan_json(capsys, *NEWS, "--task", "(at pippi = bed)", code=1)
    assert d["steps"] == [] and d["actions"] == [] and d["cost"] is None
    assert "no configuration for (dock-to pippi bed) at position" in d["reason"]
    assert err.startswith("peisplan: no configuration plan")


def test_unreachable_task_exits_1_quickly(capsys):
    d, err = plan_json(capsys, *NEWS, "--task", "(holding johanna sofa)", code=1)
    assert d["steps"] == [] and "unreachable" in d["reason"]


def test_bound_and_timeout(capsys):
    d, _ = plan_json(capsys, *NEWS, "--task", "(holding johanna paper)", "--max-length", "3", code=1)
    assert "at most 3 actions" in d["reason"]
    d, _ = plan_json(capsys, *NEWS, "--task", "(at pippi = bed)", "--iterative-deepening", "--timeout", "0.5", code=1)
    assert "timed out" in d["reason"]


def test_independent_mode_steps_have_no_configuration(capsys):
    d, _ = plan_json(capsys, *NEWS, "--task", "(holding johanna paper)", "--mode", "independent")
    assert d["mode"] == "independent" and d["actions"][0] == "(dock-to pippi entrance)"
    assert all(s["configuration"] is None and s["alternatives"] == [] for s in d["steps"])
    assert d["stats"]["configurations_generated"] == 0


def test_integrated_mode_reports_more_configurations(capsys):
    loose, _ = plan_json(capsys, *NEWS, "--task", "(holding johanna paper)")
    integrated, _ = plan_json(capsys, *NEWS, "--task", "(holding johanna paper)", "--mode", "integrated")
    assert integrated["mode"] == "integrated" and integrated["cost"] == loose["cost"]
    assert integrated["stats"]["configurations_generated"] > loose["stats"]["configurations_generated"]


def test_configs_per_action(capsys):
    one, _ = plan_json(capsys, *NEWS, "--task", "(holding johanna paper)", "--configs-per-action", "1")
    every, _ = plan_json(capsys, *NEWS, "--task", "(holding johanna paper)", "--configs-per-action", "all")
    assert all(s["alternatives"] == [] for s in one["steps"])
    assert sum(len(s["alternatives"]) for s in every["steps"]) >= 1


def test_text_format_is_a_numbered_list_with_functionalities(capsys):
    code, out, _ = run(capsys, "plan", *NEWS, "--task", "(holding johanna paper)", "--format", "text")
    assert code == 0
    lines = out.splitlines()
    assert lines[0].startswith("task (holding johanna paper) (loose): 6 action(s), cost 6")
    assert any(line.startswith("1. (goto astrid living)") for line in lines)
    assert any(line.startswith("6. (deliver astrid paper johanna)") for line in lines)
    assert any("(scan-matcher astrid sm2)" in line for line in lines)
    assert any("re-planned after: no configuration for (dock-to pippi bed)" in line for line in lines)


def test_dot_format_has_one_graph_with_a_cluster_per_step(capsys, tmp_path):
    out_file = tmp_path / "plan.dot"
    code, _, _ = run(
        capsys, "plan", *NEWS, "--task", "(holding johanna paper)", "--format", "dot", "--out", str(out_file)
    )
    assert code == 0
    text = out_file.read_text()
    assert text.count("digraph") == 1 and text.count('label="step ') == 6


@pytest.mark.parametrize(
    "args, message",
    [
        (
            [
                "--task",
                "(holding johanna paper",
            ],
            "--task:1:1",
        ),
        (["--task", "(holding johanna paper)", "--configs-per-action", "0"], "positive integer or 'all'"),
        (["--task", "(holding johanna paper)", "--top", "2"], "apply to --goal"),
        (["--task", "(a)", "--goal", "(dock pippi bed)"], "exclude each other"),
        (["--goal", "(dock pippi bed)", "--mode", "integrated"], "--mode applies to --task"),
        (["--goal", "(dock pippi bed)", "--max-length", "3"], "--max-length applies to --task"),
        (["--task", "(a)", "--mode", "psychic"], "psychic"),
        (["--task", "(a)", "--timeout", "0"], "0"),
    ],
)
def test_bad_task_options_exit_2_with_one_line(capsys, args, message):
    code, out, err = run(capsys, "plan", *NEWS, *args)
    assert code == 2 and out == "" and message in err and err.count("\n") == 1


def test_domain_without_actions_is_bad_input(capsys):
    code, _, err = run(
        capsys,
        "plan",
        "--domain",
        os.path.join(DATA, "door.dom"),
        "--state",
        os.path.join(DATA, "door.state"),
        "--task",
        "(in pippi = kitchen)",
    )
    assert code == 2 and "no action operators" in err


def test_goal_mode_is_unchanged(capsys):
    d, _ = plan_json(capsys, *NEWS, "--goal", "(dock pippi entrance)")
    assert list(d)[:3] == ["goal", "configurations", "stats"]


def test_scenario_task_is_used_when_there_is_no_goal(capsys, tmp_path):
    path = tmp_path / "news.toml"
    path.write_text(
        f'domain = "{os.path.join(DATA, "task-news.dom")}"\n'
        f'state = "{os.path.join(DATA, "task-news.state")}"\n'
        'task = "(holding johanna paper)"\n'
    )
    d, _ = plan_json(capsys, str(path))
    assert d["task"] == "(holding johanna paper)" and len(d["steps"]) == 6
    d, _ = plan_json(capsys, str(path), "--task", "(at astrid = entrance)")  # --task wins
    assert d["actions"] == ["(goto astrid living)", "(dock-to astrid entrance)"]
    d, _ = plan_json(capsys, str(path), "--goal", "(dock astrid bed)")  # --goal: configurations
    assert "configurations" in d


# --------------------------------------------------------------------------- the thesis's outcomes


def test_experiment_3_smell_fridge(capsys):
    d, _ = plan_json(capsys, scenario("exp3-smell-fridge.toml"))
    assert d["actions"] == [
        "(goto pippi kitchen)",
        "(open fridge door)",
        "(dock-to pippi fridge)",
        "(smell pippi fridge)",
    ]
    goto, opening, dock, smell = (s["configuration"] for s in d["steps"])
    assert goto["cost"] == 245 and any(n.startswith("(tracking-system tracker") for n in names(goto))
    assert [a["cost"] for a in d["steps"][0]["alternatives"]] == [435, 595]  # Astrid's camera, odometry
    assert opening["cost"] == 50 and names(opening) == ["(door fridge id21 open)"]
    assert dock["cost"] == 365 and any(n.startswith("(object-tracker pippi") for n in names(dock))
    assert smell["cost"] == 147 and any(n.startswith("(rfid-reader fridge") for n in names(smell))
    assert d["stats"]["action_plans"] == 1


def test_experiment_4_astrid_undocks_and_uses_her_laser(capsys):
    d, _ = plan_json(capsys, scenario("exp4-smell-fridge-astrid.toml"))
    assert d["actions"] == [
        "(undock astrid charger)",
        "(goto astrid kitchen)",
        "(open fridge door)",
        "(dock-to astrid fridge)",
        "(smell astrid fridge)",
    ]
    goto = d["steps"][1]["configuration"]
    assert goto["cost"] == 141 and any(n.startswith("(self-localization astrid") for n in names(goto))
    assert d["steps"][1]["alternatives"][0]["cost"] == 150  # the Tracker


def test_experiment_5_astrid_localizes_pippi(capsys):
    d, _ = plan_json(capsys, scenario("exp5-reconfigure.toml"))
    assert d["actions"][0] == "(goto pippi kitchen)"
    goto = d["steps"][0]["configuration"]
    assert goto["cost"] == 435 and any(n.startswith("(object-tracker astrid") for n in names(goto))


def test_experiment_6_replans_with_the_lamp(capsys):
    d, _ = plan_json(capsys, scenario("exp6-replan.toml"))
    assert d["failures"][0]["action"] == "(dock-to pippi fridge)" and d["failures"][0]["position"] == 1
    assert d["actions"] == ["(turn-on lamp kitchen)", "(dock-to pippi fridge)", "(smell pippi fridge)"]


def test_experiment_7_fetch_book(capsys):
    d, _ = plan_json(capsys, scenario("exp7-fetch-book.toml"))
    assert d["actions"] == EXPECTED_PLANS["exp7-fetch-book"]
    costs = [s["configuration"]["cost"] for s in d["steps"]]
    assert costs[1] == costs[2] == costs[5] == costs[6] == 150 and costs[7] == 221
    assert names(d["steps"][0]["configuration"])[0].startswith("(lamp lamp")
    assert any(n.startswith("(rfid-reader table") for n in names(d["steps"][3]["configuration"]))


def test_experiment_8_get_milk(capsys):
    d, _ = plan_json(capsys, scenario("exp8-get-milk.toml"))
    assert d["actions"] == EXPECTED_PLANS["exp8-get-milk"]


def test_section_5_4_5_newspaper_replans_to_astrid(capsys):
    d, _ = plan_json(capsys, scenario("sec5.4.5-newspaper.toml"))
    first = d["failures"][0]
    assert first["plan"] == [
        "(dock-to pippi entrance)",
        "(take pippi newspaper)",
        "(undock pippi entrance)",
        "(goto pippi bedroom)",
        "(dock-to pippi bed)",
        "(wake-up pippi johanna)",
    ]
    assert first["action"] == "(dock-to pippi bed)" and first["position"] == 5
    assert d["actions"] == [
        "(goto astrid living-room)",
        "(dock-to astrid entrance)",
        "(take astrid newspaper)",
        "(undock astrid entrance)",
        "(goto astrid bedroom)",
        "(dock-to astrid bed)",
        "(wake-up astrid johanna)",
    ]
    dock_bed = d["steps"][5]["configuration"]
    assert any(n.startswith("(self-localization astrid") for n in names(dock_bed))
    independent, _ = plan_json(capsys, scenario("sec5.4.5-newspaper.toml"), "--mode", "independent")
    assert independent["actions"] == first["plan"]  # would have sent Pippi


# --------------------------------------------------------------------------- status, kind, --heuristic


def test_every_outcome_has_a_status_and_every_failure_a_kind(capsys):
    d, _ = plan_json(capsys, *NEWS, "--task", "(holding johanna paper)")
    assert d["status"] == "optimal" and {f["kind"] for f in d["failures"]} == {"no_configuration"}
    d, _ = plan_json(capsys, *NEWS, "--task", "(at pippi = bed)", code=1)
    assert d["status"] == "no_configuration" and d["failures"][0]["kind"] == "no_configuration"
    d, _ = plan_json(capsys, *NEWS, "--task", "(holding johanna sofa)", code=1)
    assert d["status"] == "unsolvable"
    d, _ = plan_json(capsys, *NEWS, "--task", "(holding johanna paper)", "--max-length", "3", code=1)
    assert d["status"] == "bound_exhausted"
    d, _ = plan_json(capsys, *NEWS, "--task", "(at pippi = bed)", "--iterative-deepening", "--timeout", "0.5", code=1)
    assert d["status"] == "timeout"


def test_heuristic_option_names_a_registered_heuristic(capsys):
    hmax, _ = plan_json(capsys, *NEWS, "--task", "(holding johanna paper)")
    blind, _ = plan_json(capsys, *NEWS, "--task", "(holding johanna paper)", "--heuristic", "blind")
    assert blind["status"] == "optimal" and blind["cost"] == hmax["cost"]
    assert blind["stats"]["states_expanded"] > hmax["stats"]["states_expanded"]
    code, _, err = run(capsys, "plan", *NEWS, "--task", "(holding johanna paper)", "--heuristic", "psychic")
    assert code == 2 and "'hmax', 'blind'" in err
    code, _, err = run(capsys, "plan", *NEWS, "--goal", "(do-cross-door pippi door1)", "--heuristic", "blind")
    assert code == 2 and "--heuristic applies to --task" in err
