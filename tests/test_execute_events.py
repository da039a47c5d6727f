"""Scenario events: when they fire, what they do to the world and to the acquired state."""

import os

import pytest
from test_execute_cli import copy_scenario

from peisplan.errors import InputError
from peisplan.execute.events import EventQueue, parse_events
from peisplan.execute.run import execute
from peisplan.execute.scenario import load_execution
from peisplan.execute.session import Session

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def parsed(toml_events, domain):
    import tomllib

    text = "name = 'x'\n" + toml_events
    return parse_events(tomllib.loads(text)["events"], "s.toml", text, domain)


@pytest.fixture(scope="module")
def domain():
    return load_execution(os.path.join(ROOT, "scenarios", "exp3-smell-fridge.toml")).scenario.domain


def test_events_fire_once_at_their_time_or_after_their_condition(domain):
    events = parsed(
        """
[[events]]
kind = "light-off"
lamp = "lamp"
at = 2.0
[[events]]
label = "later"
kind = "light-on"
lamp = "lamp"
when = { done = "(goto pippi kitchen)" }
delay = 1.5
[[events]]
kind = "block-door"
door = "door1"
at = 2.0
""",
        domain,
    )
    assert [e.label for e in events] == ["light-off", "later", "block-door"]
    q = EventQueue(events)
    assert q.due(1.9) == [] and q.next_time() == 2.0
    assert [e.index for e in q.due(2.0)] == [0, 2]  # same time: file order
    assert q.next_time() is None and q.due(100.0) == []
    q.notice("done", "(goto pippi kitchen)", 10.0)
    q.notice("done", "(goto pippi kitchen)", 20.0)  # the first occurrence counts
    assert q.due(11.4) == [] and [e.label for e in q.due(11.5)] == ["later"]


@pytest.mark.parametrize(
    "body,message,line",
    [
        ('kind = "fail"\ndevice = "tracker"\nat = 1', "a 'fail' event needs 'id'", 2),
        ('kind = "fail"\ndevice = "tracker"\nid = "id32"', "give exactly one of 'at'", 2),
        ('kind = "light-off"\nlamp = "lamp"\nat = -1', "'at' must be a number of seconds >= 0", 5),
        ('kind = "goal"\ngoal = "(fly pippi)"\nat = 0', "goal (fly pippi) names no method or functionality", 4),
        ('kind = "task"\ntask = "(and (x)"\nat = 0', "", 4),
        (
            'kind = "place-robot"\nrobot = "pippi"\npose = [1, 2]\nat = 0',
            "'pose' must be [x, y, heading in degrees]",
            5,
        ),
        ('kind = "light-off"\nlamp = "lamp"\nwhen = { finished = "(goto pippi kitchen)" }', "'when' must be one of", 5),
        ('kind = "light-off"\nlamp = "lamp"\nat = 0\ncolour = "red"', "unknown key 'colour'", 6),
    ],
)
def test_bad_events_are_located(domain, body, message, line):
    with pytest.raises(InputError) as info:
        parsed("[[events]]\n" + body + "\n", domain)
    assert message in info.value.message
    assert info.value.pos.file == "s.toml" and info.value.pos.line == line


def test_world_changes_show_in_the_acquired_state():
    s = Session(load_execution(os.path.join(ROOT, "scenarios", "exp3-smell-fridge.toml")))
    try:
        events = {
            e.kind: e
            for e in parsed(
                """
[[events]]
kind = "light-off"
lamp = "lamp"
at = 0
[[events]]
kind = "block-door"
door = "door1"
at = 0
[[events]]
kind = "remove-robot"
robot = "astrid"
at = 0
[[events]]
kind = "place-robot"
robot = "pippi"
pose = [4.8, 1.5, 90.0]
at = 0
[[events]]
kind = "fail"
device = "fridge"
id = "id22"
at = 0
""",
                s.execution.scenario.domain,
            )
        }
        before = {str(f) for f in s.acquire(record=False).facts}
        assert {"(light kitchen)", "(conn kitchen living-room)", "(funct astrid camera id41)"} <= before
        for e in events.values():
            s.apply(e)
        after = {str(f) for f in s.acquire(record=False).facts}
        assert "(light kitchen)" not in after
        assert "(blocked door1)" in after and "(conn kitchen living-room)" not in after
        assert not any(f.startswith("(funct astrid") or f.startswith("(in astrid") for f in after)
        assert "(in pippi = bedroom)" in after
        assert "(failed fridge id22)" in after
        kinds = [e["kind"] for e in s.recorder.events if e["type"] == "scenario_event"]
        assert kinds == ["light-off", "block-door", "remove-robot", "place-robot", "fail"]
    finally:
        s.close()


def test_running_out_of_simulated_time_fails_the_task(tmp_path):
    path = copy_scenario("exp3-smell-fridge", tmp_path, replace=[("max_time = 400", "max_time = 8")])
    r = execute(load_execution(path))
    assert r["outcome"] == "failure" and "max_time = 8" in r["reason"]
    assert r["actions"][0]["status"] == "failed" and r["makespan"] == 8.0
