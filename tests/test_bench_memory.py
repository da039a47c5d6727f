"""``peisplan bench memory`` (issue 13): bytes per fact of a large state and a plan's peak memory.

The figures themselves are the benchmark's business; here: that it measures what it says."""

from peisplan.cli.bench.memory import bench_memory, write_state
from peisplan.lang.files import load_state


def test_the_generated_state_has_the_facts_asked_for(tmp_path):
    path = str(tmp_path / "s.state")
    size = write_state(path, 1001)
    state = load_state(path)
    assert len(state.values) == 1001 and size > 1001 * 20
    assert {k[0] for k in state.values} == {"at", "connects", "visible", "weight"}


def test_bench_memory_reports_bytes_per_fact_and_the_plan_peak():
    # big enough (about 5 MB) that the resident-set growth it measures is not lost in page-sized noise
    result = bench_memory(facts=20000)
    state, plan = result["state"], result["plan"]
    assert result["benchmark"] == "memory" and state["facts"] == 20000
    assert state["bytes_held"] >= 0 and state["peak_bytes"] > 0
    assert state["bytes_per_fact"] == round(state["bytes_held"] / 20000, 1)
    assert state["target_bytes_per_fact"] == 300 and isinstance(state["meets_target"], bool)
    assert plan["peak_bytes"] > 0 and plan["click_peak_bytes"] > 0
    assert plan["peak_bytes_over_click"] == plan["peak_bytes"] - plan["click_peak_bytes"]
