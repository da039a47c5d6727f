"""Ground actions, their successors and the transition graph of the action planner (Section 5.4.2).

Pure: no I/O. States are :class:`peisplan.lang.model.State`; actions are the operators of
LANGUAGE.md Section 9, grounded with :func:`peisplan.lang.formulas.precondition_bindings` in each state
(so applicability follows the language exactly, bindings in state-fact order). Successors are
generated in domain-file order of the action operators, then binding order.

:class:`Successors` memoises each operator's applicable instances under the facts of the dynamic
predicates its preconditions read: exactly the actions, in exactly the order,
:func:`applicable_actions` gives (tested), at a fraction of the cost.

Footnote 3 of Algorithm 5.2: after the first step all resources are back, so every successor
state has its ``(re TYPE … AVAIL MAX)`` facts at ``AVAIL = MAX`` (:func:`resources_at_max`). Both
planners see the same states. An action whose results change nothing is never planned.

:class:`TransitionGraph` keeps every state a planner has reached with its outgoing edges (computed
once) and its heuristic value, and the edges removed from it: :meth:`TransitionGraph.remove`
deletes one edge — action *a* in state *s*, as in Section 5.4.4 and Figures 5.5-5.6 —, and
:meth:`TransitionGraph.remove_where` removes an action in every state that agrees with a given one
on the facts of some predicates (the loop of Figure 5.2 uses it for the facts configuration
planning reads).
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any, cast

from ..lang.formulas import (
    And,
    Eq,
    Exists,
    Forall,
    Formula,
    FormulaVisitor,
    Lit,
    Not,
    Or,
    Precondition,
    free_vars,
    ground_precondition_terms,
    holds,
    precondition_bindings,
    precondition_steps,
)
from ..lang.model import ActionOp, Domain, Effect, Fact, State
from ..lang.terms import Goal, Key, Substitution, Term, Var, is_ground, subst, term_str, variables

#: A state's identity in the transition graph: its facts as ``(key, value)`` items.
StateKey = frozenset[tuple[Key, Term]]

# --------------------------------------------------------------------------- ground actions


@dataclass(frozen=True)
class GroundAction:
    """One ground action instance: the edge label of the transition graph."""

    head: Goal  # (name, args …), ground
    effects: tuple[Effect, ...]  # ground (key, value) results
    execute: tuple[Goal, ...]  # configuration goal terms
    cost: float | int = 1
    preconditions: tuple[Term, ...] = field(default=(), compare=False)  # ground formula terms (carried)
    sigma: tuple[tuple[Var, Term], ...] = field(default=(), compare=False)  # the binding, as sorted items
    op: ActionOp | None = field(default=None, compare=False, repr=False)
    _hash: int = field(default=0, init=False, compare=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_hash", hash((self.head, self.effects, self.execute, self.cost)))

    def __hash__(self) -> int:
        return self._hash

    @property
    def name(self) -> str:
        return str(self.head[0])

    def __str__(self) -> str:
        return term_str(self.head)

    def binding(self) -> Substitution:
        return dict(self.sigma)

    def holds_in(self, state: State) -> bool:
        """Do the action's preconditions (with its own binding) hold in ``state``?"""
        if self.op is None:
            raise ValueError(f"{self} carries no operator")
        for _ in precondition_bindings(self.op.precond, self.binding(), state):
            return True
        return False


def ground_action(op: ActionOp, sigma: Substitution) -> GroundAction | None:
    head = subst(op.head, sigma)
    effects: tuple[Effect, ...] = tuple((subst(k, sigma), subst(v, sigma)) for k, v in op.results)
    if not is_ground(head) or not is_ground(effects):
        return None
    items = tuple(sorted(sigma.items(), key=lambda kv: kv[0].name))
    execute = cast(tuple[Goal, ...], subst(op.execute, sigma))  # substitution keeps their shapes
    return GroundAction(
        head=head,
        effects=effects,
        execute=execute,
        cost=op.cost,
        preconditions=ground_precondition_terms(op.precond, sigma),
        sigma=items,
        op=op,
    )


def applicable_actions(domain: Domain, state: State, key: Hashable | None = None) -> list[GroundAction]:
    """Ground actions applicable in ``state``: operator file order, then binding order, no repeats.

    (``key``, the state's key, is accepted for the signature of :class:`Successors` and ignored.)
    """
    out: list[GroundAction] = []
    seen: set[GroundAction] = set()
    for alternatives in domain.actions.values():
        for op in alternatives:
            for sigma in precondition_bindings(op.precond, {}, state):
                a = ground_action(op, sigma)
                if a is None or a in seen:
                    continue
                seen.add(a)
                out.append(a)
    return out


class Successors:
    """:func:`applicable_actions` with memoisation (exact: same actions, same order).

    The states a planner reaches differ only in the facts of the *dynamic* predicates (those an
    action or a functionality writes, and ``re``); the others are the same in every state of the
    family. An operator's bindings are enumerated in two levels — the solutions of its first
    precondition element, then, below each, the bindings of the rest — and each level is kept
    under what its enumeration *read* of the dynamic facts (every state variable it looked up,
    every set of candidate facts it scanned, the universe if it enumerated it: evaluation reads a
    state only through :class:`peisplan.lang.formulas.StateView`). An enumeration that reads the
    same is the same computation, so a kept result is reused whenever those reads give what they
    gave. The second level is per solution of the first, usually per robot: a robot's bindings
    are reused while its own facts stay as they were, whatever the other robots do.
    """

    def __init__(self, domain: Domain, state: State) -> None:
        self.domain = domain
        self.dynamic: set[str] = dynamic_predicates(domain) | {
            str(k[0]) for op in domain.functionalities.values() for k, _ in op.postcond
        }
        self.ops = [op for alternatives in domain.actions.values() for op in alternatives]
        self._first: dict[Hashable, _Node] = {}  # op index -> the tree of its first element's solutions
        self._rest: dict[Hashable, _Node] = {}  # (op index, first solution) -> the tree of its actions
        self._ground: dict[tuple[int, tuple[tuple[Var, Term], ...]], GroundAction | None] = {}

    def __call__(self, domain: Domain, state: State, key: Hashable | None = None) -> list[GroundAction]:
        out: list[GroundAction] = []
        seen: set[GroundAction] = set()
        view = _Reading(state, self.dynamic)
        for i, op in enumerate(self.ops):
            head, tail = op.precond[:1], op.precond[1:]
            for s1 in self._kept(self._first, i, view, _first_bindings, head, view):
                found = self._kept(self._rest, (i, tuple(s1.items())), view, self._actions, i, op, tail, s1, view)
                for a in found:
                    if a not in seen:
                        seen.add(a)
                        out.append(a)
        return out

    @staticmethod
    def _kept(
        memo: dict[Hashable, _Node], key: Hashable, view: _Reading, compute: Callable[..., list[Any]], *args: Any
    ) -> list[Any]:
        """The result kept under ``key`` for what its reads give in ``view``'s state, or a new one.

        The results of one key form a tree: the computation is deterministic, so it starts with
        the same read every time; each node holds a read and, by what it gave, the next node, and
        a leaf the result. A lookup makes the reads the computation would make, and no others.
        """
        node = memo.get(key)
        path: list[tuple[_Read, Any]] = []
        while isinstance(node, _Read):
            seen = view.observe(node.kind, node.arg)
            path.append((node, seen))
            node = node.next.get(seen)
        if node is not None:
            return node.result
        reads: list[tuple[int, Any, Any]] = []
        view.log = reads
        result = compute(*args)
        view.log = None
        rest = reads[len(path) :]  # the reads already made on the way down come first
        child: _Node = _Leaf(result)
        for kind, arg, seen in reversed(rest):
            read = _Read(kind, arg)
            read.next[seen] = child
            child = read
        if path:
            parent, seen = path[-1]
            parent.next[seen] = child
        else:
            memo[key] = child
        return result

    def _actions(
        self, i: int, op: ActionOp, tail: Precondition, s1: Substitution, view: _Reading
    ) -> list[GroundAction]:
        found: list[GroundAction] = []
        for sigma in precondition_bindings(tail, s1, view):
            gk = (i, tuple(sorted(sigma.items(), key=lambda kv: kv[0].name)))
            a = self._ground.get(gk)
            if a is None:
                a = self._ground[gk] = ground_action(op, sigma)
            if a is not None:
                found.append(a)
        return found


def _first_bindings(head: Precondition, view: _Reading) -> list[Substitution]:
    return list(precondition_bindings(head, {}, view))


class _Read:
    """A node of a memo tree: a read (kind and argument) and, by what it gave, the next node."""

    __slots__ = ("kind", "arg", "next")

    def __init__(self, kind: int, arg: Any) -> None:
        self.kind, self.arg = kind, arg
        self.next: dict[Any, _Node] = {}


class _Leaf:
    """A leaf of a memo tree: the result of the computation whose reads led here."""

    __slots__ = ("result",)

    def __init__(self, result: list[Any]) -> None:
        self.result = result


_Node = _Read | _Leaf


class _Reading:
    """A :class:`~peisplan.lang.formulas.StateView` of a state that logs what evaluation reads of
    its dynamic facts (``log``: None, not logging), and observes a read again."""

    __slots__ = ("state", "dynamic", "log")

    def __init__(self, state: State, dynamic: set[str]) -> None:
        self.state, self.dynamic = state, dynamic
        self.log: list[tuple[int, Any, Any]] | None = None

    def value(self, key: Key) -> Term | None:
        v = self.state.value(key)
        if self.log is not None and key[0] in self.dynamic:
            self.log.append((0, key, v))
        return v

    def candidates(self, key: Key) -> Sequence[Fact]:
        facts = self.state.candidates(key)
        if self.log is not None and key[0] in self.dynamic:
            self.log.append((1, key, tuple((f.key, f.value) for f in facts)))
        return facts

    @property
    def universe(self) -> list[Term]:
        u = self.state.universe
        if self.log is not None:
            self.log.append((2, None, tuple(u)))
        return u

    def in_universe(self, term: Term) -> bool:
        r = self.state.in_universe(term)
        if self.log is not None:
            self.log.append((3, term, r))
        return r

    def observe(self, kind: int, arg: Any) -> Any:
        """What a logged read gives in this state."""
        state = self.state
        if kind == 0:
            return state.value(arg)
        if kind == 1:
            return tuple((f.key, f.value) for f in state.candidates(arg))
        if kind == 2:
            return tuple(state.universe)
        return state.in_universe(arg)


def dynamic_predicates(domain: Domain) -> set[str]:
    """The predicates whose facts can differ between states: those some action writes, and ``re``
    (footnote 3 rewrites resource facts)."""
    written: set[str] = {str(k[0]) for alts in domain.actions.values() for op in alts for k, _ in op.results}
    written.add("re")
    return written


def has_compound_terms(domain: Domain, state: State) -> bool:
    """Could a variable ever be bound to a compound term (which ``=`` would read as a state variable)?"""
    for key, value in state.values.items():
        if any(isinstance(t, tuple) for t in key[1:]) or isinstance(value, tuple):
            return True
    for alts in domain.actions.values():
        for op in alts:
            for k, v in op.results:
                if any(isinstance(t, tuple) for t in k[1:]) or isinstance(v, tuple):
                    return True
    return False


class _Reads(FormulaVisitor[set[Var]]):
    """What evaluating a formula reads: ``visit(f, bound)`` returns the variables bound after it and
    collects the predicates read and whether evaluation enumerates the universe or compares a
    variable operand (see :func:`precondition_reads`)."""

    def __init__(self) -> None:
        super().__init__()
        self.preds: set[str] = set()
        self.universe = False
        self.var_operand = False

    def lit(self, f: Lit, bound: set[Var]) -> set[Var]:
        self.preds.add(str(f[1][0]))
        return bound | variables(f[1]) | variables(f[2])

    def eq(self, f: Eq, bound: set[Var]) -> set[Var]:
        x, y = f[1], f[2]
        for t in (x, y):
            if isinstance(t, tuple) and t and isinstance(t[0], str):
                self.preds.add(t[0])
            elif isinstance(t, Var):
                self.var_operand = True
        vx, vy = variables(x) - bound, variables(y) - bound
        if not vx and not vy:
            return bound
        if isinstance(x, Var) and vx == {x} and not vy:
            return bound | {x}
        if isinstance(y, Var) and vy == {y} and not vx:
            return bound | {y}
        self.universe = True
        return bound | vx | vy

    def not_(self, f: Not, bound: set[Var]) -> set[Var]:
        if free_vars(f[1]) - bound:
            self.universe = True
        self.visit(f[1], bound)
        return bound

    def and_(self, f: And, bound: set[Var]) -> set[Var]:
        for g in f[1]:
            bound = self.visit(g, bound)
        return bound

    def or_(self, f: Or, bound: set[Var]) -> set[Var]:
        outs = [self.visit(g, bound) for g in f[1]]
        return set.intersection(*outs) if outs else bound

    def exists(self, f: Exists | Forall, bound: set[Var]) -> set[Var]:
        self.visit(f[2], bound - set(f[1]))
        return bound

    def forall(self, f: Forall, bound: set[Var]) -> set[Var]:
        self.universe = True
        return self.exists(f, bound)

    def default(self, f: Formula, *args: Any) -> set[Var]:
        bound: set[Var] = args[0]
        return bound


def precondition_reads(precond: Precondition) -> tuple[set[str], bool, bool]:
    """``(predicates read, an = has a variable operand, needs the whole state)`` for preconditions.

    A variable operand of ``=`` reads any state variable if the variable is bound to a compound
    term. The whole state is needed when evaluation enumerates the universe.
    """
    reads = _Reads()
    bound: set[Var] = set()
    for gen, test in precondition_steps(precond):
        if gen is not None:
            bound = reads.visit(gen, bound)
            if test is not None:
                reads.visit(test, bound)
        elif test is not None:
            reads.visit(test, bound)
    return reads.preds, reads.var_operand, reads.universe


def resources_at_max(state: State) -> State:
    """The state with every ``(re TYPE … AVAIL MAX)`` fact at ``AVAIL = MAX`` (footnote 3, Alg. 5.2)."""
    if not _has_short_resources(state):
        return state
    out = []
    for fact in state.facts:
        if _re_short(fact.key, fact.value):
            out.append(Fact(fact.key[:-2] + (fact.key[-1], fact.key[-1]), fact.value, fact.pos))
        else:
            out.append(fact)
    return State(out)


def _has_short_resources(state: State) -> bool:
    values = state.values
    return any(_re_short(k, values[k]) for k in state.keys_of("re"))


def _re_short(k: Key, value: Term) -> bool:
    return (
        k[0] == "re"
        and value == "t"
        and len(k) >= 4
        and isinstance(k[-1], (int, float))
        and isinstance(k[-2], (int, float))
        and k[-2] < k[-1]
    )


def advance(state: State, effects: Iterable[Effect]) -> State:
    """The successor state: effects applied, resources back at their maximum."""
    return resources_at_max(state.updated(effects))


def state_key(state: State) -> StateKey:
    return frozenset(state.values.items())


UNIVERSE = "?universe"  # in a predicate list: the state's universe of terms (no predicate is named so)


def _project(state: State, predicates: Sequence[Term]) -> tuple[Any, ...]:
    values, keys_of = state.values, state.keys_of
    out: tuple[Any, ...] = tuple((k, values[k]) for p in predicates if p != UNIVERSE for k in keys_of(p))
    if UNIVERSE in predicates:
        out += (frozenset(state.universe),)
    return out


# --------------------------------------------------------------------------- the transition graph


class Node:
    """A state of the transition graph: its key, heuristic value, whether the task holds, its edges.

    Made by a :class:`TransitionGraph` (``graph``), the heuristic value is computed when it is first
    read: a search that skips a state (a duplicate up to symmetry) never pays for it.
    """

    __slots__ = ("key", "state", "_h", "goal", "edges", "reduced", "_graph")

    def __init__(
        self, key: StateKey, state: State, h: float | None, goal: bool, graph: TransitionGraph | None = None
    ) -> None:
        self.key, self.state, self._h, self.goal, self._graph = key, state, h, goal, graph
        self.edges: list[tuple[GroundAction, StateKey]] | None = None  # once expanded
        self.reduced: list[tuple[GroundAction, StateKey]] | None = None  # once expanded up to symmetry

    @property
    def h(self) -> float:
        if self._h is None:
            if self._graph is None:
                raise ValueError("a node made without a graph needs its heuristic value")
            self._h = self._graph.heuristic(self.state)
            self._graph.stats.heuristic_evaluations += 1
        return self._h


class TransitionGraph:
    """The states reached so far, their outgoing edges (computed once) and the removed edges.

    ``heuristic(state)`` and ``task`` give each new node its ``h`` and ``goal``; ``stats`` (the
    planner's) counts the states, heuristic evaluations and removed edges.
    """

    def __init__(
        self,
        domain: Domain,
        successors: Callable[[Domain, State, StateKey], list[GroundAction]],
        heuristic: Callable[[State], float],
        task: Formula,
        stats: Any,
    ) -> None:
        self.domain, self.successors, self.heuristic, self.task, self.stats = domain, successors, heuristic, task, stats
        self.nodes: dict[Hashable, Node] = {}
        self.removed: set[tuple[StateKey, GroundAction]] = set()
        self._removed_like: dict[GroundAction, dict[tuple[Term, ...], set[tuple[Any, ...]]]] = {}
        # action -> {predicates: {the facts of them in the states it is removed in}}

    def __len__(self) -> int:
        return len(self.nodes)

    def __getitem__(self, key: StateKey) -> Node:
        return self.nodes[key]

    def node(self, state: State) -> Node:
        """The node of ``state``, created (and evaluated) the first time."""
        key = state_key(state)
        node = self.nodes.get(key)
        if node is None:
            node = Node(key, state, None, holds(self.task, {}, state), self)
            self.nodes[key] = node
            self.stats.states += 1
        return node

    def edges(self, node: Node) -> list[tuple[GroundAction, StateKey]]:
        """The outgoing edges of a state (computed once, kept in the graph)."""
        if node.edges is None:
            node.edges = self._edges(node, self.successors(self.domain, node.state, node.key))
        return node.edges

    def reduced_edges(self, node: Node, keep: Callable[[Term], bool] | None) -> list[tuple[GroundAction, StateKey]]:
        """The outgoing edges of the actions ``keep`` accepts (by ``(head, results, configuration
        goals)``; None: all), computed once per node: the successors of a search up to symmetry,
        whose other edges lead to renamed copies (:meth:`~peisplan.planning.symmetry.StateCanon.action_filter`)."""
        if node.reduced is None:
            if keep is None:
                node.reduced = self.edges(node)
            elif node.edges is not None:
                node.reduced = [e for e in node.edges if keep((e[0].head, e[0].effects, e[0].execute))]
            else:
                actions = self.successors(self.domain, node.state, node.key)
                node.reduced = self._edges(node, [a for a in actions if keep((a.head, a.effects, a.execute))])
        return node.reduced

    def _edges(self, node: Node, actions: Iterable[GroundAction]) -> list[tuple[GroundAction, StateKey]]:
        edges: list[tuple[GroundAction, StateKey]] = []
        state, nodes = node.state, self.nodes
        plain = not _has_short_resources(state)
        for a in actions:
            if plain:  # the key first: most successors are known
                values = dict(state.values)
                values.update(a.effects)
                key = frozenset(values.items())
                if key == node.key:
                    continue  # changes nothing
                child = nodes.get(key)
                if child is None:
                    child = self.node(state.updated(a.effects))
            else:
                succ = advance(state, a.effects)
                key = state_key(succ)
                if key == node.key:
                    continue
                child = nodes.get(key) or self.node(succ)
            edges.append((a, child.key))
        return edges

    # ------------------------------------------------------------------ removal (Section 5.4.4)
    def remove(self, state: State, action: GroundAction) -> None:
        """Remove action ``action`` in state ``state`` (only that edge)."""
        self.removed.add((state_key(state), action))
        self._count_removed()

    def remove_where(self, state: State, action: GroundAction, predicates: Iterable[Term] | None) -> None:
        """Remove ``action`` in every state whose facts of ``predicates`` are those of ``state``.

        ``predicates=None`` means the whole state (the same as :meth:`remove`); :data:`UNIVERSE`
        among them also compares the states' universes of terms.
        """
        if predicates is None:
            return self.remove(state, action)
        names = tuple(sorted(predicates, key=str))
        self._removed_like.setdefault(action, {}).setdefault(names, set()).add(_project(state, names))
        self._count_removed()

    def _count_removed(self) -> None:
        self.stats.removed_edges = len(self.removed) + sum(
            len(projections) for patterns in self._removed_like.values() for projections in patterns.values()
        )

    @property
    def has_removals(self) -> bool:
        return bool(self.removed or self._removed_like)

    def removal_marks(self) -> frozenset[tuple[Any, ...]]:
        """Every removal made so far, one mark each: ``("edge", state key, action)`` for
        :meth:`remove`, ``("like", action, predicates, facts)`` for :meth:`remove_where`."""
        marks: set[tuple[Any, ...]] = {("edge", key, action) for key, action in self.removed}
        for action, patterns in self._removed_like.items():
            for names, projections in patterns.items():
                marks.update(("like", action, names, facts) for facts in projections)
        return frozenset(marks)

    def removes_edge_of(self, mark: tuple[Any, ...], node: Node) -> bool:
        """Does the removal ``mark`` (see :meth:`removal_marks`) take away an edge ``node`` has?
        (False for a node whose edges were never computed.)"""
        action = mark[1] if mark[0] == "like" else mark[2]
        if node.edges is None or not any(a == action for a, _ in node.edges):
            return False
        if mark[0] == "edge":
            return bool(mark[1] == node.key)
        return bool(_project(node.state, mark[2]) == mark[3])

    def is_removed(self, node: Node, action: GroundAction) -> bool:
        if (node.key, action) in self.removed:
            return True
        for predicates, projections in self._removed_like.get(action, {}).items():
            if _project(node.state, predicates) in projections:
                return True
        return False
