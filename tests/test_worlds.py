"""World kinds (peisplan.worlds): the registry, the symbolic world — its spec, generic implementation,
clock, failures and events — the set/unset events in the pybullet world, and every bad input,
located at its key."""

import os
import re
import textwrap

import pytest
from conftest import ROOT

from peisplan import worlds
from peisplan.errors import InputError, PeisplanError
from peisplan.execute.process import TopLevel
from peisplan.execute.run import execute
from peisplan.execute.runtime import REGISTRY, Functionality
from peisplan.execute.scenario import load_execution
from peisplan.execute.session import Session
from peisplan.lang.terms import term_str
from peisplan.planning.config_planner import plan_configurations
from peisplan.worlds.symbolic.generic import Generic

WAREHOUSE = os.path.join(ROOT, "examples", "warehouse")

# A producer feeding a terminating consumer on another device; two producers to choose from.
RELAY_DOM = """
(functionality :name (beacon ?d ?id ?r) :output (((signal ?r) pulse)) :precond ((near ?d ?r)) :cost 1)
(functionality :name (walk ?r ?id ?to) :input (((signal ?r) pulse)) :postcond ((at ?r = ?to)) :term t :cost 1
  :duration 2.5)
(method :name (go ?r ?to)
  :precond (((?w) (funct ?r walk ?w)) ((?d ?b) (funct ?d beacon ?b)))
  :channels ((?s ?g ((signal ?r) pulse)))
  :body ((?s (beacon ?d ?b ?r)) (?g (walk ?r ?w ?to))))
(action :name (goto ?r ?to) :precond (((?r) (robot ?r)) ((?to) (spot ?to)) (not (at ?r = ?to)))
  :results ((at ?r = ?to)) :execute (go ?r ?to) :duration 3)
"""
RELAY_STATE = """
(state (robot walker) (robot helper) (peis post1) (peis post2) (spot hall) (spot yard)
       (near post1 walker) (near post2 walker) (near helper walker) (at walker = hall)
       (funct walker walk w1) (funct post1 beacon b1) (funct post2 beacon b2) (funct helper beacon b3)
       (cost post2 b2 3) (cost helper b3 5 off))
"""


def scenario(tmp_path, body: str, name: str = "relay.toml", domain: str = RELAY_DOM, state: str = RELAY_STATE):
    (tmp_path / "relay.dom").write_text(domain, encoding="utf-8")
    (tmp_path / "relay.state").write_text(state, encoding="utf-8")
    path = tmp_path / name
    path.write_text('domain = "relay.dom"\nstate = "relay.state"\n' + textwrap.dedent(body), encoding="utf-8")
    return str(path)


SYMBOLIC = """
task = "(at walker = yard)"
[world]
kind = "symbolic"
"""


# --------------------------------------------------------------------------- the registry


def test_the_registry_lists_the_kinds_and_refuses_unknown_and_duplicate_ones(monkeypatch):
    assert worlds.names()[:1] == ["pybullet"] and "symbolic" in worlds.names()
    with pytest.raises(PeisplanError, match=r"unknown world kind 'ros3' \(known: pybullet, .*symbolic"):
        worlds.get("ros3")
    monkeypatch.setattr(worlds, "_added", {})
    with pytest.raises(PeisplanError, match="registered already"):
        worlds.register(type(worlds.get("symbolic"))())
    with pytest.raises(TypeError):
        worlds.register("symbolic")

    class Mine(type(worlds.get("symbolic"))):
        name = "mine"

    worlds.register(Mine())
    assert worlds.get("mine").name == "mine" and worlds.names()[0] == "pybullet"


def test_a_scenario_runs_in_the_apartment_unless_it_says_otherwise(tmp_path):
    exp3 = os.path.join(ROOT, "scenarios", "exp3-smell-fridge.toml")
    default = load_execution(exp3)
    assert default.world_kind == "pybullet" and default.kind.geometry
    text = open(exp3, encoding="utf-8").read().replace("[world]\n", '[world]\nkind = "pybullet"\n', 1)
    explicit = tmp_path / "exp3.toml"
    explicit.write_text(
        text.replace('"../domains/', f'"{ROOT}/domains/')
        .replace('"peis-home-static', f'"{ROOT}/scenarios/peis-home-static')
        .replace('"exp3-', f'"{ROOT}/scenarios/exp3-')
    )
    assert load_execution(str(explicit)).world == default.world


# --------------------------------------------------------------------------- the symbolic world


def test_the_spec_holds_the_devices_of_the_state_and_every_type_with_its_parameters(tmp_path):
    x = load_execution(scenario(tmp_path, SYMBOLIC + "[world.functionalities.beacon]\nrate = 4\nfail_rate = 0.5\n"))
    spec = x.world
    assert x.world_kind == "symbolic" and not x.kind.geometry and x.kind.discrete_event
    assert sorted(spec["robots"]) == ["helper", "walker"] and sorted(spec["devices"]) == ["post1", "post2"]
    assert spec["devices"]["post2"]["functionalities"]["b2"] == {
        "type": "beacon",
        "cost": 3,
        "active": True,
        "units": 1,
        "free": 1,
    }
    assert spec["robots"]["helper"]["functionalities"]["b3"]["active"] is False
    assert not [f for f in spec["facts"] if f.startswith(("(funct ", "(cost "))]
    assert spec["functionalities"] == {
        "beacon": {"rate": 4.0, "duration": None, "fail_rate": 0.5},
        "walk": {"rate": 10.0, "duration": 2.5, "fail_rate": 0.0},
    }


def test_execution_plans_what_plan_plans_from_the_state_files(tmp_path):
    x = load_execution(scenario(tmp_path, SYMBOLIC))
    session = Session(x)
    try:
        acquired = session.acquire(record=False)
    finally:
        session.close()
    goal = ("go", "walker", "yard")
    from_files = [
        term_str(f.name)
        for c in plan_configurations(x.scenario.domain, x.scenario.state, goal)
        for f in c.functionalities
    ]
    acquired_plans = [
        term_str(f.name) for c in plan_configurations(x.scenario.domain, acquired, goal) for f in c.functionalities
    ]
    assert acquired_plans == from_files
    assert [str(f) for f in acquired.facts][:3] == ["(robot walker)", "(robot helper)", "(peis post1)"]


def test_the_generic_implementation_samples_at_its_rate_and_is_done_after_its_duration(tmp_path):
    x = load_execution(scenario(tmp_path, SYMBOLIC + "[world.functionalities.beacon]\nrate = 4\n"))
    session = Session(x)
    try:
        state = session.acquire(record=False)
        [config] = plan_configurations(x.scenario.domain, state, ("go", "walker", "yard"), top=1)
        samples = []
        session.fabric.subscribe("peis/post1/beacon/b1/out/**", lambda _key, message: samples.append(message))
        session.deployment.apply(config.functionalities, config.channels, lambda f: (), state)
        [signal] = session.run()
        assert (signal.name, signal.status, signal.reason) == ("(walk walker w1 yard)", "done", "done after 2.5 s")
        assert session.time == 2.5  # exactly: the clock jumps to the instance's alarm
        assert len(samples) == 10 and samples[0]["value"] == {"seq": 1}
        assert [m["t"] for m in samples[:3]] == [0.05, 0.3, 0.55]
    finally:
        session.close()


def test_durations_come_from_the_world_then_the_functionality_then_the_action(tmp_path):
    def makespan(extra="", domain=RELAY_DOM):
        return execute(load_execution(scenario(tmp_path, SYMBOLIC + extra, domain=domain)))["makespan"]

    assert makespan() == 2.5  # walk's :duration
    assert makespan("[world.functionalities.walk]\nduration = 7\n") == 7.0  # the world's
    assert makespan(domain=RELAY_DOM.replace(":duration 2.5", "")) == 3.0  # the action's
    no_durations = RELAY_DOM.replace(":duration 2.5", "").replace(":duration 3", "")
    assert makespan(domain=no_durations) == 1.0  # 1 s


def test_failures_drawn_from_the_seed_are_reconfigured_and_repeat_with_the_seed(tmp_path):
    path = scenario(
        tmp_path,
        SYMBOLIC + "[world.functionalities.beacon]\nfail_rate = 2.0\n[world.functionalities.walk]\nduration = 2\n",
    )
    runs = {seed: execute(load_execution(path), seed=seed) for seed in (1, 2)}
    again = execute(load_execution(path), seed=1)
    assert again["events"] == runs[1]["events"]
    assert runs[1]["events"] != runs[2]["events"]
    for r in runs.values():
        failed = [e for e in r["events"] if e["type"] == "functionality_failed"]
        assert failed and all(e["reason"].startswith("failed by itself after") for e in failed)
        assert r["reconfigurations"] and r["reconfigurations"][0]["replaced_detail"][0]["type"] == "beacon"


def test_removing_a_robot_takes_its_facts_and_fails_its_instances(tmp_path):
    path = scenario(
        tmp_path,
        SYMBOLIC
        + """
        [world.functionalities.walk]
        duration = 4
        [[events]]
        kind = "remove-robot"
        robot = "helper"
        at = 0.5
        [[events]]
        kind = "fail"
        device = "post1"
        id = "b1"
        at = 1
        """,
        state=RELAY_STATE.replace("(cost post2 b2 3)", "(cost post2 b2 30)"),
    )
    x = load_execution(path)
    session = Session(x)
    try:
        outcome = TopLevel(session).run()
        facts = [str(f) for f in session.acquire(record=False).facts]
    finally:
        session.close()
    assert outcome.outcome == "success"
    assert not [f for f in facts if "helper" in f]
    [rec] = outcome.reconfigurations  # b1 fails; the removed helper's b3 is not there
    assert rec["replaced"] == ["post1/b1"] and rec["by"] == ["post2/b2"]


def test_set_and_unset_change_the_facts_and_unset_warns_when_nothing_holds(tmp_path):
    path = scenario(
        tmp_path,
        SYMBOLIC.replace("(at walker = yard)", "(at walker = hall)")
        + """
        [[events]]
        kind = "set"
        fact = "(near post2 helper)"
        at = 0.2
        [[events]]
        kind = "unset"
        fact = "(near post1 walker)"
        at = 0.3
        [[events]]
        kind = "unset"
        fact = "(at walker = yard)"
        at = 0.4
        """,
    )
    session = Session(load_execution(path))
    logs = []
    session.recorder.log = lambda t, message, level="info": logs.append((t, message, level))
    try:
        session.run(idle=True)
        facts = [str(f) for f in session.acquire(record=False).facts]
    finally:
        session.close()
    assert "(near post2 helper)" in facts and "(near post1 walker)" not in facts and "(at walker = hall)" in facts
    assert (
        0.4,
        "scenario: unset: (at walker = yard) was not unset: its value is (at walker = hall)",
        "warning",
    ) in logs


def test_an_implementation_of_its_own_runs_instead_of_the_generic_one(tmp_path, monkeypatch):
    monkeypatch.setitem(REGISTRY, "beacon", type("AnyWorldBeacon", (Functionality,), {"step": lambda self: None}))
    monkeypatch.setitem(REGISTRY, "walk", type("ApartmentWalk", (Functionality,), {"worlds": ("pybullet",)}))
    x = load_execution(scenario(tmp_path, SYMBOLIC))
    assert x.kind.implementation(x.world, "beacon") is REGISTRY["beacon"]
    walk = x.kind.implementation(x.world, "walk")
    assert issubclass(walk, Generic) and walk is not REGISTRY["walk"]
    with pytest.raises(InputError, match=r"world.functionalities.beacon: beacon runs its own implementation"):
        load_execution(scenario(tmp_path, SYMBOLIC + "[world.functionalities.beacon]\nrate = 2\n"))


def test_a_goal_is_reconfigured_in_the_symbolic_world(tmp_path):
    path = scenario(
        tmp_path,
        """
        goal = "(go walker yard)"
        [world]
        kind = "symbolic"
        [[events]]
        kind = "fail"
        device = "post1"
        id = "b1"
        at = 1.0
        """,
    )
    r = execute(load_execution(path))
    assert r["outcome"] == "success" and r["makespan"] == 2.5
    [rec] = r["reconfigurations"]
    assert rec["replaced_detail"] == [{"device": "post1", "type": "beacon", "id": "b1"}]
    assert rec["by_detail"] == [{"device": "post2", "type": "beacon", "id": "b2"}]


# --------------------------------------------------------------------------- set and unset in the apartment


def test_set_and_unset_change_what_the_apartment_does_not_sense(tmp_path):
    exp3 = open(os.path.join(ROOT, "scenarios", "exp3-smell-fridge.toml"), encoding="utf-8").read()
    exp3 = exp3.replace('"../domains/', f'"{ROOT}/domains/').replace(
        '"peis-home-static', f'"{ROOT}/scenarios/peis-home-static'
    )
    exp3 = exp3.replace('"exp3-', f'"{ROOT}/scenarios/exp3-')
    smelled = '\n[[events]]\nkind = "KIND"\nfact = "(object-smelled fridge)"\nat = 0.1\n'

    def facts_after(text):
        path = tmp_path / "exp3.toml"
        path.write_text(text, encoding="utf-8")
        session = Session(load_execution(str(path)))
        try:
            before = [str(f) for f in session.acquire(record=False).facts]
            session.run(idle=True)
            return before, [str(f) for f in session.acquire(record=False).facts]
        finally:
            session.close()

    before, after = facts_after(exp3 + smelled.replace("KIND", "set"))
    assert "(object-smelled fridge)" not in before and "(object-smelled fridge)" in after
    static = exp3.replace('facts = ["(object fridge)"]', 'facts = ["(object fridge)", "(object-smelled fridge)"]')
    before, after = facts_after(static + smelled.replace("KIND", "unset"))  # a static fact, retracted
    assert "(object-smelled fridge)" in before and "(object-smelled fridge)" not in after
    refused = exp3 + smelled.replace("KIND", "unset").replace("(object-smelled fridge)", "(light kitchen)")
    (tmp_path / "lit.toml").write_text(refused, encoding="utf-8")
    line = refused.splitlines().index('fact = "(light kitchen)"') + 1
    with pytest.raises(
        InputError,
        match=rf"lit.toml:{line}:9: event 1: the pybullet world senses light facts "
        r"itself, a 'unset' event cannot change them: use a light-on or light-off",
    ):
        load_execution(str(tmp_path / "lit.toml"))


# --------------------------------------------------------------------------- bad input

SYM = '[world]\nkind = "symbolic"\n'
WALK = SYM + "[world.functionalities.walk]\n"
EVENT = SYM + "[[events]]\nat = 1\n"

# (scenario body, the line the error is at, its column, the message)
BAD = [
    ('[world]\nkind = "ros3"\n', 'kind = "ros3"', 1, r"unknown world kind 'ros3' \(known: pybullet, .*symbolic\)"),
    ("[world]\nkind = 3\n", "kind = 3", 1, "'world.kind' must be the name of a world kind"),
    (SYM + "rooms = {}\n", "rooms = {}", 1, "world.rooms: unknown key 'rooms' of a symbolic world"),
    (
        WALK + "rate = -1\n",
        "rate = -1",
        1,
        "world.functionalities.walk.rate: must be a positive number of samples per second, got -1",
    ),
    (WALK + "rate = 0\n", "rate = 0", 1, "world.functionalities.walk.rate: must be a positive number"),
    (
        WALK + "rate = inf\n",
        "rate = inf",
        1,
        "world.functionalities.walk.rate: must be a finite number of samples per second, got inf",
    ),
    (
        WALK + "duration = nan\n",
        "duration = nan",
        1,
        "world.functionalities.walk.duration: must be a finite number of seconds, got nan",
    ),
    (WALK + "duration = -2\n", "duration = -2", 1, "world.functionalities.walk.duration: must not be negative, got -2"),
    (
        WALK + "fail_rate = -0.5\n",
        "fail_rate = -0.5",
        1,
        "world.functionalities.walk.fail_rate: must not be negative, got -0.5",
    ),
    (
        WALK + "fail_rate = -inf\n",
        "fail_rate = -inf",
        1,
        "world.functionalities.walk.fail_rate: must be a finite number of failures per second, got -inf",
    ),
    (
        WALK + 'fail_rate = "often"\n',
        'fail_rate = "often"',
        1,
        "world.functionalities.walk.fail_rate: must be a number of failures per second, got 'often'",
    ),
    (
        WALK + "speed = 1\n",
        "speed = 1",
        1,
        r"world.functionalities.walk.speed: unknown key 'speed' \(known: rate, duration, fail_rate\)",
    ),
    (
        SYM + "[world.functionalities.run]\nrate = 1\n",
        "[world.functionalities.run]",
        1,
        r"world.functionalities.run: the domain has no functionality type 'run' \(its types: beacon, walk\)",
    ),
    (
        EVENT + 'kind = "fail"\ndevice = "post9"\nid = "b1"\n',
        'device = "post9"',
        1,
        r"event 1: the state has no device named 'post9' \(devices: helper, post1, post2, walker\)",
    ),
    (
        EVENT + 'kind = "fail"\ndevice = "post1"\nid = "b9"\n',
        'id = "b9"',
        1,
        r"event 1: post1 has no functionality instance 'b9' \(its instances: b1\)",
    ),
    (
        EVENT + 'kind = "remove-robot"\nrobot = "post1"\n',
        'robot = "post1"',
        1,
        r"event 1: the state has no robot named 'post1' \(robots: helper, walker\)",
    ),
    (
        EVENT + 'kind = "set"\nfact = "(nearby post1 walker)"\n',
        'fact = "(nearby post1 walker)"',
        9,
        r"event 1: \(nearby post1 walker\): no operator reads or writes nearby",
    ),
    (
        EVENT + 'kind = "set"\nfact = "(near post1)"\n',
        'fact = "(near post1)"',
        9,
        r"event 1: \(near post1\): near takes 2 argument\(s\) in the domain and the state, not 1",
    ),
    (
        EVENT + 'kind = "unset"\nfact = "(near post1 walkr)"\n',
        'fact = "(near post1 walkr)"',
        9,
        r"event 1: \(near post1 walkr\): walkr appears nowhere in the state, the domain or the world",
    ),
    (
        EVENT + 'kind = "set"\nfact = "(failed post1 b1)"\n',
        'fact = "(failed post1 b1)"',
        9,
        r"event 1: \(failed post1 b1\): failed facts are the devices' .*use a 'fail' event",
    ),
    (
        EVENT + 'kind = "set"\nfact = "(near ?d walker)"\n',
        'fact = "(near ?d walker)"',
        9,
        "a state fact must be ground",
    ),
    (EVENT + 'kind = "set"\nfact = 3\n', "fact = 3", 1, "event 1: 'fact' must be a string"),
    (
        EVENT + 'kind = "light-off"\nlamp = "lamp"\n',
        'kind = "light-off"',
        1,
        "event 1: a 'light-off' event needs the pybullet world; the symbolic world runs fail, goal, kill-agent, "
        "remove-robot, set, task, unset",
    ),
    (
        EVENT + 'kind = "place-robot"\nrobot = "walker"\npose = [0, 0, 0]\n',
        'kind = "place-robot"',
        1,
        "event 1: a 'place-robot' event needs the pybullet world",
    ),
]


@pytest.mark.parametrize("body, line, col, message", BAD, ids=[re.sub(r"\W+", "-", b[3])[:48] for b in BAD])
def test_bad_input_is_located_at_its_key(tmp_path, body, line, col, message):
    text = 'task = "(at walker = yard)"\n' + body
    path = scenario(tmp_path, text, name="bad.toml")
    where = open(path, encoding="utf-8").read().splitlines().index(line) + 1
    with pytest.raises(InputError) as refused:
        execute(load_execution(path))
    assert re.fullmatch(rf"{re.escape(str(tmp_path))}/bad\.toml:{where}:{col}: {message}.*", str(refused.value)), str(
        refused.value
    )


def test_bad_input_on_the_command_line_is_one_located_line_and_exit_2(tmp_path, capsys):
    from conftest import run_cli

    path = scenario(
        tmp_path,
        'task = "(at walker = yard)"\n[world]\nkind = "symbolic"\n[world.functionalities.walk]\nrate = -3\n',
        name="bad.toml",
    )
    code, out, err = run_cli(capsys, "execute", path, "--trace", str(tmp_path / "t.mcap"))
    assert code == 2 and out == ""
    assert (
        err == f"peisplan: error: {path}:7:1: world.functionalities.walk.rate: must be a positive number of "
        "samples per second, got -3\n"
    )
