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
from peisplan.verify.properties import PROPERTIES  # noqa: E402
from verify.broken_mergers import ALSO_CAUGHT_BY as MERGERS_ALSO_CAUGHT_BY  # noqa: E402
from verify.broken_mergers import CAUGHT_BY as MERGERS_CAUGHT_BY  # noqa: E402
from verify.broken_planners import CAUGHT_BY  # noqa: E402
from verify.broken_task_planners import CAUGHT_BY as TASK_PLANNERS_CAUGHT_BY  # noqa: E402

#: (the run's keyword for the implementation under test, its module, its CAUGHT_BY)
MUTANTS = {
    "planner": ("verify.broken_planners", CAUGHT_BY),
    "task_planner": ("verify.broken_task_planners", TASK_PLANNERS_CAUGHT_BY),
    "merger": ("verify.broken_mergers", MERGERS_CAUGHT_BY),
}
#: what each kind of problem's replay.sh plans: a goal, a task, or the goals of both actions to merge
REPLAYS = {"configuration": "--goal", "task": "--task", "merge": "--goal"}


CASES = [(kind, name, prop) for kind, (_, caught) in MUTANTS.items() for name, prop in sorted(caught.items())]
CASES += [("merger", name, prop) for name, prop in sorted(MERGERS_ALSO_CAUGHT_BY.items())]


@pytest.mark.parametrize("kind,broken,prop", CASES)
def test_broken_implementation_is_caught_by_the_property_it_breaks(kind, broken, prop, tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    module, _ = MUTANTS[kind]
    spec = f"{module}:{broken}"
    report = runner.run(
        profile="ci",
        seed=3,
        examples=1000 if kind == "planner" else 600,
        properties=[prop],
        counterexamples=str(tmp_path),
        shrink=False,
        **{kind: spec},
    )
    assert report["failed"] == [prop], f"{broken} was not caught by {prop}"
    [summary] = report["properties"]
    folder = Path(summary["failure"]["counterexample"])
    assert folder == tmp_path / prop
    for name in ("domain.dom", "state.state", "goal.txt", "params.json", "failure.txt", "replay.sh"):
        assert (folder / name).is_file(), name
    script = (folder / "replay.sh").read_text()
    problem_kind = PROPERTIES[prop].kind
    assert REPLAYS[problem_kind] in script
    assert (folder / "goal2.txt").is_file() == (problem_kind == "merge")
    assert spec in script  # the replay re-checks the same implementation


@pytest.mark.slow  # the README's test command runs every property on 20x the examples (verify --profile ci)
def test_the_real_planner_passes_those_properties(tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    report = runner.run(
        profile="ci", seed=3, examples=40, properties=sorted(set(CAUGHT_BY.values())), counterexamples=str(tmp_path)
    )
    assert report["ok"], report["failed"]
    assert not any(tmp_path.iterdir())


@pytest.mark.slow  # the README's test command runs every property on 20x the examples (verify --profile ci)
def test_the_real_merger_passes_the_merge_properties(tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    props = sorted(set(MERGERS_CAUGHT_BY.values()))
    report = runner.run(profile="ci", seed=3, examples=60, properties=props, counterexamples=str(tmp_path))
    assert report["ok"], report["failed"]
    assert all(s["passed"] == s["examples"] > 0 for s in report["properties"])


def test_cli_catches_drops_one_and_writes_a_replayable_shrunk_counterexample(tmp_path):
    out = tmp_path / "cx"
    report = tmp_path / "report.json"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "peisplan.cli",
            "verify",
            "--planner",
            "verify.broken_planners:drops_one",
            "--property",
            "theorem_4_2_completeness",
            "--seed",
            "3",
            "--counterexamples",
            str(out),
            "--report",
            str(report),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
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
    # replay.sh: the answer of the broken planner (one configuration dropped), and its verify line fails
    # again; peisplan's own plan command is there for comparison
    script = (folder / "replay.sh").read_text()
    assert "# peisplan plan --domain domain.dom --state state.state --goal '(task pippi)' --all" in script
    env = dict(os.environ, PATH=str(Path(sys.executable).parent) + os.pathsep + os.environ.get("PATH", ""))
    replay = subprocess.run(
        ["sh", str(folder / "replay.sh")], cwd=ROOT, capture_output=True, text=True, env=env, timeout=120
    )
    assert "# the answer of verify.broken_planners:drops_one\ngoal (task pippi): 0 configuration(s)" in replay.stdout
    assert replay.returncode == 1 and "FAILED" in replay.stdout
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "peisplan.cli",
            "verify",
            "--replay",
            str(folder),
            "--planner",
            "verify.broken_planners:drops_one",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 1 and "FAILED" in proc.stdout
    proc = subprocess.run(
        [sys.executable, "-m", "peisplan.cli", "verify", "--replay", str(folder)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stdout


def test_a_planner_that_hangs_is_reported_not_waited_for(monkeypatch):
    monkeypatch.chdir(ROOT)
    r = runner.run_task(
        {
            "property": "theorem_4_1_soundness",
            "profile": "ci",
            "seed": 1,
            "examples": 2,
            "planner": "verify.broken_planners:hangs",
            "time_limit": 0.05,
        }
    )
    assert r["timeouts"] >= 1 and r["passed"] == 0
    assert "examples in a row ran out of time" in r["failure"]["message"]


def test_a_merge_counterexample_replays_from_its_script(tmp_path):
    out = tmp_path / "cx"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "peisplan.cli",
            "verify",
            "--merger",
            "verify.broken_mergers:drops_terminating",
            "--property",
            "theorem_6_5_merge_soundness",
            "--seed",
            "3",
            "--counterexamples",
            str(out),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 1, proc.stderr
    folder = out / "theorem_6_5_merge_soundness"
    assert json.loads((folder / "params.json").read_text())["kind"] == "merge"
    assert "is lost (Lemma 6.4)" in (folder / "failure.txt").read_text()
    env = dict(os.environ, PATH=str(Path(sys.executable).parent) + os.pathsep + os.environ.get("PATH", ""))
    replay = subprocess.run(
        ["sh", str(folder / "replay.sh")], cwd=ROOT, capture_output=True, text=True, env=env, timeout=120
    )
    goals = [(folder / name).read_text().strip() for name in ("goal.txt", "goal2.txt")]
    assert all(f"goal {g}: " in replay.stdout for g in goals)  # the configurations to merge
    assert "# the answer of verify.broken_mergers:drops_terminating" in replay.stdout
    assert "merge of a #1 and b #1: " in replay.stdout  # what the broken merger made of them
    assert "theorem_6_5_merge_soundness" in replay.stdout and "FAILED" in replay.stdout
    proc = subprocess.run(
        [sys.executable, "-m", "peisplan.cli", "verify", "--replay", str(folder)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stdout


def test_the_schedule_property_catches_a_prediction_that_keeps_busy_resources(monkeypatch, tmp_path):
    """The bug section_6_5_merged_schedule found (verify/counterexamples/schedule-busy-resource): the
    schedule predicted AVAIL after the first action instead of MAX, as the configuration plan assumes."""
    import peisplan.planning.schedule

    monkeypatch.chdir(ROOT)
    monkeypatch.setattr(peisplan.planning.schedule, "resources_at_max", lambda state: state)
    report = runner.run(
        profile="ci",
        seed=1,
        examples=400,
        properties=["section_6_5_merged_schedule"],
        counterexamples=str(tmp_path),
        shrink=False,
    )
    assert report["failed"] == ["section_6_5_merged_schedule"]
    assert "is exhausted" in report["properties"][0]["failure"]["message"]


def test_the_replay_answers_with_the_task_planner_that_failed(tmp_path, monkeypatch):
    """replay.sh asks the broken task planner, not peisplan's, for the plan it shows."""
    monkeypatch.chdir(ROOT)
    spec = "verify.broken_task_planners:drops_last_step"
    report = runner.run(
        profile="ci",
        seed=3,
        examples=600,
        properties=["theorem_5_7_soundness"],
        counterexamples=str(tmp_path),
        shrink=False,
        task_planner=spec,
    )
    folder = report["properties"][0]["failure"]["counterexample"]
    assert f"--task-planner {spec} --answer" in (Path(folder) / "replay.sh").read_text()
    lines = []
    again = runner.replay(folder, task_planner=spec, answer=True, progress=lines.append)
    assert not again["ok"]
    answer = lines[0].splitlines()
    assert answer[0] == f"# the answer of {spec}" and answer[1].startswith("task ")
    mine = []
    runner.replay(folder, answer=True, progress=mine.append)  # peisplan's own: one more step
    steps = [line for line in lines[0].splitlines() if line[:1].isdigit()]
    own = [line for line in mine[0].splitlines() if line[:1].isdigit()]
    assert len(own) == len(steps) + 1
