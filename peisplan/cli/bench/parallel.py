"""``peisplan bench parallel``: planning time and makespan ratio of merged schedules, and how the
combination step grows with the alternatives per action.

Cases: the scenarios (Section 6.2.3 vacuum cleaning and its failing variant, Experiment 8), each
planned by :func:`peisplan.planning.config_plans.plan_task`, and random valid plans of 5-50 actions. The
random ecologies and plans are built here, from a seeded ``random.Random``, so the numbers are
reproducible; the tests draw from the same generators. ``combination_growth`` counts the merges of
the literal Algorithm 6.3 against the bounded search for k actions with m alternatives each.
"""

from __future__ import annotations

import os
import random
import statistics
import time
from dataclasses import dataclass

from ...lang.formulas import And, Lit
from ...lang.model import Fact, State
from ...planning.configuration import Channel, Configuration, Instance, configuration_cost
from ...planning.merge import admissibility_reason, mark
from ...planning.parallel import (
    DEFAULT_COMBINATION_BUDGET,
    DEFAULT_MAX_ALTERNATIVES,
    PlanAction,
    actions_from_steps,
    best_combination,
    combine_actions,
    select_merged,
)
from ...planning.schedule import merged_schedule
from . import ROOT

SCENARIOS = ("sec6.2.3-vacuum", "sec6.2.3-vacuum-track-robots", "exp8-get-milk")

# --------------------------------------------------------------------------- random ecologies


@dataclass(frozen=True)
class Ecology:
    """A pool of functionality instances (one definition per name) and the state they live in."""

    robots: tuple
    producers: dict  # port -> [Instance] producing it
    state: State


def _port(k):
    return (("info", f"k{k}"), "data")


def random_ecology(rng: random.Random, *, robots: int = 4, ports: int = 5, dynamic: float = 0.3) -> Ecology:
    """Producers of ``ports`` ports on ``robots`` robots: several producers per port, chains, shared
    devices with 1 or 2 units, and (with probability ``dynamic``) preconditions on ``(ok R)``."""
    names = tuple(f"r{i}" for i in range(robots))
    facts = [Fact(("robot", r), "t") for r in names] + [Fact(("ok", r), "t") for r in names]
    for r in names:
        units = rng.choice((1, 2))
        facts.append(Fact(("re", "dev", r, units, units), "t"))
    producers: dict = {}
    for k in range(ports):
        for j in range(rng.randint(1, 3)):
            r = rng.choice(names)
            inputs = (_port(rng.randrange(k)),) if k and rng.random() < 0.4 else ()
            pre = (("robot", r),) + ((("ok", r),) if rng.random() < dynamic else ())
            producers.setdefault(_port(k), []).append(
                Instance(
                    label="",
                    name=(f"make{k}x{j}", r, f"m{k}x{j}"),
                    cost=rng.randint(1, 3),
                    terminating=False,
                    inputs=inputs,
                    outputs=(_port(k),),
                    preconditions=pre,
                    postconditions=(),
                    resources=(("dev", r),) if rng.random() < 0.5 else (),
                )
            )
    return Ecology(robots=names, producers=producers, state=State(facts))


def random_terminating(rng: random.Random, eco: Ecology, ident: str, *, modes: float = 0.2) -> Instance:
    """A terminating functionality reading one or two of the ecology's ports; with probability
    ``modes`` it also sets ``(mode R)``, so two of them on one robot may conflict."""
    r = rng.choice(eco.robots)
    ports = sorted(eco.producers, key=str)
    inputs = tuple(rng.sample(ports, rng.randint(1, min(2, len(ports)))))
    post = ((("mode", r), rng.choice(("a", "b"))),) if rng.random() < modes else ()
    return Instance(
        label="",
        name=(f"do{ident}", r, ident),
        cost=rng.randint(1, 5),
        terminating=True,
        inputs=inputs,
        outputs=(),
        preconditions=(("robot", r),),
        postconditions=post,
        resources=(("arm", r),) if rng.random() < 0.5 else (),
    )


def domain_and_state(instances, state):
    """A domain with one functionality operator per instance shape, and ``state`` with the
    ``(funct R TYPE ID)`` facts that declare the instances: what the admissibility checker reads."""
    from ...lang.parser import parse_domain
    from ...lang.terms import term_str

    forms, facts, seen = ["(costs :robot 10 :channel 1)"], [], set()
    for f in instances:
        if f.name in seen:
            continue
        seen.add(f.name)
        typ, robot, ident = f.name

        def text(term, robot=robot):
            return term_str(_lift(term, robot))

        fields = [f":name ({typ} ?r ?id)", f":cost {f.cost}"]
        if f.preconditions:
            fields.append(":precond (" + " ".join(text(p) for p in f.preconditions) + ")")
        if f.inputs:
            fields.append(":input (" + " ".join(text(p) for p in f.inputs) + ")")
        if f.outputs:
            fields.append(":output (" + " ".join(text(p) for p in f.outputs) + ")")
        if f.resources:
            fields.append(":resource (" + " ".join(text(("re",) + r) for r in f.resources) + ")")
        if f.postconditions:
            fields.append(
                ":postcond (" + " ".join(text(k)[:-1] + " = " + text(v) + ")" for k, v in f.postconditions) + ")"
            )
        if f.terminating:
            fields.append(":term t")
        forms.append("(functionality " + " ".join(fields) + ")")
        facts.append((("funct", robot, typ, ident), "t"))
    return parse_domain("\n".join(forms), "<random ecology>"), state.updated(facts)


def _lift(term, robot):
    """``term`` with the robot's name replaced by the operator's ``?r``."""
    from ...lang.terms import Var

    if isinstance(term, tuple):
        return tuple(_lift(t, robot) for t in term)
    return Var("?r") if term == robot else term


def random_configuration(rng: random.Random, eco: Ecology, terminating: Instance) -> Configuration:
    """``terminating`` fed by randomly chosen producers (one per port), with their own producers."""
    members = [terminating]
    chosen: dict = {}
    channels = set()
    stack = [terminating]
    while stack:
        f = stack.pop()
        for port in f.inputs:
            p = chosen.get(port)
            if p is None:
                p = chosen[port] = rng.choice(eco.producers[port])
                members.append(p)
                stack.append(p)
            channels.add((p.name, port, f.name))
    label = {f.name: f"f{i + 1}" for i, f in enumerate(members)}
    funcs = tuple(
        Instance(
            label[f.name],
            f.name,
            f.cost,
            f.terminating,
            f.inputs,
            f.outputs,
            f.preconditions,
            f.postconditions,
            f.resources,
        )
        for f in members
    )
    chans = tuple(
        sorted(
            (Channel(label[s], label[t], p) for s, p, t in channels),
            key=lambda c: (int(c.source[1:]), int(c.target[1:]), str(c.port)),
        )
    )
    return Configuration(functionalities=funcs, channels=chans, cost=configuration_cost(funcs, chans))


def standalone_admissible(config: Configuration, state) -> bool:
    """Admissible on its own in ``state`` (what a configuration planner would have returned)."""
    return admissibility_reason(mark(config, "?"), state) is None


@dataclass(frozen=True)
class RandomPlan:
    actions: tuple  # PlanAction
    state: State
    task: tuple  # formula
    domain: object  # the functionality operators of every instance used


def random_plan(
    rng: random.Random, n: int, *, alternatives: int = 2, robots: int = 4, ports: int = 5, variables: int | None = None
) -> RandomPlan:
    """A valid configuration plan of ``n`` actions: each action's preconditions hold and each of its
    configurations is admissible in the state the plan reaches before it; the task is part of the
    final state."""
    eco = random_ecology(rng, robots=robots, ports=ports)
    nvars = variables or max(4, n)
    keys = [("v", f"x{j}") for j in range(nvars)]
    state = eco.state.updated([(k, rng.choice(("t", "f"))) for k in keys])
    start = state
    actions, written = [], []
    for i in range(n):
        pre = tuple(Lit(k, state.value(k)) for k in rng.sample(keys, rng.randint(0, 2)))
        results = [(k, rng.choice(("t", "f"))) for k in rng.sample(keys, rng.randint(1, 2))]
        if rng.random() < 0.1:
            results.append((("ok", rng.choice(eco.robots)), rng.choice(("t", "f"))))
        configs, tries = [], 0
        while len(configs) < alternatives and tries < 8 * alternatives:
            tries += 1
            c = random_configuration(rng, eco, random_terminating(rng, eco, f"t{i}x{tries}"))
            if standalone_admissible(c, state) and not _conflicts(c, results):
                configs.append(c)
        if not configs:
            t = Instance("f1", (f"dot{i}x0", eco.robots[0], f"t{i}x0"), 1, True, (), (), (), (), ())
            configs.append(Configuration((t,), (), configuration_cost((t,), ())))
        configs.sort(key=lambda c: c.cost)
        action = PlanAction(
            key=f"(a{i})",
            term=(f"a{i}",),
            preconditions=pre,
            results=tuple(results),
            configurations=tuple(configs),
            duration=float(rng.choice((1, 2, 3, 5, 8))),
        )
        actions.append(action)
        state = state.updated(action.effects)
        written.extend(k for k, _ in results if k[0] == "v")
    goal_keys = list(dict.fromkeys(written))[-3:] or keys[:1]
    task = And(Lit(k, state.value(k) or "f") for k in goal_keys)
    instances = [f for a in actions for c in a.configurations for f in c.functionalities]
    domain, start = domain_and_state(instances, start)
    return RandomPlan(actions=tuple(actions), state=start, task=task, domain=domain)


def _conflicts(config, results) -> bool:
    mine = dict(results)
    return any(k in mine and mine[k] != v for f in config.functionalities for k, v in f.postconditions)


# --------------------------------------------------------------------------- measurements


def _median_time(fn, repeat):
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def _schedule_case(name, actions, state, task, repeat) -> dict:
    seconds, s = _median_time(lambda: merged_schedule(actions, state, task=task), repeat)
    return {
        "case": name,
        "actions": len(actions),
        "seconds_median": seconds,
        "makespan": s.makespan,
        "sequential_makespan": s.sequential_makespan,
        "ratio": (s.makespan / s.sequential_makespan) if s.sequential_makespan else 1.0,
        "phases": len(s.phases),
        "merges": s.merges,
        "budget_exhausted": s.exhausted,
        "complete": s.complete,
        "task_reached": s.task_reached,
    }


def scenario_actions(name):
    """(actions, state, task) of a scenario, planned by :func:`peisplan.planning.config_plans.plan_task`;
    None if the scenario or its plan is not there."""
    from ...lang.scenario import load_scenario
    from ...planning.config_plans import plan_task

    path = os.path.join(ROOT, "scenarios", name + ".toml")
    if not os.path.exists(path):
        return None
    sc = load_scenario(path)
    if not sc.tasks:
        return None
    result = plan_task(sc.domain, sc.state, sc.tasks[0])
    if not result.ok:
        return None
    return actions_from_steps(result.steps), sc.state, sc.tasks[0]


def independent_actions(rng: random.Random, k: int, m: int):
    """``k`` actions on separate robots with ``m`` alternatives each, all pairwise mergeable: the
    worst case of the combination step."""
    eco = random_ecology(rng, robots=k * 2, ports=3, dynamic=0.0)
    facts = [f for f in eco.state.facts if f.key[0] != "re"] + [Fact(("re", "dev", r, 99, 99), "t") for r in eco.robots]
    eco = Ecology(eco.robots, eco.producers, State(facts))
    out = []
    for i in range(k):
        configs = []
        for j in range(m):
            t = Instance("", (f"dot{i}x{j}", eco.robots[i], f"t{i}x{j}"), 1 + j, True, (_port(j % 3),), (), (), (), ())
            configs.append(random_configuration(rng, eco, t))
        out.append(PlanAction(key=f"(a{i})", term=(f"a{i}",), configurations=tuple(configs)))
    return out, eco.state


def combination_growth(ks=(2, 3, 4, 5, 6), ms=(1, 2, 3, 4, 6), *, seed=7, exhaustive_limit=20000) -> list:
    """Merges made by the literal Algorithm 6.3 and by the bounded search, for k actions with m
    alternatives each; the exhaustive run is skipped when it would build more than ``exhaustive_limit``
    combinations."""
    rows = []
    for k in ks:
        for m in ms:
            actions, state = independent_actions(random.Random(seed * 100 + k * 10 + m), k, m)
            marked = [[mark(c, a.key) for c in a.configurations] for a in actions]
            base, others = marked[0], list(zip(actions[1:], marked[1:]))
            combos = m * (m + 1) ** (k - 1)
            row = {"actions": k, "alternatives": m, "combinations": combos}
            if combos <= exhaustive_limit:
                t0 = time.perf_counter()
                allc = combine_actions(base, others, state)
                row["exhaustive_seconds"] = time.perf_counter() - t0
                row["exhaustive_merges"] = sum(m * (m + 1) ** i * (m + 1) for i in range(k - 1))
                row["exhaustive_cost"] = select_merged(allc).cost
            t0 = time.perf_counter()
            best = best_combination(base, others, state, check_interference=False)
            row["bounded_seconds"] = time.perf_counter() - t0
            row["bounded_merges"] = best.merges
            row["bounded_cost"] = best.merged.cost
            row["bounded_exhausted"] = best.exhausted
            rows.append(row)
    return rows


def bench_parallel(repeat: int = 5, sizes=(5, 10, 20, 30, 40, 50), seeds=(1, 2, 3), progress=None) -> dict:
    """The scenarios, random plans of ``sizes`` actions (``seeds`` each) and the combination growth;
    ``progress(done, total, case)`` is told before each case."""
    steps = [*SCENARIOS, *(f"random-{n}-seed{seed}" for n in sizes for seed in seeds), "combination growth"]
    tell = progress or (lambda done, total, item: None)
    out = {
        "benchmark": "parallel",
        "max_alternatives": DEFAULT_MAX_ALTERNATIVES,
        "combination_budget": DEFAULT_COMBINATION_BUDGET,
        "cases": [],
        "random": [],
        "skipped": [],
    }
    for name in SCENARIOS:
        tell(steps.index(name), len(steps), name)
        planned = scenario_actions(name)
        if planned is None:
            out["skipped"].append({"case": name, "reason": "scenario or its configuration plan is not available"})
            continue
        actions, state, task = planned
        out["cases"].append(_schedule_case(name, actions, state, task, repeat))
    for n in sizes:
        rows = []
        for seed in seeds:
            tell(steps.index(f"random-{n}-seed{seed}"), len(steps), f"random-{n}-seed{seed}")
            plan = random_plan(random.Random(seed * 1000 + n), n)
            rows.append(
                _schedule_case(
                    f"random-{n}-seed{seed}",
                    plan.actions,
                    plan.state,
                    plan.task,
                    max(1, repeat // 2) if n > 20 else repeat,
                )
            )
        out["random"].append(
            {
                "actions": n,
                "runs": rows,
                "seconds_median": statistics.median(r["seconds_median"] for r in rows),
                "ratio_median": statistics.median(r["ratio"] for r in rows),
            }
        )
    tell(len(steps) - 1, len(steps), "combination growth")
    out["combination_growth"] = combination_growth()
    tell(len(steps), len(steps), None)
    return out
