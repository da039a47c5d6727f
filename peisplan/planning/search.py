"""One A* for the planners: best-first search on ``f = g + h`` over a graph given by a successor function.

Pure: no I/O. The action planner (:mod:`peisplan.planning.action_planner`: the cheapest plan, and
every plan in cost order) and the integrated coupling (:mod:`peisplan.planning.config_plans`: A*
over configuration plans) are this one loop with different graphs.

The rules, shared by all of them:

* the queue is ordered by ``f``, ties by the smaller ``h`` (the deeper node), then by generation
  order, so that equal inputs give equal plans;
* a node at ``max_depth`` edges from the root is not expanded (the bound on plan length; None:
  no bound — the search then ends when the queue is empty or its budget is spent);
* with ``closed=True`` a node reached again is expanded again only if it is reached with fewer
  edges than before: with a consistent heuristic its first expansion has its least cost, and a
  costlier but shorter path can still be the only one inside the depth bound. ``closed=False``
  keeps no closed list, so every path within the bound is enumerated (A* over paths);
* a goal node is reported when it is taken from the queue; a caller that goes on iterating gets
  the next one (the goal node itself is expanded too, so longer paths through it follow);
* a :class:`~peisplan.planning.budget.Budget` is charged with the nodes each expansion puts in the
  queue (so its node limit bounds the queue's memory; it reads the clock every few dozen
  nodes), a :class:`~peisplan.planning.budget.Deadline` is ticked once per expansion.

Costs are anything that adds and compares: numbers, or :class:`Lexicographic` pairs for the
integrated coupling (action cost first, configuration cost second).
"""

from __future__ import annotations

import heapq
import operator
from collections.abc import Callable, Hashable, Iterable, Iterator
from dataclasses import dataclass
from typing import Any, Generic, Protocol, Self, TypeAlias, TypeVar, overload

from .budget import Budget, Deadline, PlanningTimeout

INF = float("inf")

__all__ = [
    "INF",
    "Budget",
    "Cost",
    "Deadline",
    "Found",
    "Lexicographic",
    "PlanningTimeout",
    "SearchCounts",
    "Successors",
    "astar",
]


class Cost(Protocol):
    """What a path cost must do: add (``g + cost``, ``g + h``) and compare (the queue's order)."""

    def __add__(self, other: Self, /) -> Self: ...

    def __lt__(self, other: Self, /) -> bool: ...


class SearchCounts(Protocol):
    """The counters :func:`astar` keeps when given ``counts`` (as
    :class:`~peisplan.planning.action_planner.PlannerStats` has them)."""

    expanded: int
    deepest: int


K = TypeVar("K", bound=Hashable)  # a node's key
L = TypeVar("L")  # an edge's label
C = TypeVar("C", bound=Cost)  # a cost


class Lexicographic(tuple[Any, ...]):
    """A cost vector added component-wise and compared lexicographically (tuple order)."""

    __slots__ = ()

    def __add__(self, other: tuple[Any, ...]) -> Lexicographic:
        return Lexicographic(map(operator.add, self, other))


@dataclass(frozen=True)
class Found(Generic[K, L, C]):
    """A goal node and the path to it: ``keys[i]`` is the node before ``labels[i]``; ``keys[-1]`` the goal."""

    cost: C
    keys: tuple[K, ...]
    labels: tuple[L, ...]


Successors: TypeAlias = Callable[[K], Iterable[tuple[L, K, C, C]]]
"""``successors(key)`` -> (edge label, child key, edge cost, child h) for every child that is not a dead end."""


@overload
def astar(
    root: K,
    h_root: float,
    successors: Successors[K, L, float],
    is_goal: Callable[[K], bool],
    *,
    max_depth: int | None,
    closed: bool = True,
    zero: float = 0,
    deadline: Deadline | None = None,
    budget: Budget | None = None,
    counts: SearchCounts | None = None,
) -> Iterator[Found[K, L, float]]: ...


@overload
def astar(
    root: K,
    h_root: C,
    successors: Successors[K, L, C],
    is_goal: Callable[[K], bool],
    *,
    max_depth: int | None,
    closed: bool = True,
    zero: C,
    deadline: Deadline | None = None,
    budget: Budget | None = None,
    counts: SearchCounts | None = None,
) -> Iterator[Found[K, L, C]]: ...


def astar(
    root: Hashable,
    h_root: Any,
    successors: Successors[Any, Any, Any],
    is_goal: Callable[[Any], bool],
    *,
    max_depth: int | None,
    closed: bool = True,
    zero: Any = 0,
    deadline: Deadline | None = None,
    budget: Budget | None = None,
    counts: SearchCounts | None = None,
) -> Iterator[Found[Any, Any, Any]]:
    """Yield the goal nodes in the order A* takes them from the queue (see the module docstring).

    ``successors(key)`` gives the edges out of a node that lead to live children (a child whose
    heuristic value is infinite is a dead end: leave it out). ``is_goal(key)`` is called once for
    every node taken from the queue. ``zero`` is the cost of the empty path; ``counts``, if given,
    has its ``expanded`` attribute incremented for every node expanded (a goal node that ends the
    iteration is not) and its ``deepest`` attribute raised to the most edges of a node taken from
    the queue (how far the search got, for the message when a limit stops it).
    """
    limit: float = INF if max_depth is None else max_depth
    heap: list[tuple[Any, ...]] = [(zero + h_root, h_root, 0, zero, 0, root, None)]
    seq = 0
    deepest = -1
    done: dict[Hashable, int] | None = {} if closed else None  # key -> fewest edges it was expanded with
    push, pop = heapq.heappush, heapq.heappop
    while heap:
        _, _, _, g, depth, key, path = pop(heap)
        if done is not None:
            if done.get(key, INF) <= depth:
                continue
            done[key] = depth
        if depth > deepest:
            deepest = depth
            if counts is not None and depth > getattr(counts, "deepest", -1):
                counts.deepest = depth
        if is_goal(key):
            yield _found(root, path, g)
        if counts is not None:
            counts.expanded += 1
        if deadline is not None:
            deadline.tick()
        if depth >= limit:
            continue
        depth += 1
        before = seq
        for label, child, cost, h in successors(key):
            if done is not None and done.get(child, INF) <= depth:
                continue
            seq += 1
            ng = g + cost
            push(heap, (ng + h, h, seq, ng, depth, child, (path, key, label, child)))
        if budget is not None:
            budget.spend(seq - before)


def _found(root: Hashable, path: Any, cost: Any) -> Found[Any, Any, Any]:
    labels: list[Any] = []
    keys: list[Hashable] = []
    final = root if path is None else path[3]
    while path is not None:
        path, key, label, _ = path
        labels.append(label)
        keys.append(key)
    labels.reverse()
    keys.reverse()
    keys.append(final)
    return Found(cost, tuple(keys), tuple(labels))


# successors(key) -> (edge label, child key, edge cost, child's h as a function, called only if needed)
LazySuccessors = Callable[[Any], Iterable[tuple[Any, Hashable, Any, Callable[[], Any]]]]


def astar_up_to(
    root: Hashable,
    h_root: Any,
    successors: LazySuccessors,
    is_goal: Callable[[Any], bool],
    identity: Callable[[Hashable], Hashable],
    *,
    max_depth: int | None,
    zero: Any = 0,
    budget: Budget | None = None,
    counts: Any = None,
) -> Iterator[Found[Any, Any, Any]]:
    """:func:`astar` with ``closed=True`` over nodes *up to* ``identity``: nodes of the same identity
    (states equal up to a symmetry of the problem: the same cost to go, and the same actions up to
    the renaming) are expanded once — again only when reached cheaper (or, under ``max_depth``,
    with fewer edges). Paths stay real: a node is never replaced by another of its identity, it is
    only not expanded when one has been, at no more cost.

    Why plans stay cheapest with any admissible heuristic, consistent across a symmetry or not:
    this is A* with re-opening on the graph of identities, where a node's ``h`` is that of the
    member reached (admissible for every member, as they share their cost to go). A child whose
    identity was already expanded at no more cost is left out *before* its heuristic is computed
    (``successors`` give it as a function), which is where the saving lies; so is a child whose
    identity is in the queue already at no more cost (that entry is expanded first, or is itself
    covered by a cheaper one).
    """
    limit: float = INF if max_depth is None else max_depth
    heap: list[tuple[Any, ...]] = [(zero + h_root, h_root, 0, zero, 0, root, None)]
    seq = 0
    deepest = -1
    done: dict[Hashable, list[tuple[Any, int]]] = {}  # identity -> (cost, edges) of its expansions
    queued: dict[Hashable, list[tuple[Any, int]]] = {}  # identity -> (cost, edges) of its entries

    def covered(ident: Hashable, g: Any, depth: int) -> bool:
        return any(g0 <= g and (max_depth is None or d0 <= depth) for g0, d0 in done.get(ident, ())) or any(
            g0 <= g and (max_depth is None or d0 <= depth) for g0, d0 in queued.get(ident, ())
        )

    push, pop = heapq.heappush, heapq.heappop
    while heap:
        _, _, _, g, depth, key, path = pop(heap)
        ident = identity(key)
        if any(g0 <= g and (max_depth is None or d0 <= depth) for g0, d0 in done.get(ident, ())):
            continue
        done.setdefault(ident, []).append((g, depth))
        if depth > deepest:
            deepest = depth
            if counts is not None and depth > getattr(counts, "deepest", -1):
                counts.deepest = depth
        if is_goal(key):
            yield _found(root, path, g)
        if counts is not None:
            counts.expanded += 1
        if depth >= limit:
            continue
        depth += 1
        before = seq
        for label, child, cost, h_of in successors(key):
            ng = g + cost
            child_ident = identity(child)
            if covered(child_ident, ng, depth):
                continue
            h = h_of()
            if h == INF:
                continue
            queued.setdefault(child_ident, []).append((ng, depth))
            seq += 1
            push(heap, (ng + h, h, seq, ng, depth, child, (path, key, label, child)))
        if budget is not None:
            budget.spend(seq - before)
