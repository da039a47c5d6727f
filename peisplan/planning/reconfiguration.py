"""Re-configuration that continues the configuration search made before a failure (Sections 4.9.4, 5.5.6).

Pure: no I/O. When a functionality fails during execution, the configurator acquires the state
again and generates the best configuration left. Often the only difference from the state it
searched before is that some instances are now marked ``(failed R ID)`` — execution's exclusion
of what failed, a failure tuple an operator set — and then the search need not start again:
:class:`ConfigurationStream` keeps the configuration planner's search (its queue, its closed
list) and goes on with it, dropping the configurations, and the partial configurations, that use
a failed instance.

When the search may go on (:func:`failed_since`): the new state has every fact of the searched
one with the same value, and besides them only ``(failed R ID)`` facts that mark an instance
failed, naming terms the state had already (so the universe of terms is the same); and the domain
reads ``failed`` only through the implicit ``(not (failed ?device ?id))`` every functionality
operator starts with (LANGUAGE.md: no method or functionality precondition names it).

Why it then gives exactly what a fresh search in the new state gives, in the same order: in the
new state each functionality binding is one of the old state's — the ``funct`` facts are
enumerated as before and the implicit test drops the failed instances — and nothing else the
search reads (methods' and functionalities' other preconditions, costs, resources) differs. So
the new search tree is the old one without the children that add a failed instance (and below
them), every surviving choice keeps its place among its siblings, and the order of the queue —
bound, then choices in binding order — is the same on what survives; the configurations the old
search lists, without those that use a failed instance, are the new search's, in its order (a
failed instance in a configuration was added by one of those children). That the output does not
depend on how devices are interchangeable (symmetry, which the failure markers change) is the
configuration planner's own guarantee. A partial configuration with a failed member is dropped
when it comes out of the queue (none of its completions survive), unless it lies below parked
mirrors, whose entry's bound it holds up (the mirrors may not use the failed instance).
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from typing import Any

from ..lang.model import FALSE_VALUES, Domain, State
from ..lang.terms import Key, Term
from .actions import precondition_reads
from .budget import Budget
from .config_planner import ConfigurationPlanner
from .configuration import Configuration
from .symmetry import constants, domain_constants, symmetry

Instance = tuple[Term, Term]
"""An instance as ``(device, id)``."""


def reads_failed(domain: Domain) -> bool:
    """Does a method or functionality precondition read ``failed`` (beyond the implicit test)?"""
    for op in domain.functionalities.values():
        if "failed" in precondition_reads(op.precond[2:])[0]:  # the first two are the implicit funct/failed
            return True
    return any("failed" in precondition_reads(m.precond)[0] for alts in domain.methods.values() for m in alts)


def failed_since(domain: Domain, before: State, after: State) -> frozenset[Instance] | None:
    """The instances ``after`` marks failed beyond ``before``, when that is all it changes and a search
    in ``before`` may go on in ``after`` (see the module docstring); None when it may not."""
    old, new = before.values, after.values
    if len(new) < len(old) or any(new.get(k, _MISSING) != v for k, v in old.items()):
        return None
    added: set[Instance] = set()
    for key, value in new.items():
        if key in old:
            continue
        if not _marks_failed(key, value):
            return None
        added.add((key[1], key[2]))
    if added and (list(after.universe) != list(before.universe) or reads_failed(domain)):
        return None
    return frozenset(added)


_MISSING = object()


def _marks_failed(key: Key, value: Term) -> bool:
    return key[0] == "failed" and len(key) == 3 and value not in FALSE_VALUES


def uses(config: Configuration, instances: Iterable[Instance]) -> bool:
    """Does ``config`` have a member among ``instances``?"""
    wanted = set(instances)
    return any((f.robot, f.ident) in wanted for f in config.functionalities)


class ConfigurationStream:
    """The configurations for goals in one state, cheapest first, generated as far as they are asked
    for — and, in a later state that only marks instances failed, continued (see the module docstring).

    :meth:`take` gives the first ``top`` configurations that use no instance failed in the state
    it is asked in: what :func:`~peisplan.planning.config_planner.plan_configurations` gives there
    with the same goals and options. ``expanded`` is what the configuration planner expanded for
    the last :meth:`take`, ``resumed`` whether it went on with a search made before (the
    configurations found by then are not searched for again), and ``nodes_saved`` how many
    expansions a search from scratch in that state would have made more: the earlier expansions
    of partial configurations without a failed instance, up to where that search would have
    stopped — exact when no devices are interchangeable in either state (or the search does not
    use symmetry), None otherwise (the mirrors a symmetric search skips differ between the states;
    ``peisplan bench replan`` measures those cases).
    """

    def __init__(
        self,
        domain: Domain,
        state: State,
        goals: Any,
        *,
        require_terminating: bool = False,
        fixed_post: dict[Key, Term] | None = None,
        max_functionalities: int | None = None,
        budget: Budget | None = None,
        use_symmetry: bool = True,
    ) -> None:
        self.domain, self.state = domain, state
        self.goals = [goals] if goals and isinstance(goals[0], str) else list(goals)
        self.planner = ConfigurationPlanner(
            domain, state, fixed_post=fixed_post, budget=budget, use_symmetry=use_symmetry
        )
        self._search: Iterator[Configuration] | None = self.planner.search(
            self.goals, max_functionalities=max_functionalities, require_terminating=require_terminating
        )
        self.found: list[Configuration] = []  # every configuration the search has given, in order
        self._found_after: list[int] = []  # the expansions made before each of them came out
        self.planner.expansions = []
        fixed = set(domain_constants(domain))
        constants((tuple(self.goals), tuple((fixed_post or {}).items())), fixed)
        self._fixed = fixed
        self.expanded = 0
        self.nodes_saved: int | None = None
        self.resumed = False
        self._taken = False
        self._broken = False  # a search stopped by its budget: what it found is not all there is

    def failed_in(self, state: State) -> frozenset[Instance] | None:
        """The instances failed in ``state`` and not in the stream's, or None when :meth:`take` cannot
        answer for ``state`` (it differs otherwise, or marks failed fewer than an earlier take dropped)."""
        failed = failed_since(self.domain, self.state, state)
        if failed is None or self._broken or not self.planner.excluded <= failed:
            return None
        return failed

    def take(self, top: int | None, state: State | None = None, budget: Budget | None = None) -> list[Configuration]:
        """The first ``top`` configurations (None: all) admissible as far as failures go in ``state``
        (default: the stream's own state); ``budget`` bounds this call. Raises ValueError when
        ``state`` is not one the stream can answer for (:meth:`failed_in` is None)."""
        failed = self.failed_in(self.state if state is None else state)
        if failed is None:
            raise ValueError("the stream cannot answer for this state: it differs by more than failure markers")
        self.resumed = self._taken
        self._taken = True
        planner = self.planner
        if budget is not None:
            planner.budget = budget
        planner.excluded = failed
        expanded_before = planner.stats.expanded
        kept = [(c, after) for c, after in zip(self.found, self._found_after) if not uses(c, failed)]
        out = [c for c, _ in kept]
        try:
            while (top is None or len(out) < top) and self._search is not None:
                config = next(self._search, None)
                if config is None:
                    self._search = None
                    break
                self.found.append(config)
                self._found_after.append(planner.stats.expanded)
                if not uses(config, failed):
                    out.append(config)
        except BaseException:
            self._search, self._broken = None, True  # a search stopped by its budget cannot go on
            raise
        finally:
            self.expanded = planner.stats.expanded - expanded_before
        self.nodes_saved = self._saved(failed, kept, top, expanded_before, state)
        return out if top is None else out[:top]

    def _saved(
        self,
        failed: frozenset[Instance],
        kept: list[tuple[Configuration, int]],
        top: int | None,
        expanded_before: int,
        state: State | None,
    ) -> int | None:
        """What a fresh search would have expanded more than this take (see the class docstring)."""
        if not self.resumed:
            return 0
        planner = self.planner
        if planner.use_symmetry and (planner.sym or symmetry(state if state is not None else self.state, self._fixed)):
            return None
        # a fresh search stops when its top-th configuration comes out: before this take, if it had
        cut = kept[top - 1][1] if top is not None and len(kept) >= top else expanded_before
        assert planner.expansions is not None
        return sum(1 for members in planner.expansions[:cut] if not members & failed)
