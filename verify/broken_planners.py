"""Deliberately broken planners, to check the checks (``peisplan verify --planner verify.broken_planners:NAME``).

Each one wraps the real planner, ``peisplan.plan_configurations``, and breaks
one guarantee. :data:`CAUGHT_BY` names the property that must catch it; the
mutation tests (``tests/test_verify_mutation.py``) run ``peisplan verify`` on
each and assert that this property fails.

Run from the repository root so that ``verify.broken_planners`` is importable
(``peisplan verify`` puts the current directory on the import path).
"""

from __future__ import annotations

import copy
import dataclasses
import random
import time

from peisplan import plan_configurations as _real
from peisplan.lang.model import BindingGroup, State
from peisplan.planning.symmetry import device_classes


def _replace(config, **changes):
    return dataclasses.replace(config, **changes)


def drops_one(domain, state, goal, *, top=None, max_functionalities=None):
    """``--all`` silently loses one configuration (the middle one)."""
    configs = _real(domain, state, goal, top=top, max_functionalities=max_functionalities)
    if top is None and configs:
        del configs[len(configs) // 2]
    return configs


def duplicates_one(domain, state, goal, *, top=None, max_functionalities=None):
    """``--all`` returns its first configuration twice."""
    configs = _real(domain, state, goal, top=top, max_functionalities=max_functionalities)
    if top is None and configs:
        configs.insert(1, configs[0])
    return configs


def out_of_order(domain, state, goal, *, top=None, max_functionalities=None):
    """Returns the configurations most expensive first (and ``--top K`` the K most expensive)."""
    configs = list(reversed(_real(domain, state, goal, top=None, max_functionalities=max_functionalities)))
    return configs if top is None else configs[:top]


def first_not_optimal(domain, state, goal, *, top=None, max_functionalities=None):
    """The default answer (``top=1``) is the most expensive configuration, not the cheapest."""
    if top == 1:
        configs = _real(domain, state, goal, top=None, max_functionalities=max_functionalities)
        return configs[-1:]
    return _real(domain, state, goal, top=top, max_functionalities=max_functionalities)


def top_k_too_few(domain, state, goal, *, top=None, max_functionalities=None):
    """``--top K`` (K > 1) returns only K - 1 configurations."""
    configs = _real(domain, state, goal, top=top, max_functionalities=max_functionalities)
    if top is not None and top > 1 and len(configs) == top:
        configs = configs[:-1]
    return configs


def shuffles_ties(domain, state, goal, *, top=None, max_functionalities=None):
    """Configurations of equal cost come out in a random order (the tie order is not deterministic)."""
    configs = _real(domain, state, goal, top=None, max_functionalities=max_functionalities)
    rng = random.Random()
    groups, out = {}, []
    for c in configs:
        groups.setdefault(c.cost, []).append(c)
    for cost in sorted(groups):
        g = groups[cost]
        rng.shuffle(g)
        out += g
    return out if top is None else out[:top]


class _Plenty(State):
    """A state in which every resource has a million units free."""

    def resource(self, rkey):
        return (10**6, 10**6)


def ignores_resources(domain, state, goal, *, top=None, max_functionalities=None):
    """Plans as if every resource were unlimited (no Equation 3.5)."""
    plenty = copy.copy(state)
    plenty.__class__ = _Plenty
    return _real(domain, plenty, goal, top=top, max_functionalities=max_functionalities)


def _generators_only(precond):
    """Keep what binds variables (generators), drop every test -- including (not (failed …))."""
    out = []
    for element in precond:
        if isinstance(element, BindingGroup):
            out.append(BindingGroup(element.variables, element.gen, None, element.pos))
        elif element[0] == "lit" and element[2] == "t":
            out.append(element)
    return tuple(out)


def ignores_preconditions(domain, state, goal, *, top=None, max_functionalities=None):
    """Functionality preconditions are not tested, only used to bind variables."""
    relaxed = copy.deepcopy(domain)
    for op in relaxed.functionalities.values():
        op.precond = _generators_only(op.precond)
    return _real(relaxed, state, goal, top=top, max_functionalities=max_functionalities)


def ignores_conflicts(domain, state, goal, *, top=None, max_functionalities=None):
    """Postconditions of different operators never conflict (no PostcondConflict check)."""
    tagged = copy.deepcopy(domain)
    for op in tagged.functionalities.values():
        op.postcond = tuple((("#" + op.name,) + key, value) for key, value in op.postcond)
    configs = _real(tagged, state, goal, top=top, max_functionalities=max_functionalities)
    out = []
    for c in configs:
        members = tuple(
            _replace(f, postconditions=tuple((key[1:], value) for key, value in f.postconditions))
            for f in c.functionalities
        )
        out.append(_replace(c, functionalities=members))
    return out


def wrong_cost(domain, state, goal, *, top=None, max_functionalities=None):
    """Ignores the state's ``(cost R ID V)`` facts: every instance costs its operator's ``:cost``."""
    facts = [f for f in state.facts if f.key[0] != "cost"]
    return _real(domain, State(facts), goal, top=top, max_functionalities=max_functionalities)


def drops_channel(domain, state, goal, *, top=None, max_functionalities=None):
    """Forgets the last channel of every configuration that has one (an input is left unconnected)."""
    configs = _real(domain, state, goal, top=top, max_functionalities=max_functionalities)
    return [
        _replace(c, channels=c.channels[:-1], cost=c.cost - domain.channel_cost) if c.channels else c for c in configs
    ]


def _classes_as_if(state, ignored):
    """``state`` with the interchangeable devices of the same state without the facts of the
    ``ignored`` predicates (the planner keeps a state's classes in ``State.memo``: give it those)."""
    twin = copy.copy(state)
    twin._memo = {"peisplan.symmetry": device_classes(State([f for f in state.facts if f.key[0] not in ignored]))}
    return twin


def merges_near_copies(domain, state, goal, *, top=None, max_functionalities=None):
    """Finds the interchangeable devices as if the state had no ``(cost R ID V)`` facts: copies that
    differ only in a cost are merged, so a cheaper one is parked behind a dearer representative."""
    twin = _classes_as_if(state, {"cost"})
    return _real(domain, twin, goal, top=top, max_functionalities=max_functionalities)


def merges_unlike_copies(domain, state, goal, *, top=None, max_functionalities=None):
    """Finds the interchangeable devices as if the state had no ``failed``, ``sees`` or ``re`` facts:
    copies that differ in what they can do are merged, and when the representative can do less, its
    mirrors are dropped with its subtree."""
    twin = _classes_as_if(state, {"failed", "sees", "re"})
    return _real(domain, twin, goal, top=top, max_functionalities=max_functionalities)


def hangs(domain, state, goal, *, top=None, max_functionalities=None):
    """Never returns. No property can judge it: every example runs out of the profile's time limit,
    and after ten in a row ``peisplan verify`` stops the property and reports it failed."""
    while True:
        time.sleep(0.01)


#: broken planner -> the property that must catch it (``hangs`` is caught by the time limit instead)
CAUGHT_BY = {
    "drops_one": "theorem_4_2_completeness",
    "duplicates_one": "theorem_4_2_completeness",
    "out_of_order": "theorem_4_3_optimality",
    "first_not_optimal": "theorem_4_3_optimality",
    "top_k_too_few": "theorem_4_3_top_k",
    "shuffles_ties": "section_10_deterministic_order",
    "ignores_resources": "theorem_4_1_soundness",
    "ignores_preconditions": "theorem_4_1_soundness",
    "ignores_conflicts": "theorem_4_1_soundness",
    "wrong_cost": "theorem_4_1_soundness",
    "drops_channel": "theorem_4_1_soundness",
    "merges_near_copies": "theorem_4_3_optimality_fleets",
    "merges_unlike_copies": "theorem_4_2_completeness_fleets",
}
