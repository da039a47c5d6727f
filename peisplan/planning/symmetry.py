"""Interchangeable devices: the symmetry classes of a state (issue 15; thesis Section 8.2.2).

Many homogeneous robots give many configurations (and action plans) that are the same up to
which robot does what. Two devices are **interchangeable** in a state when exchanging their
names — and the names of their *private* constants, the instance identifiers and the like that
occur only in facts about them — maps the set of facts onto itself: the same functionality
instances by type, the same costs and resources, the same facts up to that renaming. A domain or
a goal that names a device (or one of its private constants) fixes it: it is in no class.

Interchangeability is an equivalence (if exchanging a with b and b with c are automorphisms, so
is a with c: conjugate one by the other), so the devices fall into classes, and every
permutation of a class is an automorphism of the state. A planner that only reads the state
through the domain's formulas gives the same answers, up to the renaming, for renamed
inputs: so of several choices that differ only by interchangeable devices that the rest of
the search has not yet mentioned, one needs expanding. ``docs/language.md`` §10 states what
the configuration planner does with this.

How it is found (:func:`device_classes`, once per state, kept on the state): the candidate
devices are the symbols that are the first argument of some fact; a constant is private to a
device when every fact it occurs in has that device as its first argument. A device's
*signature* is the set of its facts (every fact it occurs in) with its name replaced by a mark
and its private constants by numbered marks, numbered in the order of their own signatures.
Devices of equal signature are interchangeable when no fact names two of them (then the
exchange maps each one's facts onto the other's by construction); otherwise the exchange is
checked fact by fact.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Hashable, Iterable, Iterator
from dataclasses import dataclass
from typing import Any, TypeAlias, cast
from weakref import WeakKeyDictionary

from ..lang.formulas import And, BindingGroup, Lit, Precondition, holds, solve
from ..lang.model import FALSE_VALUES, TRUE, Domain, State
from ..lang.terms import Key, Substitution, Term, Var

_NOT_DEVICE = frozenset((TRUE, *FALSE_VALUES))


class _Mark:
    """A mark in a signature: the device itself, another private constant, or the i-th private one."""

    __slots__ = ("i",)

    def __init__(self, i: int) -> None:
        self.i = i

    def __eq__(self, other: object) -> bool:
        return type(other) is _Mark and other.i == self.i

    def __hash__(self) -> int:
        return hash(("mark", self.i))

    def __repr__(self) -> str:
        return f"<{self.i}>"


_SELF = _Mark(-1)  # the device itself
_OTHER = _Mark(-2)  # another private constant, in a private constant's own signature
_THIS = _Mark(-3)  # the private constant whose signature it is
_MISSING = object()

Item: TypeAlias = tuple[Key, Term]
"""A fact as ``(key, value)``."""
Pattern: TypeAlias = tuple[Any, ...]
"""A fact with marks in place of a device and its private constants."""
Signature: TypeAlias = frozenset[Pattern]


@dataclass(frozen=True)
class DeviceClass:
    """Interchangeable devices, in first-mention order, and each one's private constants (the
    i-th of one corresponds to the i-th of another)."""

    members: tuple[Term, ...]
    private: tuple[tuple[Term, ...], ...]


class Symmetry:
    """The classes of interchangeable devices of a state, for a domain and goals that fix some
    constants. ``owner[c]`` is the device a constant belongs to (itself, or the device it is
    private to) and ``index[c]`` its position among that device's private constants (-1: the
    device itself); ``klass[d]`` is the class number of a device."""

    def __init__(self, classes: Iterable[DeviceClass]) -> None:
        self.classes = tuple(classes)
        self.owner: dict[Term, Term] = {}
        self.index: dict[Term, int] = {}
        self.klass: dict[Term, int] = {}
        for k, cls in enumerate(self.classes):
            for device, private in zip(cls.members, cls.private):
                self.klass[device] = k
                self.owner[device] = device
                self.index[device] = -1
                for i, c in enumerate(private):
                    self.owner[c] = device
                    self.index[c] = i

    def __bool__(self) -> bool:
        return bool(self.classes)

    def mapping(self, pairs: Iterable[tuple[Term, Term]]) -> dict[Term, Term]:
        """The constant renaming that sends each device ``a`` to ``b`` (with their private constants)."""
        out: dict[Term, Term] = {}
        for a, b in pairs:
            k = self.klass[a]
            cls = self.classes[k]
            pa = cls.private[cls.members.index(a)]
            pb = cls.private[cls.members.index(b)]
            out[a] = b
            out.update(zip(pa, pb))
        return out


NO_SYMMETRY = Symmetry(())


def rename(term: Term, mapping: dict[Term, Term]) -> Term:
    """``term`` with constants renamed."""
    if isinstance(term, tuple):
        return tuple(rename(t, mapping) for t in term)
    if isinstance(term, Var):
        return term
    return mapping.get(term, term)


def constants(term: object, acc: set[Term]) -> None:
    """Collect the symbols (and strings, numbers) of a term, formula or tuple structure."""
    if isinstance(term, tuple):
        for t in term:
            constants(t, acc)
    elif isinstance(term, (str, int, float)):
        acc.add(term)


def domain_constants(domain: Domain) -> frozenset[Term]:
    """Every constant the domain's operators, methods and actions mention (they fix devices)."""
    acc: set[Term] = set()
    for op in domain.functionalities.values():
        acc |= _operator_constants(op, (op.params, op.inputs, op.outputs, op.precond, op.postcond, op.resources))
    for methods in domain.methods.values():
        for m in methods:
            acc |= _operator_constants(m, (m.params, m.precond, m.inputs, m.outputs, m.channels, m.body))
    for ops in domain.actions.values():
        for a in ops:
            acc |= _operator_constants(a, (a.params, a.precond, a.results, a.execute))
    return frozenset(acc)


_OPERATOR_CONSTANTS: WeakKeyDictionary[object, frozenset[Term]] = WeakKeyDictionary()


def _operator_constants(op: object, parts: tuple[object, ...]) -> frozenset[Term]:
    """The constants of one operator (operators are frozen: found once per operator, as every
    planning call in a domain asks again)."""
    found = _OPERATOR_CONSTANTS.get(op)
    if found is None:
        acc: set[Term] = set()
        _collect(parts, acc)
        found = _OPERATOR_CONSTANTS[op] = frozenset(acc)
    return found


def _collect(part: object, acc: set[Term]) -> None:
    if isinstance(part, tuple):
        for x in part:
            _collect(x, acc)
    elif isinstance(part, (str, int, float)):
        acc.add(part)
    elif isinstance(part, BindingGroup):
        _collect(part.gen, acc)
        _collect(part.test, acc)


# --------------------------------------------------------------------------- finding the classes


def _atoms_of(term: Term, out: list[Term]) -> None:
    if isinstance(term, tuple):
        for t in term:
            _atoms_of(t, out)
    else:
        out.append(term)


def _flat(key: Key, value: Term) -> list[Term]:
    """The atoms of a fact's arguments and value (keys are usually flat: the fast path)."""
    for t in key:
        if type(t) is tuple:
            out: list[Term] = []
            _atoms_of(key[1:], out)
            _atoms_of(value, out)
            return out
    if type(value) is tuple:
        out = list(key[1:])
        _atoms_of(value, out)
        return out
    return [*key[1:], value]


def _mark(term: Term, marks: dict[Term, _Mark]) -> Any:
    if type(term) is tuple:
        return tuple([_mark(t, marks) for t in term])
    return marks.get(term, term)


def _pattern(key: Key, value: Term, marks: dict[Term, _Mark]) -> Pattern:
    get = marks.get
    return (
        tuple([_mark(t, marks) if type(t) is tuple else get(t, t) for t in key]),
        _mark(value, marks) if type(value) is tuple else get(value, value),
    )


def _scan(state: State) -> tuple[dict[Term, list[Item]], dict[Term, Term], list[list[Term]]]:
    """One pass over the facts: candidate devices with the facts they occur in, each private
    constant's device, and the facts that name two or more devices."""
    values = state.values
    devices: dict[Term, list[Item]] = {}
    for key in values:
        if len(key) > 1:
            first = key[1]
            if type(first) is str and first not in _NOT_DEVICE and first not in devices:
                devices[first] = []
    owner: dict[Term, Any] = {}
    shared: list[list[Term]] = []
    for key, value in values.items():
        head: Term | None = key[1] if len(key) > 1 else None
        named = 0
        seen = _flat(key, value)
        for t in set(seen) if len(seen) > 2 else seen:
            facts = devices.get(t)
            if facts is not None:
                facts.append((key, value))
                named += 1
            elif type(t) is str and t not in _NOT_DEVICE:
                o = owner.get(t, _MISSING)
                if o is _MISSING:
                    owner[t] = head if head in devices else None
                elif o != head:
                    owner[t] = None
        if named > 1:
            shared.append(seen)
    private = {c: d for c, d in owner.items() if d is not None}
    return devices, private, shared


def _signatures(
    devices: dict[Term, list[Item]], private: dict[Term, Term]
) -> dict[Term, tuple[Signature, tuple[Term, ...], bool]]:
    """device -> (signature, its private constants in mark order, whether marks were tied)."""
    mine: dict[Term, list[Term]] = {}
    for c, d in private.items():
        mine.setdefault(d, []).append(c)
    out = {}
    for d, facts in devices.items():
        privs = mine.get(d, [])
        tied = False
        if privs:
            anon: dict[Term, _Mark] = {p: _OTHER for p in privs}
            anon[d] = _SELF
            ranked = []
            for p in privs:
                marks = dict(anon)
                marks[p] = _THIS
                sig = frozenset(_pattern(k, v, marks) for k, v in facts if p in _flat(k, v))
                ranked.append((sorted(map(repr, sig)), sig, p))
            ranked.sort(key=lambda r: r[0])
            sigs = [r[1] for r in ranked]
            tied = len(set(sigs)) < len(sigs)
            privs = [r[2] for r in ranked]
        marks = {p: _Mark(i) for i, p in enumerate(privs)}
        marks[d] = _SELF
        out[d] = (frozenset([_pattern(k, v, marks) for k, v in facts]), tuple(privs), tied)
    return out


def device_classes(state: State) -> tuple[DeviceClass, ...]:
    """The classes of interchangeable devices of ``state`` (of at least two members), ignoring
    which constants a domain fixes; computed once per state."""
    return state.memo("peisplan.symmetry", lambda: _device_classes(state))


def _device_classes(state: State) -> tuple[DeviceClass, ...]:
    devices, private, shared = _scan(state)
    sigs = _signatures(devices, private)
    groups: dict[Signature, list[Term]] = {}
    for d, (sig, _, _) in sigs.items():
        groups.setdefault(sig, []).append(d)
    group_of = {d: i for i, members in enumerate(groups.values()) if len(members) > 1 for d in members}
    unclean = set()
    for atoms in shared:  # a fact naming two members of one group
        found: dict[int, Term] = {}
        for t in atoms:
            g = group_of.get(t)
            if g is not None and found.setdefault(g, t) != t:
                unclean.add(g)
    out = []
    for g, members in enumerate(groups.values()):
        if len(members) < 2:
            continue
        if g not in unclean and not any(sigs[d][2] for d in members):
            out.append(DeviceClass(tuple(members), tuple(sigs[d][1] for d in members)))
            continue
        todo = list(members)
        while len(todo) > 1:
            rep, rest = todo[0], todo[1:]
            cls: list[Term] = [rep]
            left: list[Term] = []
            for d in rest:
                (cls if _exchange_holds(state, devices, rep, d, sigs) else left).append(d)
            if len(cls) > 1:
                out.append(DeviceClass(tuple(cls), tuple(sigs[d][1] for d in cls)))
            todo = left
    return tuple(out)


def _exchange_holds(
    state: State,
    devices: dict[Term, list[Item]],
    a: Term,
    b: Term,
    sigs: dict[Term, tuple[Signature, tuple[Term, ...], bool]],
) -> bool:
    """Does exchanging ``a`` and ``b`` (with their private constants) map the facts onto themselves?"""
    pa, pb = sigs[a][1], sigs[b][1]
    if len(pa) != len(pb):
        return False
    mapping: dict[Term, Term] = {a: b, b: a}
    for x, y in zip(pa, pb):
        mapping[x], mapping[y] = y, x
    values = state.values
    for key, value in devices[a] + devices[b]:
        image = tuple(rename(t, mapping) for t in key)
        if values.get(image, _MISSING) != rename(value, mapping):
            return False
    return True


def symmetry(state: State, fixed: Iterable[Term] = ()) -> Symmetry:
    """The classes of ``state`` without the devices that ``fixed`` constants (a domain's, a goal's)
    name, directly or through a private constant."""
    classes = device_classes(state)
    if not classes:
        return NO_SYMMETRY
    fixed = set(fixed)
    out = []
    for cls in classes:
        keep = [(d, p) for d, p in zip(cls.members, cls.private) if d not in fixed and not fixed.intersection(p)]
        if len(keep) > 1:
            out.append(DeviceClass(tuple(d for d, _ in keep), tuple(p for _, p in keep)))
    return Symmetry(out) if out else NO_SYMMETRY


# --------------------------------------------------------------------------- bindings up to symmetry


class Block:
    """The bindings a precondition list gives below one generator solution (a *representative*),
    and the solutions whose bindings are the same up to interchangeable devices (its mirrors,
    not enumerated: :class:`Mirror`)."""

    __slots__ = ("parents", "size", "mirrors")

    def __init__(self, parents: tuple[Block, ...]) -> None:
        self.parents = parents  # the blocks this one lies in
        self.size = 0  # how many bindings it holds
        self.mirrors: list[Mirror] = []


@dataclass(frozen=True)
class Mirror:
    """A block not enumerated: its bindings are numbered from ``start``, and they are what the
    precondition list gives from element ``step`` on under ``sigma``."""

    start: int
    step: int
    sigma: Substitution


Binding: TypeAlias = tuple[int, Substitution, tuple[Block, ...]]
"""A binding's number, the substitution, and the representative blocks it lies in."""


class SymmetricBindings:
    """The bindings of a precondition list in a state, in the order (and with the numbers)
    :func:`peisplan.lang.formulas.precondition_bindings` gives them, except that below a generator
    solution that differs from an earlier one of the same element only by interchangeable devices
    that neither ``mentioned`` nor the bindings so far name, nothing is enumerated: the solution is
    recorded as a :class:`Mirror` of the earlier one's :class:`Block` (its bindings are that block's
    under the exchange of those devices, as many, numbered after it). :meth:`mirror` enumerates
    such a block later.

    Each binding comes as ``(number, substitution, blocks)``: ``blocks`` are the representative
    blocks it lies in, outermost first.
    """

    def __init__(self, precond: Precondition, state: State, sym: Symmetry, mentioned: Iterable[Term]) -> None:
        self.precond = tuple(precond)
        self.state = state
        self.sym = sym
        self.mentioned = mentioned

    def __call__(self, sigma0: Substitution) -> Iterator[Binding]:
        return _Run(self, 0).bind(0, sigma0, ())

    def mirror(self, m: Mirror) -> Iterator[Binding]:
        return _Run(self, m.start).bind(m.step, m.sigma, ())

    def key(self, sigma: Substitution, s: Substitution, named: set[Term]) -> tuple[Any, ...] | None:
        """The new bindings of ``s`` with the devices neither named nor in ``sigma`` marked by class
        and first-occurrence number; None when there are none."""
        sym = self.sym
        owner, klass, index = sym.owner, sym.klass, sym.index
        numbers: dict[Term, tuple[int, int]] = {}
        free = False

        def mark(t: Term) -> Any:
            nonlocal free
            if isinstance(t, tuple):
                return tuple(mark(x) for x in t)
            d = owner.get(t)
            if d is None or d in named:
                return t
            free = True
            n = numbers.get(d)
            if n is None:
                k = klass[d]
                n = numbers[d] = (k, sum(1 for e in numbers.values() if e[0] == k))
            return (_SELF, n, index[t])

        new = tuple((v, mark(t)) for v, t in s.items() if v not in sigma)
        return new if free else None


class _Run:
    def __init__(self, bindings: SymmetricBindings, start: int) -> None:
        self.b = bindings
        self.counter = start

    def bind(self, i: int, sigma: Substitution, blocks: tuple[Block, ...]) -> Iterator[Binding]:
        b = self.b
        precond, state = b.precond, b.state
        if i == len(precond):
            k = self.counter
            self.counter += 1
            yield k, sigma, blocks
            return
        element = precond[i]
        if isinstance(element, BindingGroup):
            gen, test = element.gen, element.test
        elif type(element) is Lit:
            gen, test = element, None
        else:
            if holds(element, sigma, state):
                yield from self.bind(i + 1, sigma, blocks)
            return
        owner = b.sym.owner
        named: set[Term] | None = None
        reps: dict[tuple[Any, ...], Block] = {}
        for s in solve(gen, sigma, state):
            key = None
            if owner:
                if named is None:
                    named = set(b.mentioned)
                    found: set[Term] = set()
                    constants(tuple(sigma.values()), found)
                    named |= {owner[c] for c in found if c in owner}
                key = b.key(sigma, s, named)
            if key is None:
                if test is None or holds(test, s, state):
                    yield from self.bind(i + 1, s, blocks)
                continue
            block = reps.get(key)
            if block is not None:
                if block.size:
                    block.mirrors.append(Mirror(self.counter, i + 1, s))
                    self.counter += block.size
                continue
            block = reps[key] = Block(blocks)
            if test is not None and not holds(test, s, state):
                continue
            start = self.counter
            yield from self.bind(i + 1, s, blocks + (block,))
            block.size = self.counter - start


# --------------------------------------------------------------------------- states up to symmetry


class StateCanon:
    """A canonical form of the states of one planning problem up to its interchangeable devices,
    for the action planner's duplicate detection (issue 15: robots that are copies of each other).

    The states an action planner reaches differ only in the facts of the ``dynamic`` predicates;
    the other facts are those of the initial state, which every permutation of a class maps onto
    themselves (that is what :func:`symmetry` checks). So a state is put in canonical form by
    renaming its dynamic facts only: the members of each class are ordered by their *profile* —
    the dynamic facts that mention them or their private constants, with every constant of a
    class member replaced by its class and private index, and a mark for the member itself — and
    the member in ``i``-th place is renamed to the class's ``i``-th member. Two states with equal
    canonical forms are images of each other under a permutation of classes (the composition of
    the two renamings), hence have the same cost to go and the same plans up to that renaming;
    states that are images of each other may still get different forms (members with equal
    profiles are left in their order), which only costs duplicates, never a wrong answer.
    """

    def __init__(self, sym: Symmetry, dynamic: Iterable[Term]) -> None:
        self.sym = sym
        self.dynamic = tuple(sorted(set(dynamic), key=repr))
        self._items: dict[Item, tuple[Term, ...] | tuple[Term, Item]] = {}

    def _dynamic_items(self, state: State) -> list[Item]:
        values = state.values
        return [(k, values[k]) for p in self.dynamic for k in state.keys_of(p)]

    def _profiles(self, items: list[Item]) -> tuple[list[Item], dict[Term, list[Item]]] | None:
        """The usual case: no dynamic fact names two class members. Then ``(the facts of no member,
        {member: its facts, marked})``; None when some fact names two members."""
        plain: list[Item] = []
        profiles: dict[Term, list[Item]] = {}
        for item in items:
            info = self._info(item)
            if len(info) == 0:
                plain.append(item)
            elif len(info) == 2:
                profiles.setdefault(info[0], []).append(info[1])  # type: ignore[arg-type]
            else:
                return None
        return plain, profiles

    def __call__(self, state: State) -> Hashable:
        items = self._dynamic_items(state)
        # In the usual case the facts of no member and, for each class, the multiset of its
        # members' profiles (their facts, marked) determine the state up to a permutation of
        # classes, and are its canonical form.
        split = self._profiles(items)
        if split is None:
            return self._general(items)
        plain, profiles = split
        klass = self.sym.klass
        per_class: dict[int, Counter[frozenset[Item]]] = {}
        for device, marked in profiles.items():
            per_class.setdefault(klass[device], Counter())[frozenset(marked)] += 1
        return (frozenset(plain), frozenset((k, frozenset(c.items())) for k, c in per_class.items()))

    def action_filter(self, state: State) -> Callable[[Term], bool] | None:
        """Which of a state's successors to generate, up to the state's own symmetries (None: all).

        Members of a class with equal profiles in ``state`` are *exchangeable there*: swapping two
        of them (and their private constants) maps the state onto itself, so it maps an action
        applicable in it to another applicable one, whose successor is the first's image — equal
        up to renaming, the duplicate :func:`~peisplan.planning.search.astar_up_to` would skip. Of
        such images the filter keeps one: the action whose exchangeable members, in order of first
        appearance in it (head, results, configuration goals), are the first members of their
        group. Only the usual case is filtered (no dynamic fact names two members)."""
        split = self._profiles(self._dynamic_items(state))
        if split is None:
            return None
        profiles = split[1]
        groups: dict[tuple[int, frozenset[Item]], list[Term]] = {}
        for cls in self.sym.classes:
            for m in cls.members:
                groups.setdefault((self.sym.klass[m], frozenset(profiles.get(m, ()))), []).append(m)
        place: dict[Term, tuple[int, int]] = {}  # member -> (its group, its place in the group)
        for g, members in enumerate(groups.values()):
            if len(members) > 1:
                for i, m in enumerate(members):
                    place[m] = (g, i)
        if not place:
            return None
        owner = self.sym.owner

        def keep(term: Term) -> bool:
            taken: dict[int, int] = {}
            met: set[Term] = set()
            for c in _constants_in_order(term):
                m = owner.get(c)
                if m is None or m in met:
                    continue
                met.add(m)
                where = place.get(m)
                if where is None:
                    continue
                g, i = where
                if i != taken.get(g, 0):
                    return False
                taken[g] = i + 1
            return True

        return keep

    def _info(self, item: Item) -> tuple[Term, ...] | tuple[Term, Item]:
        """``()`` for a fact that names no class member, ``(member, the fact marked)`` for one that
        names one, ``(member, member, …)`` for one that names more."""
        info = self._items.get(item)
        if info is None:
            owner, index, klass = self.sym.owner, self.sym.index, self.sym.klass
            found: set[Term] = set()
            constants(item, found)
            devices = sorted({owner[c] for c in found if c in owner}, key=repr)
            if not devices:
                info = ()
            elif len(devices) == 1:

                def mark(t: Term) -> Term:
                    o = owner.get(t)
                    return t if o is None else ("?self", klass[o], index[t])

                info = (devices[0], (_map(item[0], mark), _map(item[1], mark)))
            else:
                info = tuple(devices)
            self._items[item] = info
        return info

    def _general(self, items: list[Item]) -> Hashable:
        """The canonical form when some fact names two class members: order each class by its
        members' profiles (other members marked by class only) and rename."""
        sym = self.sym
        owner, index, klass = sym.owner, sym.index, sym.klass
        profiles: dict[Term, list[str]] = {}
        for key, value in items:
            found: set[Term] = set()
            constants((key, value), found)
            for d in {owner[c] for c in found if c in owner}:

                def mark(t: Term, d: Term = d) -> Term:
                    o = owner.get(t)
                    if o is None:
                        return t
                    return ("?self" if o == d else "?class", klass[o], index[t])

                profiles.setdefault(d, []).append(repr((_map(key, mark), _map(value, mark))))
        pairs: list[tuple[Term, Term]] = []
        for cls in sym.classes:
            order = sorted(range(len(cls.members)), key=lambda i: (sorted(profiles.get(cls.members[i], ())), i))
            pairs.extend((cls.members[j], cls.members[i]) for i, j in enumerate(order) if i != j)
        if not pairs:
            return frozenset(items)
        mapping = sym.mapping(pairs)
        return frozenset((rename(k, mapping), rename(v, mapping)) for k, v in items)


def _constants_in_order(term: Term) -> Iterator[Term]:
    if isinstance(term, tuple):
        for t in term:
            yield from _constants_in_order(t)
    elif not isinstance(term, Var):
        yield term


def _map(term: Term, f: Any) -> Term:
    if isinstance(term, tuple):
        return tuple(_map(t, f) for t in term)
    if isinstance(term, Var):
        return term
    return f(term)  # type: ignore[no-any-return]


def state_canon(domain: Domain, state: State, task: object, dynamic: Iterable[Term]) -> StateCanon | None:
    """The canonical form of :class:`StateCanon` for a problem, None when it has no interchangeable
    devices (the domain's constants fix the devices they name; the task keeps together only the
    devices it treats alike: :func:`task_stable`)."""
    sym = task_stable(symmetry(state, domain_constants(domain)), task)
    return StateCanon(sym, dynamic) if sym else None


def task_stable(sym: Symmetry, task: object) -> Symmetry:
    """The classes of ``sym`` split so that every permutation within a class maps the task onto
    itself — its conjuncts, as a set, onto themselves. Members stay together when the conjuncts
    naming them (or their private constants) are the same up to the member's name and no conjunct
    names two members; a member named in a conjunct with another is fixed. "Alex has book1 and
    Alex has book2" keeps the two books interchangeable (a plan for one order is a plan for the
    other, renamed); a task that is not a conjunction is one conjunct."""
    if not sym:
        return sym
    owner, index, klass = sym.owner, sym.index, sym.klass
    conjuncts = task.parts if isinstance(task, And) else (task,)
    profiles: dict[Term, set[Term]] = {}
    fixed: set[Term] = set()
    for c in conjuncts:
        found: set[Term] = set()
        constants(c, found)
        members = {owner[x] for x in found if x in owner}
        if len(members) > 1:
            fixed |= members
        elif members:
            m = members.pop()

            def mark(t: Term, m: Term = m) -> Term:
                return ("?self", klass[m], index[t]) if owner.get(t) == m else t

            profiles.setdefault(m, set()).add(_map(cast(Term, c), mark))
    out = []
    for cls in sym.classes:
        groups: dict[frozenset[Term], list[int]] = {}
        for i, m in enumerate(cls.members):
            if m not in fixed:
                groups.setdefault(frozenset(profiles.get(m, ())), []).append(i)
        for picked in groups.values():
            if len(picked) > 1:
                out.append(DeviceClass(tuple(cls.members[i] for i in picked), tuple(cls.private[i] for i in picked)))
    return Symmetry(out) if out else NO_SYMMETRY
