"""The Chapter 6 properties: merging and reducing configurations (Sections 6.2-6.3).

A merge problem (:func:`merge_problems`) is a configuration problem of
:mod:`.strategies` with a second goal ``(task R)``: for another robot ``R`` (given a
``work`` instance if it has none), or for the first goal's robot again (two
actions of one robot).
The configurations to merge are the (up to) three cheapest admissible ones of
each goal, from ``peisplan.plan_configurations`` -- which the Chapter 4
properties verify -- and each is confirmed admissible by the independent
checker before it is used; every pair is merged by the merger under test
(``--merger``, default ``peisplan.planning.merge:merge``) as the configurations of two
actions ``a`` and ``b``.

* ``theorem_6_5_merge_soundness`` -- a merge of two configurations admissible in
  ``s`` is admissible in ``s`` (independent checker), keeps every terminating
  functionality of both (Lemma 6.4), has no member outside theirs, feeds each
  input by one channel (REMOVE-REDUNDANCIES), and belongs to both actions; a
  refused merge says why;
* ``section_6_3_reduce_soundness`` -- removing one action from a merge
  (``peisplan.planning.merge.reduce``) leaves a configuration admissible in ``s`` that
  belongs to the other action only and still holds all its terminating
  functionalities; removing both leaves nil;
* ``section_6_5_merged_schedule`` -- on a configuration plan of a task problem
  (:mod:`.task_strategies`), the merged schedule of Section 6.5 runs every
  action once, each phase's merged configuration is admissible in the state
  the phase runs in and holds a terminating functionality of each running
  action, its start order is a sequential plan whose preconditions hold in turn
  (the verifier's own formula semantics) and that reaches the task, and it takes
  no longer than running the actions one after the other (the schedule merges
  with the merger under test);
* ``section_6_2_producer_sharing`` -- merging with producer sharing (Figure 6.4)
  succeeds whenever Algorithm 6.1 (``share_producers=False``) does and never
  costs more; a configuration merged with itself merges, costs no more, and
  is itself when no input of it has two channels.
"""

from __future__ import annotations

import re
from dataclasses import replace

from hypothesis import strategies as st

from ..lang.parser import parse_formula, parse_term
from ..lang.terms import term_str
from ..planning.config_planner import plan_configurations
from ..planning.config_plans import plan_task
from ..planning.merge import Merged, MergeFailure, mark, reduce
from ..planning.parallel import actions_from_steps
from ..planning.schedule import merged_schedule
from .checker import check_configuration
from .property import PropertyFailure, Unverifiable, load, load_task, register
from .semantics import World
from .strategies import SMALL, problems
from .task_strategies import task_problems

PAIRS_PER_GOAL = 3


@st.composite
def merge_problems(draw, scale=SMALL):
    """A configuration problem plus a second goal ``(task R)``, R drawn among the robots with work."""
    p = draw(problems(scale))
    first = p.goal_text[len("(task ") : -1]
    others = sorted(set(re.findall(r"\(robot (\S+)\)", p.state_text)) - {first})
    if not others or draw(st.booleans()):
        return replace(p, kind="merge", other_goal_text=f"(task {first})")
    other = draw(st.sampled_from(others))
    state_text = p.state_text
    if f"(funct {other} work " not in state_text:  # give the second robot something to work with
        state_text = state_text.replace(f"  (robot {other})\n", f"  (robot {other})\n  (funct {other} work wk1)\n")
    return replace(p, kind="merge", state_text=state_text, other_goal_text=f"(task {other})")


# --------------------------------------------------------------------------- inputs


def _inputs(ctx, problem):
    """(domain, state, [(c_a, c_b)]) -- the marked configuration pairs to merge, cached per problem."""
    key = ("merge-inputs", problem)
    if key not in ctx.cache:
        ctx.cache.clear()
        domain, state, goal = load(problem)
        other = parse_term(problem.other_goal_text, "goal2.txt")
        lists = []
        for g in (goal, other):
            configs = plan_configurations(
                domain,
                state,
                [g],
                top=PAIRS_PER_GOAL,
                max_functionalities=problem.max_functionalities,
                require_terminating=True,
            )
            for c in configs:
                found = check_configuration(domain, state, c, require_terminating=True)
                if found:  # the Chapter 4 properties catch this; a merge cannot be judged on it
                    raise Unverifiable(f"an input configuration is not admissible: {found[0]}")
            lists.append(configs)
        if not lists[0] or not lists[1]:
            raise Unverifiable("a goal has no configuration: nothing to merge")
        pairs = [(mark(c1, "a"), mark(c2, "b")) for c1 in lists[0] for c2 in lists[1]]
        ctx.cache[key] = (domain, state, pairs)
    return ctx.cache[key]


def _merge(ctx, c1, c2, state, **kwargs):
    try:
        result = ctx.merger(c1, c2, state, **kwargs)
    except Exception as exc:
        raise PropertyFailure(
            f"the merger raised {type(exc).__name__}: {exc}",
            expected="a Merged or a MergeFailure",
            got=f"{type(exc).__name__}: {exc}",
        ) from None
    if not isinstance(result, (Merged, MergeFailure)):
        raise PropertyFailure(
            f"the merger returned {type(result).__name__}",
            expected="a Merged or a MergeFailure",
            got=repr(result)[:200],
        )
    if isinstance(result, MergeFailure) and not (isinstance(result.reason, str) and result.reason.strip()):
        raise PropertyFailure("the merger refused without a reason", expected="a reason", got=repr(result))
    return result


def _names(configs) -> set:
    return {term_str(f.name) for c in configs for f in c.functionalities}


def _terminating(c, key=None) -> set:
    return {term_str(f.name) for f in c.terminating(key)}


def _text(m) -> str:
    lines = [
        f"  {f.label} {term_str(f.name)}"
        + (" [terminating]" if f.terminating else "")
        + f"  actions {{{', '.join(sorted(mk))}}}"
        for f, mk in zip(m.functionalities, m.marks)
    ]
    lines += [f"  {c.source} -> {c.target} {term_str(c.port)}" for c in m.channels]
    return "\n".join(lines) or "  (nil)"


def _pair_text(c1, c2) -> str:
    return f"configuration of a:\n{_text(c1)}\nconfiguration of b:\n{_text(c2)}"


def _doubled(m) -> list:
    """The inputs fed by more than one channel (what REMOVE-REDUNDANCIES leaves none of)."""
    fed: dict = {}
    for ch in m.channels:
        fed[(ch.target, ch.port)] = fed.get((ch.target, ch.port), 0) + 1
    return [f"{t} {term_str(p)}" for (t, p), n in fed.items() if n > 1]


def _violations(domain, state, m) -> list:
    return [str(v) for v in check_configuration(domain, state, m.as_configuration())]


# --------------------------------------------------------------------------- properties


@register(
    "theorem_6_5_merge_soundness",
    "Theorem 6.5 (Soundness of merging; Lemmas 6.1-6.4)",
    "a merge of two admissible configurations is admissible and keeps every terminating functionality",
    strategy=merge_problems,
    uses="merger",
    kind="merge",
    share=0.5,
)
def theorem_6_5_merge_soundness(ctx, problem):
    domain, state, pairs = _inputs(ctx, problem)
    for c1, c2 in pairs:
        for share in (True, False):
            m = _merge(ctx, c1, c2, state, share_producers=share)
            if isinstance(m, MergeFailure):
                continue
            how = "with producer sharing" if share else "as Algorithm 6.1 (share_producers=False)"
            found = _violations(domain, state, m)
            missing = (_terminating(c1) | _terminating(c2)) - _names([m])
            alien = _names([m]) - _names([c1, c2])
            doubled = _doubled(m)
            problems_found = (
                [f"not admissible: {v}" for v in found]
                + [f"terminating functionality {n} is lost (Lemma 6.4)" for n in sorted(missing)]
                + [f"{n} is in neither configuration" for n in sorted(alien)]
                + [f"input {d} has more than one channel (REMOVE-REDUNDANCIES)" for d in doubled]
                + ([f"it belongs to actions {list(m.actions)}, not a and b"] if set(m.actions) != {"a", "b"} else [])
            )
            if problems_found:
                raise PropertyFailure(
                    f"the merge {how} is wrong:\n"
                    + "\n".join(f"  {p}" for p in problems_found)
                    + f"\n{_pair_text(c1, c2)}\nmerged:\n{_text(m)}",
                    expected="an admissible merge holding both terminating functionalities",
                    got=problems_found,
                )


@register(
    "section_6_3_reduce_soundness",
    "Section 6.3 (reduction keeps the rest admissible)",
    "removing one action from a merge leaves an admissible configuration of the other action",
    strategy=merge_problems,
    uses="merger",
    kind="merge",
    share=0.5,
)
def section_6_3_reduce_soundness(ctx, problem):
    domain, state, pairs = _inputs(ctx, problem)
    for c1, c2 in pairs:
        m = _merge(ctx, c1, c2, state)
        if isinstance(m, MergeFailure):
            continue
        for gone, stays, original in (("a", "b", c2), ("b", "a", c1)):
            left = reduce(m, [gone])
            problems_found = [f"not admissible: {v}" for v in _violations(domain, state, left)]
            if left.actions != (stays,):
                problems_found.append(f"it belongs to actions {list(left.actions)}, not to {stays} only")
            lost = _terminating(original) - _terminating(left, stays)
            problems_found += [f"terminating functionality {n} of {stays} is lost" for n in sorted(lost)]
            if problems_found:
                raise PropertyFailure(
                    f"reducing the merge by action {gone} is wrong:\n"
                    + "\n".join(f"  {p}" for p in problems_found)
                    + f"\n{_pair_text(c1, c2)}\nmerged:\n{_text(m)}\nreduced:\n{_text(left)}",
                    expected=f"an admissible configuration of {stays}",
                    got=problems_found,
                )
        if not reduce(m, ["a", "b"]).is_nil:
            rest = _text(reduce(m, ["a", "b"]))
            raise PropertyFailure(
                "reducing the merge by both actions leaves something:\n" + rest, expected="nil", got=rest
            )


@register(
    "section_6_2_producer_sharing",
    "Section 6.2 and Figure 6.4 (producer sharing)",
    "sharing producers merges whenever Algorithm 6.1 does and never costs more",
    strategy=merge_problems,
    uses="merger",
    kind="merge",
    share=0.5,
)
def section_6_2_producer_sharing(ctx, problem):
    domain, state, pairs = _inputs(ctx, problem)
    for c1, c2 in pairs:
        plain = _merge(ctx, c1, c2, state, share_producers=False)
        shared = _merge(ctx, c1, c2, state)
        if isinstance(plain, Merged) and isinstance(shared, MergeFailure):
            raise PropertyFailure(
                f"Algorithm 6.1 merges but sharing refuses: {shared.reason}\n{_pair_text(c1, c2)}",
                expected=f"a merge costing <= {plain.cost}",
                got=shared.reason,
            )
        if isinstance(plain, Merged) and shared.cost > plain.cost + 1e-9:
            raise PropertyFailure(
                f"the merge with sharing costs {shared.cost}, Algorithm 6.1's {plain.cost}\n"
                f"{_pair_text(c1, c2)}\nwith sharing:\n{_text(shared)}\nAlgorithm 6.1:\n"
                f"{_text(plain)}",
                expected=f"<= {plain.cost}",
                got=shared.cost,
            )
    for c1, _ in pairs[::PAIRS_PER_GOAL]:
        again = mark(c1.as_configuration(), "b")
        plain = _merge(ctx, c1, again, state, share_producers=False)
        shared = _merge(ctx, c1, again, state)
        # an input c1 already feeds twice (an instance reused by two branches) is cleaned up by
        # REMOVE-REDUNDANCIES, so only a configuration without one must come back unchanged
        unchanged = not _doubled(c1)
        if any(isinstance(m, MergeFailure) or m.cost > c1.cost + 1e-9 for m in (plain, shared)) or (
            unchanged and plain.signature() != c1.signature()
        ):
            got = "\n".join(m.reason if isinstance(m, MergeFailure) else _text(m) for m in (plain, shared))
            raise PropertyFailure(
                "a configuration merged with itself is not itself (Algorithm 6.1) or costs more:\n"
                f"{_text(c1)}\ngot (Algorithm 6.1, then with sharing):\n{got}",
                expected=_text(c1),
                got=got,
            )


def _task_schedule_problems(scale=SMALL):
    return task_problems(scale)


@register(
    "section_6_5_merged_schedule",
    "Section 6.5 (parallel execution of a configuration plan)",
    "the merged schedule runs every action, each phase admissible, and its order reaches the task",
    strategy=_task_schedule_problems,
    uses="merger",
    kind="task",
    replay_flags=("--parallel",),
    share=0.25,
)
def section_6_5_merged_schedule(ctx, problem):
    domain, state, task = load_task(problem)
    result = plan_task(
        domain,
        state,
        task,
        configs_per_action=None,
        max_length=problem.max_length,
        max_functionalities=problem.max_functionalities,
    )
    if not result.ok or not result.steps:
        raise Unverifiable("no configuration plan of at least one action to schedule")
    actions = actions_from_steps(result.steps)
    try:
        schedule = merged_schedule(actions, state, task=task, merger=ctx.merger)
    except Exception as exc:  # the merger under test crashed inside the schedule
        raise PropertyFailure(
            f"the schedule raised {type(exc).__name__}: {exc}",
            expected="a schedule",
            got=f"{type(exc).__name__}: {exc}",
        ) from None
    plan = " ".join(a.key for a in actions)
    if not schedule.complete or not schedule.task_reached:
        raise PropertyFailure(
            f"the merged schedule of [{plan}] does not run to the task: "
            f"{schedule.reason or 'the task does not hold at the end'}",
            expected="every action run, the task reached",
            got=schedule.reason,
        )
    if sorted(schedule.order) != sorted(a.key for a in actions):
        raise PropertyFailure(
            f"the schedule runs {list(schedule.order)}, the plan is [{plan}]",
            expected=sorted(a.key for a in actions),
            got=sorted(schedule.order),
        )
    for i, phase in enumerate(schedule.phases):
        m = phase.configuration
        found = [f"not admissible: {v}" for v in _violations(domain, phase.state, m)]
        found += [f"{key} runs without a terminating functionality" for key in phase.running if not m.terminating(key)]
        if set(m.actions) != set(phase.running):
            found.append(f"the configuration belongs to {sorted(m.actions)}, the phase runs {list(phase.running)}")
        if found:
            raise PropertyFailure(
                f"phase {i + 1} of the schedule of [{plan}] (running {', '.join(phase.running)}) "
                "is wrong:\n" + "\n".join(f"  {x}" for x in found) + f"\nmerged:\n{_text(m)}",
                expected="an admissible merged configuration",
                got=found,
            )
    world, by_key = state, {a.key: a for a in actions}
    for key in schedule.order:
        a = by_key[key]
        failing = [t for t in a.precondition_terms if not World(world).holds(parse_formula(t), {})]
        if failing:
            raise PropertyFailure(
                f"run one at a time in the schedule's order {list(schedule.order)}, {key} cannot "
                f"start: {term_str(failing[0])} does not hold",
                expected="every action executable in turn",
                got=term_str(failing[0]),
            )
        world = world.updated(schedule.effects[key])
    if not World(world).holds(task, {}):
        raise PropertyFailure(
            f"the schedule's order {list(schedule.order)}, run one at a time, does not reach the task",
            expected="the task holds",
            got="it does not",
        )
    if schedule.makespan > schedule.sequential_makespan + 1e-9:
        raise PropertyFailure(
            f"the schedule takes {schedule.makespan} s, the actions one after the other "
            f"{schedule.sequential_makespan} s",
            expected=f"<= {schedule.sequential_makespan}",
            got=schedule.makespan,
        )
