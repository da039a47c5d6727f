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
  nodes), a :class:`~peisplan.planning.budget.Deadline` is ticked once per expansion;
* a run given a :class:`SearchLog` records what it did, and a later run over a graph that differs
  only in the edges of some nodes can start from the log (``resume``) at the first expansion where
  the two differ: it then goes on exactly as a run from the root would (incremental re-planning,
  used by the action planner after the loop of Figure 5.2 removes an edge).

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
    "SearchLog",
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


_Entry: TypeAlias = tuple[Any, ...]
"""A queue entry: ``(f, h, generation number, g, edges from the root, key, path)``."""


class SearchLog:
    """What one :func:`astar` run did, kept so that a later run can start where the two first differ.

    A run is a deterministic function of its successors: two runs whose successor functions agree
    on every node expanded before the ``n``-th entry is taken from the queue take the same first
    ``n`` entries, queue the same entries under the same generation numbers and close the same
    nodes. So a later run may begin with the queue, the closed list and the counters the logged
    run had at that point (:meth:`state_at`) — nothing before it is expanded again — and from there
    it goes on exactly as a run from the root would: the same order, the same ties, the same
    goals. The caller says where the successors first differ (:meth:`first_expansion`: the earliest
    expansion of a node whose edges changed); everything the queue's order depends on (f, h, the
    generation numbers) is in the entries themselves.

    ``taken[i]`` is the i-th entry taken from the queue, ``opened[i]`` whether it passed the closed
    list (and was expanded, unless it was the goal the run stopped at), ``queued[i]`` the entries
    its expansion put in the queue; ``complete`` counts the entries whose processing finished (a
    run stopped at a goal, or by its budget, leaves the last one open).
    """

    __slots__ = ("root", "taken", "opened", "queued", "complete", "_first")

    def __init__(self) -> None:
        self.root: _Entry | None = None
        self.taken: list[_Entry] = []
        self.opened: list[bool] = []
        self.queued: list[list[_Entry]] = []
        self.complete = 0
        self._first: dict[Hashable, int] = {}  # key -> index of its first opened entry, in that order

    def __len__(self) -> int:
        return len(self.taken)

    def first_expansion(self, key: Hashable) -> int | None:
        """The index of the first entry of ``key`` that passed the closed list, or None."""
        return self._first.get(key)

    def opened_keys(self) -> Iterable[tuple[Hashable, int]]:
        """``(key, index of its first opened entry)`` in the order the run first opened them."""
        return self._first.items()

    def expansions_before(self, n: int) -> int:
        """How many of the first ``n`` entries were expanded (what a run from the root counts for them)."""
        return sum(self.opened[:n])

    def state_at(self, n: int, closed: bool) -> tuple[list[_Entry], int, int, dict[Hashable, int] | None]:
        """``(queue, last generation number, deepest, closed list)`` just before the ``n``-th entry was taken."""
        if self.root is None or n > self.complete:
            raise ValueError(f"the log has {self.complete} complete entries, not {n}")
        live: dict[int, _Entry] = {self.root[2]: self.root}
        done: dict[Hashable, int] | None = {} if closed else None
        seq, deepest = 0, -1
        for i in range(n):
            entry = self.taken[i]
            del live[entry[2]]
            if self.opened[i]:
                depth = entry[4]
                if done is not None:
                    done[entry[5]] = depth
                deepest = max(deepest, depth)
            for child in self.queued[i]:
                live[child[2]] = child
                seq = child[2]
        heap = list(live.values())
        heapq.heapify(heap)  # generation numbers are unique: the order is the logged run's
        return heap, seq, deepest, done

    def _start(self, root: _Entry) -> None:
        self.root = root
        self.taken, self.opened, self.queued, self.complete = [], [], [], 0
        self._first = {}

    def _truncate(self, n: int) -> None:
        for i in range(n, len(self.taken)):
            key = self.taken[i][5]
            if self._first.get(key) == i:
                del self._first[key]
        del self.taken[n:], self.opened[n:], self.queued[n:]
        self.complete = n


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
    log: SearchLog | None = None,
    resume: int = 0,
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
    log: SearchLog | None = None,
    resume: int = 0,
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
    log: SearchLog | None = None,
    resume: int = 0,
) -> Iterator[Found[Any, Any, Any]]:
    """Yield the goal nodes in the order A* takes them from the queue (see the module docstring).

    ``successors(key)`` gives the edges out of a node that lead to live children (a child whose
    heuristic value is infinite is a dead end: leave it out). ``is_goal(key)`` is called once for
    every node taken from the queue. ``zero`` is the cost of the empty path; ``counts``, if given,
    has its ``expanded`` attribute incremented for every node expanded (a goal node that ends the
    iteration is not) and its ``deepest`` attribute raised to the most edges of a node taken from
    the queue (how far the search got, for the message when a limit stops it).

    ``log`` records the run (:class:`SearchLog`). With ``resume = n`` the run starts from the
    state ``log`` had before its ``n``-th entry was taken (the same root and ``closed`` as the
    logged run; ``successors`` must agree with the logged run's on every node expanded before
    it) and records its own entries after them: the first ``n`` are neither taken again nor
    counted nor charged to ``budget``.
    """
    limit: float = INF if max_depth is None else max_depth
    push, pop = heapq.heappush, heapq.heappop
    done: dict[Hashable, int] | None  # key -> fewest edges it was expanded with
    if resume:
        if log is None:
            raise ValueError("resume needs the log of the run to resume")
        heap, seq, deepest, done = log.state_at(resume, closed)
        log._truncate(resume)
    else:
        heap = [(zero + h_root, h_root, 0, zero, 0, root, None)]
        seq, deepest = 0, -1
        done = {} if closed else None
        if log is not None:
            log._start(heap[0])
    queued: list[_Entry] = []
    while heap:
        entry = pop(heap)
        _, _, _, g, depth, key, path = entry
        if log is not None:
            log.taken.append(entry)
            log.opened.append(False)
            queued = []
            log.queued.append(queued)
        if done is not None:
            if done.get(key, INF) <= depth:
                if log is not None:
                    log.complete += 1
                continue
            done[key] = depth
        if log is not None:
            log.opened[-1] = True
            log._first.setdefault(key, len(log.taken) - 1)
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
            if log is not None:
                log.complete += 1
            continue
        depth += 1
        before = seq
        for label, child, cost, h in successors(key):
            if done is not None and done.get(child, INF) <= depth:
                continue
            seq += 1
            ng = g + cost
            item = (ng + h, h, seq, ng, depth, child, (path, key, label, child))
            push(heap, item)
            if log is not None:
                queued.append(item)
        if budget is not None:
            budget.spend(seq - before)
        if log is not None:
            log.complete += 1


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
