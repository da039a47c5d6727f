"""The checks checked: every deliberately broken planner of verify/broken_planners.py is caught by the
property it breaks (``peisplan verify --planner verify.broken_planners:NAME``)."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from peisplan.verify import runner  # noqa: E402
from verify.broken_planners import CAUGHT_BY  # noqa: E402


@pytest.mark.parametrize("broken", sorted(CAUGHT_BY))
def test_broken_planner_is_caught_by_the_property_it_breaks(broken, tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    prop = CAUGHT_BY[broken]
    report = runner.run(profile="ci", seed=3, examples=1000, planner=f"verify.broken_planners:{broken}",
                        properties=[prop], counterexamples=str(tmp_path), shrink=False)
    assert report["failed"] == [prop], f"{broken} was not caught by {prop}"
    [summary] = report["properties"]
    assert summary["failure"]["counterexample"] == str(tmp_path / prop)


def test_the_real_planner_passes_those_properties(tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    report = runner.run(profile="ci", seed=3, examples=40, properties=sorted(set(CAUGHT_BY.values())),
                        counterexamples=str(tmp_path))
    assert report["ok"], report["failed"]
    assert not any(tmp_path.iterdir())


def test_cli_catches_drops_one_and_writes_a_replayable_shrunk_counterexample(tmp_path):
    out = tmp_path / "cx"
    report = tmp_path / "report.json"
    proc = subprocess.run([sys.executable, "-m", "peisplan.cli", "verify", "--planner", "verify.broken_planners:drops_one",
                           "--property", "theorem_4_2_completeness", "--seed", "3", "--counterexamples", str(out),
                           "--report", str(report)], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 1, proc.stderr
    lines = proc.stdout.splitlines()
    assert any(line.startswith("theorem_4_2_completeness") and line.endswith("FAILED") for line in lines)
    folder = out / "theorem_4_2_completeness"
    for name in ("domain.dom", "state.state", "goal.txt", "params.json", "failure.txt", "replay.sh"):
        assert (folder / name).is_file(), name
    assert "missing from the planner's --all" in (folder / "failure.txt").read_text()
    data = json.loads(report.read_text())
    assert data["failed"] == ["theorem_4_2_completeness"] and data["planner"] == "verify.broken_planners:drops_one"
    # shrunk: one robot, two functionalities
    assert len((folder / "domain.dom").read_text().splitlines()) < 25
    # replay.sh: the peisplan plan line works on the files; the verify line fails again with the broken planner
    script = (folder / "replay.sh").read_text()
    assert "peisplan plan --domain domain.dom --state state.state --goal '(task pippi)' --all" in script
    env = dict(os.environ, PATH=str(Path(sys.executable).parent) + os.pathsep + os.environ.get("PATH", ""))
    replay = subprocess.run(["sh", str(folder / "replay.sh")], cwd=ROOT, capture_output=True, text=True, env=env,
                            timeout=120)
    assert "goal (task pippi): 1 configuration(s)" in replay.stdout
    proc = subprocess.run([sys.executable, "-m", "peisplan.cli", "verify", "--replay", str(folder),
                           "--planner", "verify.broken_planners:drops_one"], cwd=ROOT, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 1 and "FAILED" in proc.stdout
    proc = subprocess.run([sys.executable, "-m", "peisplan.cli", "verify", "--replay", str(folder)], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout


def test_a_planner_that_hangs_is_reported_not_waited_for(monkeypatch):
    monkeypatch.chdir(ROOT)
    r = runner.run_task({"property": "theorem_4_1_soundness", "profile": "ci", "seed": 1, "examples": 2,
                         "planner": "verify.broken_planners:hangs", "time_limit": 0.05})
    assert r["timeouts"] >= 1 and r["passed"] == 0
    assert "examples in a row ran out of time" in r["failure"]["message"]
