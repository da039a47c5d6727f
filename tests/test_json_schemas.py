"""Every JSON peisplan writes matches its published JSON Schema (docs/schemas/*.json).

The schemas close their objects (``additionalProperties: false``): a key added to an output without
its description in the schema fails here. Outputs are produced the way a user gets them (the CLI,
in-process) on small inputs; the benchmarks run on a subset of their cases, which have the same shape.
"""

from __future__ import annotations

import glob
import json
import os
import re

import pytest
from conftest import DATA, ROOT, run_cli
from schemas import SCHEMAS, assert_matches, registry, validator

SCENARIOS = os.path.join(ROOT, "scenarios")
CROSS_DOOR = os.path.join(SCENARIOS, "sec4.7-cross-door.toml")
EXP8 = os.path.join(SCENARIOS, "exp8-get-milk.toml")


def plan_json(capsys, *args, code=0):
    status, out, err = run_cli(capsys, "plan", *args)
    assert status == code, err
    return json.loads(out)


# --------------------------------------------------------------------------- the schemas themselves


def _refs(node):
    if isinstance(node, dict):
        if "$ref" in node:
            yield node["$ref"]
        for value in node.values():
            yield from _refs(value)
    elif isinstance(node, list):
        for value in node:
            yield from _refs(value)


def test_every_schema_is_a_valid_2020_12_schema_with_a_title_and_resolvable_refs():
    files = sorted(glob.glob(os.path.join(SCHEMAS, "*.json")))
    assert len(files) >= 14
    reg = registry()
    for path in files:
        name = os.path.basename(path)
        with open(path, encoding="utf-8") as handle:
            schema = json.load(handle)
        validator(name).check_schema(schema)
        assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
        assert schema.get("title"), name
        resolver = reg.resolver(base_uri=name)
        for ref in _refs(schema):
            resolver.lookup(ref)  # raises when the file or the pointer is missing


def test_every_schema_is_listed_in_the_docs_and_every_benchmark_has_one():
    from peisplan.cli.app import BENCHMARKS

    with open(os.path.join(SCHEMAS, "README.md"), encoding="utf-8") as handle:
        readme = handle.read()
    names = {os.path.basename(p) for p in glob.glob(os.path.join(SCHEMAS, "*.json"))}
    assert names == set(re.findall(r"\(([a-z0-9.-]+\.json)\)", readme))
    assert {f"bench-{name}.json" for name in BENCHMARKS} <= names


def test_the_documented_keys_are_described():
    """The keys issue 14 found undocumented have their meaning in the schema."""
    with open(os.path.join(SCHEMAS, "plan-task.json"), encoding="utf-8") as handle:
        task = json.load(handle)
    with open(os.path.join(SCHEMAS, "schedule.json"), encoding="utf-8") as handle:
        schedule = json.load(handle)
    with open(os.path.join(SCHEMAS, "trace-summary.json"), encoding="utf-8") as handle:
        summary = json.load(handle)
    result = task["$defs"]["result"]["properties"]
    assert "configurations' costs" in result["configuration_cost"]["description"]
    assert "Figure 5.2" in result["failures"]["description"]
    assert "reason" in schedule["$defs"]["phase"]["properties"]["deferred"]["items"]["required"]
    assert "command line" in summary["properties"]["path"]["description"]


def test_a_closed_schema_rejects_an_undocumented_key(capsys):
    out = plan_json(capsys, CROSS_DOOR)
    out["extra"] = 1
    assert list(validator("plan-goal.json").iter_errors(out))


# --------------------------------------------------------------------------- plan


@pytest.mark.parametrize("args", [(), ("--top", "2"), ("--all",)], ids=["optimal", "top", "all"])
def test_plan_goal(capsys, args):
    assert_matches(plan_json(capsys, CROSS_DOOR, *args), "plan-goal.json")


def test_plan_goal_failures(capsys):
    none = plan_json(capsys, CROSS_DOOR, "--goal", "(do-cross-door emil door1)", code=1)
    assert none["status"] == "no_configuration"
    assert_matches(none, "plan-goal.json")
    stopped = plan_json(
        capsys,
        "--domain",
        os.path.join(DATA, "boom.dom"),
        "--state",
        os.path.join(DATA, "boom.state"),
        "--goal",
        "(boom r)",
        "--max-nodes",
        "200",
        "--top",
        "2",
        code=1,
    )
    assert stopped["status"] == "bound_exhausted" and stopped["limits"][0]["name"] == "max_nodes"
    assert_matches(stopped, "plan-goal.json")


def test_plan_task_with_a_schedule_and_deferred_actions(capsys):
    exp8 = plan_json(capsys, EXP8, "--parallel")
    assert exp8["configuration_cost"] is not None and exp8["schedule"]["makespan"] == 230
    assert_matches(exp8, "plan-task.json")
    deferred = plan_json(capsys, os.path.join(SCENARIOS, "sec6.2.3-vacuum-track-robots.toml"), "--parallel")
    assert any(p["deferred"] for p in deferred["schedule"]["phases"])
    assert_matches(deferred, "plan-task.json")


def test_plan_task_modes_several_tasks_and_failures(capsys):
    independent = plan_json(capsys, EXP8, "--mode", "independent")
    assert independent["configuration_cost"] is None and independent["steps"][0]["configuration"] is None
    assert_matches(independent, "plan-task.json")
    deepened = plan_json(capsys, EXP8, "--iterative-deepening", "--max-length", "8")
    assert_matches(deepened, "plan-task.json")
    several = plan_json(capsys, EXP8, "--task", "(in astrid = kitchen)", "--task", "(have-object astrid milk)")
    assert len(several["tasks"]) == 2 and "schedule" in several
    assert_matches(several, "plan-task.json")
    short = plan_json(capsys, EXP8, "--max-length", "2", code=1)
    assert short["status"] == "bound_exhausted" and short["limits"]
    assert_matches(short, "plan-task.json")
    failed = plan_json(capsys, EXP8, "--task", "(in astrid = kitchen)", "--task", "(in nobody = kitchen)", code=1)
    assert "reason" in failed
    assert_matches(failed, "plan-task.json")


def test_plan_task_failures_are_described(capsys):
    """An action plan without a configuration plan is a failure with its kind (Figure 5.2's loop)."""
    out = plan_json(capsys, os.path.join(SCENARIOS, "exp6-replan.toml"))
    assert out["status"] == "optimal" and out["failures"][0]["kind"] == "no_configuration"
    assert_matches(out, "plan-task.json")


# --------------------------------------------------------------------------- check


def test_check_json(capsys, tmp_path):
    plan = plan_json(capsys, CROSS_DOOR, "--all")
    bad = json.loads(json.dumps(plan["configurations"][0]))
    bad["functionalities"][0]["name"] = "(camera nobody ca9)"
    results = []
    for name, obj in (("all.json", plan), ("bad.json", bad)):
        path = tmp_path / name
        path.write_text(json.dumps(obj), encoding="utf-8")
        code, out, _ = run_cli(
            capsys,
            "check",
            "--domain",
            os.path.join(ROOT, "domains", "cross-door.dom"),
            "--state",
            os.path.join(SCENARIOS, "sec4.7-cross-door.state"),
            str(path),
            "--format",
            "json",
        )
        results.append((code, json.loads(out)))
    assert [c for c, _ in results] == [0, 1] and results[1][1]["configurations"][0]["violations"]
    for _, out in results:
        assert_matches(out, "check.json")


# --------------------------------------------------------------------------- execute and the trace


def test_execute_json_and_trace_summary(capsys, tmp_path):
    trace = str(tmp_path / "w.mcap")
    code, out, err = run_cli(
        capsys, "execute", os.path.join(ROOT, "examples", "warehouse", "warehouse.toml"), "--json", "--trace", trace
    )
    assert code == 0, err
    result = json.loads(out)
    assert result["reconfigurations"] and result["replans"]
    assert_matches(result, "execute.json")
    code, out, err = run_cli(capsys, "trace", "summary", trace, "--json")
    assert code == 0, err
    summary = json.loads(out)
    assert summary["path"] == trace and summary["failures"] and summary["scenario_events"]
    assert_matches(summary, "trace-summary.json")


# --------------------------------------------------------------------------- verify


def test_verify_report_and_the_counterexample_params(capsys, tmp_path):
    report = tmp_path / "report.json"
    code, _, err = run_cli(
        capsys,
        "verify",
        "--property",
        "theorem_4_1_soundness",
        "--property",
        "theorem_5_7_soundness",
        "--examples",
        "2",
        "--seed",
        "1",
        "--report",
        str(report),
        "--counterexamples",
        str(tmp_path / "ce"),
    )
    assert code == 0, err
    assert_matches(json.loads(report.read_text(encoding="utf-8")), "verify-report.json")
    stored = sorted(glob.glob(os.path.join(ROOT, "verify", "counterexamples", "*", "params.json")))
    assert stored
    for path in stored:
        with open(path, encoding="utf-8") as handle:
            assert_matches(json.load(handle), "counterexample-params.json")
    replayed = tmp_path / "replay.json"
    code, _, err = run_cli(capsys, "verify", "--replay", os.path.dirname(stored[0]), "--report", str(replayed))
    assert code in (0, 1), err
    assert_matches(json.loads(replayed.read_text(encoding="utf-8")), "verify-report.json")


def test_a_failing_verify_report(tmp_path):
    """A failure carries its message, the shrunk problem and the counterexample folder."""
    from peisplan.verify import runner

    report = runner.run(
        profile="ci",
        seed=3,
        examples=5,
        jobs=1,
        planner="verify.broken_planners:drops_one",
        properties=["theorem_4_2_completeness"],
        counterexamples=str(tmp_path),
        shrink=False,
    )
    assert not report["ok"] and report["properties"][0]["failure"]["counterexample"]
    assert_matches(json.loads(json.dumps(report, default=str)), "verify-report.json")
    with open(os.path.join(tmp_path, "theorem_4_2_completeness", "params.json"), encoding="utf-8") as handle:
        params = json.load(handle)
    assert set(params) == {"property", "kind", "max_functionalities", "top_k", "features"}
    assert_matches(params, "counterexample-params.json")


# --------------------------------------------------------------------------- benchmarks (a subset of the cases)


def test_bench_configurations(capsys):
    from peisplan.cli.bench.configurations import bench_configurations

    assert_matches(bench_configurations(sizes=(2, 4), repeat=1), "bench-configurations.json")


def test_bench_scale(monkeypatch):
    from peisplan.cli.bench import scale

    monkeypatch.setattr(scale, "ECOLOGY_SIZES", (2, 1024))  # 1024 carries its target
    monkeypatch.setattr(scale, "HOUSEHOLDS", ((3, 1, 1),))
    seen: list = []
    result = scale.bench_scale(repeat=1, progress=seen.append)
    assert_matches(result, "bench-scale.json")
    assert [c["robots"] for c in result["ecology"]] == [2, 1024] and "meets_target" in result["ecology"][1]
    assert seen and seen[0] == "ecology N = 2"


def test_bench_memory():
    from peisplan.cli.bench.memory import bench_memory

    steps: list = []
    result = bench_memory(facts=2000, progress=lambda done, total, item: steps.append((done, total)))
    assert_matches(result, "bench-memory.json")
    assert result["state"]["facts"] == 2000 and steps == [(k, 4) for k in range(5)]


def test_bench_replan(monkeypatch):
    from peisplan.cli.bench import replan

    monkeypatch.setattr(replan, "LOOP_CASES", ((5, 1, 1, "late"),))
    monkeypatch.setattr(replan, "TASK_CASES", replan.TASK_CASES[1:2])
    monkeypatch.setattr(replan, "EXECUTE_CASES", (("scenarios/exp1-cross-door", True),))
    monkeypatch.setattr(replan, "RECONFIGURATION_CASES", (("ecology-8", 8), ("exp2-carry-bar", "exp2-carry-bar")))
    steps: list = []
    result = replan.bench_replan(repeat=1, progress=lambda done, total, item: steps.append((done, total)))
    assert_matches(result, "bench-replan.json")
    assert result["summary"]["all_identical"] and result["summary"]["reported_exactly"]
    assert result["summary"]["nodes_saved"] > 0 and steps == [(k, 5) for k in range(6)]


def test_bench_table_5_1(monkeypatch):
    from peisplan.cli.bench import plans

    monkeypatch.setattr(plans, "CASES", [("3", "exp3-smell-fridge.toml"), ("8", "no-such-scenario.toml")])
    result = plans.bench_table_5_1(repeat=1, heuristics=("hmax",))
    assert result["planners"]["hmax"][1]["missing"]
    assert_matches(result, "bench-table-5.1.json")


def test_bench_parallel(monkeypatch):
    from peisplan.cli.bench import parallel

    growth = parallel.combination_growth
    monkeypatch.setattr(parallel, "combination_growth", lambda: growth(ks=(2, 3), ms=(1, 2)))
    assert_matches(parallel.bench_parallel(repeat=1, sizes=(5,), seeds=(1,)), "bench-parallel.json")


def test_bench_execute(monkeypatch):
    from peisplan.execute import bench

    monkeypatch.setattr(bench, "CASES", [("exp1-cross-door", True)])
    assert_matches(bench.bench_execute(repeat=1), "bench-execute.json")


@pytest.mark.slow
def test_bench_execute_experiment_8(monkeypatch):
    from peisplan.execute import bench

    monkeypatch.setattr(bench, "CASES", [("exp8-get-milk", True), ("exp8-get-milk", False)])
    result = bench.bench_execute(repeat=1)
    assert result["exp8"]["thesis"]["parallel"] == 230
    assert_matches(result, "bench-execute.json")
