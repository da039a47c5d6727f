"""``peisplan bench replan``: incremental re-planning against planning from scratch (issue 15).

Each re-planning situation is planned twice — from scratch and incrementally — and the results
are compared: they must be identical (plans, costs, configurations, statuses and reasons), and
the expansions the incremental run says it saved must be what the run from scratch did more.

* **loops** — the action planner in the loop of Figure 5.2 on households
  (:mod:`peisplan.cli.bench.households`): plan, remove the edge of the plan at a position
  (``early``: a quarter in, ``late``: three quarters in; Section 5.4.4), plan again, four
  times; ``ActionPlanner(resume=False)`` searches from the root each time, the default resumes
  the previous search where the removal first changes it.
* **tasks** — whole runs of the loop (:func:`~peisplan.planning.config_plans.plan_task`) whose
  first action plans have no configuration: Section 5.4.5's newspaper, and households where an
  instance has failed (``(failed R ID)``), fresh or incremental action planner.
* **execute** — the experiments whose scenario makes something fail, executed with
  ``incremental`` planning calls and without (``Execution.incremental``): the same events
  (figures aside), and the sums of the figures the ``plan``, ``replan`` and ``reconfigure``
  events carry.
* **reconfigurations** — a configuration goal re-configured after failures: the synthetic
  cross-door ecology of ``bench configurations`` (interchangeable helper robots) and Experiment
  1's and 2's goals; each time the helper of the best configuration left loses its camera
  (or the configuration's first instance fails), a fresh search in the new state against the
  :class:`~peisplan.planning.reconfiguration.ConfigurationStream` that continues the last one.

Times are medians of ``repeat`` runs (a case slower than :data:`REPEAT_BELOW` seconds runs once;
an execution runs :data:`EXECUTE_REPEAT` times at most). Progress goes to stderr.
"""

from __future__ import annotations

import dataclasses
import os
from functools import partial

from ...lang.files import load_domain
from ...lang.formulas import conjunction
from ...lang.model import TRUE
from ...lang.parser import parse_state, parse_term
from ...lang.scenario import load_scenario
from ...planning.action_planner import ActionPlanner
from ...planning.config_planner import SearchStats, plan_configurations
from ...planning.config_plans import plan_task
from ...planning.reconfiguration import ConfigurationStream
from . import ROOT, timed
from .configurations import CROSS_DOOR, ecology_state
from .households import load_household

#: (rooms, robots, books) of the households, and where in the plan the loop removes an edge.
LOOP_CASES = ((9, 1, 2, "late"), (9, 1, 2, "early"), (17, 1, 1, "late"), (4, 2, 1, "late"), (5, 1, 3, "late"))
LOOP_REMOVALS = 4
POSITIONS = {"early": 0.25, "late": 0.75}
#: (name, scenario or household, failed instances): runs of the loop of Figure 5.2.
TASK_CASES = (
    ("sec5.4.5-newspaper", "sec5.4.5-newspaper", ()),
    ("household-3-1-1 astrid/id46 failed", (3, 1, 1), (("astrid", "id46"),)),
    ("household-3-1-1 table/id61 failed", (3, 1, 1), (("table", "id61"),)),
    ("household-5-2-1 astrid/id41 failed", (5, 2, 1), (("astrid", "id41"),)),
)
#: (scenario, parallel): executions with failures.
EXECUTE_CASES = (
    ("scenarios/exp1-cross-door", True),
    ("scenarios/exp2-carry-bar", True),
    ("scenarios/exp5-reconfigure", True),
    ("scenarios/exp5-flaky-tracker", True),
    ("scenarios/exp6-replan", True),
    ("scenarios/exp6-replan", False),
    ("scenarios/exp7-fetch-book", True),
    ("examples/warehouse/warehouse", True),
    ("examples/warehouse/warehouse", False),
)
#: (name, robots of the ecology or scenario): configuration goals re-configured after failures.
RECONFIGURATION_CASES = (
    ("ecology-8", 8),
    ("ecology-64", 64),
    ("exp1-cross-door", "exp1-cross-door"),
    ("exp2-carry-bar", "exp2-carry-bar"),
)
RECONFIGURATION_FAILURES = 3
TOP = 3  # configurations per call, as execution asks for (DEFAULT_CONFIGS_PER_ACTION)
REPEAT_BELOW = 1.0
EXECUTE_REPEAT = 3
FIGURES = ("expanded", "nodes_saved", "configuration_calls", "configuration_calls_saved", "resumed")


def timed_median(fn, repeat: int):
    """``(median seconds, last result)`` (:func:`peisplan.cli.bench.timed`)."""
    median, _, _, result = timed(fn, repeat, REPEAT_BELOW)
    return median, result


def _path(name: str) -> str:
    return os.path.join(ROOT, name + ".toml")


# --------------------------------------------------------------------------- the loop's searches


def _loop(domain, state, task, *, resume: bool, position: float):
    """The plans of a planner that removes an edge of each plan at ``position``; and its statistics."""
    planner = ActionPlanner(domain, state, task, resume=resume)
    plans = []
    for _ in range(LOOP_REMOVALS + 1):
        plan = planner.plan()
        plans.append(None if plan is None else (plan.actions, plan.cost))
        if plan is None or not plan.actions:
            break
        i = min(len(plan.actions) - 1, int(len(plan.actions) * position))
        planner.remove(plan.states[i], plan.actions[i])
    return plans, planner.stats


def loop_case(rooms: int, robots: int, books: int, where: str, repeat: int) -> dict:
    domain, state, task = load_household(rooms, robots, books)
    runs = {}
    for mode, resume in (("fresh", False), ("incremental", True)):
        seconds, (plans, stats) = timed_median(
            partial(_loop, domain, state, task, resume=resume, position=POSITIONS[where]), repeat
        )
        runs[mode] = {
            "seconds_median": seconds,
            "expanded": stats.expanded,
            "reused": stats.expansions_reused,
            "plans": plans,
        }
    fresh, inc = runs["fresh"], runs["incremental"]
    saved = fresh["expanded"] - inc["expanded"]
    return {
        "household": {"rooms": rooms, "robots": robots, "books": books},
        "position": where,
        "searches": len(inc["plans"]),
        "identical": fresh["plans"] == inc["plans"],
        "fresh": {"expanded": fresh["expanded"], "seconds_median": fresh["seconds_median"]},
        "incremental": {"expanded": inc["expanded"], "seconds_median": inc["seconds_median"]},
        "nodes_saved": saved,
        "nodes_saved_reported": inc["reused"],
        "saved_fraction": saved / fresh["expanded"] if fresh["expanded"] else 0.0,
    }


# --------------------------------------------------------------------------- whole runs of the loop


def _task_problem(source, failed):
    if isinstance(source, str):
        scenario = load_scenario(_path(os.path.join("scenarios", source)))
        return scenario.domain, scenario.state, conjunction(scenario.tasks)
    domain, state, task = load_household(*source)
    return domain, state.updated([(("failed", r, i), TRUE) for r, i in failed]), task


def _outcome(result) -> tuple:
    steps = tuple((s.action, s.configuration, s.alternatives) for s in result.steps)
    failures = tuple((f.action, f.position, f.reason, f.plan) for f in result.failures)
    return (result.status, result.reason, result.cost, steps, failures)


def task_case(name: str, source, failed, repeat: int) -> dict:
    domain, state, task = _task_problem(source, failed)
    runs = {}
    for mode, factory in (("fresh", partial(ActionPlanner, resume=False)), ("incremental", None)):
        seconds, result = timed_median(partial(plan_task, domain, state, task, action_planner=factory), repeat)
        planner = result.stats.planner
        runs[mode] = {
            "seconds_median": seconds,
            "expanded": planner.get("expanded", 0),
            "nodes": result.stats.nodes,
            "reused": planner.get("expansions_reused", 0),
            "outcome": _outcome(result),
            "status": str(result.status),
            "action_plans": result.stats.action_plans,
        }
    fresh, inc = runs["fresh"], runs["incremental"]
    return {
        "case": name,
        "status": inc["status"],
        "action_plans": inc["action_plans"],
        "identical": fresh["outcome"] == inc["outcome"],
        "fresh": {k: fresh[k] for k in ("expanded", "nodes", "seconds_median")},
        "incremental": {k: inc[k] for k in ("expanded", "nodes", "seconds_median")},
        "nodes_saved": fresh["expanded"] - inc["expanded"],
        "nodes_saved_reported": inc["reused"],
    }


# --------------------------------------------------------------------------- executions


def _events_without_figures(events) -> list:
    return [{k: v for k, v in e.items() if k not in FIGURES} for e in events]


def _sums(events) -> dict:
    """The figures of the planning events, summed: the action planner's (``plan`` events of tasks,
    re-plans included), the configuration planner's (a goal's ``plan`` event, ``reconfigure``
    events; ``configuration_nodes_saved`` is None when one of them did not know its saving)."""
    out: dict = {
        "plans": 0,
        "action_expanded": 0,
        "action_nodes_saved": 0,
        "configuration_calls": 0,
        "configuration_calls_saved": 0,
        "configuration_searches": 0,
        "configuration_expanded": 0,
        "configuration_nodes_saved": 0,
        "configuration_resumed": 0,
    }
    for e in events:
        if e["type"] == "plan" and "configuration_calls" in e:
            out["plans"] += 1
            out["action_expanded"] += e["expanded"]
            out["action_nodes_saved"] += e["nodes_saved"]
            out["configuration_calls"] += e["configuration_calls"]
            out["configuration_calls_saved"] += e["configuration_calls_saved"]
        elif e["type"] in ("plan", "reconfigure") and "expanded" in e:
            out["configuration_searches"] += 1
            out["configuration_expanded"] += e["expanded"]
            saved = e["nodes_saved"]
            known = out["configuration_nodes_saved"]
            out["configuration_nodes_saved"] = None if saved is None or known is None else known + saved
            out["configuration_resumed"] += bool(e.get("resumed"))
    return out


def execute_case(name: str, parallel: bool, repeat: int) -> dict:
    from ...execute.run import execute
    from ...execute.scenario import load_execution

    execution = load_execution(_path(name))
    runs = {}
    for mode, incremental in (("fresh", False), ("incremental", True)):
        ex = dataclasses.replace(execution, incremental=incremental)
        seconds, result = timed_median(partial(execute, ex, parallel=parallel), min(repeat, EXECUTE_REPEAT))
        runs[mode] = {"seconds_median": seconds, "result": result, **_sums(result["events"])}
    fresh, inc = runs["fresh"], runs["incremental"]
    reported = inc["configuration_nodes_saved"]
    return {
        "scenario": os.path.basename(name),
        "mode": "parallel" if parallel else "sequential",
        "outcome": inc["result"]["outcome"],
        "replans": len(inc["result"]["replans"]),
        "reconfigurations": len(inc["result"]["reconfigurations"]),
        "identical": _events_without_figures(fresh["result"]["events"])
        == _events_without_figures(inc["result"]["events"]),
        "fresh": {k: v for k, v in fresh.items() if k != "result"},
        "incremental": {k: v for k, v in inc.items() if k != "result"},
        "nodes_saved": (fresh["action_expanded"] - inc["action_expanded"])
        + (fresh["configuration_expanded"] - inc["configuration_expanded"]),
        "nodes_saved_reported": None if reported is None else inc["action_nodes_saved"] + reported,
    }


# --------------------------------------------------------------------------- re-configurations


def _goal_problem(source):
    if isinstance(source, int):
        domain = load_domain([CROSS_DOOR])
        return domain, parse_state(ecology_state(source), f"<ecology-{source}>"), parse_term("(do-cross-door r1 door1)")
    scenario = load_scenario(_path(os.path.join("scenarios", source)))
    return scenario.domain, scenario.state, scenario.goal


def _failures(domain, state, goal):
    """The states after each failure: the best configuration's camera fails (its first helper's),
    else its first instance; each state adds one failure marker to the one before."""
    states, now = [], state
    for _ in range(RECONFIGURATION_FAILURES):
        best = plan_configurations(domain, now, goal, top=1, require_terminating=True)
        if not best:
            break
        members = best[0].functionalities
        camera = [f for f in members if f.type == "camera"]
        f = (camera or list(members))[-1]
        now = now.updated([(("failed", f.robot, f.ident), TRUE)])
        states.append(now)
    return states


def _fresh_reconfigurations(domain, states, goal):
    out, expanded = [], 0
    for s in states:
        stats = SearchStats()
        out.append(plan_configurations(domain, s, goal, top=TOP, require_terminating=True, stats=stats))
        expanded += stats.expanded
    return out, expanded, None


def _incremental_reconfigurations(domain, state, states, goal):
    stream = ConfigurationStream(domain, state, goal, require_terminating=True)
    stream.take(TOP)
    out, expanded, reported = [], 0, 0
    for s in states:
        out.append(stream.take(TOP, s))
        expanded += stream.expanded
        reported = None if reported is None or stream.nodes_saved is None else reported + stream.nodes_saved
    return out, expanded, reported


def reconfiguration_case(name: str, source, repeat: int) -> dict:
    domain, state, goal = _goal_problem(source)
    states = _failures(domain, state, goal)
    seconds_f, (fresh, expanded_f, _) = timed_median(partial(_fresh_reconfigurations, domain, states, goal), repeat)
    seconds_i, (inc, expanded_i, reported) = timed_median(
        partial(_incremental_reconfigurations, domain, state, states, goal), repeat
    )
    return {
        "case": name,
        "failures": len(states),
        "identical": fresh == inc,
        "fresh": {"expanded": expanded_f, "seconds_median": seconds_f},
        "incremental": {"expanded": expanded_i, "seconds_median": seconds_i},
        "nodes_saved": expanded_f - expanded_i,
        "nodes_saved_reported": reported,
    }


# --------------------------------------------------------------------------- the benchmark


def bench_replan(repeat: int = 5, progress=None) -> dict:
    """JSON-ready results of every section (see the module docstring); ``progress(done, total, item)``
    is told before each case."""
    tell = progress or (lambda done, total, item: None)
    jobs = (
        [("loops", f"household {r}-{n}-{b} {w}", partial(loop_case, r, n, b, w)) for r, n, b, w in LOOP_CASES]
        + [("tasks", name, partial(task_case, name, src, failed)) for name, src, failed in TASK_CASES]
        + [("execute", name, partial(execute_case, name, par)) for name, par in EXECUTE_CASES]
        + [("reconfigurations", name, partial(reconfiguration_case, name, src)) for name, src in RECONFIGURATION_CASES]
    )
    out: dict = {
        "benchmark": "replan",
        "repeat": repeat,
        "loops": [],
        "tasks": [],
        "execute": [],
        "reconfigurations": [],
    }
    for done, (section, label, job) in enumerate(jobs):
        tell(done, len(jobs), f"{section}: {label}")
        out[section].append(job(repeat))
    tell(len(jobs), len(jobs), None)
    cases = [c for section in ("loops", "tasks", "execute", "reconfigurations") for c in out[section]]
    out["summary"] = {
        "all_identical": all(c["identical"] for c in cases),
        "reported_exactly": all(
            c["nodes_saved_reported"] in (None, c["nodes_saved"]) for c in cases if "nodes_saved_reported" in c
        ),
        "nodes_saved": sum(c["nodes_saved"] for c in cases),
        "fresh_expanded": sum(_fresh_expanded(c) for c in cases),
    }
    return out


def _fresh_expanded(case: dict) -> int:
    fresh = case["fresh"]
    if "expanded" in fresh:
        return int(fresh["expanded"])
    return int(fresh["action_expanded"] + fresh["configuration_expanded"])
