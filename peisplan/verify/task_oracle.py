"""The Chapter 5 oracle: brute force over configuration plans, and a step-by-step plan checker.

Written from Definitions 5.1-5.3, footnote 3 and LANGUAGE.md Section 9, sharing no code with the
planner (nothing here imports ``peisplan.planning.action_planner``, ``peisplan.planning.config_plans``,
``peisplan.planning.config_planner``, ``peisplan.planning.configuration``, ``peisplan.lang.formulas`` or
``peisplan.planning.merge``): actions are read with :class:`~peisplan.verify.semantics.World`, the
configurations of an action with the Chapter 4 oracle :func:`~peisplan.verify.oracle.explore`.

The semantics. A ground action (an operator binding its preconditions in the state) is
applicable in a state. A configuration for it solves its ``:execute`` goals in that state (so it
is admissible there), holds a terminating functionality and sets no state variable to a value
other than the action's results give. The next state is the state with the action's results and
the members' postconditions applied, every ``(re … AVAIL MAX)`` back at ``AVAIL = MAX``: only the
first step sees the resources the initial state says are busy (footnote 3). A configuration plan
of at most ``m`` actions, each configuration of at most ``n`` members, solves the task when the
task holds in its last state; its cost is the sum of its actions' costs.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..errors import InputError
from ..lang.model import Fact
from ..lang.parser import parse_term
from ..lang.terms import term_str
from .canon import canonical, effect_pair
from .checker import check_configuration
from .oracle import DEFAULT_MAX_DEPTH, OracleLimit, explore
from .semantics import World, effect_text, has_vars, instantiate

DEFAULT_MAX_NODES = 200_000


# --------------------------------------------------------------------------- states and actions


def state_values(state) -> dict:
    """A parsed state as an ordered map state variable -> value."""
    return {f.key: f.value for f in state.facts}


def _facts(values: dict) -> list:
    return [Fact(k, v) for k, v in values.items()]


def _resources_at_max(values: dict) -> dict:
    """Footnote 3: after a step every resource is free again (``AVAIL = MAX``)."""
    out = {}
    for k, v in values.items():
        if k[0] == "re" and v == "t" and len(k) >= 4 and _number(k[-1]) and _number(k[-2]) and k[-2] < k[-1]:
            k = k[:-2] + (k[-1], k[-1])
        out[k] = v
    return out


def _number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def successor(values: dict, effects) -> dict:
    """The state after a step whose action results and configuration postconditions are ``effects``."""
    out = dict(values)
    for k, v in effects:
        out[k] = v
    return _resources_at_max(out)


def _key(values: dict) -> frozenset:
    return frozenset((k, "f" if v == "nil" else v) for k, v in values.items())


@dataclass(frozen=True)
class Action:
    """A ground action: its term, results, configuration goals and cost."""

    head: tuple
    results: tuple  # (key, value) terms
    execute: tuple  # goal terms
    cost: float | int

    def __str__(self) -> str:
        return term_str(self.head)


def ground_actions(domain, world: World) -> list:
    """Every ground action applicable in the world (operator file order, then binding order)."""
    out, seen = [], set()
    for alternatives in domain.actions.values():
        for op in alternatives:
            for env in world.solutions(op.precond, {}):
                a = Action(
                    instantiate((op.name,) + tuple(op.params), env),
                    tuple((instantiate(k, env), instantiate(v, env)) for k, v in op.results),
                    tuple(instantiate(g, env) for g in op.execute),
                    op.cost,
                )
                if has_vars((a.head, a.results, a.execute)) or a in seen:
                    continue
                seen.add(a)
                out.append(a)
    return out


def _effects_of(config) -> list:
    """A canonical configuration's member postconditions as (key, value) terms."""
    return [(parse_term(k), parse_term(v)) for _, effects in config.members for k, v in effects]


def _contradicts(config, results) -> str | None:
    """The first member postcondition that gives an action result another value, as text."""
    wanted = dict(effect_pair(k, v) for k, v in results)
    for name, effects in sorted(config.members):
        for k, v in sorted(effects):
            if k in wanted and wanted[k] != v:
                return f"{name} sets {k} to {v}, the action to {wanted[k]}"
    return None


def _terminating(config) -> bool:
    return any(d.get("terminating") for d in config.details)


# --------------------------------------------------------------------------- the brute force


@dataclass(frozen=True)
class OracleStep:
    action: Action
    configuration: object  # CanonicalConfiguration
    state: dict  # the state it runs in


@dataclass
class TaskOracleResult:
    cost: float | int | None  # the cheapest configuration plan's action cost; None: no plan
    plan: tuple = ()  # a cheapest plan (OracleStep …)
    states: int = 0
    nodes: int = 0

    @property
    def found(self) -> bool:
        return self.cost is not None


class _Search:
    """Configurations per (state, action), with the node budget shared by all their enumerations."""

    def __init__(self, domain, max_functionalities, max_depth, max_nodes):
        self.domain, self.n, self.max_depth, self.max_nodes = domain, max_functionalities, max_depth, max_nodes
        self.nodes = 0
        self.cache: dict = {}

    def configurations(self, values: dict, action: Action, n="bound") -> list:
        """Every configuration for ``action`` in the state (terminating, consistent with its results)."""
        n = self.n if n == "bound" else n
        ck = (_key(values), action, n)
        if ck not in self.cache:
            result = explore(
                self.domain,
                _facts(values),
                list(action.execute),
                max_functionalities=n,
                max_depth=self.max_depth,
                max_nodes=max(1, self.max_nodes - self.nodes),
            )
            self.nodes += result.nodes
            if result.truncated:
                raise OracleLimit(f"the configurations of {action} need more than {self.max_depth} expansions")
            self.cache[ck] = [
                c for c in result.configurations if _terminating(c) and _contradicts(c, action.results) is None
            ]
        return self.cache[ck]

    def steps(self, values: dict):
        """``(action, configuration, next state)`` for every step possible in the state."""
        for a in ground_actions(self.domain, World(_facts(values))):
            for c in self.configurations(values, a):
                yield a, c, successor(values, tuple(a.results) + tuple(_effects_of(c)))


def cheapest_plan(
    domain,
    state,
    task,
    *,
    max_length: int,
    max_functionalities=None,
    max_depth=DEFAULT_MAX_DEPTH,
    max_nodes=DEFAULT_MAX_NODES,
) -> TaskOracleResult:
    """The minimal action cost over every admissible configuration plan of at most ``max_length``
    actions (configurations of at most ``max_functionalities`` members) that achieves ``task``,
    with one such plan; raises :class:`OracleLimit` beyond ``max_nodes`` enumeration nodes.

    Breadth first by number of actions; a (state, depth) is dropped when the same state was
    reached with no more actions for no more cost (it can do nothing the other cannot)."""
    search = _Search(domain, max_functionalities, max_depth, max_nodes)
    start = state_values(state)
    best_cost, best_plan = (0, ()) if World(_facts(start)).holds(task, {}) else (None, ())
    seen = {_key(start): 0}
    frontier = [(start, 0, ())]
    for _depth in range(max_length):
        layer: dict = {}
        for values, cost, path in frontier:
            if best_cost is not None and cost >= best_cost:
                continue
            for a, c, nxt in search.steps(values):
                total = cost + a.cost
                k = _key(nxt)
                if seen.get(k, total + 1) <= total or (k in layer and layer[k][1] <= total):
                    continue
                layer[k] = (nxt, total, path + (OracleStep(a, c, values),))
            if search.nodes > max_nodes:
                raise OracleLimit(f"more than {max_nodes} nodes")
        frontier = []
        for k, (nxt, total, path) in layer.items():
            seen[k] = total
            frontier.append((nxt, total, path))
            if (best_cost is None or total < best_cost) and World(_facts(nxt)).holds(task, {}):
                best_cost, best_plan = total, path
        if not frontier:
            break
    return TaskOracleResult(best_cost, best_plan, len(seen), search.nodes)


# --------------------------------------------------------------------------- the plan checker


@dataclass
class PlanCheck:
    violations: list = field(default_factory=list)
    cost: float | int = 0  # the plan's action cost (of the steps that could be read)
    states: list = field(default_factory=list)  # the predicted state before each step, then the last


def _action_term(action):
    head = getattr(action, "head", action)
    if isinstance(head, str):
        head = parse_term(head, "<action>")
    if not isinstance(head, tuple) or not head or not isinstance(head[0], str):
        raise InputError(f"an action is a term (NAME args …), got {head!r}")
    return head


def replay_plan(
    domain,
    state,
    task,
    steps,
    *,
    max_length=None,
    max_functionalities=None,
    max_depth=DEFAULT_MAX_DEPTH,
    max_nodes=DEFAULT_MAX_NODES,
) -> PlanCheck:
    """Definition 5.2 step by step on a plan of ``(action, configuration)`` pairs: each action is
    applicable in the state the plan predicts, its configuration solves the action's goals there
    (admissible, terminating, consistent with the results), at most ``max_functionalities``
    members; the task holds at the end; at most ``max_length`` steps."""
    out = PlanCheck()
    search = _Search(domain, None, max_depth, max_nodes)
    values = state_values(state)
    steps = list(steps)
    if max_length is not None and len(steps) > max_length:
        out.violations.append(f"the plan has {len(steps)} actions, more than --max-length {max_length}")
    for i, step in enumerate(steps, start=1):
        out.states.append(values)
        try:
            action, config = step
            head = _action_term(action)
            cc = canonical(config)
        except (InputError, TypeError, ValueError) as exc:
            out.violations.append(f"step {i}: cannot be read as (action, configuration): {exc}")
            return out
        where = f"step {i} {term_str(head)}"
        candidates = [a for a in ground_actions(domain, World(_facts(values))) if a.head == head]
        if not candidates:
            out.violations.append(
                f"{where}: not applicable in the state the plan predicts "
                f"(its preconditions do not hold)\n    state: {state_text(values)}"
            )
            return out
        if max_functionalities is not None and len(cc.members) > max_functionalities:
            out.violations.append(
                f"{where}: the configuration has {len(cc.members)} functionalities, more than "
                f"--max-functionalities {max_functionalities}"
            )
        problems = None
        for a in candidates:
            found = _step_violations(domain, values, a, config, cc, search)
            if problems is None or len(found) < len(problems):
                problems, chosen = found, a
            if not found:
                break
        out.violations += [f"{where}: {p}" for p in problems]
        if problems:
            return out
        out.cost += chosen.cost
        values = successor(values, tuple(chosen.results) + tuple(_effects_of(cc)))
    out.states.append(values)
    if not World(_facts(values)).holds(task, {}):
        out.violations.append(f"the task does not hold in the state the plan ends in\n    state: {state_text(values)}")
    return out


def _step_violations(domain, values, action, config, cc, search) -> list:
    try:
        found = [
            str(v)
            for v in check_configuration(
                domain, _facts(values), config, require_terminating=True, extra_postconditions=action.results
            )
        ]
    except InputError as exc:
        return [f"the configuration cannot be read: {exc}"]
    clash = _contradicts(cc, action.results)
    if clash and not any(v.startswith("postcondition-conflict") for v in found):
        found.append(f"postcondition-conflict: {clash}")
    if not found and cc not in set(search.configurations(values, action, n=len(cc.members))):
        found.append(
            "the configuration does not solve the action's :execute goal "
            + " ".join(term_str(g) for g in action.execute)
            + " in this state"
        )
    return found


def check_configuration_plan(domain, state, task, steps, **bounds) -> list:
    """The violations of Definition 5.2 by a plan (empty: admissible and achieving the task)."""
    return replay_plan(domain, state, task, steps, **bounds).violations


# --------------------------------------------------------------------------- text


def state_text(values: dict, dynamic=("loc", "open", "drift", "re")) -> str:
    """The facts of the predicates plans change, on one line."""
    shown = [effect_text(k, v) for k, v in values.items() if k[0] in dynamic and v not in ("f", "nil")]
    return " ".join(shown) or "(none)"


def plan_text(steps) -> str:
    """A plan of ``(action, configuration)`` pairs or :class:`OracleStep` s, one line per step."""
    lines = []
    for i, step in enumerate(steps, start=1):
        if isinstance(step, OracleStep):
            action, config, cost = step.action.head, step.configuration, f" (cost {step.action.cost})"
        else:
            action, config, cost = step[0], step[1], ""
        try:
            members = " ".join(canonical(config).names)
        except Exception:  # shown as given: the message must not fail on bad output
            members = repr(config)[:120]
        head = action if isinstance(action, str) else term_str(getattr(action, "head", action))
        lines.append(f"  {i}. {head}{cost}  by  {members}")
    return "\n".join(lines) or "  (no step)"


__all__ = [
    "Action",
    "OracleStep",
    "PlanCheck",
    "TaskOracleResult",
    "check_configuration_plan",
    "cheapest_plan",
    "ground_actions",
    "plan_text",
    "replay_plan",
    "state_text",
    "state_values",
    "successor",
]
