"""Deliberately broken mergers, to check the Chapter 6 checks
(``peisplan verify --merger verify.broken_mergers:NAME``).

Each wraps the real :func:`peisplan.planning.merge.merge` (or its parts) and breaks one
guarantee of Sections 6.2-6.3; :data:`CAUGHT_BY` names the property that must
catch it (``tests/test_verify_mutation.py`` asserts it does). Run from the
repository root so that ``verify.broken_mergers`` is importable.
"""

from __future__ import annotations

from dataclasses import replace

from peisplan.planning import merge as real
from peisplan.planning.merge import Merged, MergeFailure


def drops_terminating(c1, c2, state, *, share_producers=True):
    """Leaves out the second action's terminating functionality (and its channels)."""
    m = real.merge(c1, c2, state, share_producers=share_producers)
    if isinstance(m, MergeFailure):
        return m
    second = frozenset(c2.actions) - frozenset(c1.actions)
    keep = [i for i, (f, own) in enumerate(zip(m.functionalities, m.own)) if not (f.terminating and own <= second)]
    labels = {m.functionalities[i].label for i in keep}
    return replace(
        m,
        functionalities=tuple(m.functionalities[i] for i in keep),
        own=tuple(m.own[i] for i in keep),
        channels=tuple(c for c in m.channels if c.source in labels and c.target in labels),
    )


def _algorithm_6_1(c1, c2, state, *, conflicts=True, resources=True, redundancies=True):
    """Algorithm 6.1 (no producer sharing) with the named checks or steps left out."""
    if c1.is_nil or c2.is_nil:
        return real.merge(c1, c2, state, share_producers=False)
    conflict = real.postcondition_conflict(c1.postconditions, c2.postconditions) if conflicts else None
    if conflict:
        return MergeFailure(conflict)
    union = real._union(c1, c2)
    if isinstance(union, MergeFailure):
        return union
    short = real.resource_shortage(union, state) if resources else None
    if short:
        return MergeFailure(short)
    return real.remove_redundancies(union) if redundancies else union


def ignores_conflicts(c1, c2, state, *, share_producers=True):
    """Algorithm 6.1 without COMPATIBLE-POSTCONDITIONS (line 10)."""
    return _algorithm_6_1(c1, c2, state, conflicts=False)


def ignores_resources(c1, c2, state, *, share_producers=True):
    """Algorithm 6.1 without RESOURCES-AVAIL (line 23)."""
    return _algorithm_6_1(c1, c2, state, resources=False)


def keeps_redundancies(c1, c2, state, *, share_producers=True):
    """Algorithm 6.1 without REMOVE-REDUNDANCIES (line 32): inputs fed twice, producers kept."""
    return _algorithm_6_1(c1, c2, state, redundancies=False)


def forgets_shared_marks(c1, c2, state, *, share_producers=True):
    """A functionality both configurations hold is marked for the first action only, so reducing
    the merge by that action removes what the second still needs."""
    m = real.merge(c1, c2, state, share_producers=share_producers)
    if isinstance(m, MergeFailure):
        return m
    first = m.actions[0]
    own = tuple(frozenset([first]) if len(o) > 1 else o for o in m.own)
    return Merged(
        functionalities=m.functionalities,
        own=own,
        channels=m.channels,
        action_preconditions=m.action_preconditions,
        action_postconditions=m.action_postconditions,
        actions=m.actions,
        robot_cost=m.robot_cost,
        channel_cost=m.channel_cost,
    )


def refuses_exclusive(c1, c2, state, *, share_producers=True):
    """Producer sharing turned into a refusal: with sharing asked for, it fails whenever Algorithm 6.1
    would have to drop a redundant producer."""
    plain = real.merge(c1, c2, state, share_producers=False)
    if share_producers and isinstance(plain, Merged) and plain.cost < real._union(c1, c2).cost:
        return MergeFailure("refused: a producer would have to be shared")
    return real.merge(c1, c2, state, share_producers=share_producers)


#: broken merger -> the property that must catch it (see also ALSO_CAUGHT_BY)
CAUGHT_BY = {
    "drops_terminating": "theorem_6_5_merge_soundness",
    "ignores_conflicts": "theorem_6_5_merge_soundness",
    "ignores_resources": "theorem_6_5_merge_soundness",
    "keeps_redundancies": "theorem_6_5_merge_soundness",
    "forgets_shared_marks": "section_6_3_reduce_soundness",
    "refuses_exclusive": "section_6_2_producer_sharing",
}

#: broken merger -> a second property that must catch it: the merged schedule merges with it too
ALSO_CAUGHT_BY = {
    "drops_terminating": "section_6_5_merged_schedule",
    "ignores_resources": "section_6_5_merged_schedule",
}
