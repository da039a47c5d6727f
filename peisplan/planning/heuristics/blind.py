"""The blind heuristic: ``h = 0`` everywhere, so A* is uniform-cost search.

Closer to PTLplan (Section 5.4.2), which searched without a heuristic; ``peisplan bench
table-5.1`` compares it with h_max. Admissible and consistent, trivially.
"""

from __future__ import annotations

from typing import Any

from ...lang.model import Domain, State


class Blind:
    """``h(s) = 0``."""

    admissible = True

    def __init__(self, domain: Domain, state: State, task: Any) -> None:
        pass

    def __call__(self, state: State) -> float:
        return 0
