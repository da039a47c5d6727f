"""The limits of a planning run: wall-clock seconds and search nodes, checked inside every search.

Pure (reading the monotonic clock is the only outside call). One :class:`Budget` is shared by all
the searches of one run — the action planner's A*, every configuration-planner call, the loosely
coupled loop, iterative deepening, the integrated coupling, the merge's combination step — so a
limit bounds the run as a whole, not each search separately. A search calls :meth:`Budget.spend`
with the nodes it generated (each one it puts in its queue: memory grows with them, so the node
limit also bounds memory); passing a limit raises a :class:`BudgetExceeded` that names the limit
and its value: :class:`PlanningTimeout` (status ``timeout``) or :class:`NodeLimitReached`
(status ``bound_exhausted``).

The clock is read only every ``every`` nodes (reading it is not free), so a time limit is
overrun by at most that many nodes' work; the node limit is exact.
"""

from __future__ import annotations

import math
import time
from typing import TypeAlias

from ..errors import UnsolvableError
from .configuration import Configuration

LimitValue: TypeAlias = int | float | str | None
"""The value of a named limit: seconds, nodes, a bound, or ``"as-needed"``/None for ``configs_per_action``."""

#: The command line's limits when none are given (``--timeout``, ``--max-nodes``); see README.
DEFAULT_TIMEOUT = 60.0
DEFAULT_MAX_NODES = 1_000_000


class BudgetExceeded(UnsolvableError):
    """A search stopped by a limit of its budget (exit status 1, like any other unsolved problem).

    ``limit`` names the limit (``"timeout"`` or ``"max_nodes"``, the keywords and, with dashes, the
    command-line flags), ``value`` is its value. ``found`` holds what the search had found when it
    stopped (the configuration planner puts its configurations so far there).
    """

    limit = "budget"

    def __init__(self, message: str, value: LimitValue = None) -> None:
        super().__init__(message)
        self.value = value
        self.found: tuple[Configuration, ...] = ()


class PlanningTimeout(BudgetExceeded):
    """The search ran out of time."""

    limit = "timeout"


class NodeLimitReached(BudgetExceeded):
    """The search generated as many nodes as it was allowed."""

    limit = "max_nodes"


class Deadline:
    """A wall-clock limit (``time.monotonic()`` seconds, None: none) checked every ``every`` ticks.

    The count runs on over every search that shares the object, so a planner called many times
    for short searches still looks at the clock. (A :class:`Budget` is a deadline with a node limit.)
    """

    __slots__ = ("at", "every", "message", "ticks")

    def __init__(self, at: float | None, message: str, every: int = 64) -> None:
        self.at, self.message, self.every, self.ticks = at, message, every, 0

    def tick(self) -> None:
        self.ticks += 1
        if self.at is not None and self.ticks % self.every == 0 and time.monotonic() > self.at:
            raise PlanningTimeout(self.message)


class Budget:
    """Seconds and nodes one planning run may use (None: no such limit), shared by its searches.

    ``timeout`` counts from ``start`` (default: now); ``at`` is the resulting ``time.monotonic()``
    deadline. ``nodes`` is the count so far; ``doing`` says what the run was doing, for the
    message when a limit stops it (the searches set it as they start: a text, or a tuple of parts
    joined when the message is written, so that setting it costs no formatting).
    """

    __slots__ = ("timeout", "max_nodes", "at", "every", "nodes", "doing", "_next")

    doing: str | tuple[object, ...]

    def __init__(
        self,
        timeout: float | None = None,
        max_nodes: int | None = None,
        *,
        start: float | None = None,
        at: float | None = None,
        every: int = 64,
    ) -> None:
        if timeout is not None and not (timeout > 0 and math.isfinite(timeout)):
            raise ValueError(f"a time limit is a positive number of seconds, got {timeout!r}")
        if max_nodes is not None and (not isinstance(max_nodes, int) or max_nodes < 1):
            raise ValueError(f"a node limit is a positive integer, got {max_nodes!r}")
        self.timeout, self.max_nodes, self.every = timeout, max_nodes, every
        if at is None and timeout is not None:
            at = (time.monotonic() if start is None else start) + timeout
        self.at = at
        self.nodes = 0
        self.doing = "planning"
        self._next = self._next_check()

    @classmethod
    def of(cls, value: Budget | float | None) -> Budget:
        """A budget from what callers used to pass as a deadline: a Budget, a monotonic time, or None."""
        if isinstance(value, Budget):
            return value
        return cls(at=value)

    @property
    def limited(self) -> bool:
        return self.at is not None or self.max_nodes is not None

    def spend(self, nodes: int = 1) -> None:
        """Count ``nodes`` generated; raise :class:`BudgetExceeded` when a limit is passed."""
        self.nodes += nodes
        if self.nodes >= self._next:
            self.check()

    def tick(self) -> None:
        """One node (what a :class:`Deadline` is asked; searches that share either call this)."""
        self.nodes += 1
        if self.nodes >= self._next:
            self.check()

    def check(self) -> None:
        """Raise if a limit is passed (the searches call it through :meth:`spend`; callers between
        searches may call it directly)."""
        if self.max_nodes is not None and self.nodes > self.max_nodes:
            raise NodeLimitReached(
                f"stopped at the limit of {self.max_nodes} search nodes "
                f"(--max-nodes {self.max_nodes}) while {self._doing()}",
                self.max_nodes,
            )
        if self.at is not None and time.monotonic() > self.at:
            what = f"{self.timeout:g} s (--timeout {self.timeout:g})" if self.timeout is not None else "its deadline"
            raise PlanningTimeout(f"timed out after {what} while {self._doing()}", self.timeout)
        self._next = self._next_check()

    def _doing(self) -> str:
        return self.doing if isinstance(self.doing, str) else " ".join(map(str, self.doing))

    @property
    def activity(self) -> str:
        """What the run is doing now, as text (for progress shown while it runs)."""
        return self._doing()

    def _next_check(self) -> float:
        nxt: float = self.nodes + self.every if self.at is not None else math.inf
        if self.max_nodes is not None:
            nxt = min(nxt, self.max_nodes + 1)
        return nxt

    def describe(self) -> str:
        parts = [
            f"--timeout {self.timeout:g}" if self.timeout is not None else None,
            f"--max-nodes {self.max_nodes}" if self.max_nodes is not None else None,
        ]
        return ", ".join(p for p in parts if p) or "no limits"
