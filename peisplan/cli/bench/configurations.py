"""``peisplan bench``: timings of the planners, median of repeated in-process runs (JSON).

Targets (core issue): the Section 4.7 example under 2 ms; the optimal
configuration in a synthetic ecology of 64 robots under 1 s.
"""

from __future__ import annotations

import os
import statistics
import time

from ...lang.files import load_domain
from ...lang.parser import parse_state
from ...lang.scenario import load_scenario
from ...planning.config_planner import SearchStats, plan_configurations
from . import ROOT

SEC47 = os.path.join(ROOT, "scenarios", "sec4.7-cross-door.toml")
CROSS_DOOR = os.path.join(ROOT, "domains", "cross-door.dom")


def time_planning(domain, state, goal, *, repeat: int, top=1) -> dict:
    """Median wall time of ``repeat`` planning runs, with the search statistics of one run."""
    times = []
    for _ in range(repeat):
        stats = SearchStats()
        start = time.perf_counter()
        configs = plan_configurations(domain, state, goal, top=top, stats=stats)
        times.append(time.perf_counter() - start)
    return {
        "seconds_median": statistics.median(times),
        "seconds_min": min(times),
        "repeat": repeat,
        "nodes_expanded": stats.expanded,
        "nodes_generated": stats.generated,
        "configurations_found": len(configs),
        "optimal_cost": configs[0].cost if configs else None,
    }


def ecology_state(n: int) -> str:
    """A cross-door state with ``n`` robots, each carrying every cross-door functionality.

    Robot r1 must cross door1 but cannot see it; every other robot sees the door
    and r1, so each is a candidate helper (the search has n-1 equal choices).
    """
    types = [
        "camera",
        "compass",
        "measure-door",
        "measure-robot-pos",
        "measure-robot-orient-compass",
        "measure-bearing",
        "measure-robot-orient-camera",
        "transform-info",
        "cross-door",
    ]
    facts = [
        "(door door1)",
        "(room room1)",
        "(room room2)",
        "(connects door1 room1 room2)",
        "(open door1)",
        "(light room1)",
    ]
    for i in range(1, n + 1):
        r = f"r{i}"
        facts += [f"(robot {r})", f"(in {r} = room1)"]
        for k, t in enumerate(types):
            facts.append(f"(funct {r} {t} {t[:2]}{k})")
            facts.append(f"(cost {r} {t[:2]}{k} {1 + k % 3} on)")
        if i > 1:
            facts += [f"(visible {r} door1)", f"(visible {r} r1)", f"(visible r1 {r})"]
    return "(state " + " ".join(facts) + ")"


def bench_configurations(
    sizes=(2, 4, 8, 16, 32, 64),
    repeat: int = 21,
    domain_path: str = CROSS_DOOR,
    scenario_path: str = SEC47,
    progress=None,
) -> dict:
    """The Section 4.7 example and the synthetic ecologies, with the targets they are measured against;
    ``progress(done, total, case)`` is told before each case."""
    from ...lang.parser import parse_term

    tell = progress or (lambda done, total, item: None)
    sc = load_scenario(scenario_path)
    out = {"benchmark": "configurations", "cases": []}
    tell(0, 1 + len(sizes), "sec4.7-cross-door")
    sec = time_planning(sc.domain, sc.state, sc.goal, repeat=repeat)
    out["cases"].append(
        {"case": "sec4.7-cross-door", "target_seconds": 0.002, **sec, "meets_target": sec["seconds_median"] < 0.002}
    )
    domain = load_domain(domain_path)
    goal = parse_term("(do-cross-door r1 door1)")
    for i, n in enumerate(sizes, 1):
        tell(i, 1 + len(sizes), f"ecology-{n}")
        state = parse_state(ecology_state(n))
        res = time_planning(domain, state, goal, repeat=max(3, repeat // 4) if n > 16 else repeat)
        case = {"case": f"ecology-{n}", "robots": n, **res}
        if n == 64:
            case["target_seconds"] = 1.0
            case["meets_target"] = res["seconds_median"] < 1.0
        out["cases"].append(case)
    tell(1 + len(sizes), 1 + len(sizes), None)
    return out
