"""The configuration planner: Algorithm 4.2 under best-first branch-and-bound (Section 4.6).

A search node is a partial configuration: the functionalities added so far, the
channels (whose ends may still name pending goals), the goal stack, the
postconditions and resource use so far. Nodes are expanded in order of a lower
bound on the cost of any completion, ties broken by the choices made (method
alternative in file order, then binding order), so complete configurations come
out cheapest first and in the tie order of LANGUAGE.md Section 10.

That tie-break is already depth first among equal bounds: a child's choice path extends its
parent's, and a tuple sorts before its extensions and they before any later path, so the nodes
of one bound come out in preorder of the choice tree, deepest along the leftmost branch first.
The first complete optimum is therefore taken before every equal-bound node whose path follows
its own; the equal-bound nodes expanded before it are its ancestors and the nodes whose paths
precede it, each of which may hold a configuration of the same cost that Section 10 lists first.
Preferring more complete nodes (more members, longer paths) before the path would reorder ties,
for too little: measured for issue 15, no expansion saved on the Section 4.7 example or the
benchmark ecologies (17 at every size), about 2 % on fleets of interchangeable helpers (and fewer
pending goals first is not depth first at all: a method expansion adds goals).

Why the bound is admissible (never above the final cost of a completion): the
functionalities added stay; every pending functionality goal with a ground
name becomes a member (added or reused), so its robot and — counted once per
distinct name — its cost are due; channels can merge when their ends are
redirected (Algorithm 4.2 step 2a), so only the channels whose two ends are
already members are certain, but a channel never disappears and never changes
its port, so each port present keeps at least one channel. Every term grows
along a path, so the bound is also monotone. ``tests/test_config_planner.py``
checks the bound against exhaustive enumeration.

Symmetry (issue 15; thesis Section 8.2.2). Devices that are interchangeable in the state
(:mod:`peisplan.planning.symmetry`) give isomorphic partial configurations. At each choice, the
alternatives that differ from an earlier one only by a permutation of interchangeable devices
that the partial configuration does not mention yet are *mirrors* of it: their subtrees are the
renamed subtree of the first one (the *representative*), with the same costs. Only the
representative is built and expanded; its mirrors are parked in one queue entry whose key is a
lower bound on every completion below them — the least bound still open below the
representative, or a completion found there. The entry is raised as the representative's subtree
is searched; only when that bound comes down to the entry's key are the mirrors built and
searched (instantiated lazily). So the first configuration of least cost is found without
expanding its mirrors, and ``--all``/``--top K`` still give every distinct configuration in the
order of LANGUAGE.md Section 10: no configuration below a parked entry can come out before the
entry is taken from the queue. A partial configuration taken from the queue after a smaller one
(by key) with the same canonical form was expanded out of order is expanded again, so the first
derivation of every configuration is the one the order names. ``docs/language.md`` §10 says
which devices are interchangeable.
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
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any, cast

from ..errors import InputError, quote
from ..lang.formulas import ground_precondition_terms, precondition_bindings
from ..lang.lint import goal_binding_problem
from ..lang.model import Domain, FunctionalityOp, Label, Method, Port, State
from ..lang.terms import Key, Substitution, Term, Var, is_ground, subst, term_str
from .budget import Budget, BudgetExceeded
from .configuration import Channel, Configuration, Instance, configuration_cost, information_problem, relabel_instance
from .symmetry import (
    NO_SYMMETRY,
    Binding,
    Block,
    Mirror,
    SymmetricBindings,
    Symmetry,
    constants,
    domain_constants,
    symmetry,
)

DEFAULT_MAX_EXPANSIONS = 64

Frame = tuple[str, Any]
"""A pending goal of a partial configuration: its label and the goal term."""
Link = tuple[str, Any, str]
"""A channel of a partial configuration: (source label, port, target label)."""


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
    mirrors_parked: int = 0  # alternatives not built: mirrors of a representative (symmetry)
    mirrors_built: int = 0  # of those, built after all (their entry came up in the queue)
    pruned_functionalities: int = 0  # partial configurations over max_functionalities
    pruned_expansions: int = 0  # derivations over max_expansions method expansions
    stopped_at_top: bool = False  # ``top`` configurations found with the queue not empty

    def as_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


@dataclass
class _Node:
    stack: tuple[Frame, ...]  # ((label, term), …), top first
    members: tuple[Instance, ...]  # in the order added
    ids: dict[Any, str]  # ground name -> label
    channels: frozenset[Link]  # (from_label, port, to_label)
    post: dict[Key, Term]  # state variable -> value set by members
    used: dict[Term, int]  # resource -> units taken
    next_label: int
    path: tuple[tuple[int, ...], ...]
    expansions: int
    bound: float = 0
    seq: int = 0
    extras: dict[str, Any] = field(default_factory=dict)
    mentions: frozenset[Term] = frozenset()  # interchangeable devices the node names (symmetry)
    watch: tuple[_Mirrors, ...] = ()  # the mirror groups whose representative's subtree holds it

    def key(self) -> tuple[float, tuple[tuple[int, ...], ...], int]:
        return (self.bound, self.path, self.seq)


INF = float("inf")


class _Mirrors:
    """The parked mirrors of one representative block of alternatives (see the module docstring):
    how to build them, and what is known of the completions below the representatives."""

    __slots__ = ("outer", "specs", "path", "bound", "seq", "found", "frozen", "reps", "_open", "_bounds")

    def __init__(self, outer: tuple[_Mirrors, ...], specs: list[_Spec]) -> None:
        self.outer = outer  # the groups whose representatives' subtrees hold these mirrors
        self.specs = specs  # (path, bindings, Mirror, build) of each parked block, in choice order
        self.path = specs[0][0]  # the first parked alternative's path
        self.bound = 0.0
        self.seq = 0
        self.found = INF  # least cost of a completion taken from the queue below the representatives
        self.frozen = INF  # least bound of a node below them not expanded as a duplicate
        self.reps: list[_Node] = []  # the representatives, until the group is queued
        self._open: dict[float, int] = {}  # bound -> entries in the queue below the representatives
        self._bounds: list[float] = []

    def key(self) -> tuple[float, tuple[tuple[int, ...], ...], int]:
        return (self.bound, self.path, self.seq)

    def opened(self, bound: float) -> None:
        n = self._open.get(bound, 0)
        self._open[bound] = n + 1
        if n == 0:
            heapq.heappush(self._bounds, bound)

    def closed(self, bound: float) -> None:
        self._open[bound] -= 1

    def least_open(self) -> float:
        bounds, open_ = self._bounds, self._open
        while bounds and not open_.get(bounds[0]):
            heapq.heappop(bounds)
        return bounds[0] if bounds else INF


class ConfigurationPlanner:
    """Plans configurations for goals in one domain and state (pure: no I/O)."""

    def __init__(
        self,
        domain: Domain,
        state: State,
        *,
        fixed_post: dict[Key, Term] | None = None,
        max_expansions: int = DEFAULT_MAX_EXPANSIONS,
        budget: Budget | None = None,
        use_symmetry: bool = True,
    ) -> None:
        self.domain = domain
        self.use_symmetry = use_symmetry
        self.state = state
        self.fixed_post = dict(fixed_post or {})
        self.max_expansions = max_expansions
        self.budget = budget
        self.stats = SearchStats()
        self.failures: dict[str, int] = {}
        self._seq = 0
        self.sym: Symmetry = NO_SYMMETRY
        self._groups: list[_Mirrors] = []  # the mirror groups the last expansion made
        self._heap: _Queue = []  # the queue of the search under way
        self.excluded: frozenset[tuple[Term, Term]] = frozenset()  # (device, id) of instances to drop (search)
        self.skipped = 0  # partial configurations dropped for using one of them
        self.expansions: list[frozenset[tuple[Term, Term]]] | None = None  # members of each one expanded, if kept

    # ------------------------------------------------------------------ API
    def plan(
        self,
        goals: Any,
        *,
        top: int | None = None,
        max_functionalities: int | None = None,
        require_terminating: bool = False,
    ) -> list[Configuration]:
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

    def _plan(
        self,
        goals: Any,
        results: list[Configuration],
        top: int | None,
        max_functionalities: int | None,
        require_terminating: bool,
    ) -> list[Configuration]:
        for config in self.search(
            goals, top=top, max_functionalities=max_functionalities, require_terminating=require_terminating
        ):
            results.append(config)
            if top is not None and len(results) >= top:
                break
        # nodes left in the queue, or pruned as costlier than the top ones, may hold more configurations
        self.stats.stopped_at_top = (
            top is not None and len(results) >= top and (bool(self._heap) or self.stats.pruned_bound > 0)
        )
        return results

    def search(
        self,
        goals: Any,
        *,
        top: int | None = None,
        max_functionalities: int | None = None,
        require_terminating: bool = False,
    ) -> Iterator[Configuration]:
        """The configurations for ``goals`` in cost order, one at a time (what :meth:`plan` lists).

        ``top`` only prunes partial configurations that cannot give one of the ``top`` cheapest;
        without it the search can be taken as far as the caller asks, and left and taken up again
        later (:class:`~peisplan.planning.reconfiguration.ConfigurationStream`). A partial
        configuration with a member in ``excluded`` (``(device, id)`` pairs) is dropped when it is
        taken from the queue, unless it lies below a representative of parked mirrors (whose
        bounds it holds up); ``skipped`` counts them. ``expansions``, when a list, gets the members
        (``(device, id)``) of every partial configuration expanded, in order.
        """
        goals = tuple(check_goal(g, self.domain) for g in goals)
        fixed = set(domain_constants(self.domain))
        constants((goals, tuple(self.fixed_post.items())), fixed)
        self.sym = symmetry(self.state, fixed) if self.use_symmetry else NO_SYMMETRY
        stack = tuple((f"g{i}", g) for i, g in enumerate(goals))
        root = _Node(
            stack=stack,
            members=(),
            ids={},
            channels=frozenset(),
            post=dict(self.fixed_post),
            used={},
            next_label=0,
            path=(),
            expansions=0,
        )
        root.bound = self._bound(root)
        heap: _Queue = [(root.key(), root)]
        self._heap = heap
        incumbents: list[float] = []  # max-heap (negated) of the best complete costs seen
        seen: set[Any] = set()
        incumbent_sigs: set[Any] = set()
        expanded: dict[Any, tuple[float, Any]] = {}  # canonical partial configuration -> (bound, path) expanded at
        limits: _Limits = (top, max_functionalities, require_terminating, goals)
        while heap:
            _, node = heapq.heappop(heap)
            if isinstance(node, _Mirrors):
                self._take_mirrors(node, heap, incumbents, incumbent_sigs, limits)
                continue
            for group in node.watch:
                group.closed(node.bound)
            if self.excluded and not node.watch and any((f.robot, f.ident) in self.excluded for f in node.members):
                self.skipped += 1
                continue
            if node.stack:
                state_key = _canonical(node)
                before = expanded.get(state_key)
                if before is not None and before <= (node.bound, node.path):
                    self.stats.duplicates += 1
                    for group in node.watch:
                        group.frozen = min(group.frozen, node.bound)
                    continue
                expanded[state_key] = (node.bound, node.path)
            if top is not None and len(incumbents) >= top and node.bound > -incumbents[0]:
                self.stats.pruned_bound += 1
                continue
            if not node.stack:
                for group in node.watch:
                    group.found = min(group.found, node.bound)
                config = node.extras["config"]
                sig = config.signature()
                if sig in seen:
                    self.stats.duplicates += 1
                    continue
                seen.add(sig)
                self.stats.configurations += 1
                yield config
                continue
            self.stats.expanded += 1
            if self.expansions is not None:
                self.expansions.append(frozenset((f.robot, f.ident) for f in node.members))
            children = list(self._expand(node))
            if self.budget is not None:
                self.budget.spend(len(children))
            if not children:
                self.stats.dead_ends += 1
            self._admit(children, heap, incumbents, incumbent_sigs, limits)
            for group in self._groups:
                self._park(group, heap)

    def _admit(
        self, children: list[_Node], heap: _Queue, incumbents: list[float], incumbent_sigs: set[Any], limits: _Limits
    ) -> None:
        """Bound, check and queue the children of an expansion (or the mirrors of a group)."""
        top, max_functionalities, require_terminating, goals = limits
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
            for group in child.watch:
                group.opened(child.bound)
            heapq.heappush(heap, (child.key(), child))

    # ------------------------------------------------------------------ mirrors (symmetry)
    def _park(self, group: _Mirrors, heap: _Queue) -> None:
        """Queue a new group of parked mirrors at its representatives' least bound (none queued:
        they were pruned or are dead ends, and so are the mirrors)."""
        group.bound = min((rep.bound for rep in group.reps if rep.seq), default=INF)
        group.reps = []
        if group.bound == INF:
            return
        self._seq += 1
        group.seq = self._seq
        for outer in group.outer:
            outer.opened(group.bound)
        heapq.heappush(heap, (group.key(), group))

    def _take_mirrors(
        self, group: _Mirrors, heap: _Queue, incumbents: list[float], incumbent_sigs: set[Any], limits: _Limits
    ) -> None:
        """A group's entry came up: build its first parked block, or raise the entry to the bound now
        known below the representatives, or drop it when nothing is left there."""
        top = limits[0]
        for g in group.outer:
            g.closed(group.bound)
        if top is not None and len(incumbents) >= top and group.bound > -incumbents[0]:
            self.stats.pruned_bound += 1
            return
        below = min(group.found, group.frozen, group.least_open())
        if below == INF:
            return  # the representatives' subtrees are spent without completions
        if below > group.bound:
            group.bound = below
            self._seq += 1
            group.seq = self._seq
            for g in group.outer:
                g.opened(group.bound)
            heapq.heappush(heap, (group.key(), group))
            return
        # The first parked block; the others mirror it too, so they stay parked behind it.
        (_, bindings, mirror, build), specs = group.specs[0], group.specs[1:]
        rest = _Mirrors(group.outer, specs) if specs else None
        outer = group.outer + ((rest,) if rest else ())
        made = [(build(k, sigma), blocks) for k, sigma, blocks in bindings.mirror(mirror)]
        self.stats.mirrors_built += 1
        children = [c for c, _ in made if c is not None]
        if self.budget is not None:
            self.budget.spend(len(children))
        new_groups = self._group_mirrors(made, bindings, build, outer)
        if rest is not None:
            rest.reps = children
        self._admit(children, heap, incumbents, incumbent_sigs, limits)
        for g in new_groups:
            self._park(g, heap)
        if rest is not None:
            self._park(rest, heap)

    def _choices(
        self, node: _Node, precond: Any, sigma0: Substitution
    ) -> tuple[SymmetricBindings | None, Iterator[Binding]]:
        """``(number, binding, blocks)`` of a precondition list: every binding, or, with
        interchangeable devices, up to symmetry (:class:`~peisplan.planning.symmetry.SymmetricBindings`);
        returns the binding enumerator too, for the mirrors."""
        if not self.sym:
            return None, ((k, sigma, ()) for k, sigma in enumerate(precondition_bindings(precond, sigma0, self.state)))
        bindings = SymmetricBindings(precond, self.state, self.sym, node.mentions)
        return bindings, bindings(sigma0)

    def _group_mirrors(
        self,
        made: list[tuple[_Node | None, tuple[Block, ...]]],
        bindings: SymmetricBindings,
        build: _Build,
        outer: tuple[_Mirrors, ...],
    ) -> list[_Mirrors]:
        """Make a group for each block of ``made`` (``(child, blocks)`` in choice order) that has
        mirrors, and give every child the groups it lies below; the new groups, outermost first."""
        groups: dict[Block, _Mirrors] = {}
        for _, blocks in made:
            for block in blocks:
                if block.mirrors and block not in groups:
                    specs = [(build.path(m.start), bindings, m, build) for m in block.mirrors]
                    g = groups[block] = _Mirrors(outer + tuple(groups[p] for p in block.parents if p in groups), specs)
                    self.stats.mirrors_parked += sum(1 for _ in block.mirrors)
        if not groups:
            for child, _ in made:
                if child is not None:
                    child.watch = outer
            return []
        for child, blocks in made:
            if child is None:
                continue
            mine = tuple(groups[b] for b in blocks if b in groups)
            child.watch = outer + mine
            for g in mine:
                g.reps.append(child)
        return list(groups.values())

    def _mentions_of(self, node: _Node, terms: object) -> frozenset[Term]:
        """``node.mentions`` plus the interchangeable devices that ``terms`` name."""
        owner = self.sym.owner
        found: set[Term] = set()
        constants(terms, found)
        new = {owner[c] for c in found if c in owner}
        return node.mentions | new if new else node.mentions

    def _fail(self, reason: str) -> None:
        self.failures[reason] = self.failures.get(reason, 0) + 1

    def failure_reason(
        self, limit: int = 3, *, max_functionalities: int | None = None, max_expansions: int | None = None
    ) -> str:
        """The most frequent reasons the search hit dead ends, for the user, and the bounds that
        pruned it (given their values)."""
        if not self.failures:
            text = "the search found no way to expand the goal"
        else:
            ranked = sorted(self.failures.items(), key=lambda kv: -kv[1])[:limit]
            text = "; ".join(reason for reason, _ in ranked)
        return text + "".join(bounds_note(self.stats, max_functionalities, max_expansions))

    # ------------------------------------------------------------------ expansion
    def _expand(self, node: _Node) -> Iterator[_Node]:
        """The children of a node; alternatives that mirror an earlier one are parked in
        ``self._groups`` instead (see :class:`~peisplan.planning.symmetry.SymmetricBindings`)."""
        self._groups = []
        (label, term), rest = node.stack[0], node.stack[1:]
        name = term[0]
        if name in self.domain.functionalities:
            yield from self._expand_functionality(node, label, term, rest)
        else:
            yield from self._expand_method(node, label, term, rest)

    def _expand_functionality(self, node: _Node, label: str, term: Any, rest: tuple[Frame, ...]) -> Iterator[_Node]:
        op = self.domain.functionalities[term[0]]
        if is_ground(term) and term in node.ids:
            self.stats.reused += 1
            yield self._reuse(node, label, node.ids[term], rest, (0,))
            return
        sigma0 = _unify_params(op.params, term[1:])
        if sigma0 is None:
            return
        build = _BuildInstance(self, node, label, op, rest)
        bindings, choices = self._choices(node, op.precond, sigma0)
        made: list[tuple[_Node | None, tuple[Block, ...]]] = []
        found = False
        for k, sigma, blocks in choices:
            found = True
            child = build(k, sigma)
            made.append((child, blocks))
            if child is not None:
                yield child
        if bindings is not None:
            self._groups.extend(self._group_mirrors(made, bindings, build, node.watch))
        if not found:
            self._fail(f"no instance of {term_str(term)} exists whose preconditions hold")

    def _reuse(self, node: _Node, label: str, existing: str, rest: tuple[Frame, ...], choice: tuple[int, ...]) -> _Node:
        channels = frozenset(_rename(c, label, existing) for c in node.channels)
        return _Node(
            stack=rest,
            members=node.members,
            ids=node.ids,
            channels=channels,
            post=node.post,
            used=node.used,
            next_label=node.next_label,
            path=node.path + (choice,),
            expansions=node.expansions,
            mentions=node.mentions,
            watch=node.watch,
        )

    def _add(
        self,
        node: _Node,
        label: str,
        op: FunctionalityOp,
        head: Any,
        sigma: Substitution,
        rest: tuple[Frame, ...],
        choice: tuple[int, ...],
    ) -> _Node | None:
        inputs = cast(tuple[Port, ...], subst(op.inputs, sigma))  # substitution keeps their shapes
        outputs = cast(tuple[Port, ...], subst(op.outputs, sigma))
        resources = cast(tuple[Key, ...], subst(op.resources, sigma))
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
        inst = Instance(
            label=label,
            name=head,
            cost=cost,
            terminating=op.terminating,
            inputs=inputs,
            outputs=outputs,
            preconditions=ground_precondition_terms(op.precond, sigma),
            postconditions=effects,
            resources=resources,
        )
        ids = dict(node.ids)
        ids[head] = label
        child = _Node(
            stack=rest,
            members=node.members + (inst,),
            ids=ids,
            channels=node.channels,
            post=post,
            used=used,
            next_label=node.next_label,
            path=node.path + (choice,),
            expansions=node.expansions,
            mentions=node.mentions,
            watch=node.watch,
        )
        if self.sym:
            child.mentions = self._mentions_of(
                node, (head, inst.inputs, inst.outputs, inst.preconditions, effects, resources)
            )
        return child

    def _expand_method(self, node: _Node, label: str, term: Any, rest: tuple[Frame, ...]) -> Iterator[_Node]:
        if node.expansions >= self.max_expansions:
            self.stats.pruned_size += 1
            self.stats.pruned_expansions += 1
            return
        applicable = False
        for method in self.domain.methods[term[0]]:
            sigma0 = _unify_params(method.params, term[1:])
            if sigma0 is None:
                continue
            build = _BuildExpansion(self, node, label, method, rest)
            bindings, choices = self._choices(node, method.precond, sigma0)
            made: list[tuple[_Node | None, tuple[Block, ...]]] = []
            for b, sigma, blocks in choices:
                applicable = True
                child = build(b, sigma)
                made.append((child, blocks))
                if child is not None:
                    yield child
            if bindings is not None:
                self._groups.extend(self._group_mirrors(made, bindings, build, node.watch))
        if not applicable:
            self._fail(f"no method for {term_str(term)} has preconditions that hold")

    def _apply_method(
        self,
        node: _Node,
        label: str,
        method: Method,
        sigma: Substitution,
        rest: tuple[Frame, ...],
        choice: tuple[int, ...],
    ) -> _Node | None:
        n = node.next_label
        fresh: dict[Label, str] = {}
        for body_label, _ in method.body:
            fresh[body_label] = f"n{n}"
            n += 1
        body: list[Frame] = []
        for body_label, t in method.body:
            t = subst(t, sigma)
            if t[0] not in self.domain.functionalities and not is_ground(t):
                return None
            body.append((fresh[body_label], t))
        ins = [(fresh[lb], subst(p, sigma)) for lb, p in method.inputs]
        outs = [(fresh[lb], subst(p, sigma)) for lb, p in method.outputs]
        channels: set[Link] = set()
        for src, port, dst in node.channels:
            # Section 4.4 clause (4): reconnect each end that is the expanded element (both, for a loop)
            sources = [lb for lb, p in outs if p == port] if src == label else [src]
            targets = [lb for lb, p in ins if p == port] if dst == label else [dst]
            if not sources or not targets:
                return None
            channels.update((s, port, t) for s in sources for t in targets)
        for src_label, dst_label, port_term in method.channels:
            port = subst(port_term, sigma)
            if not is_ground(port):
                return None
            channels.add((fresh[src_label], port, fresh[dst_label]))
        child = _Node(
            stack=tuple(body) + rest,
            members=node.members,
            ids=node.ids,
            channels=frozenset(channels),
            post=node.post,
            used=node.used,
            next_label=n,
            path=node.path + (choice,),
            expansions=node.expansions + 1,
            mentions=node.mentions,
            watch=node.watch,
        )
        if self.sym:
            child.mentions = self._mentions_of(node, (tuple(body), tuple(channels)))
        return child

    # ------------------------------------------------------------------ cost
    def _bound(self, node: _Node) -> float:
        labels = {f.label for f in node.members}
        robots = {f.robot for f in node.members}
        cost = sum(f.cost for f in node.members)
        pending: set[Any] = set()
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
        resolved: dict[Term, int] = {}
        ports: set[Term] = set()
        for src, port, dst in node.channels:
            ports.add(port)
            if src in labels and dst in labels:
                resolved[port] = resolved.get(port, 0) + 1
        channel_bound = sum(max(resolved.get(p, 0), 1) for p in ports)
        return self.domain.robot_cost * len(robots) + self.domain.channel_cost * channel_bound + cost

    # ------------------------------------------------------------------ completion
    def _finish(self, node: _Node, goals: tuple[Any, ...], require_terminating: bool) -> Configuration | None:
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
        channels = tuple(
            sorted(
                (Channel(relabel[s], relabel[d], p) for s, p, d in node.channels),
                key=lambda c: (_label_order(c.source), _label_order(c.target), term_str(c.port)),
            )
        )
        cost = configuration_cost(instances, channels, self.domain.robot_cost, self.domain.channel_cost)
        return Configuration(
            functionalities=instances,
            channels=channels,
            cost=cost,
            robot_cost=self.domain.robot_cost,
            channel_cost=self.domain.channel_cost,
            goals=goals,
            choices=node.path,
        )


class _BuildInstance:
    """The child of a functionality goal for binding number ``k``: a reuse or a new instance."""

    def __init__(
        self, planner: ConfigurationPlanner, node: _Node, label: str, op: FunctionalityOp, rest: tuple[Frame, ...]
    ) -> None:
        self.planner, self.node, self.label, self.op, self.rest = planner, node, label, op, rest
        self.reused: set[Any] = set()

    def path(self, k: int) -> tuple[tuple[int, ...], ...]:
        return self.node.path + ((k,),)

    def __call__(self, k: int, sigma: Substitution) -> _Node | None:
        planner, node = self.planner, self.node
        head = subst(self.op.head, sigma)
        if not is_ground(head):
            return None
        if head in node.ids:
            if head in self.reused:
                return None
            self.reused.add(head)
            planner.stats.reused += 1
            return planner._reuse(node, self.label, node.ids[head], self.rest, (k,))
        return planner._add(node, self.label, self.op, head, sigma, self.rest, (k,))


class _BuildExpansion:
    """The child of a method goal for binding number ``k`` of one alternative."""

    def __init__(
        self, planner: ConfigurationPlanner, node: _Node, label: str, method: Method, rest: tuple[Frame, ...]
    ) -> None:
        self.planner, self.node, self.label, self.method, self.rest = planner, node, label, method, rest

    def path(self, k: int) -> tuple[tuple[int, ...], ...]:
        return self.node.path + ((self.method.alternative, k),)

    def __call__(self, k: int, sigma: Substitution) -> _Node | None:
        return self.planner._apply_method(
            self.node, self.label, self.method, sigma, self.rest, (self.method.alternative, k)
        )


_Queue = list[tuple[tuple[float, Any, int], "_Node | _Mirrors"]]
"""The search queue: partial configurations and groups of parked mirrors, by key."""
_Limits = tuple[int | None, int | None, bool, tuple[Any, ...]]
"""``(top, max_functionalities, require_terminating, goals)`` of a search."""
_Build = _BuildInstance | _BuildExpansion
_Spec = tuple[tuple[tuple[int, ...], ...], SymmetricBindings, Mirror, _Build]
"""A parked block of mirrors: its first alternative's path, the enumerator, the block, its builder."""


def _canonical(node: _Node) -> tuple[Any, ...]:
    """A partial configuration up to labels: members, pending goals, and channels between them.

    Two derivations that reach the same partial configuration have the same
    completions, so only the first one popped (the lowest key) is expanded;
    this also ends recursion that only re-uses instances.
    """
    names: dict[str, tuple[str, Any]] = {f.label: ("f", f.name) for f in node.members}
    for i, (label, _) in enumerate(node.stack):
        names[label] = ("g", i)
    return (
        frozenset((f.name, f.postconditions) for f in node.members),
        tuple(term for _, term in node.stack),
        frozenset((names[s], p, names[d]) for s, p, d in node.channels),
    )


def _information_reason(problem: tuple[Any, ...]) -> str:
    if problem[0] == "dangling":
        return "a channel is left without a functionality at one end"
    if problem[0] == "port":
        return f"a channel carries {term_str(problem[1][1])} between functionalities that do not produce or consume it"
    _, f, port = problem
    return f"input {term_str(port)} of {term_str(f.name)} is not connected"


def _label_order(label: str) -> int:
    return int(label[1:])


def _rename(channel: Link, old: str, new: str) -> Link:
    src, port, dst = channel
    return (new if src == old else src, port, new if dst == old else dst)


def _unify_params(params: tuple[Term, ...], args: tuple[Term, ...]) -> Substitution | None:
    """Bind operator parameters to a goal's arguments; variable arguments leave the parameter free."""
    if len(params) != len(args):
        return None
    sigma: Substitution = {}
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


def bounds_note(
    stats: SearchStats, max_functionalities: int | None = None, max_expansions: int | None = None
) -> list[str]:
    """What the functionality and derivation bounds pruned, as clauses for a reason (empty: nothing)."""
    notes = []
    if stats.pruned_functionalities and max_functionalities is not None:
        notes.append(
            f"; the bound of {max_functionalities} functionalities per configuration "
            f"(--max-functionalities {max_functionalities}) pruned {stats.pruned_functionalities} "
            "partial configuration(s)"
        )
    if stats.pruned_expansions and max_expansions is not None:
        notes.append(
            f"; the bound of {max_expansions} method expansions per derivation pruned "
            f"{stats.pruned_expansions} partial configuration(s) (recursive methods)"
        )
    return notes


def check_goal(goal: Any, domain: Domain) -> Any:
    if not isinstance(goal, tuple) or not goal or not isinstance(goal[0], str):
        raise InputError(f"a configuration goal is (NAME args …), got {quote(term_str(goal))}")
    name = goal[0]
    if name in domain.functionalities:
        arity = len(domain.functionalities[name].params)
    elif name in domain.methods:
        arity = len(domain.methods[name][0].params)
    else:
        raise InputError(f"goal {quote(term_str(goal))} names no functionality or method of the domain")
    if len(goal) - 1 != arity:
        raise InputError(f"goal {quote(term_str(goal))} has {len(goal) - 1} arguments; {quote(name)} takes {arity}")
    problem = goal_binding_problem(domain, goal)
    if problem is not None:
        raise InputError(problem)
    return goal


def plan_configurations(
    domain: Domain,
    state: State,
    goal: Any,
    *,
    top: int | None = None,
    max_functionalities: int | None = None,
    require_terminating: bool = False,
    fixed_post: dict[Key, Term] | None = None,
    stats: SearchStats | None = None,
    max_depth: int = DEFAULT_MAX_EXPANSIONS,
    budget: Budget | None = None,
    use_symmetry: bool = True,
) -> list[Configuration]:
    """The admissible configurations for ``goal`` (a term or list of terms) in cost order.

    ``top=None`` returns all of them (bounded by ``max_functionalities`` when methods recurse);
    a derivation expands at most ``max_depth`` methods. ``budget`` bounds the search (see the
    module docstring: on :class:`~peisplan.planning.budget.BudgetExceeded` ``stats`` are still
    filled in, and the exception's ``found`` has the configurations so far). ``use_symmetry=False``
    expands every alternative (the same configurations in the same order, more slowly: for checking).
    """
    goals = [goal] if goal and isinstance(goal[0], str) else list(goal)
    planner = ConfigurationPlanner(
        domain, state, fixed_post=fixed_post, max_expansions=max_depth, budget=budget, use_symmetry=use_symmetry
    )
    result: list[Configuration] = []
    try:
        result = planner.plan(
            goals, top=top, max_functionalities=max_functionalities, require_terminating=require_terminating
        )
    finally:
        if stats is not None:
            stats.__dict__.update(planner.stats.__dict__)
            stats.reason = (
                planner.failure_reason(max_functionalities=max_functionalities, max_expansions=max_depth)
                if not result
                else None
            )
    return result
