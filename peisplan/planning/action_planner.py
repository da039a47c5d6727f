"""The action planner (the role of PTLplan in Section 5.4.2): progression search over states.

Pure: no I/O. Ground actions, successors and the transition graph are in
:mod:`peisplan.planning.actions`, the heuristics in :mod:`peisplan.planning.heuristics`, the
search loop in :mod:`peisplan.planning.search`; this module puts them together, and says what the
loop of Figure 5.2 needs of an action planner (:class:`ActionPlannerProtocol`), so that another
one can be plugged into :func:`peisplan.planning.config_plans.plan_task`.

Search
------
A* from the initial state with an admissible, consistent heuristic (h_max by default), so the first
plan returned is a cheapest one by the actions' ``:cost`` (default 1). Ties between nodes of equal
``f = g + h`` go to the smaller ``h`` (the deeper node), then to generation order; successors are
generated in domain-file order of the action operators, then binding order. By default there
is no bound on plan length: the search is complete over the (finite) reachable states and ends
when a plan is found, when no state is left, or when the run's :class:`~peisplan.planning.budget.Budget`
(time, nodes) is spent. With a bound (``max_length``), a state reached again is expanded again
only if it is reached with fewer actions than before (with non-unit costs a costlier but shorter
path can be the only one inside the bound), so every plan within the bound is found.

The planner keeps its transition graph (every expanded state with its outgoing edges and its
heuristic value). :meth:`ActionPlanner.remove` deletes one edge — action *a* in state *s*, as in
Section 5.4.4 and Figures 5.5-5.6 — and the next :meth:`ActionPlanner.plan` searches the graph
without it, re-using the cached edges, so the new plan is the cheapest one that avoids exactly that
edge. That search does not start from the root either: it starts from the previous search's
record (:class:`~peisplan.planning.search.SearchLog`) at the first expansion of a state whose edges
the removals since then changed — everything before is what a search from the root would do again,
step for step — so it returns exactly the plan a search from the root returns, and
``stats.expansions_reused`` counts the expansions it did not repeat (incremental re-planning: the
loop of Figure 5.2 removes edges of the last plan, usually late in it).
:meth:`ActionPlanner.remove_where` removes an action in every state that agrees with a given one
on the facts of some predicates (the loop uses it for the facts configuration planning reads).
:meth:`ActionPlanner.iter_plans` enumerates every plan within a length bound in cost order, removed
edges included (A* over paths, used by the iterative deepening of Theorem 5.8).

Where configurations enter
--------------------------
The planner knows nothing of configurations; :mod:`peisplan.planning.config_plans` turns plans into
configuration plans and calls :meth:`ActionPlanner.remove` when an action has no configuration.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any, Protocol, TypeAlias

from ..errors import InputError
from ..lang.formulas import Formula
from ..lang.model import Domain, State
from .actions import GroundAction, Node, Successors, TransitionGraph, dynamic_predicates
from .budget import Budget
from .heuristics import DEFAULT_HEURISTIC, make_heuristic
from .search import INF, Found, SearchLog, astar, astar_up_to
from .symmetry import state_canon

_Found: TypeAlias = Found[Hashable, GroundAction, float]  # a goal state found, the path of actions to it

#: No bound on plan length unless one is given: the run's budget bounds the search (issue 20).
DEFAULT_MAX_LENGTH = None


@dataclass(frozen=True)
class ActionPlan:
    """A sequence of ground actions with the states they are executed in (``states[i]`` before
    ``actions[i]``; ``states[-1]`` is the final state)."""

    actions: tuple[GroundAction, ...]
    states: tuple[State, ...]
    cost: float | int

    def __len__(self) -> int:
        return len(self.actions)

    def texts(self) -> list[str]:
        return [str(a) for a in self.actions]


@dataclass
class PlannerStats:
    """What ``plan --task`` reports of the action planner (``as_dict`` keys; others may add more)."""

    expanded: int = 0  # states expanded, over all searches
    states: int = 0  # states in the transition graph
    removed_edges: int = 0  # one per edge removed, one per state pattern removed
    heuristic_evaluations: int = 0
    deepest: int = 0  # the most actions of a state taken from the queue, over all searches
    expansions_reused: int = 0  # expansions a search took over from the previous one's record, not repeated

    def as_dict(self) -> dict[str, int]:
        return dict(self.__dict__)


class PlannerCounters(Protocol):
    """An action planner's statistics: counters by name, for the JSON (:class:`PlannerStats` is one)."""

    def as_dict(self) -> dict[str, Any]: ...


class ActionPlannerProtocol(Protocol):
    """What the loop of Figure 5.2 (:func:`peisplan.planning.config_plans.plan_task`) needs of an
    action planner: the cheapest plan from one state, avoiding removed ``(state, action)`` edges.

    A planner is built by a factory called as
    ``factory(domain, state, task, *, max_length, heuristic, deadline)`` (:class:`ActionPlanner`
    itself is one): ``state`` is the initial state, ``task`` a formula, ``max_length`` the bound on
    plan length (None: no bound), ``heuristic`` a registered heuristic name (a planner may ignore
    it), ``deadline`` the run's :class:`peisplan.planning.budget.Budget` (time and nodes, shared with
    configuration planning; its ``at`` is the ``time.monotonic()`` deadline or None): a planner
    charges it with ``deadline.spend(n)`` for the ``n`` nodes it generates, which raises
    :class:`peisplan.planning.budget.PlanningTimeout` or
    :class:`peisplan.planning.budget.NodeLimitReached` when a limit is passed. Then, any number of
    times:

    * :meth:`plan` returns an :class:`ActionPlan` of at most ``max_length`` actions — its
      ``actions`` are :class:`peisplan.planning.actions.GroundAction` (build them with
      :func:`peisplan.planning.actions.ground_action` or take them from
      :class:`peisplan.planning.actions.Successors`), its ``states`` the states before each action
      and the final one, computed with :func:`peisplan.planning.actions.advance` (footnote 3:
      resources at their maximum after the first step) — that uses no removed edge; or None when
      there is none. The task must hold in the final state.
    * :meth:`remove` removes one edge: ``action`` in ``state`` (a state of a returned plan).
    * :meth:`remove_where` removes ``action`` in every state that has the same facts of
      ``predicates`` as ``state`` (``None``: the whole state;
      :data:`peisplan.planning.actions.UNIVERSE` among them: the same universe of terms too).
      The loop only asks for it when every such state fails alike, so a planner may implement it
      as :meth:`remove` (complete, only slower).
    * ``unreachable`` is True only when no plan exists at all (the loop then says so); False when
      the planner does not know.
    * ``optimal`` is True when every plan returned is a cheapest one by action cost among those
      avoiding the removed edges (the result's status is then ``optimal``, else ``solved``).
    * ``stats.as_dict()`` gives counters for the JSON: ``expanded``, ``states``,
      ``removed_edges`` and ``deepest`` (the most actions of a state searched, reported when a
      limit stops the run) are read (missing ones count 0).

    :meth:`iter_plans` is needed only for ``iterative_deepening`` (Theorem 5.8): every plan of at
    most ``max_length`` actions, removed edges included, cheapest first (see
    :class:`EnumeratingActionPlanner`).
    """

    optimal: bool

    @property
    def stats(self) -> PlannerCounters: ...

    @property
    def unreachable(self) -> bool: ...

    def plan(self) -> ActionPlan | None: ...

    def remove(self, state: State, action: GroundAction) -> None: ...

    def remove_where(self, state: State, action: GroundAction, predicates: Sequence[str] | None) -> None: ...


class EnumeratingActionPlanner(ActionPlannerProtocol, Protocol):
    """An action planner that also enumerates plans (for iterative deepening)."""

    def iter_plans(self, max_length: int | None = None) -> Iterator[ActionPlan]: ...


def check_bounds(domain: Domain, max_length: int | None) -> None:
    """The inputs every action planner needs: action operators and a bound (if any) that is not negative."""
    if not domain.actions:
        raise InputError("the domain has no action operators: a task needs (action …) forms")
    if max_length is not None and max_length < 0:
        raise InputError("the bound on plan length must not be negative")


class ActionPlanner:
    """Cheapest-first progression planning with a kept transition graph (see the module docstring).

    ``heuristic`` names a registered heuristic (:mod:`peisplan.planning.heuristics`); ``deadline``
    is a :class:`~peisplan.planning.budget.Budget`, or a ``time.monotonic()`` time, or None.
    With interchangeable devices (robots that are copies of each other:
    :class:`~peisplan.planning.symmetry.StateCanon`) and no removed edge, :meth:`plan` expands
    one state of each set of states equal up to renaming them (:func:`~peisplan.planning.search.astar_up_to`;
    plans stay cheapest); ``symmetry=False`` expands every state (for checking). A search after a
    removal resumes the previous one where they first differ (see the module docstring);
    ``resume=False`` searches from the root every time (the same plans, for checking).

    When a search may resume the previous one: both run on this planner — the same domain, initial
    state (the root) and task, so the same transition graph and heuristic values — without
    symmetry (a search up to symmetry is not recorded) and with the closed list (:meth:`plan`, not
    :meth:`iter_plans`); the removals made in between change the edges of some states, and the
    resumed search starts at the first expansion of one of them (at the root when it is the
    first). Nothing else changes between two searches of one planner, so nothing else is checked.
    """

    def __init__(
        self,
        domain: Domain,
        state: State,
        task: Formula,
        *,
        max_length: int | None = DEFAULT_MAX_LENGTH,
        heuristic: str = DEFAULT_HEURISTIC,
        deadline: Budget | float | None = None,
        symmetry: bool = True,
        resume: bool = True,
    ) -> None:
        check_bounds(domain, max_length)
        self.domain = domain
        self.task = task
        self.max_length = max_length
        self.budget = Budget.of(deadline)
        self.stats = PlannerStats()
        self.h = make_heuristic(heuristic, domain, state, task)
        self.optimal = bool(self.h.admissible)
        self.graph = TransitionGraph(domain, Successors(domain, state), self.h, task, self.stats)
        self.root = self.graph.node(state)
        self.canon = state_canon(domain, state, task, dynamic_predicates(domain)) if symmetry else None
        self._canonical: dict[Any, Any] = {}
        self.resume = resume
        self._log: SearchLog | None = None  # the last recorded search (plain A* with the closed list)
        self._marks: frozenset[tuple[Any, ...]] = frozenset()  # the removals it searched without

    @property
    def unreachable(self) -> bool:
        return bool(self.root.h == INF)

    def remove(self, state: State, action: GroundAction) -> None:
        """Remove action ``action`` in state ``state`` (only that edge) from the transition graph."""
        self.graph.remove(state, action)

    def remove_where(self, state: State, action: GroundAction, predicates: Sequence[str] | None) -> None:
        """Remove ``action`` in every state whose facts of ``predicates`` are those of ``state``.

        ``predicates=None`` means the whole state (the same as :meth:`remove`).
        """
        self.graph.remove_where(state, action, predicates)

    # ------------------------------------------------------------------ search
    def plan(self) -> ActionPlan | None:
        """The cheapest plan within the bound that uses no removed edge, or None."""
        if self.root.h == INF:
            return None
        self.budget.doing = "searching for an action plan"
        found = next(self._search(self.max_length, avoid_removed=True, closed=True), None)
        if found is None:
            self._log = None  # no plan: the loop of Figure 5.2 asks no more, so nothing is kept
            return None
        return self._plan_of(found)

    def iter_plans(self, max_length: int | None = None) -> Iterator[ActionPlan]:
        """Every plan of at most ``max_length`` actions (default: the planner's bound), cheapest
        first (paths may revisit states; removed edges are not excluded). Without any bound the
        enumeration goes on until the budget is spent (paths may cycle)."""
        if self.root.h == INF:
            return
        bound = self.max_length if max_length is None else max_length
        self.budget.doing = ("enumerating action plans of at most", bound, "actions")
        for found in self._search(bound, avoid_removed=False, closed=False):
            yield self._plan_of(found)

    def _search(self, bound: int | None, *, avoid_removed: bool, closed: bool) -> Iterator[_Found]:
        graph = self.graph
        nodes = graph.nodes

        def successors(key: Hashable) -> Iterator[tuple[GroundAction, Hashable, float, float]]:
            node = nodes[key]
            check = avoid_removed and graph.has_removals
            for a, child_key in graph.edges(node):
                if check and graph.is_removed(node, a):
                    continue
                h = nodes[child_key].h
                if h != INF:
                    yield a, child_key, a.cost, h

        canon = self.canon
        if canon is not None and closed and not graph.has_removals:
            self._log = None
            known = self._canonical

            def identity(key: Any) -> Any:
                c = known.get(key)
                if c is None:
                    c = known[key] = canon(nodes[key].state)
                return c

            def lazy(key: Any) -> Iterator[tuple[GroundAction, Any, Any, Callable[[], float]]]:
                node = nodes[key]  # no edge is removed here; of the state's own mirror images, one
                edges = (
                    node.reduced
                    if node.reduced is not None
                    else graph.reduced_edges(node, canon.action_filter(node.state))
                )
                for a, child_key in edges:
                    yield a, child_key, a.cost, _value_of(nodes[child_key])

            return astar_up_to(
                self.root.key,
                self.root.h,
                lazy,
                lambda key: nodes[key].goal,
                identity,
                max_depth=bound,
                budget=self.budget,
                counts=self.stats,
            )
        log, start = None, 0
        if closed and avoid_removed and self.resume:
            start = self._resume_point()
            if not start:
                self._log = SearchLog()
            log = self._log
            assert log is not None
            self.stats.expansions_reused += log.expansions_before(start)
            self._marks = graph.removal_marks()
        return astar(
            self.root.key,
            self.root.h,
            successors,
            lambda key: nodes[key].goal,
            max_depth=bound,
            closed=closed,
            budget=self.budget,
            counts=self.stats,
            log=log,
            resume=start,
        )

    def _resume_point(self) -> int:
        """How many entries of the last recorded search the next one can take over: up to the first
        expansion of a state an edge of which was removed (or put back) since; 0 for none."""
        log = self._log
        if log is None:
            return 0
        point = log.complete
        nodes, graph = self.graph.nodes, self.graph
        for mark in graph.removal_marks() ^ self._marks:
            if mark[0] == "edge":
                i = log.first_expansion(mark[1])
                if i is not None and i < point and graph.removes_edge_of(mark, nodes[mark[1]]):
                    point = i
                continue
            for key, i in log.opened_keys():  # in the order they were first expanded
                if i >= point:
                    break
                if graph.removes_edge_of(mark, nodes[key]):
                    point = i
                    break
        return point

    def _plan_of(self, found: _Found) -> ActionPlan:
        nodes = self.graph.nodes
        return ActionPlan(actions=found.labels, states=tuple(nodes[k].state for k in found.keys), cost=found.cost)


def _value_of(node: Node) -> Callable[[], float]:
    """The node's heuristic value, computed when the search asks for it."""
    return lambda: node.h
