"""Costs learned from traces (docs/learning.md): the statistics a trace gives, the Gamma–Poisson
estimate on synthetic traces of known failure rates, the costs file, ``peisplan costs``, the
``--costs``/``--learn`` options, bad input, and the learning benchmark's reproducibility."""

import json
import math
import os
import random

import pytest
from conftest import ROOT, run_cli
from schemas import assert_matches

from peisplan.learn.costfile import read_cost_file
from peisplan.learn.estimate import failure_probability, failure_rate, learn, pooled_prior
from peisplan.learn.learner import learn_costs, read_traces
from peisplan.learn.stats import InstanceStats, trace_stats
from peisplan.trace import TraceWriter, read_trace

WAREHOUSE = os.path.join(ROOT, "examples", "warehouse")


def write_trace(path, instances, *, seed=0, scenario="synthetic", weight=None, costs=None):
    """A trace of runs of each instance ``(device, id, type, rate, duration, runs)``, one run after
    the other: a run fails after an exponential time at ``rate`` (per second of running) unless it
    is over after ``duration`` s first (``done`` for a type ending in ``-t``, else ``stopped``)."""
    rng = random.Random(seed)
    records = []
    for device, fid, ftype, rate, duration, runs in instances:
        t = 0.0
        for _ in range(runs):
            fails_at = rng.expovariate(rate) if rate > 0 else math.inf
            length = min(fails_at, duration)
            status = "failed" if fails_at < duration else ("done" if ftype.endswith("-t") else "stopped")
            records.append((t, device, fid, ftype, "started"))
            records.append((t + length, device, fid, ftype, status))
            t += length + 0.5
    records.sort(key=lambda r: r[0])
    metadata = {"seed": seed} if weight is None else {"seed": seed, "failure_weight": weight}
    base = costs or {f"{d}/{i}": 1 for d, i, *_ in instances}
    with TraceWriter(path, scenario=scenario, metadata=metadata) as w:
        w.event(0.0, "state_acquired", facts=1, instances=len(instances), failed=[], costs=base)
        for t, device, fid, ftype, status in records:
            w.functionality(round(t, 6), device=device, type=ftype, id=fid, status=status, actions=["(act)"])
    return path


# --------------------------------------------------------------------------- statistics of one trace


def test_a_trace_gives_runs_running_time_failures_and_time_to_done(tmp_path):
    path = str(tmp_path / "t.mcap")
    with TraceWriter(path, scenario="s", metadata={"seed": 3, "failure_weight": 50}) as w:
        w.event(0.0, "state_acquired", costs={"cam/c1": 2, "arm/a1": 4})
        w.functionality(0.0, device="cam", type="camera", id="c1", status="started")
        w.functionality(0.0, device="arm", type="arm", id="a1", status="started")
        w.functionality(2.5, device="cam", type="camera", id="c1", status="failed")
        w.functionality(3.0, device="arm", type="arm", id="a1", status="done")
        w.functionality(3.0, device="cam", type="camera", id="c1", status="started")
        w.functionality(7.0, device="cam", type="camera", id="c1", status="stopped")
        w.functionality(8.0, device="arm", type="arm", id="a1", status="started")
        w.functionality(9.0, device="arm", type="arm", id="a1", status="done")
    part = trace_stats(read_trace(path))
    assert part.complete and part.seed == 3 and part.open_runs == 0
    cam, arm = part.instances[("cam", "c1")], part.instances[("arm", "a1")]
    assert (cam.runs, cam.running, cam.failures, cam.done, cam.uses, cam.use_time) == (2, 6.5, 1, 0, 1, 4.0)
    assert (cam.base, cam.weight, cam.type, cam.mean_time_to_done, cam.mean_use) == (2, 50, "camera", None, 4.0)
    assert (arm.runs, arm.running, arm.failures, arm.done, arm.mean_time_to_done) == (2, 4.0, 0, 2, 2.0)


def test_a_cut_trace_is_read_as_far_as_it_goes_and_its_open_runs_count_until_there(tmp_path):
    path = str(tmp_path / "t.mcap")
    write_trace(path, [("cam", "c1", "camera", 0.0, 3.0, 400)], seed=1)
    cut = str(tmp_path / "cut.mcap")
    data = open(path, "rb").read()
    with open(cut, "wb") as f:
        f.write(data[: len(data) // 2])
    parts, warnings = read_traces([cut])
    [part] = parts
    assert not part.complete and 0 < part.instances[("cam", "c1")].runs < 400
    assert len(warnings) == 1 and "cut off" in warnings[0] and cut in warnings[0]


def test_a_file_that_is_no_peisplan_trace_is_refused_with_its_name(tmp_path, capsys):
    from mcap.writer import Writer

    text = tmp_path / "notes.mcap"
    text.write_text("no trace\n")
    plain = tmp_path / "plain.mcap"
    with open(plain, "wb") as f:
        writer = Writer(f)
        writer.start(profile="", library="other")
        writer.finish()
    for path, message in ((text, "not an MCAP file"), (plain, "not a peisplan trace")):
        code, out, err = run_cli(capsys, "costs", "learn", str(path), "--out", str(tmp_path / "x.state"))
        assert code == 2 and err.startswith(f"peisplan: error: {path}: ") and message in err
        assert len(err.splitlines()) == 1 and not (tmp_path / "x.state").exists()


# --------------------------------------------------------------------------- the estimate


@pytest.mark.parametrize("rate", [0.02, 0.1, 0.5])
def test_the_estimate_converges_to_the_rate_the_synthetic_traces_were_drawn_with(tmp_path, rate):
    """The stated tolerance: three standard errors of a Poisson count, 3/sqrt(failures) relative."""
    for runs in (50, 400, 3200):
        path = write_trace(
            str(tmp_path / f"{runs}.mcap"),
            [("dev", "f1", "flaky", rate, 10.0, runs), ("dev", "f2", "steady", 0.0, 10.0, runs)],
            seed=runs,
        )
        stats = trace_stats(read_trace(path)).instances
        flaky = stats[("dev", "f1")]
        prior = pooled_prior(stats.values())
        error = abs(failure_rate(flaky, prior) - rate) / rate
        assert error <= 3 / math.sqrt(flaky.failures), (runs, flaky.failures, error)
    assert error < 0.1  # 3200 runs: within 10 %
    assert failure_rate(stats[("dev", "f2")], prior) < rate / 20


def test_the_prior_is_worth_n_runs_at_the_pooled_rate_and_zero_runs_give_the_maximum_likelihood():
    a = InstanceStats("d", "a", "t", runs=10, running=100.0, failures=5)
    b = InstanceStats("d", "b", "t", runs=30, running=300.0, failures=0)
    prior = pooled_prior([a, b], 2)
    assert prior.rate == 5 / 400 and prior.run_time == 10.0
    assert prior.beta == 20.0 and prior.alpha == pytest.approx(0.25)
    assert failure_rate(a, prior) == pytest.approx((0.25 + 5) / (20 + 100))
    assert failure_rate(a, pooled_prior([a, b], 0)) == 0.05
    fresh = InstanceStats("d", "c", "t", runs=1, running=0.0)
    assert failure_rate(fresh, prior) == pytest.approx(prior.rate)  # nothing seen: the prior's mean
    assert failure_probability(0.05, 10.0) == pytest.approx(1 - math.exp(-0.5))
    with pytest.raises(ValueError):
        pooled_prior([a], -1)


def test_the_learned_cost_is_base_plus_weight_times_the_chance_of_a_failure_per_use():
    s = InstanceStats("cam", "c1", "camera", runs=4, running=20.0, failures=2, uses=2, use_time=16.0, base=3, weight=10)
    item = learn(s, pooled_prior([s], 0))
    assert item.rate == 0.1 and item.use == 8.0
    assert item.cost == pytest.approx(3 + 10 * (1 - math.exp(-0.8)))
    assert learn(s, pooled_prior([s], 0), weight=100).cost == pytest.approx(3 + 100 * (1 - math.exp(-0.8)))


# --------------------------------------------------------------------------- files and commands


def _warehouse_traces(tmp_path, n=4):
    """Synthetic warehouse traces in which the ceiling tracker fails in most of its uses."""
    costs = {"ceiling/t1": 2, "rover/l1": 8, "rover/m1": 4, "rover/d1": 5}
    return [
        write_trace(
            str(tmp_path / f"w{seed}.mcap"),
            [("ceiling", "t1", "tracker", 0.4, 4.0, 3), ("rover", "d1", "drive-t", 0.0, 4.0, 3)],
            seed=seed,
            scenario="warehouse",
            costs=costs,
        )
        for seed in range(n)
    ]


def test_costs_learn_writes_facts_with_their_statistics_and_show_prints_them(tmp_path, capsys):
    traces = _warehouse_traces(tmp_path)
    out = tmp_path / "learned.state"
    code, _, err = run_cli(capsys, "costs", "learn", *traces, "--out", str(out), "--prior-runs", "2")
    assert code == 0 and "2 learned cost(s) of 2 instance(s) from 4 trace(s)" in err
    text = out.read_text()
    data = read_cost_file(str(out))
    assert data.prior_runs == 2 and data.traces == 4 and data.scenarios == {"warehouse": 4}
    t1 = next(s for s in data.stats if s.key == ("ceiling", "t1"))
    assert t1.runs == 12 and t1.base == 2 and t1.weight == 10 and t1.type == "tracker"
    [fact] = [f for f in data.facts if f.key[1:3] == ("ceiling", "t1")]
    assert 2 + 10 * 0.5 < fact.key[3] < 12  # it fails in most uses
    assert text.index("; ceiling t1 tracker: runs=12 ") < text.index("(cost ceiling t1 ")
    code, out_text, _ = run_cli(capsys, "costs", "show", str(out))
    lines = out_text.splitlines()
    assert code == 0 and lines[0].startswith("prior: 2 run(s) at the pooled rate")
    assert lines[1].split() == [
        "device",
        "id",
        "type",
        "runs",
        "running",
        "s",
        "failures",
        "done",
        "to",
        "done",
        "s",
        "rate",
        "/s",
        "p_fail",
        "base",
        "weight",
        "cost",
    ]
    row = next(line.split() for line in lines if line.startswith("ceiling"))
    assert row[:4] == ["ceiling", "t1", "tracker", "12"] and row[-1] == str(fact.key[3])
    again = tmp_path / "again.state"  # the same traces, the same bytes
    run_cli(capsys, "costs", "learn", *traces, "--out", str(again), "--prior-runs", "2")
    assert again.read_bytes() == out.read_bytes()


def test_learned_costs_change_the_configuration_the_planner_chooses(tmp_path, capsys):
    traces = _warehouse_traces(tmp_path)
    learned = tmp_path / "learned.state"
    run_cli(capsys, "costs", "learn", *traces, "--out", str(learned))
    scenario = os.path.join(WAREHOUSE, "warehouse.toml")
    goal = [
        "--domain",
        os.path.join(WAREHOUSE, "warehouse.dom"),
        "--state",
        os.path.join(WAREHOUSE, "warehouse.state"),
        "--goal",
        "(move rover shelf-a)",
    ]

    def members(*extra):
        code, out, err = run_cli(capsys, "plan", *goal, *extra)
        assert code == 0, err
        return [f["name"] for f in json.loads(out)["configurations"][0]["functionalities"]]

    assert members() == ["(tracker ceiling t1 rover)", "(drive rover d1 shelf-a)"]
    assert members("--costs", str(learned)) == [
        "(lidar rover l1)",
        "(scan-matcher rover m1)",
        "(drive rover d1 shelf-a)",
    ]
    code, out, _ = run_cli(capsys, "plan", scenario, "--costs", str(learned), "--format", "text")
    assert code == 0 and "(tracker ceiling t1 rover)" not in out and "(lidar rover l1)" in out


def test_a_costs_file_naming_unknown_instances_or_other_facts_gives_located_warnings(tmp_path, capsys):
    costs = tmp_path / "c.state"
    costs.write_text("(state\n  (cost ceiling t1 30)\n  (cost nobody x1 3)\n  (robot r2))\n")
    code, out, err = run_cli(capsys, "plan", os.path.join(WAREHOUSE, "warehouse.toml"), "--costs", str(costs))
    assert code == 0 and json.loads(out)["steps"]
    assert err.splitlines() == [
        f"peisplan: warning: {costs}:4:3: a costs file holds (cost DEVICE ID VALUE) facts; (robot r2) is ignored",
        f"peisplan: warning: {costs}:3:3: no instance nobody x1 here (no (funct nobody TYPE x1) fact): "
        "its cost is not used",
    ]
    costs.write_text("(state (cost ceiling t1 -3))\n")
    code, _, err = run_cli(capsys, "plan", os.path.join(WAREHOUSE, "warehouse.toml"), "--costs", str(costs))
    assert code == 2 and err == f"peisplan: error: {costs}:1:8: cost must not be negative, got -3\n"


@pytest.mark.parametrize(
    "option,value",
    [("--failure-weight", "-1"), ("--failure-weight", "nan"), ("--prior-runs", "inf"), ("--prior-runs", "-2")],
)
def test_a_negative_or_non_finite_option_is_a_located_error(tmp_path, capsys, option, value):
    traces = _warehouse_traces(tmp_path, 1)
    code, _, err = run_cli(capsys, "costs", "learn", *traces, "--out", str(tmp_path / "x.state"), option, value)
    shown = f"{float(value):g}"
    assert code == 2 and err == f"peisplan: error: {option}:1:1: must be a finite number >= 0, got {shown}\n"


# 1e999: the reader refuses a float literal beyond the float range wherever it stands (issue 13), at the number
@pytest.mark.parametrize(
    "weight,message",
    [
        ("-1", "1: :failure must be at least 0, got -1"),
        ("1e999", "17: number 1e999 is out of range (not a finite float)"),
    ],
)
def test_a_negative_or_non_finite_failure_weight_in_a_domain_is_located(tmp_path, capsys, weight, message):
    dom = tmp_path / "w.dom"
    dom.write_text(open(os.path.join(WAREHOUSE, "warehouse.dom")).read() + f"\n(costs :failure {weight})\n")
    code, _, err = run_cli(
        capsys,
        "plan",
        "--domain",
        str(dom),
        "--state",
        os.path.join(WAREHOUSE, "warehouse.state"),
        "--goal",
        "(move rover shelf-a)",
    )
    line = len(dom.read_text().splitlines())
    assert code == 2 and err == f"peisplan: error: {dom}:{line}:{message}\n"


def test_traces_of_different_scenarios_combine_and_disagreements_are_warned(tmp_path):
    a = write_trace(
        str(tmp_path / "a.mcap"), [("dev", "f1", "cam", 0.1, 5.0, 10)], seed=1, scenario="one", costs={"dev/f1": 2}
    )
    b = write_trace(
        str(tmp_path / "b.mcap"),
        [("dev", "f1", "cam", 0.1, 5.0, 10), ("dev", "f2", "arm-t", 0, 2.0, 3)],
        seed=2,
        scenario="two",
        costs={"dev/f1": 3, "dev/f2": 1},
        weight=40,
    )
    parts, _ = read_traces([a, b])
    learning = learn_costs(parts)
    by_key = {item.stats.key: item for item in learning.learned}
    f1 = by_key[("dev", "f1")]
    assert f1.stats.runs == 20 and f1.stats.traces == 2 and f1.stats.base == 3 and f1.stats.weight == 40
    assert learning.scenarios == {"one": 1, "two": 1} and learning.traces == 2
    assert sorted(learning.warnings) == [
        f"dev f1: base cost 2 in {a} but 3 in {b}; using 3",
        f"dev f1: failure weight 10 in {a} but 40 in {b}; using 40",
    ]


# --------------------------------------------------------------------------- execute --costs / --learn


def test_execute_learn_adds_each_run_and_costs_override_what_the_devices_announce(tmp_path, capsys):
    scenario = os.path.join(WAREHOUSE, "flaky-ceiling.toml")
    learned = tmp_path / "learned.state"
    for seed in (1, 2):
        code, _, err = run_cli(
            capsys,
            "execute",
            scenario,
            "--seed",
            str(seed),
            "--trace",
            str(tmp_path / f"{seed}.mcap"),
            "--learn",
            str(learned),
        )
        assert code == 0 and f"from {seed} trace(s); updated {learned}" in err
    data = read_cost_file(str(learned))
    assert data.traces == 2 and data.scenarios == {"warehouse-flaky-ceiling": 2}
    separately = tmp_path / "separately.state"
    run_cli(capsys, "costs", "learn", str(tmp_path / "1.mcap"), str(tmp_path / "2.mcap"), "--out", str(separately))
    assert separately.read_text() == learned.read_text()  # one run at a time, or both at once
    # with the learned costs: the acquired state carries them, the trace says which were used
    code, _, err = run_cli(
        capsys, "execute", scenario, "--seed", "3", "--trace", str(tmp_path / "3.mcap"), "--costs", str(learned)
    )
    assert code == 0
    [first, *_] = read_trace(str(tmp_path / "3.mcap")).events_of("state_acquired")
    t1 = next(f for f in data.facts if f.key[1:3] == ("ceiling", "t1")).key[3]
    assert first.get("costs")["ceiling/t1"] == 2 and first.get("learned")["ceiling/t1"] == t1
    bad = tmp_path / "bad.state"
    bad.write_text("(state (cost ghost g1 1))\n")
    code, _, err = run_cli(capsys, "execute", scenario, "--trace", str(tmp_path / "4.mcap"), "--costs", str(bad))
    assert code == 0 and err.startswith(f"peisplan: warning: {bad}:1:8: no instance ghost g1 here")


# --------------------------------------------------------------------------- the benchmark


def test_the_learning_bench_is_reproducible_with_its_seeds():
    from peisplan.learn.bench import bench_learning

    lines = []
    a = bench_learning(episodes=3, scenarios=["warehouse-flaky-ceiling"], progress=lines.append)
    b = bench_learning(episodes=3, scenarios=["warehouse-flaky-ceiling"], progress=lambda _line: None)
    assert a == b
    [entry] = a["scenarios"]
    assert list(entry) == ["name", "runs", "before", "after"] and entry["runs"] == 3
    for phase in ("before", "after"):
        assert list(entry[phase]) == ["reconfigurations_per_run", "failures_per_run", "makespan", "success_rate"]
    assert entry["before"]["reconfigurations_per_run"] > 0
    assert len(lines) == 3 + 1 + 3 and "seed 1001" in lines[4]
    assert_matches(a, "bench-learning.json")


def test_bench_learning_refuses_options_of_other_benchmarks(capsys):
    code, _, err = run_cli(capsys, "bench", "learning", "--repeat", "3")
    assert code == 2 and err == "peisplan: error: --repeat does not apply to bench learning\n"
    code, _, err = run_cli(capsys, "bench", "startup", "--episodes", "3")
    assert code == 2 and err == "peisplan: error: --episodes does not apply to bench startup\n"


@pytest.mark.slow
def test_the_learning_bench_writes_its_json_and_chart(tmp_path, capsys):
    out = tmp_path / "bench.json"
    code, _, err = run_cli(capsys, "bench", "learning", "--episodes", "1", "--out", str(out))
    result = json.loads(out.read_text())
    assert code == 0 and [s["name"] for s in result["scenarios"]] == ["exp5-flaky-tracker", "warehouse-flaky-ceiling"]
    assert (tmp_path / "bench.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert f"wrote {tmp_path / 'bench.png'}" in err


def test_plan_with_a_costs_file_imports_neither_the_learner_nor_the_trace_reader(tmp_path):
    from test_architecture import _heavy, loaded_by

    costs = tmp_path / "c.state"
    costs.write_text("(state (cost ceiling t1 30))\n")
    code, modules = loaded_by("plan", os.path.join(WAREHOUSE, "warehouse.toml"), "--costs", str(costs))
    assert code == 0 and "peisplan.lang.costs" in modules
    assert _heavy(modules) == []  # no adapter (peisplan.learn among them), no mcap
