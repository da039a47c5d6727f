"""``peisplan bench scale``: how the planners grow with devices, robots, rooms and objects (issue 15).

Two families, each measured in-process (median wall time of repeated runs; a case slower than
:data:`REPEAT_BELOW` seconds runs once), with the nodes the search expanded:

* **ecology** — the synthetic cross-door ecology of ``peisplan bench configurations`` for
  N = 2, 4, …, 4096 robots (the optimum is 46 at every N): the configuration planner, top 1; the
  first call in a fresh state (``seconds_first``: it also finds the interchangeable devices and
  builds the fact indexes the state keeps) and the median of the calls after it.
  Targets: N = 1024 under 50 ms and under 100 nodes expanded; N = 4096 under 250 ms.
* **households** — Experiment 7's fetch task in larger PEIS-Homes
  (:mod:`peisplan.cli.bench.households`): the action planner alone (grounding, heuristic set-up
  and A*), once per registered admissible heuristic, every plan checked to be as short as
  :func:`~peisplan.cli.bench.households.shortest_plan_length` says. Each case is compared with a
  Fast Downward process (A* with LM-cut, translation included) on the same task when Fast
  Downward is installed (:mod:`peisplan.cli.bench.fast_downward`); otherwise the result says so.
  The cases vary one axis at a time from 3 rooms, 1 robot, 1 book — rooms 3 … 129, robots
  1 … 16, books 1, 4, 16 — plus the corners the issue names. Targets: 3 rooms with 8 robots under
  100 ms, 65 rooms under 100 ms, and no household slower than Fast Downward.

A case that runs past :data:`CASE_TIMEOUT` seconds is reported as a timeout. Progress goes to
stderr (the run takes minutes); the JSON to stdout.
"""

from __future__ import annotations

import sys
import time

from ...lang.files import load_domain
from ...lang.parser import parse_state, parse_term
from ...planning.action_planner import ActionPlanner
from ...planning.config_planner import SearchStats, plan_configurations
from ...planning.heuristics import admissible_heuristics
from ...planning.search import PlanningTimeout
from . import fast_downward, timed
from .configurations import CROSS_DOOR, ecology_state
from .households import load_household, shortest_plan_length

ECOLOGY_SIZES = tuple(2**k for k in range(1, 13))  # 2 … 4096
ECOLOGY_TARGETS = {1024: {"seconds": 0.050, "nodes_expanded": 100}, 4096: {"seconds": 0.250}}

BASE = (3, 1, 1)
HOUSEHOLDS = tuple(
    dict.fromkeys(
        [(rooms, 1, 1) for rooms in (3, 9, 17, 33, 65, 129)]
        + [(3, robots, 1) for robots in (1, 2, 3, 4, 5, 8, 16)]
        + [(3, 1, objects) for objects in (1, 4, 16)]
        + [(9, 4, 4), (17, 8, 1), (65, 8, 1), (3, 16, 4)]
    )
)
HOUSEHOLD_TARGETS = {(3, 8, 1): 0.100, (65, 1, 1): 0.100}

CASE_TIMEOUT = 60.0
DIRECT_ENCODING = "peisplan.cli.bench.fast_downward.household_pddl"
REPEAT_BELOW = 1.0
PROGRESS_SECONDS = 2.0


class _Progress:
    """One line on stderr at most every :data:`PROGRESS_SECONDS` (the first right away)."""

    def __init__(self) -> None:
        self.start = time.monotonic()
        self.last = -PROGRESS_SECONDS

    def __call__(self, text: str) -> None:
        now = time.monotonic()
        if now - self.last >= PROGRESS_SECONDS:
            print(f"scale: {now - self.start:6.1f} s  {text}", file=sys.stderr, flush=True)
            self.last = now


# --------------------------------------------------------------------------- ecology


def ecology_case(domain, goal, n: int, repeat: int) -> dict:
    """The configuration planner on the ecology of ``n`` robots. ``seconds_first`` is the first
    call in a freshly read state: it also finds the state's classes of interchangeable devices and
    builds its fact indexes, which the state keeps; the median is over the later calls."""
    state = parse_state(ecology_state(n), f"<ecology-{n}>")

    def run():
        stats = SearchStats()
        return stats, plan_configurations(domain, state, goal, top=1, stats=stats)

    start = time.perf_counter()
    run()
    first = time.perf_counter() - start
    median, fastest, runs, (stats, configs) = timed(run, repeat, REPEAT_BELOW)
    case = {
        "robots": n,
        "seconds_first": round(first, 5),
        "seconds_median": round(median, 5),
        "seconds_min": round(fastest, 5),
        "runs": runs,
        "nodes_expanded": stats.expanded,
        "nodes_generated": stats.generated,
        "optimal_cost": configs[0].cost if configs else None,
    }
    target = ECOLOGY_TARGETS.get(n)
    if target:
        case["target"] = target
        case["meets_target"] = median < target["seconds"] and stats.expanded < target.get(
            "nodes_expanded", float("inf")
        )
        case["meets_target_first"] = first < target["seconds"] and stats.expanded < target.get(
            "nodes_expanded", float("inf")
        )
    return case


def bench_ecology(sizes=ECOLOGY_SIZES, repeat: int = 5, progress=None) -> list:
    domain = load_domain(CROSS_DOOR)
    goal = parse_term("(do-cross-door r1 door1)")
    out = []
    for n in sizes:
        if progress:
            progress(f"ecology N = {n}")
        out.append(ecology_case(domain, goal, n, repeat))
    return out


# --------------------------------------------------------------------------- households


def household_case(
    rooms: int, robots: int, objects: int, heuristic: str, repeat: int, timeout: float = CASE_TIMEOUT
) -> dict:
    """The action planner on one household: grounding, heuristic set-up and A*, timed together."""
    domain, state, task = load_household(rooms, robots, objects)
    shortest = shortest_plan_length(rooms, objects)

    def run():
        planner = ActionPlanner(
            domain, state, task, max_length=shortest + 4, heuristic=heuristic, deadline=time.monotonic() + timeout
        )
        return planner, planner.plan()

    try:
        median, fastest, runs, (planner, plan) = timed(run, repeat, REPEAT_BELOW)
    except PlanningTimeout:
        return {"heuristic": heuristic, "timeout": timeout}
    return {
        "heuristic": heuristic,
        "seconds_median": round(median, 5),
        "seconds_min": round(fastest, 5),
        "runs": runs,
        "expanded": planner.stats.expanded,
        "states": planner.stats.states,
        "plan_length": None if plan is None else len(plan),
        "shortest": plan is not None and len(plan) == shortest,
    }


def fd_case(rooms: int, robots: int, objects: int, timeout: float = CASE_TIMEOUT) -> dict:
    domain, state, task = load_household(rooms, robots, objects)
    domain_pddl, problem_pddl, encoding = fast_downward.task_pddl(
        domain, state, task, rooms=rooms, robots=robots, objects=objects
    )
    out = fast_downward.run(domain_pddl, problem_pddl, timeout=timeout)
    out["encoding"] = encoding
    if "error" in out and encoding != DIRECT_ENCODING:
        # the general export may need what A* + LM-cut does not take (axioms): the direct encoding
        direct = fast_downward.run(*fast_downward.household_pddl(rooms, robots, objects), timeout=timeout)
        direct.update(encoding=DIRECT_ENCODING, export_error=out["error"])
        return direct
    return out


def bench_households(
    cases=HOUSEHOLDS,
    heuristics=None,
    repeat: int = 3,
    progress=None,
    timeout: float = CASE_TIMEOUT,
    compare: bool = True,
) -> dict:
    heuristics = tuple(heuristics or admissible_heuristics())
    heuristics = tuple(h for h in heuristics if h != "blind")
    fd_available = compare and fast_downward.driver() is not None
    rows = []
    for rooms, robots, objects in cases:
        row = {
            "rooms": rooms,
            "robots": robots,
            "objects": objects,
            "shortest_plan_length": shortest_plan_length(rooms, objects),
            "peisplan": [],
        }
        for heuristic in heuristics:
            if progress:
                progress(f"household {rooms} rooms, {robots} robots, {objects} books: peisplan --heuristic {heuristic}")
            row["peisplan"].append(household_case(rooms, robots, objects, heuristic, repeat, timeout))
        if fd_available:
            if progress:
                progress(f"household {rooms} rooms, {robots} robots, {objects} books: Fast Downward")
            row["fast_downward_lmcut"] = fd_case(rooms, robots, objects, timeout)
            fd_seconds = (
                row["fast_downward_lmcut"].get("seconds") if "plan_length" in row["fast_downward_lmcut"] else None
            )
            best = min((c["seconds_median"] for c in row["peisplan"] if "seconds_median" in c), default=None)
            if fd_seconds is not None and best is not None:
                row["not_slower_than_fast_downward"] = best <= fd_seconds
        target = HOUSEHOLD_TARGETS.get((rooms, robots, objects))
        if target is not None:
            best = min((c["seconds_median"] for c in row["peisplan"] if "seconds_median" in c), default=None)
            row["target_seconds"] = target
            row["meets_target"] = best is not None and best < target
        rows.append(row)
    return {
        "cases": rows,
        "fast_downward": (
            "A* + LM-cut, one process per case, translation included"
            if fd_available
            else "not installed: no comparison (pip install up-fast-downward)"
        ),
        "timeout_seconds": timeout,
    }


def bench_scale(repeat: int = 5, progress=None) -> dict:
    """Both families (see the module docstring); ``progress(text)`` is told what runs (default: a line
    on stderr at most every few seconds)."""
    progress = progress or _Progress()
    return {
        "benchmark": "scale",
        "repeat": repeat,
        "ecology": bench_ecology(ECOLOGY_SIZES, repeat=repeat, progress=progress),
        "households": bench_households(HOUSEHOLDS, repeat=min(repeat, 3), progress=progress),
    }
