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

import heapq
import time
from dataclasses import dataclass, field, replace

from ..lang.formulas import holds
from ..lang.model import FALSE_VALUES
from .action_planner import DEFAULT_MAX_LENGTH, INF, UNIVERSE, ActionPlanner, PlanningTimeout, advance, state_key
from .config_planner import SearchStats, plan_configurations

MODES = ("loose", "independent", "integrated")
DEFAULT_CONFIGS_PER_ACTION = 3
DEFAULT_DEEPENING_FUNCTIONALITIES = 12
TASK_FAILS = "the task does not hold"


@dataclass(frozen=True)
class Step:
    """One step of a configuration plan: the action, its configuration and the state before it."""

    action: object                       # GroundAction
    configuration: object | None         # Configuration (None in independent mode)
    alternatives: tuple                  # the other configurations generated for it, cost order
    state: object                        # State the configuration was generated for


@dataclass(frozen=True)
class Failure:
    """``P_max`` of one action plan: the furthest action without a configuration, 1-based."""

    action: object
    position: int
    reason: str
    plan: tuple                          # the action plan's actions
    state: object = field(default=None, compare=False)   # the predicted state it failed in

    def describe(self) -> str:
        plan = " ".join(str(a) for a in self.plan)
        if self.reason.startswith(TASK_FAILS):
            return (f"after {self.action} at position {self.position} of the action plan [{plan}], "
                    f"{self.reason}")
        return (f"no configuration for {self.action} at position {self.position} of the action plan "
                f"[{plan}]: {self.reason}")


@dataclass
class TaskStats:
    action_plans: int = 0
    configurations_generated: int = 0
    configuration_calls: int = 0
    configuration_reuses: int = 0
    diverging_configurations: int = 0     # set state variables their action does not predict
    seconds: float = 0.0
    planner: dict = field(default_factory=dict)
    deepening: dict | None = None


@dataclass
class TaskResult:
    """What :func:`plan_task` found: the steps (empty when it failed) and why it failed."""

    task: object
    mode: str
    steps: tuple
    cost: float | int | None
    stats: TaskStats
    failures: list = field(default_factory=list)
    reason: str | None = None
    timed_out: bool = False

    @property
    def ok(self) -> bool:
        return self.reason is None

    @property
    def actions(self) -> list:
        return [s.action for s in self.steps]

    @property
    def configuration_cost(self):
        if not self.steps or any(s.configuration is None for s in self.steps):
            return None
        return sum(s.configuration.cost for s in self.steps)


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
            goal = " ".join(_text(g) for g in action.execute)
            out = (configs, None if configs else f"no admissible configuration for {goal}: {s.reason}")
        self._cache[ck] = out
        return out


def _same_value(actual, value) -> bool:
    if value in FALSE_VALUES:
        return actual is None or actual in FALSE_VALUES
    return actual == value


def _text(term) -> str:
    from ..lang.terms import term_str
    return term_str(term)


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
                       actions, s)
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

def plan_task(domain, state, task, *, mode: str = "loose", configs_per_action=DEFAULT_CONFIGS_PER_ACTION,
              max_length: int = DEFAULT_MAX_LENGTH, max_functionalities=None, iterative_deepening: bool = False,
              timeout: float | None = None, heuristic: str = "hmax", removal: str = "configuration",
              generator=None, edge_only=None) -> TaskResult:
    """A configuration plan for ``task`` (a formula) from ``state`` (Figure 5.2 and Section 5.3).

    ``configs_per_action`` is ``r`` (None: all, bounded by ``max_functionalities``). ``removal`` is
    what step A of the loop removes when an action has no configuration: ``"edge"`` — that action
    in that state only (Section 5.4.4); ``"configuration"`` (default) — that action in every state
    that agrees with it on everything configuration planning for it reads (see
    :func:`configuration_reads`), which removes only edges that would fail the same way.

    Execution plugs in two hooks: ``generator`` builds the configuration generator (default
    :class:`ConfigurationGenerator`, called with the same keywords), and ``edge_only(state)`` says
    that a failure in ``state`` is particular to it (an instance excluded there), so only that edge
    is removed.
    """
    if mode not in MODES:
        raise ValueError(f"unknown mode {mode!r}")
    if removal not in ("edge", "configuration"):
        raise ValueError(f"unknown removal {removal!r}")
    start = time.monotonic()
    deadline = start + timeout if timeout is not None else None
    stats = TaskStats()
    result = TaskResult(task=task, mode=mode, steps=(), cost=None, stats=stats)
    planner = None
    try:
        planner = ActionPlanner(domain, state, task, max_length=max_length, heuristic=heuristic, deadline=deadline)
        generate = (generator or ConfigurationGenerator)(domain, r=configs_per_action,
                                                         max_functionalities=max_functionalities, stats=stats,
                                                         deadline=deadline)
        if mode == "independent":
            _independent(planner, result, max_length)
        elif mode == "integrated":
            _integrated(domain, planner, generate, result, max_length, deadline)
        else:
            reads = ConfigurationReads(domain, state) if removal == "configuration" else None
            _loose(planner, generate, result, max_length, reads, edge_only)
            if not result.ok and iterative_deepening:
                _deepening(planner, generate, result, max_length, max_functionalities)
            elif not result.ok and stats.diverging_configurations and result.failures:
                result.reason += ("; note: some configurations set state variables their actions do not predict, "
                                  "so removing an action in the planner's state may have lost a plan "
                                  "(--iterative-deepening searches without that assumption)")
    except PlanningTimeout as exc:
        result.steps, result.cost, result.timed_out = (), None, True
        last = f"; the last failure: {result.failures[-1].describe()}" if result.failures else ""
        result.reason = f"{exc} ({timeout:g} s){last}"
    if planner is not None:
        stats.planner = planner.stats.as_dict()
    stats.seconds = time.monotonic() - start
    return result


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
        from .action_planner import _has_compound
        self.domain = domain
        self.written = {k[0] for alts in domain.actions.values() for op in alts for k, _ in op.results} | {"re"}
        self.compound = _has_compound(domain, state)
        self._cache: dict = {}

    def __call__(self, action):
        key = (id(action.op), tuple(g[0] for g in action.execute))
        if key not in self._cache:
            self._cache[key] = self._compute(action)
        return self._cache[key]

    def _compute(self, action):
        from .action_planner import _reads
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
            read, var_operand, whole = _reads(pre)
            if var_operand and self.compound:
                return None
            universe |= whole
            preds |= read
        return tuple(sorted(preds & self.written)) + ((UNIVERSE,) if universe else ())


def _no_plan_reason(planner, max_length, failures) -> str:
    if planner.unreachable:
        return ("the task is unreachable: no sequence of actions can make it true, even ignoring what actions "
                "undo")
    if not failures:
        return f"no action plan of at most {max_length} actions achieves the task"
    return (f"no configuration plan: {len(failures)} action plan(s) had an action without configurations and the "
            f"action planner has no other plan of at most {max_length} actions; the last failure: "
            f"{failures[-1].describe()}")


def _independent(planner, result, max_length) -> None:
    plan = planner.plan()
    result.stats.action_plans = int(plan is not None)
    if plan is None:
        result.reason = _no_plan_reason(planner, max_length, [])
        return
    result.steps = tuple(Step(a, None, (), s) for a, s in zip(plan.actions, plan.states))
    result.cost = plan.cost


def _loose(planner, generate, result, max_length, reads=None, edge_only=None) -> None:
    """The loop of Figure 5.2 (steps 1, 2, A)."""
    while True:
        plan = planner.plan()
        if plan is None:
            result.reason = _no_plan_reason(planner, max_length, result.failures)
            return
        result.stats.action_plans += 1
        steps, failure = generate_configuration_plan(plan.actions, plan.states[0], result.task, generate)
        if steps is not None:
            result.steps, result.cost, result.reason = steps, plan.cost, None
            return
        result.failures.append(failure)
        k = failure.position - 1
        s, a = plan.states[k], plan.actions[k]
        if (reads is not None and failure.state is not None and not failure.reason.startswith(TASK_FAILS)
                and state_key(failure.state) == state_key(s) and not (edge_only and edge_only(s))):
            planner.remove_where(s, a, reads(a))
        else:
            planner.remove(s, a)


def _deepening(planner, generate, result, max_length, max_functionalities) -> None:
    """Theorem 5.8: every plan of at most m actions with configurations of at most n functionalities,
    for m + n = 1, 2, … (all configurations per action, no edge removal)."""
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
                    result.steps, result.cost, result.reason = steps, plan.cost, None
                    result.stats.deepening = {"m": m, "n": n, "action_plans": tried}
                    return
    result.stats.deepening = {"m": max_length, "n": n_max, "action_plans": tried}
    result.reason = (f"{result.reason}; iterative deepening found no configuration plan with at most {max_length} "
                     f"actions and {n_max} functionalities per configuration")


def _zero(state) -> int:
    return 0


def _configurations_write_what_actions_read(domain, task) -> bool:
    """Do functionality postconditions set predicates that action preconditions or the task read?"""
    from .action_planner import _reads
    written = {k[0] for op in domain.functionalities.values() for k, _ in op.postcond}
    if not written:
        return False
    read = set(_reads((task,))[0])
    for alts in domain.actions.values():
        for op in alts:
            read |= _reads(op.precond)[0]
    return bool(written & read)


def _integrated(domain, planner, generate, result, max_length, deadline) -> None:
    """Section 5.3.2: A* directly over configuration plans."""
    root_state = planner.root.state
    heuristic = planner.h
    if _configurations_write_what_actions_read(domain, result.task):
        heuristic = _zero                         # the action-only relaxation would not be a bound
    h0 = heuristic(root_state)
    if h0 == INF:
        result.reason = _no_plan_reason(planner, max_length, [])
        return
    nodes = {planner.root.key: (root_state, h0, planner.root.goal)}
    heap = [(h0, 0, h0, 0, 0, 0, planner.root.key, None)]
    done: dict = {}
    seq = expanded = 0
    any_edge_without_config = None
    while heap:
        f, g2, h, _, g, depth, key, path = heapq.heappop(heap)
        if done.get(key, INF) <= depth:
            continue
        done[key] = depth
        state, _, goal = nodes[key]
        planner.stats.expanded += 1
        planner.stats.states = len(nodes)
        if goal:
            steps = []
            while path is not None:
                path, k, a, c, alts = path
                steps.append(Step(a, c, alts, nodes[k][0]))
            steps.reverse()
            result.steps, result.cost, result.reason = tuple(steps), g, None
            result.stats.action_plans = 1
            return
        expanded += 1
        if deadline is not None and expanded % 16 == 0 and time.monotonic() > deadline:
            raise PlanningTimeout("timed out in the integrated search")
        if depth >= max_length:
            continue
        for a in planner.applicable(state, key):
            configs, reason = generate(a, state, key=key)
            if not configs:
                any_edge_without_config = any_edge_without_config or (a, reason)
                continue
            seen = set()
            for c in configs:
                posts = _posts(c)
                if posts in seen:
                    continue
                seen.add(posts)
                succ = advance(state, c.postconditions)
                skey = state_key(succ)
                if skey == key:
                    continue
                if skey not in nodes:
                    nodes[skey] = (succ, heuristic(succ), holds(result.task, {}, succ))
                    planner.stats.heuristic_evaluations += 1
                sh = nodes[skey][1]
                if sh == INF or done.get(skey, INF) <= depth + 1:
                    continue
                seq += 1
                planner.stats.generated += 1
                alts = tuple(x for x in configs if x is not c)
                heapq.heappush(heap, (g + a.cost + sh, g2 + c.cost, sh, seq, g + a.cost, depth + 1, skey,
                                      (path, key, a, c, alts)))
    result.stats.action_plans = 0
    if any_edge_without_config is None:
        result.reason = _no_plan_reason(planner, max_length, [])
    else:
        a, reason = any_edge_without_config
        result.reason = (f"no configuration plan of at most {max_length} actions achieves the task (the integrated "
                         f"search dropped every action without configurations, e.g. {a}: {reason})")
