"""The strategies and the properties themselves: generated problems are valid, small when shrunk, and the
real planner satisfies every property on them."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings

import peisplan
from peisplan.lang.lint import check_domain
from peisplan.verify import runner
from peisplan.verify.properties import PROPERTIES, Context, PropertyFailure
from peisplan.verify.strategies import KNOWN_ISSUES, Problem, Scale, _templates, problems

FAST = settings(max_examples=40, deadline=None, database=None, suppress_health_check=list(HealthCheck))


@FAST
@given(problems())
def test_generated_problems_load_and_lint_without_errors(problem):
    domain = peisplan.parse_domain(problem.domain_text)
    assert not [f for f in check_domain(domain) if f.severity == "error"]
    state = peisplan.parse_state(problem.state_text)
    goal = peisplan.parse_term(problem.goal_text)
    assert goal[0] == "task" and ("robot", goal[1]) in state.values


SIMPLE = Problem(
    domain_text="""(functionality :name (work ?r ?id) :input (((image ?r) image)) :cost 5 :term t)
(functionality :name (camera ?r ?id) :output (((image ?r) image)) :cost 3)
(method :name (task ?r) :precond (((?w) (funct ?r work ?w)))
  :channels ((?g ?a ((image ?r) image))) :body ((?a (work ?r ?w)) (?g (get-image ?r))))
(method :name (get-image ?r) :precond (((?s) (funct ?r camera ?s))) :out ((?f ((image ?r) image)))
  :body ((?f (camera ?r ?s))))
""",
    state_text="(state (robot pippi) (funct pippi work wk1) (funct pippi camera ca1))\n",
    goal_text="(task pippi)",
)


def test_known_issue_cases_are_only_generated_when_asked(monkeypatch):
    from peisplan.verify import strategies

    template = strategies.ISSUE_PRECONDITIONS["exists-constant"]
    assert KNOWN_ISSUES == {} and template in _templates(False)  # fixed: always generated
    monkeypatch.setitem(strategies.KNOWN_ISSUES, "exists-constant", "open again")
    assert template not in _templates(False) and template in _templates(True)


@settings(max_examples=15, deadline=None, database=None, suppress_health_check=list(HealthCheck))
@given(problems(Scale(known_issues=True)))
def test_known_issue_scale_still_gives_valid_problems(problem):
    domain = peisplan.parse_domain(problem.domain_text)
    assert not [f for f in check_domain(domain) if f.severity == "error"]


@pytest.mark.slow  # the README's test command runs every property on 20x the examples (verify --profile ci)
def test_every_property_holds_for_the_real_planner():
    report = runner.run(profile="ci", seed=11, examples=30, counterexamples=None)
    assert report["ok"], [(p["name"], p.get("failure", {}).get("message")) for p in report["properties"]]
    assert [p["name"] for p in report["properties"]] == list(PROPERTIES)


def test_a_property_failure_carries_expected_and_got():
    def nothing(domain, state, goal, *, top=None, max_functionalities=None):
        return []

    p = SIMPLE
    ctx = Context(planner=nothing)
    try:
        PROPERTIES["theorem_4_3_optimality"].check(ctx, p)
    except PropertyFailure as exc:
        assert exc.expected == 19 and exc.got == "none" and "(work pippi wk1)" in exc.message
    else:
        raise AssertionError("a planner that finds nothing must fail optimality")
    PROPERTIES["theorem_4_1_soundness"].check(ctx, p)  # finding nothing is sound


def test_replaying_a_problem_from_files(tmp_path):
    folder = runner.write_counterexample(
        str(tmp_path), "theorem_4_3_optimality", {"problem": runner._problem_dict(SIMPLE), "message": "m"}
    )
    report = runner.replay(folder)
    assert report["ok"] and report["properties"][0]["examples"] == 1
    assert (
        "peisplan plan --domain domain.dom --state state.state --goal '(task pippi)' --format text"
        in open(f"{folder}/replay.sh").read()
    )


def test_every_stored_counterexample_replays_clean():
    """verify/counterexamples/ keeps the cases these properties found; each is fixed and stays fixed."""
    import pathlib

    folder = pathlib.Path(__file__).resolve().parents[1] / "verify" / "counterexamples"
    report = runner.replay(str(folder))
    assert len(report["properties"]) >= 4
    assert report["ok"], [(p["replayed"], p.get("failure", {}).get("message")) for p in report["properties"]]
