"""Merging and reducing configurations (Sections 6.2-6.3 of the thesis), with producer sharing.

A :class:`Merged` configuration remembers which actions each part belongs to, so
that it can be reduced when one of them finishes or fails. Every functionality
has ``own`` marks (the actions whose configuration contained it) and, derived
from them, ``marks``: its own marks plus those of every functionality it feeds,
directly or through others. Because a producer is always marked with at least
the actions of its consumers, removing an action's marks never leaves a
remaining functionality without its producer — that is why :func:`reduce`
keeps the configuration admissible.

:func:`merge` is Algorithm 6.1 (identical functionalities are shared and their
channels redirected; conflicting postconditions or exhausted resources fail
with a reason; REMOVE-REDUNDANCIES at the end). With ``share_producers`` it
also does what the thesis shows Algorithm 6.1 cannot (Figure 6.4): when two
functionalities produce an equal port, one may serve the consumers of both and
the other is dropped, with the producers upstream of it that nothing else needs.
Only functionalities that are neither terminating nor change the world
(no postconditions) are ever dropped, so the guarantee of Theorem 6.5 stays:
the result is admissible and keeps every terminating functionality. The search
starts from Algorithm 6.1's result and only drops parts, so it never costs more.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Collection, Hashable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from functools import cached_property, lru_cache
from typing import Protocol, TypeAlias, TypeVar

from ..lang.formulas import Eq, Exists, Forall, Lit, StateView, holds, term_formula, terms_of, walk
from ..lang.model import FALSE_VALUES, Effect, Number, Port, State, effect_str
from ..lang.terms import Compound, Key, Term, term_str
from .configuration import Channel, Configuration, Instance, InstanceId, Signature, configuration_cost
from .configuration import relabel_instance as _relabel

DEFAULT_SHARING_BUDGET = 256  # producer substitutions scored per merge

ActionKey: TypeAlias = str
"""An action of the plan, by its key (:attr:`peisplan.planning.parallel.PlanAction.key`)."""

Marks: TypeAlias = frozenset[ActionKey]
"""The actions a part of a merged configuration belongs to."""

Score: TypeAlias = tuple[Number, Number]
"""(missing resource units, cost): what producer sharing minimises, in that order."""

_T = TypeVar("_T", bound=Hashable)


@dataclass(frozen=True)
class MergeFailure:
    """Why two configurations cannot run together."""

    reason: str

    def __bool__(self) -> bool:
        return False


class Merger(Protocol):
    """MERGE-CONFIGURATIONS as the combination step calls it (:func:`merge`, or another one under verification)."""

    def __call__(
        self, c1: Merged, c2: Merged, state: State, *, share_producers: bool = ...
    ) -> Merged | MergeFailure: ...


@dataclass(frozen=True)
class Merged:
    """A configuration whose parts carry the actions they belong to (Section 6.2)."""

    functionalities: tuple[Instance, ...] = ()  # labelled f1..fn
    own: tuple[Marks, ...] = ()  # one per functionality
    channels: tuple[Channel, ...] = ()
    action_preconditions: tuple[tuple[Term, Marks], ...] = ()  # (formula term, actions)
    action_postconditions: tuple[tuple[Effect, Marks], ...] = ()  # ((key, value), actions)
    actions: tuple[ActionKey, ...] = ()  # in the order they joined
    robot_cost: Number = 10
    channel_cost: Number = 1

    @property
    def is_nil(self) -> bool:
        return not self.actions

    @cached_property
    def marks(self) -> tuple[Marks, ...]:
        """Own marks closed upstream: a producer belongs to every action its consumers belong to."""
        return _close_marks(self.functionalities, self.own, self.channels)

    def marks_of(self, label: str) -> Marks:
        return self.marks[self._index[label]]

    @cached_property
    def _index(self) -> dict[str, int]:
        return {f.label: i for i, f in enumerate(self.functionalities)}

    @property
    def cost(self) -> Number:
        return configuration_cost(self.functionalities, self.channels, self.robot_cost, self.channel_cost)

    @property
    def preconditions(self) -> list[tuple[Term, Marks]]:
        """``(term, actions)``: the action preconditions, then those of the functionalities."""
        return _collect(
            self.action_preconditions,
            ((p, m) for f, m in zip(self.functionalities, self.marks) for p in f.preconditions),
        )

    @property
    def postconditions(self) -> list[tuple[Effect, Marks]]:
        """``((key, value), actions)``: the action results, then the functionalities' postconditions."""
        return _collect(
            self.action_postconditions,
            ((p, m) for f, m in zip(self.functionalities, self.own) for p in f.postconditions),
        )

    @property
    def resources(self) -> list[tuple[Compound, int, Marks]]:
        """``(resource, units, actions)`` in first-use order."""
        units: dict[Compound, int] = {}
        marks: dict[Compound, Marks] = {}
        for f, m in zip(self.functionalities, self.marks):
            for r in f.resources:
                units[r] = units.get(r, 0) + 1
                marks[r] = marks.get(r, frozenset()) | m
        return [(r, n, marks[r]) for r, n in units.items()]

    def effects(self, key: ActionKey) -> tuple[Effect, ...]:
        """What finishing ``key`` changes: its results and its own functionalities' postconditions."""
        out = [e for e, m in self.action_postconditions if key in m]
        for f, m in zip(self.functionalities, self.own):
            if key in m:
                out.extend(e for e in f.postconditions if e not in out)
        return tuple(dict.fromkeys(out))

    def terminating(self, key: ActionKey | None = None) -> list[Instance]:
        """Terminating functionalities (of one action, if ``key`` is given)."""
        return [f for f, m in zip(self.functionalities, self.marks) if f.terminating and (key is None or key in m)]

    def as_configuration(self) -> Configuration:
        """The plain configuration (Section 3.4) this merged configuration deploys."""
        return Configuration(
            functionalities=self.functionalities,
            channels=self.channels,
            cost=self.cost,
            robot_cost=self.robot_cost,
            channel_cost=self.channel_cost,
            extra_preconditions=tuple(p for p, _ in self.action_preconditions),
            extra_postconditions=tuple(e for e, _ in self.action_postconditions),
        )

    def signature(self) -> Signature:
        """Identity up to labels and marks."""
        return self.as_configuration().signature()


NIL = Merged()


def _collect(first: Iterable[tuple[_T, Marks]], rest: Iterable[tuple[_T, Marks]]) -> list[tuple[_T, Marks]]:
    out: dict[_T, Marks] = {}
    for item, m in first:
        out[item] = out.get(item, frozenset()) | m
    for item, m in rest:
        out[item] = out.get(item, frozenset()) | m
    return list(out.items())


def _close_marks(
    functionalities: Iterable[Instance], own: Iterable[Marks], channels: Iterable[Channel]
) -> tuple[Marks, ...]:
    index = {f.label: i for i, f in enumerate(functionalities)}
    marks = list(own)
    changed = True
    while changed:
        changed = False
        for ch in channels:
            s, t = index[ch.source], index[ch.target]
            if not marks[t] <= marks[s]:
                marks[s] = marks[s] | marks[t]
                changed = True
    return tuple(marks)


# --------------------------------------------------------------------------- marking


def mark(
    config: Configuration, key: ActionKey, *, preconditions: Iterable[Term] = (), results: Iterable[Effect] = ()
) -> Merged:
    """Algorithm 6.1's input: ``config`` with every part marked as belonging to action ``key``.

    ``preconditions`` (formula terms) and ``results`` (effects) are the action's
    own, added to those the configuration already carries.
    """
    keys = frozenset([key])
    pre = dict.fromkeys(tuple(config.extra_preconditions) + tuple(preconditions))
    post = dict.fromkeys(tuple(config.extra_postconditions) + tuple(results))
    return _build(
        config.functionalities,
        [keys] * len(config.functionalities),
        config.channels,
        tuple((p, keys) for p in pre),
        tuple((e, keys) for e in post),
        (key,),
        config.robot_cost,
        config.channel_cost,
    )


def _build(
    functionalities: Sequence[Instance],
    own: Iterable[Marks],
    channels: Iterable[Channel],
    pre: Iterable[tuple[Term, Marks]],
    post: Iterable[tuple[Effect, Marks]],
    actions: Iterable[ActionKey],
    robot_cost: Number,
    channel_cost: Number,
) -> Merged:
    """A Merged with labels f1..fn in member order and channels in the planner's order."""
    relabel = {f.label: f"f{i + 1}" for i, f in enumerate(functionalities)}
    instances = tuple(_relabel(f, relabel[f.label]) for f in functionalities)
    relabelled = {Channel(relabel[c.source], relabel[c.target], c.port) for c in channels}
    chans = tuple(sorted(relabelled, key=lambda c: (int(c.source[1:]), int(c.target[1:]), _port_text(c.port))))
    return Merged(
        functionalities=instances,
        own=tuple(own),
        channels=chans,
        action_preconditions=tuple(pre),
        action_postconditions=tuple(post),
        actions=tuple(actions),
        robot_cost=robot_cost,
        channel_cost=channel_cost,
    )


@lru_cache(maxsize=8192)
def _port_text(port: Port) -> str:
    return term_str(port)


def _keys_text(keys: Iterable[ActionKey]) -> str:
    return ", ".join(sorted(term_str(k) if not isinstance(k, str) else k for k in keys))


# --------------------------------------------------------------------------- merge (Algorithm 6.1)


def _norm(value: Term) -> Term:
    return "f" if value in FALSE_VALUES else value


def postcondition_conflict(first: Iterable[tuple[Effect, Marks]], second: Iterable[tuple[Effect, Marks]]) -> str | None:
    """COMPATIBLE-POSTCONDITIONS: a reason if the two ``((key, value), actions)`` lists set a variable differently."""
    seen: dict[Key, tuple[Term, Marks]] = {}
    for (key, value), m in first:
        seen.setdefault(key, (value, m))
    for (key, value), m in second:
        if key in seen and _norm(seen[key][0]) != _norm(value):
            v1, m1 = seen[key]
            return (
                f"postconditions conflict: {effect_str((key, v1))} for {_keys_text(m1)} but "
                f"{effect_str((key, value))} for {_keys_text(m)}"
            )
    return None


def merge(
    c1: Merged, c2: Merged, state: State, *, share_producers: bool = True, budget: int = DEFAULT_SHARING_BUDGET
) -> Merged | MergeFailure:
    """MERGE-CONFIGURATIONS(c1, c2, s): one admissible configuration running both, or why not.

    Both inputs must be admissible in ``state``. Without ``share_producers`` this
    is Algorithm 6.1 exactly (resources checked before REMOVE-REDUNDANCIES).
    """
    if c1.is_nil:
        return c2
    if c2.is_nil:
        return c1
    conflict = postcondition_conflict(c1.postconditions, c2.postconditions)
    if conflict:
        return MergeFailure(conflict)
    union = _union(c1, c2)
    if isinstance(union, MergeFailure):
        return union
    if not share_producers:
        short = resource_shortage(union, state)
        if short:
            return MergeFailure(short)
        return remove_redundancies(union)
    root = remove_redundancies(union)
    best = share_producers_search(root, state, budget=budget, involving=frozenset(c2.actions))
    if best is None:
        shortage = resource_shortage(root, state)
        assert shortage is not None, "only a resource shortage leaves no candidate"  # root scores 0 otherwise
        return MergeFailure(shortage + " (no producer sharing frees enough)")
    return best


def _union(c1: Merged, c2: Merged) -> Merged | MergeFailure:
    """Lines 8-31 of Algorithm 6.1 without the resource test: c2 added to c1, identical instances shared."""
    funcs, own = list(c1.functionalities), list(c1.own)
    by_name = {f.name: i for i, f in enumerate(funcs)}
    rename: dict[str, str] = {}
    n = len(funcs)
    for f, m in zip(c2.functionalities, c2.own):
        i = by_name.get(f.name)
        if i is not None:
            g = funcs[i]
            if (g.inputs, g.outputs, g.postconditions, g.resources, g.terminating) != (
                f.inputs,
                f.outputs,
                f.postconditions,
                f.resources,
                f.terminating,
            ):
                return MergeFailure(
                    f"{term_str(f.name)} is used differently by {_keys_text(own[i])} and "
                    f"{_keys_text(m)} (other ports, effects or resources)"
                )
            rename[f.label] = g.label
            own[i] = own[i] | m
        else:
            n += 1
            label = f"f{n}"
            rename[f.label] = label
            by_name[f.name] = len(funcs)
            funcs.append(_relabel(f, label))
            own.append(m)
    channels = set(c1.channels) | {Channel(rename[c.source], rename[c.target], c.port) for c in c2.channels}
    pre = _collect(c1.action_preconditions, c2.action_preconditions)
    post = _collect(c1.action_postconditions, c2.action_postconditions)
    actions = tuple(c1.actions) + tuple(a for a in c2.actions if a not in c1.actions)
    return _build(funcs, own, channels, pre, post, actions, c1.robot_cost, c1.channel_cost)


def resource_shortage(m: Merged, state: State) -> str | None:
    """Why ``m`` is not resource admissible in ``state`` (Equation 3.5), or None."""
    units_of: dict[Compound, int] = {}
    for f in m.functionalities:
        for r in f.resources:
            units_of[r] = units_of.get(r, 0) + 1
    for r, units in units_of.items():
        avail = state.resource(r)[0]
        if units > avail:
            users = [(f, o) for f, o in zip(m.functionalities, m.own) if r in f.resources]
            who = "; ".join(f"{term_str(f.name)} for {_keys_text(o)}" for f, o in users)
            same = {f.name[:3] for f, _ in users}
            hint = (
                f"; one {term_str(users[0][0].name[0])} instance {term_str(users[0][0].name[2])} cannot "
                "serve two different parameter sets at once"
                if len(same) == 1 and len(users) > 1
                else ""
            )
            return f"resource {term_str(r)} is exhausted: {avail} available, {units} needed by {who}{hint}"
    return None


def _removable(f: Instance) -> bool:
    """Step 3 of REMOVE-REDUNDANCIES: neither terminating nor acting on the world."""
    return not f.terminating and not f.postconditions


def _dropped(
    functionalities: Iterable[Instance], channels: Iterable[Channel], lost_output: set[str]
) -> tuple[set[str], set[Channel]]:
    """Steps 3-4 of REMOVE-REDUNDANCIES on labels: (labels dropped, channels left).

    What lost an output channel, feeds nothing now and is removable goes, with
    its input channels; that repeats upstream.
    """
    by = {f.label: f for f in functionalities}
    left = set(channels)
    outs: dict[str, int] = {}
    for c in left:
        outs[c.source] = outs.get(c.source, 0) + 1
    gone: set[str] = set()
    pending = deque(sorted(lost_output, key=lambda lb: int(lb[1:])))
    while pending:
        label = pending.popleft()
        f = by.get(label)
        if f is None or label in gone or not _removable(f) or outs.get(label, 0):
            continue
        gone.add(label)
        inputs = [c for c in left if c.target == label]
        left.difference_update(inputs)
        for c in inputs:
            outs[c.source] -= 1
        pending.extend(sorted({c.source for c in inputs}, key=lambda lb: int(lb[1:])))
    return gone, left


def _drop(
    functionalities: Iterable[Instance], own: Iterable[Marks], channels: Iterable[Channel], lost_output: set[str]
) -> tuple[list[Instance], list[Marks], set[Channel]]:
    gone, left = _dropped(functionalities, channels, lost_output)
    kept = [(f, o) for f, o in zip(functionalities, own) if f.label not in gone]
    return [f for f, _ in kept], [o for _, o in kept], left


def remove_redundancies(m: Merged) -> Merged:
    """REMOVE-REDUNDANCIES: one channel per input (the first producer's), then drop what feeds nothing.

    Step 2 (marking upstream producers with the consumer's actions) is the
    upstream closure :attr:`Merged.marks` always applies.
    """
    by_input: dict[tuple[str, Port], list[Channel]] = {}
    for c in m.channels:
        by_input.setdefault((c.target, c.port), []).append(c)
    channels, lost = set(m.channels), set[str]()
    for group in by_input.values():
        if len(group) > 1:
            group.sort(key=lambda c: int(c.source[1:]))
            for c in group[1:]:
                channels.discard(c)
                lost.add(c.source)
    if not lost:
        return m
    funcs, own, channels = _drop(m.functionalities, m.own, channels, lost)
    return _build(
        funcs, own, channels, m.action_preconditions, m.action_postconditions, m.actions, m.robot_cost, m.channel_cost
    )


# --------------------------------------------------------------------------- producer sharing


def _upstream(channels: Iterable[Channel], label: str) -> set[str]:
    feeds: dict[str, set[str]] = {}
    for c in channels:
        feeds.setdefault(c.target, set()).add(c.source)
    seen, stack = set[str](), [label]
    while stack:
        for s in feeds.get(stack.pop(), ()):
            if s not in seen:
                seen.add(s)
                stack.append(s)
    return seen


def producer_substitutions(m: Merged, involving: Marks | None = None) -> Iterator[tuple[str, str]]:
    """Pairs (p, q): every channel out of p carries a port q also produces, so q can serve p's consumers.

    p must be removable (not terminating, no postconditions); q must not depend on
    p or on any of p's consumers (no data cycle). With ``involving`` (action keys),
    p or q must belong to one of those actions.
    """
    if involving is not None:
        involved = {f.label for f, o in zip(m.functionalities, m.own) if o & involving}
    outs: dict[str, list[Channel]] = {}
    for c in m.channels:
        outs.setdefault(c.source, []).append(c)
    upstream: dict[str, set[str]] = {}
    for p in m.functionalities:
        out = outs.get(p.label)
        if not out or not _removable(p):
            continue
        ports = {c.port for c in out}
        consumers = {c.target for c in out} | {p.label}
        for q in m.functionalities:
            if q.label in consumers or not ports <= set(q.outputs):
                continue
            if involving is not None and p.label not in involved and q.label not in involved:
                continue
            if q.label not in upstream:
                upstream[q.label] = _upstream(m.channels, q.label)
            if not upstream[q.label] & consumers:
                yield p.label, q.label


def _substituted(m: Merged, p: str, q: str) -> tuple[set[str], set[Channel]]:
    """(labels dropped, channels left) when q takes over p's consumers."""
    channels = {Channel(q, c.target, c.port) if c.source == p else c for c in m.channels}
    return _dropped(m.functionalities, channels, {p})


def substitute_producer(m: Merged, p: str, q: str) -> Merged:
    """q takes over every consumer of p; p and the producers only it needed are dropped."""
    gone, channels = _substituted(m, p, q)
    kept = [(f, o) for f, o in zip(m.functionalities, m.own) if f.label not in gone]
    return _build(
        [f for f, _ in kept],
        [o for _, o in kept],
        channels,
        m.action_preconditions,
        m.action_postconditions,
        m.actions,
        m.robot_cost,
        m.channel_cost,
    )


def _score(
    functionalities: Collection[Instance],
    channels: Collection[Channel],
    state: State,
    robot_cost: Number,
    channel_cost: Number,
) -> Score:
    """(missing resource units, cost): what the search minimises, in that order."""
    units: dict[Compound, int] = {}
    for f in functionalities:
        for r in f.resources:
            units[r] = units.get(r, 0) + 1
    excess = sum(max(0, n - state.resource(r)[0]) for r, n in units.items())
    return excess, configuration_cost(functionalities, channels, robot_cost, channel_cost)


def share_producers_search(
    root: Merged, state: State, *, budget: int = DEFAULT_SHARING_BUDGET, involving: Marks | None = None
) -> Merged | None:
    """The cheapest resource-admissible configuration found from ``root`` by producer substitutions.

    A greedy descent: every substitution is scored (missing resource units, then
    cost) without building it, the best is applied, and that repeats while some
    substitution does not make the score worse (each one drops a functionality,
    so this ends). At most ``budget`` substitutions are scored. ``root`` counts,
    and a result replaces the best only if strictly cheaper, so ties keep
    Algorithm 6.1's answer. ``involving`` restricts the substitutions as in
    :func:`producer_substitutions` (a merge passes the actions of the
    configuration it adds: what the other one offered alone was there before).
    """
    rc, cc = root.robot_cost, root.channel_cost
    current = root
    score = _score(root.functionalities, root.channels, state, rc, cc)
    best = root if score[0] == 0 else None
    scored = 0
    while scored < budget:
        choice: tuple[Score, str, str] | None = None
        for p, q in producer_substitutions(current, involving):
            if scored >= budget:
                break
            scored += 1
            gone, channels = _substituted(current, p, q)
            s = _score([f for f in current.functionalities if f.label not in gone], channels, state, rc, cc)
            if s <= score and (choice is None or s < choice[0]):
                choice = (s, p, q)
        if choice is None:
            break
        score, p, q = choice
        current = substitute_producer(current, p, q)
        if score[0] == 0 and (best is None or current.cost < best.cost):
            best = current
    return best


# --------------------------------------------------------------------------- reduce (Section 6.3)


def reduce(m: Merged, keys: Iterable[ActionKey]) -> Merged:
    """Remove everything that belongs only to the finished or failed actions ``keys``."""
    gone = frozenset(keys)
    if not gone & set(m.actions):
        return m
    own = [o - gone for o in m.own]
    marks = _close_marks(m.functionalities, own, m.channels)
    kept = {f.label for f, mk in zip(m.functionalities, marks) if mk}
    funcs = [f for f in m.functionalities if f.label in kept]
    own = [o for f, o in zip(m.functionalities, own) if f.label in kept]
    channels = [c for c in m.channels if c.source in kept and c.target in kept]
    pre = tuple((p, mk - gone) for p, mk in m.action_preconditions if mk - gone)
    post = tuple((e, mk - gone) for e, mk in m.action_postconditions if mk - gone)
    actions = tuple(a for a in m.actions if a not in gone)
    return _build(funcs, own, channels, pre, post, actions, m.robot_cost, m.channel_cost)


def dependent_actions(m: Merged, name: InstanceId) -> Marks:
    """The actions that must be reconfigured when the functionality ``name`` (a ground Id) fails."""
    for f, mk in zip(m.functionalities, m.marks):
        if f.name == name:
            return mk
    return frozenset()


# --------------------------------------------------------------------------- admissibility


@lru_cache(maxsize=4096)
def keys_read(term: Term) -> frozenset[Key] | None:
    """The state variables a ground precondition term reads; None if it quantifies (reads any)."""
    acc: set[Key] = set()
    for node, _ in walk(term_formula(term)):
        kind = type(node)
        if kind is Exists or kind is Forall:
            return None
        if isinstance(node, Lit):
            acc.add(node.key)
        elif kind is Eq:
            acc.update(x for x in terms_of(node) if isinstance(x, tuple))
    return frozenset(acc)


def term_holds(term: Term, state: StateView) -> bool:
    """Whether a ground precondition term (as configurations store them) holds in ``state``."""
    return holds(term_formula(term), {}, state)


def admissibility_reason(m: Merged, state: State) -> str | None:
    """Why ``m`` is not admissible in ``state`` (LANGUAGE.md Section 10), or None if it is."""
    by = {f.label: f for f in m.functionalities}
    fed: set[tuple[str, Port]] = set()
    for c in m.channels:
        src, dst = by.get(c.source), by.get(c.target)
        if src is None or dst is None:
            return f"channel {c.source} -> {c.target} joins a functionality that is not in the configuration"
        if c.port not in src.outputs or c.port not in dst.inputs:
            return f"channel {c.source} -> {c.target} carries {term_str(c.port)}, which one end does not have"
        fed.add((c.target, c.port))
    for f in m.functionalities:
        for port in f.inputs:
            if (f.label, port) not in fed:
                return f"input {term_str(port)} of {term_str(f.name)} is not connected"
    for term, keys in m.preconditions:
        if not term_holds(term, state):
            return f"precondition {term_str(term)} of {_keys_text(keys)} does not hold"
    posts = m.postconditions
    for i, (e1, k1) in enumerate(posts):
        for e2, k2 in posts[i + 1 :]:
            if e1[0] == e2[0] and _norm(e1[1]) != _norm(e2[1]):
                return (
                    f"postconditions {effect_str(e1)} ({_keys_text(k1)}) and {effect_str(e2)} "
                    f"({_keys_text(k2)}) conflict"
                )
    return resource_shortage(m, state)


def kept_parts(m: Merged) -> dict[InstanceId, tuple[Number, int]]:
    """Name -> (cost, distinct inputs) of the functionalities no merge or sharing ever drops."""
    return {f.name: (f.cost, len(set(f.inputs))) for f in m.functionalities if not _removable(f)}


def cost_lower_bound(m: Merged) -> Number:
    """A bound no merge with further configurations goes below: what merging never removes.

    Terminating and world-changing functionalities are never dropped (nor their
    robots), and each of their inputs keeps at least one channel.
    """
    kept = [f for f in m.functionalities if not _removable(f)]
    return (
        m.robot_cost * len({f.robot for f in kept})
        + sum(f.cost for f in kept)
        + m.channel_cost * sum(len(set(f.inputs)) for f in kept)
    )
