"""Issue 20's households: Experiment 7's fetch task over 9, 17, 33 and 65 rooms (rooms chained behind the
bedroom) plans with the defaults — no bound on plan length — and the plan is a shortest one: as long as
a breadth-first search over the actions finds, and as the count of the chain says."""

import json
import os
from collections import deque

import pytest
from conftest import ROOT, run_cli

from peisplan.cli.bench.households import (
    household_state,
    household_task,
    load_household,
    room_names,
    shortest_plan_length,
    write_household,
)
from peisplan.lang.formulas import holds
from peisplan.lang.scenario import load_scenario
from peisplan.planning.actions import Successors, advance, state_key
from peisplan.planning.config_plans import plan_task


def breadth_first_length(domain, state, task):
    """The fewest actions that make the task true (configurations left aside), by breadth-first search."""
    successors = Successors(domain, state)
    seen, queue = {state_key(state)}, deque([(state, 0)])
    while queue:
        s, depth = queue.popleft()
        if holds(task, {}, s):
            return depth
        key = state_key(s)
        for a in successors(domain, s, key):
            t = advance(s, a.effects)
            t_key = state_key(t)
            if t_key not in seen:
                seen.add(t_key)
                queue.append((t, depth + 1))
    return None


def test_three_rooms_is_experiment_7():
    sc = load_scenario(os.path.join(ROOT, "scenarios", "exp7-fetch-book.toml"))
    _, state, _ = load_household(3)
    assert sorted(map(str, state.facts)) == sorted(map(str, sc.state.facts))
    assert household_task() == "(have-object alex book1)"


def test_the_generator_takes_rooms_robots_and_books():
    text = household_state(5, robots=3, objects=2)
    assert "(conn bedroom room4) (conn room4 bedroom)" in text and "(conn room4 room5)" in text
    assert "(place bed room5)" in text and "(in alex = room5)" in text
    assert "(funct robot3 laser id42-3) (cost robot3 id42-3 100 off)" in text and "(object book2)" in text
    assert household_task(2) == "(and (have-object alex book1) (have-object alex book2))"
    assert room_names(4) == ["kitchen", "living-room", "bedroom", "room4"]
    assert shortest_plan_length(9) == 15 and shortest_plan_length(3, objects=2) == 12
    for bad in ({"rooms": 2}, {"robots": 0}, {"objects": True}):
        with pytest.raises(ValueError):
            household_state(**bad)


@pytest.mark.parametrize("rooms", [9, 17, 33, 65])  # 65 rooms: a 71-action plan, about 3 s
def test_a_household_plans_with_the_defaults_and_the_plan_is_shortest(capsys, tmp_path, rooms):
    path = write_household(str(tmp_path), rooms)
    code, out, err = run_cli(capsys, "plan", path)
    assert code == 0, err
    d = json.loads(out)
    assert d["status"] == "optimal"
    domain, state, task = load_household(rooms)
    assert len(d["actions"]) == shortest_plan_length(rooms) == breadth_first_length(domain, state, task)
    assert d["actions"][-3:] == [
        f"(goto astrid {room_names(rooms)[-1]})",
        "(goto-position astrid bed)",
        "(deliver astrid book1)",
    ]
    assert all(s["configuration"] is not None for s in d["steps"])


def test_more_books_and_robots_plan_shortest_too():
    for rooms, robots, books in ((3, 1, 2), (3, 2, 1)):
        domain, state, task = load_household(rooms, robots, books)
        result = plan_task(domain, state, task, timeout=120)
        assert result.ok and len(result.steps) == shortest_plan_length(rooms, books) == breadth_first_length(
            domain, state, task
        )
