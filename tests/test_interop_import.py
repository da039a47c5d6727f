"""PDDL domains and problems as the action layer (peisplan.interop.pddl_import), tied to peisplan
functionalities by ``(execute ACTION (GOAL args…))``; bad PDDL is one located line, exit 2."""

from __future__ import annotations

import os

import pytest
from conftest import ROOT
from interop_helpers import needs_fd, needs_up

import peisplan
from peisplan.cli import main
from peisplan.cli.formats import register_formats
from peisplan.errors import InputError
from peisplan.planning.config_plans import plan_task

pytestmark = needs_up
LOGISTICS = os.path.join(ROOT, "tests", "data", "logistics")
PLAN = [
    "(load-truck p1 t2 c1-depot)",
    "(drive-truck t2 c1-depot c1-port c1)",
    "(unload-truck p1 t2 c1-port)",
    "(load-airplane p1 plane c1-port)",
    "(fly-airplane plane c1-port c2-port)",
    "(unload-airplane p1 plane c2-port)",
    "(load-truck p1 t3 c2-port)",
    "(drive-truck t3 c2-port c2-depot c2)",
    "(unload-truck p1 t3 c2-depot)",
]


@pytest.fixture(autouse=True)
def _pddl_reader():
    register_formats()


def _logistics():
    return peisplan.load_scenario(os.path.join(LOGISTICS, "logistics.toml"))


def test_a_logistics_domain_plans_configuration_plans_end_to_end():
    sc = _logistics()
    assert sorted(sc.domain.actions) == [
        "drive-truck",
        "fly-airplane",
        "load-airplane",
        "load-truck",
        "unload-airplane",
        "unload-truck",
    ]
    drive = sc.domain.actions["drive-truck"][0]
    assert drive.execute == (("m-drive", drive.params[0], drive.params[2]),)
    assert [str(t) for t in sc.task_texts] == ["(at p1 c2-depot)"]  # the problem's goal is the task
    result = plan_task(sc.domain, sc.state, sc.tasks[0])
    assert result.status == "optimal" and [str(a) for a in result.actions] == PLAN
    # t1's drive unit has failed: the loop removed (drive-truck t1 …) and planned again with t2
    assert result.stats.action_plans == 2 and "(drive-truck t1 c1-depot c1-port c1)" in result.failures[0].describe()
    drive = result.steps[1].configuration
    assert sorted(str(f.name) for f in drive.functionalities) == [
        "('drive-unit', 't2', 'du2', 'c1-port')",
        "('gps', 't2', 'g2')",
    ]


def test_types_become_facts_and_parameters_are_bound_by_them():
    sc = _logistics()
    facts = {str(f) for f in sc.state.facts}
    assert {
        "(truck t1)",
        "(vehicle t1)",
        "(physobj t1)",
        "(object t1)",
        "(airport c1-port)",
        "(place c1-port)",
        "(city c1)",
        "(at t1 c1-depot)",
        "(in-city c2-port c2)",
    } <= facts
    fly = sc.domain.actions["fly-airplane"][0]
    assert [str(p) for p in fly.precond][:2] == [
        "Lit(('at', ?airplane, ?loc-from), 't')",
        "Lit(('airplane', ?airplane), 't')",
    ]


@needs_fd
def test_the_logistics_domain_plans_the_same_with_fast_downward():
    from peisplan.interop.up_planner import factory

    sc = _logistics()
    result = plan_task(sc.domain, sc.state, sc.tasks[0], action_planner=factory("fast-downward-opt"))
    assert result.status == "optimal" and [str(a) for a in result.actions] == PLAN


CONDITIONAL = """(define (domain lamp)
  (:requirements :strips :negative-preconditions :conditional-effects)
  (:predicates (on ?l) (bright ?r) (in ?l ?r))
  (:action toggle :parameters (?l ?r)
    :precondition (in ?l ?r)
    :effect (and (when (on ?l) (and (not (on ?l)) (not (bright ?r))))
                 (when (not (on ?l)) (and (on ?l) (bright ?r))))))
"""
CONDITIONAL_PROBLEM = """(define (problem p) (:domain lamp) (:objects l1 kitchen)
  (:init (in l1 kitchen)) (:goal (bright kitchen)))
"""
TIES = """(functionality :name (switch ?l ?id) :term t :cost 1)
(method :name (m-toggle ?l) :body ((?s (switch ?l ?id))))
(execute toggle (m-toggle ?l))
"""


def _write(
    tmp_path, domain=CONDITIONAL, problem=CONDITIONAL_PROBLEM, ties=TIES, devices="(state (funct l1 switch s1))"
):
    (tmp_path / "domain.pddl").write_text(domain)
    (tmp_path / "problem.pddl").write_text(problem)
    (tmp_path / "ties.dom").write_text(ties)
    (tmp_path / "devices.state").write_text(devices)
    (tmp_path / "s.toml").write_text(
        'domain = ["domain.pddl", "ties.dom"]\nstate = ["problem.pddl", "devices.state"]\n'
    )
    return str(tmp_path / "s.toml")


def test_conditional_effects_become_alternatives(tmp_path):
    sc = peisplan.load_scenario(_write(tmp_path))
    alternatives = sc.domain.actions["toggle"]
    assert len(alternatives) == 4  # two conditions, each true or false
    result = plan_task(sc.domain, sc.state, sc.tasks[0])
    assert result.ok and [str(a) for a in result.actions] == ["(toggle l1 kitchen)"]
    assert ("bright", "kitchen") in {k for k, v in result.actions[0].effects if v == "t"}


def _refused(argv, capsys) -> str:
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    return err


def test_an_unsupported_requirement_is_located_and_named(tmp_path, capsys):
    domain = CONDITIONAL.replace(":conditional-effects", ":conditional-effects :durative-actions")
    path = _write(tmp_path, domain=domain)
    err = _refused(["plan", path], capsys)
    assert err.startswith(
        f"peisplan: error: {tmp_path / 'domain.pddl'}:2:71: unsupported PDDL requirement :durative-actions"
    )


def test_universal_effects_are_refused_where_they_are(tmp_path, capsys):
    domain = CONDITIONAL.replace(
        "(when (on ?l) (and (not (on ?l)) (not (bright ?r))))", "(forall (?x) (not (bright ?x)))"
    )
    err = _refused(["plan", _write(tmp_path, domain=domain)], capsys)
    assert f"{tmp_path / 'domain.pddl'}:6:18: unsupported PDDL: universal effects" in err


def test_a_pddl_action_without_tie_is_located_at_the_action(tmp_path, capsys):
    err = _refused(["plan", _write(tmp_path, ties=TIES.replace("(execute toggle (m-toggle ?l))", ""))], capsys)
    assert err == (
        f"peisplan: error: {tmp_path / 'domain.pddl'}:4:3: the PDDL action toggle has no configuration "
        "goal: tie it with (execute toggle (GOAL ?l ?r…)) in a peisplan file"
    )


def test_a_tie_to_no_action_or_with_a_foreign_variable_is_located_at_the_tie(tmp_path, capsys):
    err = _refused(["plan", _write(tmp_path, ties=TIES + "(execute fly (m-toggle ?l))\n")], capsys)
    assert err.startswith(f"peisplan: error: {tmp_path / 'ties.dom'}:4:1: (execute fly …) names no action")
    err = _refused(["plan", _write(tmp_path, ties=TIES.replace("(m-toggle ?l)", "(m-toggle ?lamp)"))], capsys)
    assert "ties.dom:3:1: (execute toggle …) uses ?lamp, which is no parameter of toggle" in err


def test_a_type_mismatch_is_located(tmp_path, capsys):
    problem = os.path.join(LOGISTICS, "problem.pddl")
    text = open(problem).read().replace("(at p1 c1-depot))", "(at c1 c1-depot))")
    (tmp_path / "problem.pddl").write_text(text)
    for name in ("domain.pddl", "logistics.dom", "devices.state"):
        (tmp_path / name).write_text(open(os.path.join(LOGISTICS, name)).read())
    (tmp_path / "s.toml").write_text(open(os.path.join(LOGISTICS, "logistics.toml")).read())
    err = _refused(["plan", str(tmp_path / "s.toml")], capsys)
    assert err == (
        f"peisplan: error: {tmp_path / 'problem.pddl'}:14:10: PDDL: The expression 'at(c1, c1-depot)' "
        "is not well-formed"
    )


def test_a_problem_whose_domain_was_not_read_is_refused(tmp_path):
    (tmp_path / "problem.pddl").write_text(CONDITIONAL_PROBLEM.replace("(:domain lamp)", "(:domain nowhere)"))
    with pytest.raises(InputError, match=r"problem.pddl:1:30: the problem's domain nowhere was not read"):
        peisplan.load_state([str(tmp_path / "problem.pddl")])


def test_plan_with_pddl_files_on_the_command_line_takes_the_problems_goal(capsys, monkeypatch):
    import json

    monkeypatch.chdir(LOGISTICS)
    main(
        [
            "plan",
            "--domain",
            "domain.pddl",
            "--domain",
            "logistics.dom",
            "--state",
            "problem.pddl",
            "--state",
            "devices.state",
        ]
    )
    out = json.loads(capsys.readouterr().out)
    assert out["task"] == "(at p1 c2-depot)" and out["actions"] == PLAN and out["status"] == "optimal"
