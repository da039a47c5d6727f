"""``peisplan export pddl``: every bundled task's export is solved by an external planner, and the plan,
replayed in peisplan's own semantics (:func:`peisplan.interop.plans.replay`), is valid and as cheap as
peisplan's."""

from __future__ import annotations

import os

import pytest
from interop_helpers import HAVE_PYPERPLAN, fast_downward, needs_fd, pyperplan, task_scenarios

import peisplan
from peisplan.cli import main
from peisplan.interop.pddl_export import export_task
from peisplan.interop.pddl_task import Task
from peisplan.interop.plans import read_pddl_plan, replay, steps_of
from peisplan.planning.config_plans import plan_task

STRIPS = {":strips", ":typing"}


@pytest.fixture(autouse=True)
def _command_group_as_found(monkeypatch):
    """``peisplan export`` is a lazy command: leave the group without it, as the other tests expect."""
    from peisplan.cli import app

    monkeypatch.setattr(app.cli, "commands", dict(app.cli.commands))


def _solve(exported: Task, tmp_path) -> list:
    domain, problem = tmp_path / "domain.pddl", tmp_path / "problem.pddl"
    domain.write_text(exported.domain_text())
    problem.write_text(exported.problem_text())
    if set(exported.requirements) <= STRIPS and HAVE_PYPERPLAN:
        return pyperplan(str(domain), str(problem))
    return fast_downward(str(domain), str(problem), str(tmp_path))


@needs_fd
@pytest.mark.parametrize("path", task_scenarios(), ids=os.path.basename)
def test_every_exported_task_is_solved_validly_and_as_cheaply(path, tmp_path):
    sc = peisplan.load_scenario(path)
    exported = export_task(sc.domain, sc.state, sc.tasks[0], name=sc.name)
    lines = _solve(exported, tmp_path)
    check = replay(sc.domain, sc.state, sc.tasks[0], steps_of(exported, read_pddl_plan(exported, lines)))
    assert check.valid, check.reason
    ours = plan_task(sc.domain, sc.state, sc.tasks[0], mode="independent")
    assert check.plan.cost == ours.cost
    assert len(check.plan) == len(ours.actions)


def test_requirements_are_only_those_used():
    sc = peisplan.load_scenario(os.path.join(os.path.dirname(__file__), "..", "scenarios", "sec6.2.3-vacuum.toml"))
    exported = export_task(sc.domain, sc.state, sc.tasks[0])
    assert exported.requirements == [":strips", ":typing", ":negative-preconditions"]
    assert set(exported.types) == {"robot", "room"}
    text = exported.domain_text()
    assert "(:action vacuum" in text and "?r - robot ?room - room" in text
    home = peisplan.load_scenario(os.path.join(os.path.dirname(__file__), "..", "scenarios", "exp8-get-milk.toml"))
    full = export_task(home.domain, home.state, home.tasks[0])
    assert ":existential-preconditions" in full.requirements and ":universal-preconditions" not in full.requirements
    assert ":conditional-effects" in full.requirements  # the single-value deletes of (at ?r = ?x)
    assert "(forall (?old - object) (and (not (at ?r ?old))))" in full.domain_text()


def test_the_value_a_precondition_binds_is_deleted_directly():
    sc = peisplan.load_scenario(os.path.join(os.path.dirname(__file__), "..", "scenarios", "exp3-smell-fridge.toml"))
    goto = next(a for a in export_task(sc.domain, sc.state, sc.tasks[0]).actions if a.name == "goto")
    assert ("del", ("atom", "in", ("?r", "?y"))) in goto.effects
    assert ("add", ("atom", "in", ("?r", "?x"))) in goto.effects
    engine = [a for a in export_task(sc.domain, sc.state, sc.tasks[0], engine=True).actions if a.op is goto.op]
    assert [a.name for a in engine] == ["goto-case1", "goto-case2"]  # (at ?r) with an old value, and without
    assert all(e[0] != "forall" for a in engine for e in a.effects)


def test_export_command_writes_both_files(tmp_path, capsys):
    main(["export", "pddl", "scenarios/exp4-smell-fridge-astrid.toml", "--out", str(tmp_path)])
    assert capsys.readouterr().out.split() == [str(tmp_path / "domain.pddl"), str(tmp_path / "problem.pddl")]
    assert (tmp_path / "domain.pddl").read_text().startswith("(define (domain exp4-smell-fridge-astrid)")
    assert "(:goal (object-smelled fridge))" in (tmp_path / "problem.pddl").read_text()


def test_export_of_a_scenario_without_task_is_a_located_error(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["export", "pddl", "scenarios/sec4.7-cross-door.toml"])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("peisplan: error: scenarios/sec4.7-cross-door.toml:1:1: the scenario has no task")
    assert len(err.splitlines()) == 1
