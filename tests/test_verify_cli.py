"""``peisplan verify`` and ``peisplan check`` on the command line."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data"
DOOR = ["--domain", str(DATA / "door.dom"), "--state", str(DATA / "door.state")]


def peisplan(*args, cwd=ROOT, timeout=300):
    return subprocess.run(
        [sys.executable, "-m", "peisplan.cli", *args], cwd=cwd, capture_output=True, text=True, timeout=timeout
    )


def plan_output(tmp_path, *extra):
    out = tmp_path / "plan.json"
    proc = peisplan("plan", *DOOR, "--goal", "(do-cross-door pippi door1)", *extra, "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    return out, json.loads(out.read_text())


def test_verify_prints_one_line_per_property_and_writes_the_report(tmp_path):
    report = tmp_path / "r.json"
    proc = peisplan(
        "verify", "--examples", "8", "--seed", "5", "--report", str(report), "--counterexamples", str(tmp_path / "cx")
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    from peisplan.verify.properties import PROPERTIES

    lines = [line for line in proc.stdout.splitlines() if line.split(" ")[0] in PROPERTIES]
    assert [line.split(" ")[0] for line in lines] == list(PROPERTIES)
    for line in lines:
        assert " 8 examples" in line and " 8 passed" in line and line.endswith("ok") and " s " in line
    data = json.loads(report.read_text())
    assert data["ok"] and data["seed"] == 5 and data["profile"] == "ci" and data["failed"] == []
    assert {p["name"] for p in data["properties"]} == set(PROPERTIES)
    assert all(p["examples"] == 8 for p in data["properties"])


def test_verify_with_two_jobs_splits_the_examples(tmp_path):
    report = tmp_path / "r.json"
    proc = peisplan(
        "verify",
        "--examples",
        "6",
        "--jobs",
        "2",
        "--seed",
        "9",
        "--property",
        "theorem_4_1_soundness",
        "--property",
        "theorem_4_2_completeness",
        "--report",
        str(report),
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    data = json.loads(report.read_text())
    assert data["jobs"] == 2 and [p["examples"] for p in data["properties"]] == [6, 6]


def test_verify_lists_properties_and_refuses_bad_options(tmp_path):
    proc = peisplan("verify", "--list")
    assert proc.returncode == 0 and "theorem_4_1_soundness" in proc.stdout and "Theorem 4.1" in proc.stdout
    proc = peisplan("verify", "--property", "theorem_9_9")
    assert proc.returncode == 2 and proc.stderr.startswith("peisplan: error:") and "theorem_9_9" in proc.stderr
    proc = peisplan("verify", "--planner", "no_such_module:plan")
    assert proc.returncode == 2 and "no_such_module" in proc.stderr
    proc = peisplan("verify", "--planner", "peisplan")
    assert proc.returncode == 2 and "MODULE:CALLABLE" in proc.stderr
    proc = peisplan("verify", "--profile", "nightly")
    assert proc.returncode == 2


def test_check_admissible_configuration_and_whole_plan_output(tmp_path):
    out, plan = plan_output(tmp_path)
    config = tmp_path / "one.json"
    config.write_text(json.dumps(plan["configurations"][0]))
    proc = peisplan("check", *DOOR, str(config))
    assert proc.returncode == 0 and proc.stdout.strip() == "admissible"
    proc = peisplan("check", *DOOR, str(out))
    assert proc.returncode == 0 and proc.stdout.strip() == "configuration 1: admissible"


def test_check_reports_each_violation_and_exits_1(tmp_path):
    _, plan = plan_output(tmp_path)
    c = plan["configurations"][0]
    c["channels"].pop(0)
    c["cost"] = 40
    config = tmp_path / "bad.json"
    config.write_text(json.dumps(c, indent=2))
    proc = peisplan("check", *DOOR, str(config))
    assert proc.returncode == 1
    lines = proc.stdout.strip().splitlines()
    assert any(line.startswith("unconnected-input: ") and "measure-door" in line for line in lines)
    assert any(line.startswith("cost: ") and "Equation 3.2 gives 51" in line for line in lines)
    proc = peisplan("check", *DOOR, "--format", "json", str(config))
    data = json.loads(proc.stdout)
    assert proc.returncode == 1 and not data["admissible"]
    assert {v["kind"] for v in data["configurations"][0]["violations"]} == {"unconnected-input", "cost"}


def test_check_input_errors_are_one_located_line_with_exit_2(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"functionalities": [\n  {"label": "f1", "name": "(camera emil ca1)"},\n]}')
    proc = peisplan("check", *DOOR, str(bad))
    assert proc.returncode == 2
    assert proc.stderr.startswith(f"peisplan: error: {bad}:3:1: ") and len(proc.stderr.strip().splitlines()) == 1
    bad.write_text('{"cost": 1,\n "functionalities": [{"label": "f1", "name": "(camera emil"}], "channels": []}')
    proc = peisplan("check", *DOOR, str(bad))
    assert proc.returncode == 2 and proc.stderr.startswith(f"peisplan: error: {bad}:2:") and "camera" in proc.stderr
    proc = peisplan("check", *DOOR, str(tmp_path / "missing.json"))
    assert proc.returncode == 2 and "missing.json:1:1: no such file" in proc.stderr
    empty = tmp_path / "empty.json"
    empty.write_text("")
    assert peisplan("check", *DOOR, str(empty)).returncode == 2
    good = tmp_path / "good.json"
    good.write_text("[]")
    proc = peisplan("check", "--domain", str(tmp_path / "nope.dom"), "--state", str(DATA / "door.state"), str(good))
    assert proc.returncode == 2 and "nope.dom:1:1" in proc.stderr


@pytest.mark.slow
def test_the_ci_profile_passes_on_the_planner(tmp_path):
    proc = peisplan(
        "verify",
        "--profile",
        "ci",
        "--jobs",
        "2",
        "--report",
        str(tmp_path / "r.json"),
        "--counterexamples",
        str(tmp_path / "cx"),
        timeout=600,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
