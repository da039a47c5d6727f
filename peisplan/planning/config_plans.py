"""Configuration plans (Chapter 5): from a task to a sequence of configurations.

Pure: no I/O. The entry point is :func:`plan_task`; the three couplings of Section 5.3 are its
``mode``:

``loose`` (the default, Section 5.4 and Figure 5.2)
    1. the action planner (:mod:`peisplan.planning.action_planner`) gives its cheapest action plan;
    2. :func:`generate_configuration_plan` (Algorithm 5.2) turns it into a configuration plan or
       reports ``P_max``, the furthest action that had no configuration, and its position;
    A. that action is removed from the planner's transition graph *in the state it was planned
       in* (Section 5.4.4), and the loop goes back to 1 — until a configuration plan is found or
       the action planner has no plan left within its bound. By default (``removal=
       "configuration"``) the action is removed in every state that agrees with that one on all
       the facts configuration planning for it can read (:class:`ConfigurationReads`): they have
       no configuration either, so the loop need not try them one by one; ``removal="edge"``
       removes the one edge, as the thesis does.
``independent`` (Section 5.3.1)
    plans actions only; configurations are left to execution time, so every step carries
    ``configuration = None``.
``integrated`` (Section 5.3.2)
    one A* search over configuration plans: the configuration planner is called for every action
    the action planner considers (every applicable action of every expanded state), an action
    without configurations is no edge, and a successor state is the state after the
    configuration's postconditions. It returns a plan cheapest in action cost and, among those,
    in total configuration cost (lexicographic A*; the action planner's heuristic is admissible
    for the first component, zero for the second). Actions are applicable in the state the
    configurations predict. When functionalities' postconditions set predicates that action
    preconditions or the task read, the action-only relaxation is no bound there and the search
    runs without a heuristic (uniform cost), so this coupling stays optimal.

Algorithm 5.2 as implemented: for each action, in the predicted state ``s``, up to ``r``
configurations are generated in cost order (``r = None``: all of them, bounded by ``n`` =
``max_functionalities``). A configuration for an action carries the action's ground
preconditions and results (LANGUAGE.md 9): its members may not contradict the results
(``fixed_post``), it must hold a terminating functionality, and the action's own preconditions must
hold in ``s`` (they do in the action planner's states; they are re-checked because configurations
may set more than the action predicts). The successor state applies the configuration's
postconditions — the action's results plus its members' — and then returns every resource to its
maximum (footnote 3: for every step after the first, ``AVAIL = MAX``). When the rest of the plan
fails after configuration ``c``, every configuration with the same postconditions as ``c`` is
dropped (REMOVE-CONFS-WITH-EQUAL-POSTCONDS: it would lead to the same state). Configurations are
generated once per (state, action) and kept; ``configurations_generated`` counts generations, not
re-uses.

Guarantees. Every returned plan is admissible step by step (Definition 5.2: each configuration is
information, causal and resource admissible in the state it will run in, resources at MAX after
the first step) and achieves the task in its final state (Theorem 5.7). Completeness up to the
bounds ``m`` (plan length) and ``n`` (functionalities per configuration) is Theorem 5.8: the
default loop is complete when ``r`` is unbounded and configurations set no state variable beyond
their action's results — then the state the action planner predicts is the state the
configurations run in, so removing an edge removes only plans without configurations. (The
thesis's algorithm has this limitation: when a configuration sets more than its action predicts,
two plans can reach the same planner state with different predicted states, and the removal made
for one loses the other; the reason then says so. ``tests/test_config_plans.py`` has such a case.)
Within these conditions the loop's plan is also a cheapest one (by action cost) among all
admissible configuration plans of at most ``m`` actions. With ``iterative_deepening`` the search does not
stop there: when the loop gives up, every action plan of at most ``m`` actions is tried with every
configuration of at most ``n`` functionalities, for ``m + n = 1, 2, …`` up to the bounds, which is
complete without that assumption.
"""
from __future__ import annotations

import time
from dataclasses import replace
from enum import StrEnum

from ..lang.formulas import holds
from ..lang.model import FALSE_VALUES
from ..lang.terms import term_str
from .action_planner import DEFAULT_MAX_LENGTH, ActionPlanner, PlannerStats, check_bounds
from .actions import (
    UNIVERSE,
    Successors,
    advance,
    dynamic_predicates,
    has_compound_terms,
    precondition_reads,
    state_key,
)
from .config_planner import SearchStats, plan_configurations
from .heuristics import DEFAULT_HEURISTIC, make_heuristic
from .heuristics.blind import Blind
from .results import TASK_FAILS, Failure, FailureKind, Status, Step, TaskResult, TaskStats
from .search import INF, Deadline, Lexicographic, PlanningTimeout, astar


class Mode(StrEnum):
    """The coupling of action and configuration planning (Section 5.3)."""

    LOOSE = "loose"
    INDEPENDENT = "independent"
    INTEGRATED = "integrated"


class Removal(StrEnum):
    """What step A of the loop removes when an action has no configuration."""

    EDGE = "edge"                        # that action in that state (Section 5.4.4)
    CONFIGURATION = "configuration"      # that action in every state configuration planning cannot tell apart


MODES = tuple(m.value for m in Mode)
DEFAULT_CONFIGS_PER_ACTION = 3
DEFAULT_DEEPENING_FUNCTIONALITIES = 12


# --------------------------------------------------------------------------- configurations per action

class ConfigurationGenerator:
    """GENERATE-CONFIGURATIONS(a, s, D, r): cached, counted calls of the configuration planner."""

    def __init__(self, domain, *, r=DEFAULT_CONFIGS_PER_ACTION, max_functionalities=None,
                 stats: TaskStats | None = None, deadline: float | None = None):
        self.domain = domain
        self.r = r
        self.max_functionalities = max_functionalities
        self.stats = stats if stats is not None else TaskStats()
        self.deadline = deadline
        self._cache: dict = {}

    def __call__(self, action, state, *, key=None, max_functionalities=None, r="default") -> tuple:
        """``(configurations, reason)``; reason says why there are none."""
        n = self.max_functionalities if max_functionalities is None else max_functionalities
        r = self.r if r == "default" else r
        ck = (key if key is not None else state_key(state), action, n, r)
        hit = self._cache.get(ck)
        if hit is not None:
            self.stats.configuration_reuses += 1
            return hit
        if self.deadline is not None and time.monotonic() > self.deadline:
            raise PlanningTimeout("timed out while generating configurations")
        if not action.execute:
            out = ((), "the action has no :execute goal, so no configuration can perform it")
        elif not action.holds_in(state):
            out = ((), "its preconditions do not hold in the state the configuration plan predicts")
        else:
            self.stats.configuration_calls += 1
            s = SearchStats()
            configs = plan_configurations(self.domain, state, list(action.execute), top=r, max_functionalities=n,
                                          require_terminating=True, fixed_post=dict(action.effects), stats=s)
            self.stats.configurations_generated += len(configs)
            predicted = state.updated(action.effects)
            self.stats.diverging_configurations += sum(
                any(not _same_value(predicted.value(k), v) for k, v in c.postconditions) for c in configs)
            configs = tuple(replace(c, extra_preconditions=action.preconditions,
                                    extra_postconditions=tuple(action.effects)) for c in configs)
            goal = " ".join(term_str(g) for g in action.execute)
            out = (configs, None if configs else f"no admissible configuration for {goal}: {s.reason}")
        self._cache[ck] = out
        return out


def _same_value(actual, value) -> bool:
    if value in FALSE_VALUES:
        return actual is None or actual in FALSE_VALUES
    return actual == value


def _posts(c) -> frozenset:
    return frozenset(c.postconditions)


# --------------------------------------------------------------------------- Algorithm 5.2

def generate_configuration_plan(actions, state, task, generate, *, max_functionalities=None, r="default"):
    """Algorithm 5.2 on an action plan: ``(steps, None)`` on success, ``(None, Failure)`` otherwise.

    ``generate`` is a :class:`ConfigurationGenerator`; ``state`` is the initial state ``s_0``.
    """
    actions = tuple(actions)

    def gcp(i, s):
        if i == len(actions):
            return (() if holds(task, {}, s) else None), None
        a = actions[i]
        pmax = Failure(a, i + 1, TASK_FAILS + " in the state the configurations' postconditions predict",
                       actions, s, FailureKind.TASK_FAILS)
        configs, reason = generate(a, s, max_functionalities=max_functionalities, r=r)
        if not configs:
            return None, Failure(a, i + 1, reason, actions, s)
        pending = list(configs)
        while pending:
            c = pending.pop(0)
            rest, failure = gcp(i + 1, advance(s, c.postconditions))
            if rest is not None:
                alternatives = tuple(x for x in configs if x is not c)
                return (Step(a, c, alternatives, s),) + rest, None
            pending = [x for x in pending if _posts(x) != _posts(c)]
            if failure is not None and failure.position > pmax.position:
                pmax = failure
        return None, pmax

    return gcp(0, state)


# --------------------------------------------------------------------------- the couplings

def plan_task(domain, state, task, *, mode: Mode | str = Mode.LOOSE, configs_per_action=DEFAULT_CONFIGS_PER_ACTION,
              max_length: int = DEFAULT_MAX_LENGTH, max_functionalities=None, iterative_deepening: bool = False,
              timeout: float | None = None, heuristic: str = DEFAULT_HEURISTIC,
              removal: Removal | str = Removal.CONFIGURATION, generator=None, edge_only=None,
              action_planner=None) -> TaskResult:
    """A configuration plan for ``task`` (a formula) from ``state`` (Figure 5.2 and Section 5.3).

    ``configs_per_action`` is ``r`` (None: all, bounded by ``max_functionalities``). ``removal`` is
    what step A of the loop removes when an action has no configuration: ``"edge"`` — that action
    in that state only (Section 5.4.4); ``"configuration"`` (default) — that action in every state
    that agrees with it on everything configuration planning for it reads (see
    :class:`ConfigurationReads`), which removes only edges that would fail the same way.
    ``heuristic`` names a registered heuristic (:mod:`peisplan.planning.heuristics`).

    ``action_planner`` is the factory of the action planner the loop calls (loose and independent
    modes; default :class:`peisplan.planning.action_planner.ActionPlanner`), called as
    ``action_planner(domain, state, task, max_length=…, heuristic=…, deadline=…)``; what it must
    provide is :class:`peisplan.planning.action_planner.ActionPlannerProtocol`. The integrated
    coupling searches configuration plans itself and takes none.

    Execution plugs in two hooks: ``generator`` builds the configuration generator (default
    :class:`ConfigurationGenerator`, called with the same keywords), and ``edge_only(state)`` says
    that a failure in ``state`` is particular to it (an instance excluded there), so only that edge
    is removed.
    """
    mode, removal = _option(Mode, mode, "mode"), _option(Removal, removal, "removal")
    if action_planner is not None and mode is Mode.INTEGRATED:
        raise ValueError("the integrated coupling searches configuration plans itself: an action planner plugs "
                         "into the loose and independent couplings")
    start = time.monotonic()
    deadline = start + timeout if timeout is not None else None
    stats = TaskStats()
    result = TaskResult(task=task, mode=mode, steps=(), cost=None, stats=stats)
    planner_stats = None
    try:
        generate = (generator or ConfigurationGenerator)(domain, r=configs_per_action,
                                                         max_functionalities=max_functionalities, stats=stats,
                                                         deadline=deadline)
        if mode is Mode.INTEGRATED:
            planner_stats = PlannerStats()
            _integrated(domain, state, generate, result, max_length, heuristic, deadline, planner_stats)
        else:
            planner = (action_planner or ActionPlanner)(domain, state, task, max_length=max_length,
                                                        heuristic=heuristic, deadline=deadline)
            planner_stats = planner.stats
            if mode is Mode.INDEPENDENT:
                _independent(planner, result, max_length)
            else:
                reads = ConfigurationReads(domain, state) if removal is Removal.CONFIGURATION else None
                _loose(planner, generate, result, max_length, reads, edge_only)
                if not result.ok and iterative_deepening:
                    _deepening(planner, generate, result, max_length, max_functionalities)
                elif not result.ok and stats.diverging_configurations and result.failures:
                    result.reason += ("; note: some configurations set state variables their actions do not "
                                      "predict, so removing an action in the planner's state may have lost a plan "
                                      "(--iterative-deepening searches without that assumption)")
    except PlanningTimeout as exc:
        last = f"; the last failure: {result.failures[-1].describe()}" if result.failures else ""
        result.fail(Status.TIMEOUT, f"{exc} ({timeout:g} s){last}")
    if planner_stats is not None:
        stats.planner = planner_stats.as_dict()
    stats.seconds = time.monotonic() - start
    return result


def _option(kind, value, what: str):
    try:
        return kind(value)
    except ValueError:
        raise ValueError(f"unknown {what} {value!r}") from None


class ConfigurationReads:
    """The dynamic predicates configuration planning for an action can read.

    GENERATE-CONFIGURATIONS(a, s) depends on ``s`` only through the facts of the predicates that
    the preconditions of the methods and functionalities reachable from ``a``'s ``:execute``
    goals read, the action's own preconditions, ``cost`` and ``re`` — and of those only the ones
    some action writes (plus ``re``, which footnote 3 rewrites) differ between states — and, when
    a precondition may enumerate the universe of terms (a negation or equality over unbound
    variables, ``forall``), on the universe. So when ``a`` has no configuration in ``s``, it has
    none in any state with the same facts of these predicates (and the same universe). None when
    an equality could read a state variable through a variable bound to a compound term.
    """

    def __init__(self, domain, state):
        self.domain = domain
        self.written = dynamic_predicates(domain)
        self.compound = has_compound_terms(domain, state)
        self._cache: dict = {}

    def __call__(self, action):
        key = (action.op.precond, tuple(g[0] for g in action.execute))     # all that _compute reads of it
        if key not in self._cache:
            self._cache[key] = self._compute(action)
        return self._cache[key]

    def _compute(self, action):
        preds = {"cost", "re", "funct", "failed"}
        todo, seen = [g[0] for g in action.execute], set()
        preconds = [action.op.precond]
        while todo:
            name = todo.pop()
            if name in seen:
                continue
            seen.add(name)
            if name in self.domain.functionalities:
                preconds.append(self.domain.functionalities[name].precond)
            for m in self.domain.methods.get(name, ()):
                preconds.append(m.precond)
                todo.extend(t[0] for _, t in m.body)
        universe = False
        for pre in preconds:
            read, var_operand, whole = precondition_reads(pre)
            if var_operand and self.compound:
                return None
            universe |= whole
            preds |= read
        return tuple(sorted(preds & self.written)) + ((UNIVERSE,) if universe else ())


def _no_plan(unreachable: bool, max_length, failures) -> tuple:
    """``(status, reason)`` when the action planner has no (more) plans."""
    if unreachable:
        return Status.UNSOLVABLE, ("the task is unreachable: no sequence of actions can make it true, even ignoring "
                                   "what actions undo")
    if not failures:
        return Status.BOUND_EXHAUSTED, f"no action plan of at most {max_length} actions achieves the task"
    return Status.NO_CONFIGURATION, (
        f"no configuration plan: {len(failures)} action plan(s) had an action without configurations and the "
        f"action planner has no other plan of at most {max_length} actions; the last failure: "
        f"{failures[-1].describe()}")


def _found(planner) -> Status:
    return Status.OPTIMAL if planner.optimal else Status.SOLVED


def _independent(planner, result, max_length) -> None:
    plan = planner.plan()
    result.stats.action_plans = int(plan is not None)
    if plan is None:
        result.fail(*_no_plan(planner.unreachable, max_length, []))
        return
    result.succeed((Step(a, None, (), s) for a, s in zip(plan.actions, plan.states)), plan.cost, _found(planner))


def _loose(planner, generate, result, max_length, reads=None, edge_only=None) -> None:
    """The loop of Figure 5.2 (steps 1, 2, A)."""
    while True:
        plan = planner.plan()
        if plan is None:
            result.fail(*_no_plan(planner.unreachable, max_length, result.failures))
            return
        result.stats.action_plans += 1
        steps, failure = generate_configuration_plan(plan.actions, plan.states[0], result.task, generate)
        if steps is not None:
            result.succeed(steps, plan.cost, _found(planner))
            return
        result.failures.append(failure)
        k = failure.position - 1
        s, a = plan.states[k], plan.actions[k]
        if (reads is not None and failure.state is not None and failure.kind is FailureKind.NO_CONFIGURATION
                and state_key(failure.state) == state_key(s) and not (edge_only and edge_only(s))):
            planner.remove_where(s, a, reads(a))
        else:
            planner.remove(s, a)


def _deepening(planner, generate, result, max_length, max_functionalities) -> None:
    """Theorem 5.8: every plan of at most m actions with configurations of at most n functionalities,
    for m + n = 1, 2, … (all configurations per action, no edge removal)."""
    if not hasattr(planner, "iter_plans"):
        raise ValueError("iterative deepening needs an action planner that enumerates plans (iter_plans)")
    n_max = max_functionalities or DEFAULT_DEEPENING_FUNCTIONALITIES
    tried = 0
    for total in range(1, max_length + n_max + 1):
        for m in range(max(0, total - n_max), min(max_length, total - 1) + 1):
            n = total - m
            for plan in planner.iter_plans(m):
                tried += 1
                result.stats.action_plans += 1
                steps, failure = generate_configuration_plan(plan.actions, plan.states[0], result.task, generate,
                                                             max_functionalities=n, r=None)
                if steps is not None:
                    result.succeed(steps, plan.cost, _found(planner))
                    result.stats.deepening = {"m": m, "n": n, "action_plans": tried}
                    return
    result.stats.deepening = {"m": max_length, "n": n_max, "action_plans": tried}
    result.reason = (f"{result.reason}; iterative deepening found no configuration plan with at most {max_length} "
                     f"actions and {n_max} functionalities per configuration")


def _configurations_write_what_actions_read(domain, task) -> bool:
    """Do functionality postconditions set predicates that action preconditions or the task read?"""
    written = {k[0] for op in domain.functionalities.values() for k, _ in op.postcond}
    if not written:
        return False
    read = set(precondition_reads((task,))[0])
    for alts in domain.actions.values():
        for op in alts:
            read |= precondition_reads(op.precond)[0]
    return bool(written & read)


def _integrated(domain, state, generate, result, max_length, heuristic, deadline, stats) -> None:
    """Section 5.3.2: A* directly over configuration plans, lexicographic in (action cost, configuration
    cost); ``stats`` are the search's :class:`PlannerStats`."""
    check_bounds(domain, max_length)
    task = result.task
    h_actions = make_heuristic(heuristic, domain, state, task)
    h = h_actions
    if _configurations_write_what_actions_read(domain, task):
        h = Blind(domain, state, task)            # the action-only relaxation would not be a bound
    successors_of = Successors(domain, state)
    root = state_key(state)
    h0 = h(state)
    nodes = {root: (state, h0, holds(task, {}, state))}
    stats.states, stats.heuristic_evaluations = 1, 1
    if h0 == INF:
        result.fail(*_no_plan(True, max_length, []))
        return
    first_without = []                            # an action without configurations, and why

    def successors(key):
        s = nodes[key][0]
        for a in successors_of(domain, s, key):
            configs, reason = generate(a, s, key=key)
            if not configs:
                if not first_without:
                    first_without.append((a, reason))
                continue
            seen = set()
            for c in configs:
                posts = _posts(c)
                if posts in seen:
                    continue
                seen.add(posts)
                succ = advance(s, c.postconditions)
                skey = state_key(succ)
                if skey == key:
                    continue
                if skey not in nodes:
                    nodes[skey] = (succ, h(succ), holds(task, {}, succ))
                    stats.heuristic_evaluations += 1
                sh = nodes[skey][1]
                if sh != INF:
                    yield (a, c, configs), skey, Lexicographic((a.cost, c.cost)), Lexicographic((sh, 0))

    def is_goal(key):
        stats.states = len(nodes)                 # the states known when the last one was taken
        return nodes[key][2]

    found = next(astar(root, Lexicographic((h0, 0)), successors, is_goal, max_depth=max_length,
                       zero=Lexicographic((0, 0)), deadline=Deadline(deadline, "timed out in the integrated search",
                                                                      every=16), counts=stats), None)
    if found is not None:
        stats.expanded += 1                       # the goal state, taken from the queue
        steps = [Step(a, c, tuple(x for x in configs if x is not c), nodes[k][0])
                 for k, (a, c, configs) in zip(found.keys, found.labels)]
        result.succeed(steps, found.cost[0], Status.OPTIMAL if h.admissible else Status.SOLVED)
        result.stats.action_plans = 1
        return
    result.stats.action_plans = 0
    if not first_without:
        result.fail(*_no_plan(h_actions(state) == INF, max_length, []))
    else:
        a, reason = first_without[0]
        result.fail(Status.NO_CONFIGURATION, f"no configuration plan of at most {max_length} actions achieves the "
                    f"task (the integrated search dropped every action without configurations, e.g. {a}: {reason})")
