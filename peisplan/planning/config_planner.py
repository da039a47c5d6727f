"""The configuration planner: Algorithm 4.2 under best-first branch-and-bound (Section 4.6).

A search node is a partial configuration: the functionalities added so far, the
channels (whose ends may still name pending goals), the goal stack, the
postconditions and resource use so far. Nodes are expanded in order of a lower
bound on the cost of any completion, ties broken by the choices made (method
alternative in file order, then binding order), so complete configurations come
out cheapest first and in the tie order of LANGUAGE.md Section 10.

Why the bound is admissible (never above the final cost of a completion): the
functionalities added stay; every pending functionality goal with a ground
name becomes a member (added or reused), so its robot and — counted once per
distinct name — its cost are due; channels can merge when their ends are
redirected (Algorithm 4.2 step 2a), so only the channels whose two ends are
already members are certain, but a channel never disappears and never changes
its port, so each port present keeps at least one channel. Every term grows
along a path, so the bound is also monotone. ``tests/test_config_planner.py``
checks the bound against exhaustive enumeration.

Bounds. A run's :class:`~peisplan.planning.budget.Budget` (time, nodes) is charged with the
partial configurations each expansion generates; when it is spent the search raises and the
configurations found so far ride on the exception (``found``). ``max_functionalities`` (None: no
bound) prunes larger partial configurations, ``max_expansions`` (default 64) ends derivations
with more method expansions (methods may recurse); the statistics count what each pruned
(``pruned_functionalities``, ``pruned_expansions``; ``pruned_size`` is their sum) and say whether
the search stopped at ``top`` with nodes left (``stopped_at_top``: more configurations may
exist), so a caller can name the bound that cut its search.
"""
from __future__ import annotations

import heapq
from dataclasses import dataclass, field
from typing import Any

from ..errors import InputError
from ..lang.formulas import ground_precondition_terms, precondition_bindings
from ..lang.terms import Var, is_ground, subst, term_str
from .budget import Budget, BudgetExceeded
from .configuration import Channel, Configuration, Instance, configuration_cost, information_problem, relabel_instance

DEFAULT_MAX_EXPANSIONS = 64


@dataclass
class SearchStats:
    expanded: int = 0
    generated: int = 0
    reused: int = 0
    dead_ends: int = 0
    pruned_bound: int = 0
    pruned_size: int = 0
    duplicates: int = 0
    configurations: int = 0
    reason: str | None = None
    pruned_functionalities: int = 0   # partial configurations over max_functionalities
    pruned_expansions: int = 0        # derivations over max_expansions method expansions
    stopped_at_top: bool = False      # ``top`` configurations found with the queue not empty

    def as_dict(self) -> dict:
        return dict(self.__dict__)


@dataclass
class _Node:
    stack: tuple                      # ((label, term), …), top first
    members: tuple                    # Instance, in the order added
    ids: dict                         # ground name -> label
    channels: frozenset               # (from_label, port, to_label)
    post: dict                        # state variable -> value set by members
    used: dict                        # resource -> units taken
    next_label: int
    path: tuple
    expansions: int
    bound: float = 0
    seq: int = 0
    extras: dict = field(default_factory=dict)

    def key(self):
        return (self.bound, self.path, self.seq)


class ConfigurationPlanner:
    """Plans configurations for goals in one domain and state (pure: no I/O)."""

    def __init__(self, domain, state, *, fixed_post: dict | None = None,
                 max_expansions: int = DEFAULT_MAX_EXPANSIONS, budget: Budget | None = None):
        self.domain = domain
        self.state = state
        self.fixed_post = dict(fixed_post or {})
        self.max_expansions = max_expansions
        self.budget = budget
        self.stats = SearchStats()
        self.failures: dict = {}
        self._seq = 0

    # ------------------------------------------------------------------ API
    def plan(self, goals: Any, *, top: int | None = None, max_functionalities: int | None = None,
             require_terminating: bool = False) -> list[Configuration]:
        """Configurations for ``goals`` in cost order (all of them when ``top`` is None).

        Raises :class:`~peisplan.planning.budget.BudgetExceeded` when the budget is spent, with the
        configurations found so far (cost order) in its ``found``.
        """
        results: list[Configuration] = []
        try:
            return self._plan(goals, results, top, max_functionalities, require_terminating)
        except BudgetExceeded as exc:
            exc.found = tuple(results)
            raise

    def _plan(self, goals: Any, results: list[Configuration], top: int | None, max_functionalities: int | None,
              require_terminating: bool) -> list[Configuration]:
        goals = tuple(check_goal(g, self.domain) for g in goals)
        budget = self.budget
        stack = tuple((f"g{i}", g) for i, g in enumerate(goals))
        root = _Node(stack=stack, members=(), ids={}, channels=frozenset(), post=dict(self.fixed_post),
                     used={}, next_label=0, path=(), expansions=0)
        root.bound = self._bound(root)
        heap = [(root.key(), root)]
        incumbents: list = []          # max-heap (negated) of the best complete costs seen
        seen, incumbent_sigs = set(), set()
        expanded = set()
        while heap:
            _, node = heapq.heappop(heap)
            if node.stack:
                state_key = _canonical(node)
                if state_key in expanded:
                    self.stats.duplicates += 1
                    continue
                expanded.add(state_key)
            if top is not None and len(incumbents) >= top and node.bound > -incumbents[0]:
                self.stats.pruned_bound += 1
                continue
            if not node.stack:
                config = node.extras["config"]
                sig = config.signature()
                if sig in seen:
                    self.stats.duplicates += 1
                    continue
                seen.add(sig)
                results.append(config)
                self.stats.configurations += 1
                if top is not None and len(results) >= top:
                    break
                continue
            self.stats.expanded += 1
            children = list(self._expand(node))
            if budget is not None:
                budget.spend(len(children))
            if not children:
                self.stats.dead_ends += 1
            for child in children:
                if max_functionalities is not None and len(child.members) > max_functionalities:
                    self.stats.pruned_size += 1
                    self.stats.pruned_functionalities += 1
                    continue
                child.bound = self._bound(child)
                if top is not None and len(incumbents) >= top and child.bound > -incumbents[0]:
                    self.stats.pruned_bound += 1
                    continue
                if not child.stack:
                    config = self._finish(child, goals, require_terminating)
                    if config is None:
                        self.stats.dead_ends += 1
                        continue
                    child.extras = {"config": config}
                    sig = config.signature()
                    if top is not None and sig not in incumbent_sigs:
                        incumbent_sigs.add(sig)
                        heapq.heappush(incumbents, -child.bound)
                        if len(incumbents) > top:
                            heapq.heappop(incumbents)
                self._seq += 1
                child.seq = self._seq
                self.stats.generated += 1
                heapq.heappush(heap, (child.key(), child))
        # nodes left in the queue, or pruned as costlier than the top ones, may hold more configurations
        self.stats.stopped_at_top = (top is not None and len(results) >= top
                                     and (bool(heap) or self.stats.pruned_bound > 0))
        return results

    def _fail(self, reason: str) -> None:
        self.failures[reason] = self.failures.get(reason, 0) + 1

    def failure_reason(self, limit: int = 3, *, max_functionalities: int | None = None,
                       max_expansions: int | None = None) -> str:
        """The most frequent reasons the search hit dead ends, for the user, and the bounds that
        pruned it (given their values)."""
        if not self.failures:
            text = "the search found no way to expand the goal"
        else:
            ranked = sorted(self.failures.items(), key=lambda kv: -kv[1])[:limit]
            text = "; ".join(reason for reason, _ in ranked)
        return text + "".join(bounds_note(self.stats, max_functionalities, max_expansions))

    # ------------------------------------------------------------------ expansion
    def _expand(self, node: _Node):
        (label, term), rest = node.stack[0], node.stack[1:]
        name = term[0]
        if name in self.domain.functionalities:
            yield from self._expand_functionality(node, label, term, rest)
        else:
            yield from self._expand_method(node, label, term, rest)

    def _expand_functionality(self, node, label, term, rest):
        op = self.domain.functionalities[term[0]]
        if is_ground(term) and term in node.ids:
            self.stats.reused += 1
            yield self._reuse(node, label, node.ids[term], rest, (0,))
            return
        sigma0 = _unify_params(op.params, term[1:])
        if sigma0 is None:
            return
        reused_heads = set()
        found = False
        for k, sigma in enumerate(precondition_bindings(op.precond, sigma0, self.state)):
            found = True
            head = subst(op.head, sigma)
            if not is_ground(head):
                continue
            if head in node.ids:
                if head not in reused_heads:
                    reused_heads.add(head)
                    self.stats.reused += 1
                    yield self._reuse(node, label, node.ids[head], rest, (k,))
                continue
            child = self._add(node, label, op, head, sigma, rest, (k,))
            if child is not None:
                yield child
        if not found:
            self._fail(f"no instance of {term_str(term)} exists whose preconditions hold")

    def _reuse(self, node, label, existing, rest, choice):
        channels = frozenset(_rename(c, label, existing) for c in node.channels)
        return _Node(stack=rest, members=node.members, ids=node.ids, channels=channels, post=node.post,
                     used=node.used, next_label=node.next_label, path=node.path + (choice,),
                     expansions=node.expansions)

    def _add(self, node, label, op, head, sigma, rest, choice):
        inputs, outputs = subst(op.inputs, sigma), subst(op.outputs, sigma)
        resources = subst(op.resources, sigma)
        effects = tuple((subst(k, sigma), subst(v, sigma)) for k, v in op.postcond)
        if not (is_ground(inputs) and is_ground(outputs) and is_ground(resources) and is_ground(effects)):
            self._fail(f"{term_str(head)} leaves a port, effect or resource unbound")
            return None
        used = dict(node.used)
        for r in resources:
            used[r] = used.get(r, 0) + 1
            avail = self.state.resource(r)[0]
            if used[r] > avail:
                self._fail(f"resource {term_str(r)} is exhausted ({avail} available)")
                return None
        post = dict(node.post)
        for key, value in effects:
            if post.get(key, value) != value:
                self._fail(f"postconditions of {term_str(head)} conflict on {term_str(key)}")
                return None
            post[key] = value
        robot, ident = head[1], head[2]
        cost = self.state.cost_of(robot, ident)
        if cost is None:
            cost = op.cost if op.cost is not None else 0
        inst = Instance(label=label, name=head, cost=cost, terminating=op.terminating, inputs=inputs,
                        outputs=outputs, preconditions=ground_precondition_terms(op.precond, sigma),
                        postconditions=effects, resources=resources)
        ids = dict(node.ids)
        ids[head] = label
        return _Node(stack=rest, members=node.members + (inst,), ids=ids, channels=node.channels, post=post,
                     used=used, next_label=node.next_label, path=node.path + (choice,),
                     expansions=node.expansions)

    def _expand_method(self, node, label, term, rest):
        if node.expansions >= self.max_expansions:
            self.stats.pruned_size += 1
            self.stats.pruned_expansions += 1
            return
        applicable = False
        for method in self.domain.methods[term[0]]:
            sigma0 = _unify_params(method.params, term[1:])
            if sigma0 is None:
                continue
            for b, sigma in enumerate(precondition_bindings(method.precond, sigma0, self.state)):
                applicable = True
                child = self._apply_method(node, label, method, sigma, rest, (method.alternative, b))
                if child is not None:
                    yield child
        if not applicable:
            self._fail(f"no method for {term_str(term)} has preconditions that hold")

    def _apply_method(self, node, label, method, sigma, rest, choice):
        n = node.next_label
        fresh = {}
        for body_label, _ in method.body:
            fresh[body_label] = f"n{n}"
            n += 1
        body = []
        for body_label, t in method.body:
            t = subst(t, sigma)
            if t[0] not in self.domain.functionalities and not is_ground(t):
                return None
            body.append((fresh[body_label], t))
        ins = [(fresh[lb], subst(p, sigma)) for lb, p in method.inputs]
        outs = [(fresh[lb], subst(p, sigma)) for lb, p in method.outputs]
        channels = set()
        for src, port, dst in node.channels:
            # Section 4.4 clause (4): reconnect each end that is the expanded element (both, for a loop)
            sources = [lb for lb, p in outs if p == port] if src == label else [src]
            targets = [lb for lb, p in ins if p == port] if dst == label else [dst]
            if not sources or not targets:
                return None
            channels.update((s, port, t) for s in sources for t in targets)
        for src, dst, port in method.channels:
            port = subst(port, sigma)
            if not is_ground(port):
                return None
            channels.add((fresh[src], port, fresh[dst]))
        return _Node(stack=tuple(body) + rest, members=node.members, ids=node.ids, channels=frozenset(channels),
                     post=node.post, used=node.used, next_label=n, path=node.path + (choice,),
                     expansions=node.expansions + 1)

    # ------------------------------------------------------------------ cost
    def _bound(self, node: _Node):
        labels = {f.label for f in node.members}
        robots = {f.robot for f in node.members}
        cost = sum(f.cost for f in node.members)
        pending = set()
        for _, term in node.stack:
            op = self.domain.functionalities.get(term[0])
            if op is None:
                continue
            if len(term) > 1 and is_ground(term[1]):
                robots.add(term[1])
            if is_ground(term) and term not in node.ids and term not in pending:
                pending.add(term)
                c = self.state.cost_of(term[1], term[2]) if len(term) > 2 else None
                if c is None:
                    c = op.cost or 0
                cost += c
        resolved, ports = {}, set()
        for src, port, dst in node.channels:
            ports.add(port)
            if src in labels and dst in labels:
                resolved[port] = resolved.get(port, 0) + 1
        channel_bound = sum(max(resolved.get(p, 0), 1) for p in ports)
        return self.domain.robot_cost * len(robots) + self.domain.channel_cost * channel_bound + cost

    # ------------------------------------------------------------------ completion
    def _finish(self, node, goals, require_terminating):
        """The configuration of a complete node, or None if it is not information admissible."""
        problem = information_problem(node.members, node.channels)
        if problem is not None:
            self._fail(_information_reason(problem))
            return None
        if require_terminating and not any(f.terminating for f in node.members):
            self._fail("no terminating functionality")
            return None
        relabel = {f.label: f"f{i + 1}" for i, f in enumerate(node.members)}
        instances = tuple(relabel_instance(f, relabel[f.label]) for f in node.members)
        channels = tuple(sorted((Channel(relabel[s], relabel[d], p) for s, p, d in node.channels),
                                key=lambda c: (_label_order(c.source), _label_order(c.target), term_str(c.port))))
        cost = configuration_cost(instances, channels, self.domain.robot_cost, self.domain.channel_cost)
        return Configuration(functionalities=instances, channels=channels, cost=cost,
                             robot_cost=self.domain.robot_cost, channel_cost=self.domain.channel_cost,
                             goals=goals, choices=node.path)


def _canonical(node: _Node):
    """A partial configuration up to labels: members, pending goals, and channels between them.

    Two derivations that reach the same partial configuration have the same
    completions, so only the first one popped (the lowest key) is expanded;
    this also ends recursion that only re-uses instances.
    """
    names = {f.label: ("f", f.name) for f in node.members}
    for i, (label, _) in enumerate(node.stack):
        names[label] = ("g", i)
    return (frozenset((f.name, f.postconditions) for f in node.members),
            tuple(term for _, term in node.stack),
            frozenset((names[s], p, names[d]) for s, p, d in node.channels))


def _information_reason(problem) -> str:
    if problem[0] == "dangling":
        return "a channel is left without a functionality at one end"
    if problem[0] == "port":
        return f"a channel carries {term_str(problem[1][1])} between functionalities that do not produce or consume it"
    _, f, port = problem
    return f"input {term_str(port)} of {term_str(f.name)} is not connected"


def _label_order(label: str) -> int:
    return int(label[1:])


def _rename(channel, old, new):
    src, port, dst = channel
    return (new if src == old else src, port, new if dst == old else dst)


def _unify_params(params, args):
    """Bind operator parameters to a goal's arguments; variable arguments leave the parameter free."""
    if len(params) != len(args):
        return None
    sigma = {}
    for p, a in zip(params, args):
        if isinstance(a, Var) or not is_ground(a):
            continue
        if isinstance(p, Var):
            if sigma.get(p, a) != a:
                return None
            sigma[p] = a
        elif p != a:
            return None
    return sigma


def bounds_note(stats: SearchStats, max_functionalities: int | None = None,
                max_expansions: int | None = None) -> list[str]:
    """What the functionality and derivation bounds pruned, as clauses for a reason (empty: nothing)."""
    notes = []
    if stats.pruned_functionalities and max_functionalities is not None:
        notes.append(f"; the bound of {max_functionalities} functionalities per configuration "
                     f"(--max-functionalities {max_functionalities}) pruned {stats.pruned_functionalities} "
                     "partial configuration(s)")
    if stats.pruned_expansions and max_expansions is not None:
        notes.append(f"; the bound of {max_expansions} method expansions per derivation pruned "
                     f"{stats.pruned_expansions} partial configuration(s) (recursive methods)")
    return notes


def check_goal(goal, domain):
    if not isinstance(goal, tuple) or not goal or not isinstance(goal[0], str):
        raise InputError(f"a configuration goal is (NAME args …), got {term_str(goal)}")
    name = goal[0]
    if name in domain.functionalities:
        arity = len(domain.functionalities[name].params)
    elif name in domain.methods:
        arity = len(domain.methods[name][0].params)
    else:
        raise InputError(f"goal {term_str(goal)} names no functionality or method of the domain")
    if len(goal) - 1 != arity:
        raise InputError(f"goal {term_str(goal)} has {len(goal) - 1} arguments; {name} takes {arity}")
    return goal


def plan_configurations(domain, state, goal, *, top=None, max_functionalities=None, require_terminating=False,
                        fixed_post=None, stats: SearchStats | None = None, max_depth=DEFAULT_MAX_EXPANSIONS,
                        budget: Budget | None = None):
    """The admissible configurations for ``goal`` (a term or list of terms) in cost order.

    ``top=None`` returns all of them (bounded by ``max_functionalities`` when methods recurse);
    a derivation expands at most ``max_depth`` methods. ``budget`` bounds the search (see the
    module docstring: on :class:`~peisplan.planning.budget.BudgetExceeded` ``stats`` are still
    filled in, and the exception's ``found`` has the configurations so far).
    """
    goals = [goal] if goal and isinstance(goal[0], str) else list(goal)
    planner = ConfigurationPlanner(domain, state, fixed_post=fixed_post, max_expansions=max_depth, budget=budget)
    result: list = []
    try:
        result = planner.plan(goals, top=top, max_functionalities=max_functionalities,
                              require_terminating=require_terminating)
    finally:
        if stats is not None:
            stats.__dict__.update(planner.stats.__dict__)
            stats.reason = planner.failure_reason(max_functionalities=max_functionalities,
                                                  max_expansions=max_depth) if not result else None
    return result
