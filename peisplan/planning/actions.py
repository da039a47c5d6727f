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

from dataclasses import dataclass, field

from ..lang.formulas import (
    FormulaVisitor,
    free_vars,
    ground_precondition_terms,
    holds,
    precondition_bindings,
    precondition_steps,
)
from ..lang.model import Fact, State
from ..lang.terms import Var, is_ground, subst, term_str, variables

# --------------------------------------------------------------------------- ground actions

@dataclass(frozen=True)
class GroundAction:
    """One ground action instance: the edge label of the transition graph."""

    head: tuple                                     # (name, args …), ground
    effects: tuple                                  # ground (key, value) results
    execute: tuple                                  # configuration goal terms
    cost: float | int = 1
    preconditions: tuple = field(default=(), compare=False)   # ground formula terms (carried)
    sigma: tuple = field(default=(), compare=False)           # the binding, as sorted items
    op: object = field(default=None, compare=False, repr=False)
    _hash: int = field(default=0, init=False, compare=False, repr=False)

    def __post_init__(self):
        object.__setattr__(self, "_hash", hash((self.head, self.effects, self.execute, self.cost)))

    def __hash__(self):
        return self._hash

    @property
    def name(self) -> str:
        return self.head[0]

    def __str__(self) -> str:
        return term_str(self.head)

    def binding(self) -> dict:
        return dict(self.sigma)

    def holds_in(self, state) -> bool:
        """Do the action's preconditions (with its own binding) hold in ``state``?"""
        for _ in precondition_bindings(self.op.precond, self.binding(), state):
            return True
        return False


def ground_action(op, sigma) -> GroundAction | None:
    head = subst(op.head, sigma)
    effects = tuple((subst(k, sigma), subst(v, sigma)) for k, v in op.results)
    if not is_ground(head) or not is_ground(effects):
        return None
    items = tuple(sorted(sigma.items(), key=lambda kv: kv[0].name))
    return GroundAction(head=head, effects=effects, execute=subst(op.execute, sigma), cost=op.cost,
                        preconditions=ground_precondition_terms(op.precond, sigma), sigma=items, op=op)

def applicable_actions(domain, state, key=None) -> list:
    """Ground actions applicable in ``state``: operator file order, then binding order, no repeats.

    (``key``, the state's key, is accepted for the signature of :class:`Successors` and ignored.)
    """
    out, seen = [], set()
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

    An operator's bindings depend only on the facts of the predicates its preconditions read, in
    state order. Facts of predicates no action writes are the same in every state, so each
    operator's applicable instances are cached under the facts of the *dynamic* predicates it
    reads. An operator whose preconditions quantify over the whole universe of terms (``forall``,
    a negation or equality with unbound variables) is cached under the whole state.
    """

    def __init__(self, domain, state):
        written = dynamic_predicates(domain)
        compound = has_compound_terms(domain, state)
        self.domain = domain
        self.ops = []
        for alternatives in domain.actions.values():
            for op in alternatives:
                reads, var_operand, whole = precondition_reads(op.precond)
                if whole or (compound and var_operand):
                    self.ops.append((op, None))
                else:
                    self.ops.append((op, tuple(sorted(reads & written))))
        self._memo: dict = {}
        self._ground: dict = {}

    def __call__(self, domain, state, key=None) -> list:
        out, seen = [], set()
        for i, (op, dyn) in enumerate(self.ops):
            if dyn is None:
                mk = (i, key if key is not None else state_key(state))
            else:
                values, keys_of = state.values, state.keys_of
                mk = (i,) + tuple((k, values[k]) for p in dyn for k in keys_of(p))
            found = self._memo.get(mk)
            if found is None:
                found = []
                for sigma in precondition_bindings(op.precond, {}, state):
                    gk = (i, tuple(sorted(sigma.items(), key=lambda kv: kv[0].name)))
                    a = self._ground.get(gk)
                    if a is None:
                        a = self._ground[gk] = ground_action(op, sigma)
                    if a is not None:
                        found.append(a)
                self._memo[mk] = found
            for a in found:
                if a not in seen:
                    seen.add(a)
                    out.append(a)
        return out


def dynamic_predicates(domain) -> set:
    """The predicates whose facts can differ between states: those some action writes, and ``re``
    (footnote 3 rewrites resource facts)."""
    written = {k[0] for alts in domain.actions.values() for op in alts for k, _ in op.results}
    written.add("re")
    return written


def has_compound_terms(domain, state) -> bool:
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


class _Reads(FormulaVisitor):
    """What evaluating a formula reads: ``visit(f, bound)`` returns the variables bound after it and
    collects the predicates read and whether evaluation enumerates the universe or compares a
    variable operand (see :func:`precondition_reads`)."""

    def __init__(self) -> None:
        super().__init__()
        self.preds: set = set()
        self.universe = False
        self.var_operand = False

    def lit(self, f, bound):
        self.preds.add(f[1][0])
        return bound | variables(f[1]) | variables(f[2])

    def eq(self, f, bound):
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

    def not_(self, f, bound):
        if free_vars(f[1]) - bound:
            self.universe = True
        self.visit(f[1], bound)
        return bound

    def and_(self, f, bound):
        for g in f[1]:
            bound = self.visit(g, bound)
        return bound

    def or_(self, f, bound):
        outs = [self.visit(g, bound) for g in f[1]]
        return set.intersection(*outs) if outs else bound

    def exists(self, f, bound):
        self.visit(f[2], bound - set(f[1]))
        return bound

    def forall(self, f, bound):
        self.universe = True
        return self.exists(f, bound)

    def default(self, f, bound):
        return bound


def precondition_reads(precond):
    """``(predicates read, an = has a variable operand, needs the whole state)`` for preconditions.

    A variable operand of ``=`` reads any state variable if the variable is bound to a compound
    term. The whole state is needed when evaluation enumerates the universe.
    """
    reads = _Reads()
    bound: set = set()
    for gen, test in precondition_steps(precond):
        if gen is not None:
            bound = reads.visit(gen, bound)
            if test is not None:
                reads.visit(test, bound)
        else:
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


def _re_short(k, value) -> bool:
    return (k[0] == "re" and value == "t" and len(k) >= 4 and isinstance(k[-1], (int, float))
            and isinstance(k[-2], (int, float)) and k[-2] < k[-1])


def advance(state: State, effects) -> State:
    """The successor state: effects applied, resources back at their maximum."""
    return resources_at_max(state.updated(effects))


def state_key(state: State) -> frozenset:
    return frozenset(state.values.items())


UNIVERSE = "?universe"          # in a predicate list: the state's universe of terms (no predicate is named so)


def _project(state: State, predicates) -> tuple:
    values, keys_of = state.values, state.keys_of
    out = tuple((k, values[k]) for p in predicates if p != UNIVERSE for k in keys_of(p))
    if UNIVERSE in predicates:
        out += (frozenset(state.universe),)
    return out


# --------------------------------------------------------------------------- the transition graph

class Node:
    """A state of the transition graph: its key, heuristic value, whether the task holds, its edges."""

    __slots__ = ("key", "state", "h", "goal", "edges")

    def __init__(self, key, state, h, goal):
        self.key, self.state, self.h, self.goal = key, state, h, goal
        self.edges = None                 # [(GroundAction, successor key)] once expanded


class TransitionGraph:
    """The states reached so far, their outgoing edges (computed once) and the removed edges.

    ``heuristic(state)`` and ``task`` give each new node its ``h`` and ``goal``; ``stats`` (the
    planner's) counts the states, heuristic evaluations and removed edges.
    """

    def __init__(self, domain, successors: Successors, heuristic, task, stats) -> None:
        self.domain, self.successors, self.heuristic, self.task, self.stats = domain, successors, heuristic, task, stats
        self.nodes: dict = {}
        self.removed: set = set()                 # (state key, action)
        self._removed_like: dict = {}             # action -> {predicates: {facts of them}}

    def __len__(self) -> int:
        return len(self.nodes)

    def __getitem__(self, key) -> Node:
        return self.nodes[key]

    def node(self, state: State) -> Node:
        """The node of ``state``, created (and evaluated) the first time."""
        key = state_key(state)
        node = self.nodes.get(key)
        if node is None:
            node = Node(key, state, self.heuristic(state), holds(self.task, {}, state))
            self.stats.heuristic_evaluations += 1
            self.nodes[key] = node
            self.stats.states += 1
        return node

    def edges(self, node: Node) -> list:
        """The outgoing edges of a state (computed once, kept in the graph)."""
        if node.edges is None:
            edges = []
            state, nodes = node.state, self.nodes
            plain = not _has_short_resources(state)
            for a in self.successors(self.domain, state, node.key):
                if plain:                         # the key first: most successors are known
                    values = dict(state.values)
                    values.update(a.effects)
                    key = frozenset(values.items())
                    if key == node.key:
                        continue                  # changes nothing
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
            node.edges = edges
        return node.edges

    # ------------------------------------------------------------------ removal (Section 5.4.4)
    def remove(self, state: State, action: GroundAction) -> None:
        """Remove action ``action`` in state ``state`` (only that edge)."""
        self.removed.add((state_key(state), action))
        self._count_removed()

    def remove_where(self, state: State, action: GroundAction, predicates) -> None:
        """Remove ``action`` in every state whose facts of ``predicates`` are those of ``state``.

        ``predicates=None`` means the whole state (the same as :meth:`remove`); :data:`UNIVERSE`
        among them also compares the states' universes of terms.
        """
        if predicates is None:
            return self.remove(state, action)
        predicates = tuple(sorted(predicates))
        self._removed_like.setdefault(action, {}).setdefault(predicates, set()).add(_project(state, predicates))
        self._count_removed()

    def _count_removed(self) -> None:
        self.stats.removed_edges = len(self.removed) + sum(
            len(projections) for patterns in self._removed_like.values() for projections in patterns.values())

    @property
    def has_removals(self) -> bool:
        return bool(self.removed or self._removed_like)

    def is_removed(self, node: Node, action: GroundAction) -> bool:
        if (node.key, action) in self.removed:
            return True
        for predicates, projections in self._removed_like.get(action, {}).items():
            if _project(node.state, predicates) in projections:
                return True
        return False
