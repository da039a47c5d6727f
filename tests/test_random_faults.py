"""Random faults in both worlds, drawn from the run's seed: per functionality type and per instance in
the symbolic world, per device or robot functionality in the pybullet world. Same seed, same
failures, same trace bytes; each failure's reason says "random failure"; bad values are located."""

import dataclasses
import os

import pytest
from conftest import ROOT
from test_worlds import RELAY_STATE, SYMBOLIC, scenario

from peisplan.errors import InputError
from peisplan.execute.run import execute
from peisplan.execute.scenario import load_execution
from peisplan.trace import read_trace


def _failures(result) -> list:
    return [(e["device"], e["id"], e["reason"]) for e in result["events"] if e["type"] == "functionality_failed"]


def test_a_per_instance_fail_rate_fails_that_instance_only_and_repeats_with_the_seed(tmp_path):
    path = scenario(
        tmp_path,
        SYMBOLIC + "[world.functionalities.walk]\nduration = 4\n[world.instances.post1.b1]\nfail_rate = 3.0\n",
        state=RELAY_STATE.replace("(cost post2 b2 3)", "(cost post2 b2 1)"),
    )
    x = load_execution(path)
    assert x.world["instances"] == {"post1": {"b1": {"fail_rate": 3.0}}}
    runs = {seed: execute(x, seed=seed, trace=str(tmp_path / f"{seed}.mcap")) for seed in (1, 2)}
    again = execute(x, seed=1, trace=str(tmp_path / "again.mcap"))
    assert (tmp_path / "1.mcap").read_bytes() == (tmp_path / "again.mcap").read_bytes()
    assert again["events"] == runs[1]["events"] != runs[2]["events"]
    for r in runs.values():
        failed = _failures(r)
        assert failed and {(d, i) for d, i, _ in failed} == {("post1", "b1")}
        assert all("random failure" in why and why.startswith("failed by itself after") for *_, why in failed)
        assert r["outcome"] == "success"


def test_an_instance_fail_rate_overrides_its_types_and_zero_switches_it_off(tmp_path):
    path = scenario(
        tmp_path,
        SYMBOLIC + "[world.functionalities.beacon]\nfail_rate = 5.0\n"
        "[world.functionalities.walk]\nduration = 3\n"
        "[world.instances.post1.b1]\nfail_rate = 0\n[world.instances.post2.b2]\nfail_rate = 0\n",
    )
    assert not _failures(execute(load_execution(path), seed=3))


@pytest.mark.parametrize(
    "body,key,message",
    [
        ("[world.instances.post9.b1]\nfail_rate = 1\n", "[world.instances.post9.b1]", "no device named 'post9'"),
        (
            "[world.instances.post1.b7]\nfail_rate = 1\n",
            "[world.instances.post1.b7]",
            "post1 has no functionality instance 'b7'",
        ),
        ("[world.instances.post1.b1]\nfail_rate = -1\n", "fail_rate = -1", "must not be negative"),
        ("[world.instances.post1.b1]\nfail_rate = inf\n", "fail_rate = inf", "must be a finite number"),
        ("[world.instances.post1.b1]\nrate = 2\n", "rate = 2", "the rate is per type"),
        ("[world.instances.post1]\nb1 = 3\n", "b1 = 3", "must be a table with duration, fail_rate"),
    ],
)
def test_bad_instance_parameters_are_located(tmp_path, body, key, message):
    path = scenario(tmp_path, SYMBOLIC + body)
    with pytest.raises(InputError) as exc:
        load_execution(path)
    text = open(path).read().splitlines()
    line = next(i for i, t in enumerate(text, start=1) if t.startswith(key))
    assert exc.value.pos.line == line and message in exc.value.message


def test_a_pybullet_functionality_with_a_fail_rate_fails_at_random_and_the_trace_repeats(tmp_path):
    x = dataclasses.replace(load_execution(os.path.join(ROOT, "scenarios", "exp5-flaky-tracker.toml")), step=0.2)
    assert x.world["devices"]["tracker"]["functionalities"]["id32"]["fail_rate"] == 0.05
    assert x.world["devices"]["tracker"]["functionalities"]["id31"]["fail_rate"] == 0.0
    a = execute(x, seed=1, trace=str(tmp_path / "a.mcap"))
    b = execute(x, seed=1, trace=str(tmp_path / "b.mcap"))
    assert (tmp_path / "a.mcap").read_bytes() == (tmp_path / "b.mcap").read_bytes()
    [(device, fid, why)] = _failures(a)
    assert (device, fid) == ("tracker", "id32") and "random failure (fail_rate 0.05/s)" in why
    assert a["outcome"] == b["outcome"] == "success"
    [rec] = a["reconfigurations"]
    assert rec["replaced"] == ["tracker/id31", "tracker/id32"] and rec["by"] == ["astrid/id41", "astrid/id45"]
    trace = read_trace(str(tmp_path / "a.mcap"))
    assert trace.metadata["failure_weight"] == 1000  # exp5-flaky-tracker.dom: (costs :failure 1000)
    assert [s.status for s in trace.activities if s.id == "id32"] == ["started", "failed"]


def test_a_bad_pybullet_fail_rate_is_located(tmp_path):
    source = open(os.path.join(ROOT, "scenarios", "exp5-flaky-tracker.toml")).read()
    path = tmp_path / "bad.toml"
    path.write_text(
        source.replace("fail_rate = 0.05", "fail_rate = -0.5")
        .replace('"../domains/', f'"{ROOT}/domains/')
        .replace('"exp', f'"{ROOT}/scenarios/exp')
        .replace('"peis-home-static', f'"{ROOT}/scenarios/peis-home-static')
    )
    with pytest.raises(InputError) as exc:
        load_execution(str(path))
    line = next(i for i, t in enumerate(path.read_text().splitlines(), start=1) if t.startswith("fail_rate"))
    assert exc.value.pos.line == line and "fail_rate: must be >= 0.0, got -0.5" in exc.value.message
