"""The command line: outputs, exit statuses, and one located line for every kind of bad input."""

import json
import os
import re

import pytest
from conftest import DATA, run_cli

DOOR = os.path.join(DATA, "door.dom")
DOOR_STATE = os.path.join(DATA, "door.state")
LOCATED = re.compile(r"^peisplan: error: [^:\n]+:\d+:\d+: \S.*\n\Z")


run = run_cli


def write(tmp_path, name, text, mode="w"):
    path = tmp_path / name
    if mode == "wb":
        path.write_bytes(text)
    else:
        path.write_text(text)
    return str(path)


def test_plan_json_shape(capsys):
    code, out, err = run(
        capsys, "plan", "--domain", DOOR, "--state", DOOR_STATE, "--goal", "(do-cross-door pippi door1)"
    )
    assert code == 0 and err == ""
    result = json.loads(out)
    assert set(result) == {"goal", "configurations", "stats"}
    [c] = result["configurations"]
    assert {"cost", "robots", "functionalities", "channels", "preconditions", "postconditions", "resources"} <= set(c)
    assert set(c["functionalities"][0]) >= {"label", "name", "cost", "terminating"}
    assert set(c["channels"][0]) == {"from", "to", "desc", "dom"}
    assert c["cost"] == 52


def test_plan_is_byte_for_byte_deterministic(capsys):
    args = ("plan", "--domain", DOOR, "--state", DOOR_STATE, "--goal", "(do-cross-door pippi door1)", "--all")
    first = run(capsys, *args)[1]
    assert run(capsys, *args)[1] == first


def test_no_configuration_exits_1_with_reason(capsys):
    code, out, err = run(
        capsys, "plan", "--domain", DOOR, "--state", DOOR_STATE, "--goal", "(do-cross-door emil door1)"
    )
    assert code == 1
    result = json.loads(out)
    assert result["configurations"] == [] and "do-cross-door emil door1" in result["reason"]
    assert err.count("\n") == 1


def test_text_and_dot_formats(capsys, tmp_path):
    code, out, _ = run(
        capsys,
        "plan",
        "--domain",
        DOOR,
        "--state",
        DOOR_STATE,
        "--goal",
        "(do-cross-door pippi door1)",
        "--format",
        "text",
    )
    assert code == 0 and "cost 52 = 2 robots x 10 + 10 channels x 1 + 22 functionalities" in out
    dot = str(tmp_path / "c.dot")
    code, out, _ = run(
        capsys,
        "plan",
        "--domain",
        DOOR,
        "--state",
        DOOR_STATE,
        "--goal",
        "(do-cross-door pippi door1)",
        "--format",
        "dot",
        "--out",
        dot,
    )
    text = open(dot).read()
    assert code == 0 and out == ""
    assert text.startswith("digraph") and text.count("subgraph cluster_") == 2 and text.count(" -> ") == 10


BAD_DOMAINS = {
    "syntax": ("(functionality :name (cam ?r ?id)\n  :output (((image ?r) image))", "unclosed"),
    "unknown-name": ("(method :name (m ?r)\n  :body ((?f (nothing ?r))))", "nothing"),
    "unbound": (
        "(functionality :name (cam ?r ?id)\n  :precond ((light ?rm)\n   (not (dark ?x))))",
        "unbound variable ?x",
    ),
    "few-params": ("(functionality :name (cam ?r))", "at least 2 parameters"),
    "unknown-field": ("(functionality :name (cam ?r ?id) :colour red)", "unknown field :colour"),
    "negative-cost": ("(functionality :name (cam ?r ?id) :cost -3)", "at least 0"),
    "both-kinds": (
        "(functionality :name (cam ?r ?id))\n(method :name (cam ?r ?id) :body ((?a (cam ?r ?id))))",
        "a name may not be both",
    ),
    "empty": ("; nothing but a comment\n", "empty domain file"),
    "unknown-form": ("(define (domain x))", "unknown form"),
    "port": ("(functionality :name (cam ?r ?id) :output ((image)))", "port"),
}


@pytest.mark.parametrize("case", sorted(BAD_DOMAINS))
def test_bad_domains_get_one_located_line_and_exit_2(capsys, tmp_path, case):
    text, words = BAD_DOMAINS[case]
    path = write(tmp_path, "bad.dom", text)
    code, out, err = run(capsys, "plan", "--domain", path, "--state", DOOR_STATE, "--goal", "(cam pippi ca1)")
    assert code == 2, err
    assert LOCATED.match(err), err
    assert path in err and words in err


BAD_STATES = {
    "duplicate": ("(state (in pippi = room1)\n (in pippi = room2))", "two values"),
    "variable": ("(state (robot ?r))", "ground"),
    "funct-arity": ("(state (funct pippi camera))", "three arguments"),
    "cost": ("(state (cost pippi ca1 cheap on))", "numeric VALUE"),
    "two-costs": ("(state (cost pippi ca1 3 on)\n (cost pippi ca1 4 off))", "two costs"),
    "resource": ("(state (re camera pippi ca1 3 1))", "AVAIL <= MAX"),
    "empty": ("", "empty state file"),
    "not-a-fact": ("(state 3)", "a fact is"),
}


@pytest.mark.parametrize("case", sorted(BAD_STATES))
def test_bad_states_get_one_located_line_and_exit_2(capsys, tmp_path, case):
    text, words = BAD_STATES[case]
    path = write(tmp_path, "bad.state", text)
    code, out, err = run(capsys, "plan", "--domain", DOOR, "--state", path, "--goal", "(do-cross-door pippi door1)")
    assert code == 2, err
    assert LOCATED.match(err), err
    assert path in err and words in err


def test_binary_missing_and_directory_files(capsys, tmp_path):
    binary = write(tmp_path, "b.dom", b"\x89PNG\x00\x01", mode="wb")
    for path, words in (
        (binary, "binary"),
        (str(tmp_path / "missing.dom"), "no such file"),
        (str(tmp_path), "directory"),
    ):
        code, _, err = run(capsys, "plan", "--domain", path, "--state", DOOR_STATE, "--goal", "(x)")
        assert code == 2 and LOCATED.match(err) and words in err, err


def test_bad_scenarios(capsys, tmp_path):
    cases = {
        "syntax.toml": ('name = "x"\ndomain = [\n', "TOML syntax"),
        "nodomain.toml": ('state = ["s.state"]\n', "no 'domain'"),
        "unknown.toml": (f'domain = ["{DOOR}"]\nstate = ["{DOOR_STATE}"]\ncolour = "red"\n', "unknown scenario key"),
        "badgoal.toml": (f'domain = ["{DOOR}"]\nstate = ["{DOOR_STATE}"]\ngoal = "(fly pippi)"\n', "names no"),
        "goalsyntax.toml": (f'domain = ["{DOOR}"]\nstate = ["{DOOR_STATE}"]\ngoal = "(fly pippi"\n', "unclosed"),
    }
    for name, (text, words) in cases.items():
        path = write(tmp_path, name, text)
        code, _, err = run(capsys, "plan", path)
        assert code == 2 and LOCATED.match(err) and words in err, (name, err)
    code, _, err = run(capsys, "plan", write(tmp_path, "g.toml", cases["goalsyntax.toml"][0]))
    assert ":3:9:" in err  # the goal string's first character


def test_usage_errors_are_one_line(capsys):
    for args in (("plan", "--bogus"), ("plan", "--top", "0"), ("frobnicate",)):
        code, out, err = run(capsys, *args)
        assert code == 2 and err.startswith("peisplan: error: ") and err.count("\n") == 1, err


def test_lint_reports_findings_with_places(capsys, tmp_path):
    path = write(
        tmp_path,
        "l.dom",
        """(functionality :name (cam ?r ?id) :output (((image ?r) image)))
(functionality :name (use ?r ?id) :input (((image ?r) image)) :term t)
(method :name (m ?r)
  :precond (((?c) (funct ?r cam ?c)) ((?u) (funct ?r use ?u)))
  :channels ((?a ?b ((picture ?r) image)))
  :body ((?a (cam ?r ?c)) (?b (use ?r ?u))))
""",
    )
    state = write(tmp_path, "l.state", "(state (robot a) (funct a cam c) (colour a red))")
    code, out, err = run(capsys, "lint", "--domain", path, "--state", state)
    assert code == 1
    lines = out.splitlines()
    assert any("not-information-admissible" in l and l.startswith(path + ":6:") for l in lines), out
    assert any("port-missing" in l for l in lines)
    assert any("unread-fact" in l and "colour" in l and l.startswith(state + ":1:") for l in lines)


def test_bench_reports_json(capsys):
    code, out, _ = run(capsys, "bench", "--repeat", "1")
    result = json.loads(out)
    cases = {c["case"]: c for c in result["cases"]}
    assert cases["sec4.7-cross-door"]["optimal_cost"] == 52
    assert cases["ecology-64"]["optimal_cost"] == cases["ecology-2"]["optimal_cost"]
    assert all(c["configurations_found"] == 1 for c in result["cases"])
