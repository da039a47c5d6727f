"""``--action-planner NAME``: ``builtin`` (peisplan's A*) or ``up:ENGINE``, an installed
unified-planning one-shot planner (``up:fast-downward-opt``, ``up:fast-downward``, ``up:pyperplan``, …)."""

from __future__ import annotations

from ..errors import InputError, Pos

BUILTIN = "builtin"


def action_planner_names() -> list:
    from .up_planner import engine_names

    return [BUILTIN] + engine_names()


def action_planner_factory(name: str | None, where: Pos | None = None):
    """The factory ``plan_task`` takes for ``name`` (None for the built-in planner)."""
    if name in (None, BUILTIN):
        return None
    from .up_planner import PREFIX, engine_names, factory

    known = engine_names()
    if name not in known:
        listed = ", ".join([BUILTIN] + known)
        hint = "" if known else " (no unified-planning engine is installed: pip install 'peisplan[interop]')"
        if not name.startswith(PREFIX):
            raise InputError(
                f"unknown action planner {name!r}: give builtin or up:ENGINE (installed: {listed}){hint}", where
            )
        raise InputError(
            f"the unified-planning engine {name[len(PREFIX) :]!r} is not installed (installed: {listed}){hint}", where
        )
    return factory(name[len(PREFIX) :])
