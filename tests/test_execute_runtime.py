"""The functionality runtime: one implementation per domain type, data flow, silence detection, deployment."""

import math
import os

import numpy as np
import pytest

import peisplan
from peisplan.execute.functionalities.localization import LikelihoodField, match, scan_points
from peisplan.execute.functionalities.poses import compose, inverse, relative
from peisplan.execute.implementations import missing_types, registry
from peisplan.execute.scenario import load_execution
from peisplan.execute.session import Session
from peisplan.lang.terms import term_str
from peisplan.sim import sensors

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DOMAINS = ["peis-home.dom", "cross-door.dom", "carry-bar.dom", "vacuum.dom"]


@pytest.mark.parametrize("domain", DOMAINS)
def test_every_functionality_type_of_the_bundled_domains_is_implemented(domain):
    d = peisplan.load_domain(os.path.join(ROOT, "domains", domain))
    assert d.functionalities and missing_types(d) == []
    assert all(registry()[name].__doc__ for name in d.functionalities)


def test_pose_algebra_round_trips():
    a, b = [1.0, 2.0, 0.7], [0.5, -0.3, -1.2]
    back = relative(a, compose(a, b))
    assert np.allclose(back, b)
    assert np.allclose(compose(a, inverse(a)), [0.0, 0.0, 0.0], atol=1e-12)


def session(name="exp3-smell-fridge"):
    return Session(load_execution(os.path.join(ROOT, "scenarios", name + ".toml")))


def test_scan_matching_finds_the_true_pose_from_a_wrong_guess():
    s = session("exp4-smell-fridge-astrid")
    try:
        truth = s.world.pose("astrid")
        field = LikelihoodField(s.world.spec, s.world.spec["robots"]["astrid"]["sensors"]["laser"]["height"])
        points = scan_points(sensors.laser(s.world, "astrid"))
        guess = [truth[0] + 0.3, truth[1] - 0.25, truth[2] + math.radians(8)]
        pose, _ = match(field, points, guess, span=0.6, turn=math.radians(12))
        assert math.hypot(pose[0] - truth[0], pose[1] - truth[1]) < 0.05
        assert abs(pose[2] - truth[2]) < math.radians(2)
    finally:
        s.close()


def goto_configuration(s):
    state = s.acquire(record=False)
    (config,) = peisplan.plan_configurations(
        s.execution.scenario.domain, state, peisplan.read_goal("(move-to-room pippi kitchen)"), top=1
    )
    return config, state


def test_data_flows_on_channels_and_a_silent_input_fails_its_consumer():
    s = session()
    try:
        config, state = goto_configuration(s)
        diff = s.deployment.apply(config.functionalities, config.channels, lambda f: ("goto",), state)
        assert len(diff.started) == 5 and len(s.fabric.channels()) == 5
        received = []
        s.fabric.subscribe("peis/pippi/tc/id13/in/pose,world,pippi:planar-pose-a", lambda k, v: received.append(v))
        start = s.world.pose("pippi")
        for _ in range(20):
            s.world.step()
            s.ctx.tick += 1
            s.deployment.tick()
        assert received and received[-1]["t"] > 1.0 and len(received[-1]["value"]) == 3
        assert math.hypot(*(np.subtract(s.world.pose("pippi")[:2], start[:2]))) > 0.05  # the wheels turned
        s.deployment.inject_failure("tracker", "id32", "test")
        signals = s.run()
        assert [(x.fid, x.status) for x in signals] == [("id32", "failed")]
        signals = s.run()
        assert [(x.fid, x.status) for x in signals] == [("id13", "failed")]
        assert signals[0].reason == "input (pose world pippi) stopped arriving (2 s)"
        assert s.time - received[-1]["t"] == pytest.approx(2.1, abs=0.11)
    finally:
        s.close()


def test_reconfiguring_keeps_the_instances_both_configurations_have():
    s = session("exp5-reconfigure")
    try:
        config, state = goto_configuration(s)
        s.deployment.apply(config.functionalities, config.channels, lambda f: ("goto",), state)
        s.failed[("tracker", "id32")] = "test"
        state = s.acquire(record=False)
        (other,) = peisplan.plan_configurations(
            s.execution.scenario.domain, state, peisplan.read_goal("(move-to-room pippi kitchen)"), top=1
        )
        diff = s.deployment.apply(other.functionalities, other.channels, lambda f: ("goto",), state)
        assert sorted(diff.stopped) == ["(cameras tracker id31)", "(tracking-system tracker id32 pippi)"]
        assert sorted(diff.started) == ["(camera astrid id41)", "(object-tracker astrid id45 pippi world)"]
        assert "(tc pippi id13 goto kitchen world pippi)" in diff.kept
        sources = {src for src, _ in s.fabric.channels()}
        assert "peis/astrid/object-tracker/id45/out/pose,world,pippi:planar-pose-a" in sources
        assert not any(src.startswith("peis/tracker/") for src in sources)
        assert term_str(other.functionalities[0].name).startswith("(")
    finally:
        s.close()


def test_devices_announce_their_instances_on_the_fabric():
    s = session("exp4-smell-fridge-astrid")
    try:
        keys = [k for k, _ in s.fabric.query("peis/*/*/*/info")]
        assert "peis/astrid/laser/id42/info" in keys and not any("/pippi/" in k for k in keys)
        info = dict(s.fabric.query("peis/astrid/laser/id42/info"))["peis/astrid/laser/id42/info"]
        assert (info["type"], info["cost"], info["active"]) == ("laser", 20, True)
        assert "peis/fridge/door/id21" in s.fabric.present("peis/fridge/**")
    finally:
        s.close()
