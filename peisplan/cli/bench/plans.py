"""``peisplan bench table-5.1``: loosely coupled vs fully integrated planning (Table 5.1).

For Experiments 3, 4, 7, 8 (their scenario files) and 7' — Experiment 7 with more alternatives per
action: two more ceiling trackers (one also covering the bedroom) and a second camera, odometer
and object-tracker on Astrid — both couplings plan the task in-process, side by side in one run.
Reported per case: the median time over repeated runs, the configurations generated, the action
plans tried, and the ratios integrated / loose.

As in the thesis both couplings generate every admissible configuration of each action they
consider (``r = all``; Table 5.1's loose counts, e.g. 6 for Experiment 3's four actions, are all
configurations of the plan's actions). Both use the same action planner. ``planners`` has one table
per heuristic: ``hmax`` (peisplan's default) and ``blind`` (uniform-cost search, closer to PTLplan,
which searched without a heuristic). The heuristic matters for the ratio: the integrated coupling
generates configurations for every action of every state it expands, so its extra work is the
number of edges the search touches over the plan's length.
"""

from __future__ import annotations

import os
import statistics
import time

from ...lang.model import State
from ...lang.parser import parse_state
from ...planning.config_plans import plan_task
from . import ROOT

THESIS = {
    "3": {"loose": {"seconds": 0.3, "configurations": 6}, "integrated": {"seconds": 1.0, "configurations": 1021}},
    "4": {"loose": {"seconds": 0.06, "configurations": 5}, "integrated": {"seconds": 0.2, "configurations": 175}},
    "7": {"loose": {"seconds": 3.4, "configurations": 9}, "integrated": {"seconds": 14.0, "configurations": 14097}},
    "8": {"loose": {"seconds": 2.4, "configurations": 8}, "integrated": {"seconds": 9.1, "configurations": 8625}},
    "7'": {
        "loose": {"seconds": 4.5, "configurations": 467},
        "integrated": {"seconds": 686.8, "configurations": 414188},
    },
}

CASES = [
    ("3", "exp3-smell-fridge.toml"),
    ("4", "exp4-smell-fridge-astrid.toml"),
    ("7", "exp7-fetch-book.toml"),
    ("8", "exp8-get-milk.toml"),
    ("7'", "exp7-fetch-book.toml"),
]

# Experiment 7': more ways to perform each action.
MORE_ALTERNATIVES = """
(state
  (peis tracker2) (peis tracker3)
  (covers tracker2 living-room) (covers tracker2 kitchen) (covers tracker2 bedroom)
  (covers tracker3 living-room) (covers tracker3 kitchen)
  (funct tracker2 cameras id71) (cost tracker2 id71 25 on)
  (funct tracker2 tracking-system id72) (cost tracker2 id72 25 on)
  (funct tracker3 cameras id81) (cost tracker3 id81 30 on)
  (funct tracker3 tracking-system id82) (cost tracker3 id82 30 on)
  (funct astrid camera id56) (cost astrid id56 90 on)
  (funct astrid odometer id57) (cost astrid id57 12 on)
  (funct astrid object-tracker id58) (cost astrid id58 140 on))
"""


def _scenario_dir() -> str:
    return os.path.join(ROOT, "scenarios")


def _problem(case, path):
    from ...lang.scenario import load_scenario

    sc = load_scenario(path)
    state = sc.state
    if case == "7'":
        state = State(list(state.facts) + list(parse_state(MORE_ALTERNATIVES, "<7'>").facts))
    return sc.domain, state, sc.tasks[0]


def _run(domain, state, task, mode, heuristic, repeat, timeout):
    times, result = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = plan_task(
            domain, state, task, mode=mode, configs_per_action=None, heuristic=heuristic, timeout=timeout
        )
        times.append(time.perf_counter() - t0)
    return {
        "seconds": round(statistics.median(times), 5),
        "configurations": result.stats.configurations_generated,
        "action_plans": result.stats.action_plans,
        "states_expanded": result.stats.planner.get("expanded", 0),
        "actions": [str(a) for a in result.actions],
        "cost": result.cost,
        "ok": result.ok,
    }


def _ratio(a, b):
    return round(a / b, 1) if b else None


def bench_table_5_1(
    repeat: int = 5,
    *,
    heuristics=("hmax", "blind"),
    timeout: float = 600.0,
    integrated_repeat: int | None = None,
    progress=None,
) -> dict:
    """Table 5.1 side by side: loose vs integrated, per heuristic. ``repeat`` runs per loose case
    (median); the integrated coupling runs ``integrated_repeat`` times (default ``min(repeat, 3)``);
    ``progress(done, total, case)`` is told before each case."""
    integrated_repeat = integrated_repeat or min(repeat, 3)
    tell = progress or (lambda done, total, item: None)
    total = len(heuristics) * len(CASES)
    base = _scenario_dir()
    planners = {}
    for heuristic in heuristics:
        rows = []
        for case, name in CASES:
            tell(sum(len(r) for r in planners.values()) + len(rows), total, f"{case}, {heuristic}")
            path = os.path.join(base, name)
            row = {"experiment": case, "scenario": os.path.join("scenarios", name)}
            if not os.path.exists(path):
                row["missing"] = True
                rows.append(row)
                continue
            domain, state, task = _problem(case, path)
            loose = _run(domain, state, task, "loose", heuristic, repeat, timeout)
            integrated = _run(domain, state, task, "integrated", heuristic, integrated_repeat, timeout)
            row.update(
                {
                    "loose": loose,
                    "integrated": integrated,
                    "ratio": {
                        "seconds": _ratio(integrated["seconds"], loose["seconds"]),
                        "configurations": _ratio(integrated["configurations"], loose["configurations"]),
                    },
                    "same_cost": loose["cost"] == integrated["cost"],
                    "thesis": dict(
                        THESIS[case],
                        ratio={
                            "seconds": _ratio(THESIS[case]["integrated"]["seconds"], THESIS[case]["loose"]["seconds"]),
                            "configurations": _ratio(
                                THESIS[case]["integrated"]["configurations"], THESIS[case]["loose"]["configurations"]
                            ),
                        },
                    ),
                }
            )
            rows.append(row)
        planners[heuristic] = rows
    tell(total, total, None)
    return {
        "benchmark": "table-5.1",
        "configurations_per_action": "all",
        "repeat": repeat,
        "integrated_repeat": integrated_repeat,
        "planners": planners,
    }
