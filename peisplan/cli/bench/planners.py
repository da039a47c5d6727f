"""``peisplan bench planners``: the same tasks with every available action planner, in one run.

Tasks: every bundled scenario with a task (``scenarios/*.toml``) and the PDDL logistics task
(``tests/data/logistics``). Planners: ``builtin`` and every installed unified-planning one-shot
engine (``up:…``), each inside the loosely coupled loop of Figure 5.2 (``plan --task``). Reported
per task and planner: the median seconds of the whole ``plan_task`` (for an engine also the seconds
inside its processes), the states it expanded (an engine's own count, where its log gives one),
the action plans the loop tried, the plan's cost and actions, the status, whether the plan is
valid — replayed in peisplan's semantics (:func:`peisplan.interop.plans.replay`) with a
configuration for every step — and whether it is the built-in planner's; with ratios of seconds
and expansions to ``builtin``. An engine is a process per call, so it runs ``min(repeat, 3)`` times.
An engine that cannot read a task (e.g. pyperplan and negative preconditions, once compiled away
too large) is reported with its error. Progress goes to stderr once the run has taken 2 s.
"""
from __future__ import annotations

import glob
import os
import statistics
import sys
import time

from ...errors import PeisplanError
from . import ROOT

TIMEOUT = 120.0


def _tasks() -> list:
    paths = sorted(glob.glob(os.path.join(ROOT, "scenarios", "*.toml")))
    logistics = os.path.join(ROOT, "tests", "data", "logistics", "logistics.toml")
    return paths + ([logistics] if os.path.exists(logistics) else [])


def _run(sc, factory, repeat: int) -> dict:
    from ...interop.plans import replay
    from ...planning.config_plans import plan_task

    times, result = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = plan_task(sc.domain, sc.state, sc.tasks[0], action_planner=factory, timeout=TIMEOUT)
        times.append(time.perf_counter() - t0)
    valid = False
    if result.ok:
        check = replay(sc.domain, sc.state, sc.tasks[0], [(a.op, a.binding()) for a in result.actions])
        valid = check.valid and all(step.configuration is not None for step in result.steps)
    out = {"seconds": round(statistics.median(times), 4), "expanded": result.stats.planner.get("expanded", 0),
           "action_plans": result.stats.action_plans, "cost": result.cost, "actions": [str(a) for a in result.actions],
           "status": result.status.value, "valid": valid}
    if "engine_seconds" in result.stats.planner:
        out["engine_seconds"] = result.stats.planner["engine_seconds"]
        out["engine_calls"] = result.stats.planner["engine_calls"]
    return out


def _ratio(a, b):
    return round(a / b, 2) if a is not None and b else None


def bench_planners(repeat: int = 21) -> dict:
    from ...interop.engines import action_planner_factory, action_planner_names
    from ...lang.scenario import load_scenario
    from ..formats import register_formats

    register_formats()
    planners = action_planner_names()
    start = time.monotonic()
    rows = []
    for path in _tasks():
        sc = load_scenario(path)
        if not sc.tasks:
            continue
        row = {"task": os.path.relpath(path, ROOT), "planners": {}}
        for name in planners:
            try:
                factory = action_planner_factory(name)
                row["planners"][name] = _run(sc, factory, repeat if factory is None else min(repeat, 3))
            except PeisplanError as exc:
                row["planners"][name] = {"error": str(exc)}
            if time.monotonic() - start > 2:
                got = row["planners"][name]
                print(f"bench planners: {row['task']} {name}: "
                      + (f"{got['seconds']} s, {got['status']}" if "seconds" in got else got["error"][:100]),
                      file=sys.stderr, flush=True)
        base = row["planners"].get("builtin", {})
        for name, got in row["planners"].items():
            if name == "builtin" or "seconds" not in got:
                continue
            got["ratio_to_builtin"] = {"seconds": _ratio(got["seconds"], base.get("seconds")),
                                       "expanded": _ratio(got["expanded"] or None, base.get("expanded"))}
            got["same_actions_as_builtin"] = got["actions"] == base.get("actions")
            got["same_cost_as_builtin"] = got["cost"] == base.get("cost")
        rows.append(row)
    return {"benchmark": "planners", "repeat": repeat, "engine_repeat": min(repeat, 3), "planners": planners,
            "timeout": TIMEOUT, "tasks": rows}
