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
import multiprocessing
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
    out = {
        "seconds": round(statistics.median(times), 4),
        "expanded": result.stats.planner.get("expanded", 0),
        "action_plans": result.stats.action_plans,
        "cost": result.cost,
        "actions": [str(a) for a in result.actions],
        "status": result.status.value,
        "valid": valid,
    }
    if "engine_seconds" in result.stats.planner:
        out["engine_seconds"] = result.stats.planner["engine_seconds"]
        out["engine_calls"] = result.stats.planner["engine_calls"]
    return out


def _case(sc, name: str, repeat: int) -> dict:
    """One task with one planner. An engine runs in a forked child: some (pyperplan) ignore the time
    limit, so the child is stopped when it runs past it and the case is reported as timed out."""
    from ...interop.engines import action_planner_factory

    factory = action_planner_factory(name)
    if factory is None:
        return _run(sc, None, repeat)
    runs = min(repeat, 3)
    receive, send = multiprocessing.get_context("fork").Pipe(duplex=False)

    def child() -> None:
        try:
            send.send(_run(sc, factory, runs))
        except PeisplanError as exc:
            send.send({"error": str(exc)})
        except Exception as exc:  # the engine's own crash, reported as this case's error
            send.send({"error": f"{type(exc).__name__}: {exc}"})

    process = multiprocessing.get_context("fork").Process(target=child, daemon=True)
    process.start()
    send.close()
    limit = runs * (TIMEOUT + 10)
    got = receive.recv() if receive.poll(limit) else None
    process.join(1)
    if process.is_alive():
        process.kill()
        process.join()
    return got if got is not None else {"error": f"timed out: no answer in {limit:g} s (the engine ignores the limit)"}


def _ratio(a, b):
    return round(a / b, 2) if a is not None and b else None


def bench_planners(repeat: int = 21, progress=None) -> dict:
    """Every task with every action planner; ``progress(done, total, item)`` is told before each run
    (without it, a line on stderr after each run once two seconds have passed)."""
    from ...interop.engines import action_planner_names
    from ...lang.scenario import load_scenario
    from ..formats import register_formats

    register_formats()
    planners = action_planner_names()
    start = time.monotonic()
    rows = []
    tasks = _tasks()
    for k, path in enumerate(tasks):
        sc = load_scenario(path)
        if not sc.tasks:
            continue
        row = {"task": os.path.relpath(path, ROOT), "planners": {}}
        for j, name in enumerate(planners):
            if progress:
                progress(k * len(planners) + j, len(tasks) * len(planners), f"{row['task']} {name}")
            try:
                row["planners"][name] = _case(sc, name, repeat)
            except PeisplanError as exc:
                row["planners"][name] = {"error": str(exc)}
            if progress is None and time.monotonic() - start > 2:
                got = row["planners"][name]
                print(
                    f"bench planners: {row['task']} {name}: "
                    + (f"{got['seconds']} s, {got['status']}" if "seconds" in got else got["error"][:100]),
                    file=sys.stderr,
                    flush=True,
                )
        base = row["planners"].get("builtin", {})
        for name, got in row["planners"].items():
            if name == "builtin" or "seconds" not in got:
                continue
            got["ratio_to_builtin"] = {
                "seconds": _ratio(got["seconds"], base.get("seconds")),
                "expanded": _ratio(got["expanded"] or None, base.get("expanded")),
            }
            got["same_actions_as_builtin"] = got["actions"] == base.get("actions")
            got["same_cost_as_builtin"] = got["cost"] == base.get("cost")
        rows.append(row)
    if progress:
        progress(len(tasks) * len(planners), len(tasks) * len(planners), None)
    return {
        "benchmark": "planners",
        "repeat": repeat,
        "engine_repeat": min(repeat, 3),
        "planners": planners,
        "timeout": TIMEOUT,
        "tasks": rows,
    }
