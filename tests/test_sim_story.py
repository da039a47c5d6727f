"""Experiment 8 driven on the world: it completes and is reproducible (its speed is `peisplan bench execute`)."""

import pytest

from peisplan.sim.story import run_get_milk


def test_get_milk_story_completes_with_the_milk_delivered():
    result = run_get_milk(step=0.1, seed=0, sensor_hz=5.0)
    assert result["ok"]
    assert 150.0 < result["sim_time"] < 300.0
    assert "(have-object alex milk)" in result["facts"] and "(open fridge)" not in result["facts"]
    assert "(in astrid = living-room)" in result["facts"]


@pytest.mark.slow
def test_get_milk_story_is_deterministic_per_seed_and_step():
    a, b = run_get_milk(step=0.1, seed=4), run_get_milk(step=0.1, seed=4)
    assert (a["trajectory_digest"], a["phases"], a["facts"]) == (b["trajectory_digest"], b["phases"], b["facts"])
    c = run_get_milk(step=0.05, seed=4)
    assert c["ok"] and c["trajectory_digest"] != a["trajectory_digest"]
