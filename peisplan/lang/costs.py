"""Instance costs as the configuration planner reads them, and a costs file's facts put over them.

A *costs file* is a state file of ``(cost DEVICE ID VALUE)`` facts — what ``peisplan costs learn``
writes — given to ``peisplan plan --costs`` or ``peisplan execute --costs``. Its facts replace the
costs the state gives those instances (§10 of docs/language.md: a learned cost is an instance's
cost like any other). A fact naming no instance of the state changes nothing and is reported as a
:class:`CostWarning`, not refused: a costs file learned in one ecology stays usable in another that
lacks some of its devices.
"""

from __future__ import annotations

from collections.abc import Collection, Iterable
from dataclasses import dataclass

from ..errors import Pos
from .model import TRUE, Domain, Fact, Number, State
from .terms import Term, term_str

Instance = tuple[Term, Term]
"""An instance by its device and id: ``(device, id)``."""


@dataclass(frozen=True)
class CostWarning:
    """A costs-file fact that is not used, and where it is."""

    message: str
    pos: Pos | None = None

    def __str__(self) -> str:
        return f"{self.pos}: {self.message}" if self.pos else self.message


def instance_costs(domain: Domain, state: State) -> dict[Instance, tuple[str, Number]]:
    """Every instance of ``state`` (its ``funct`` facts, in fact order) with its type and the cost the
    planner gives it: the state's ``cost`` fact, else the operator's ``:cost``, else 0."""
    out: dict[Instance, tuple[str, Number]] = {}
    for fact in state.by_pred.get("funct", ()):
        if fact.value != TRUE or len(fact.key) != 4:
            continue
        device, ftype, ident = fact.key[1], fact.key[2], fact.key[3]
        cost = state.cost_of(device, ident)
        if cost is None:
            op = domain.functionalities.get(term_str(ftype))
            cost = op.cost if op is not None and op.cost is not None else 0
        out.setdefault((device, ident), (term_str(ftype), cost))
    return out


def cost_facts(state: State) -> tuple[list[Fact], list[CostWarning]]:
    """The ``(cost DEVICE ID VALUE [on|off])`` facts of a costs file, and a warning for each other
    fact in it (ignored)."""
    facts: list[Fact] = []
    warnings: list[CostWarning] = []
    for fact in state.facts:
        if fact.key[0] == "cost" and fact.value == TRUE:
            facts.append(fact)
        else:
            warnings.append(
                CostWarning(f"a costs file holds (cost DEVICE ID VALUE) facts; {fact} is ignored", fact.pos)
            )
    return facts, warnings


def unknown_instances(costs: Iterable[Fact], known: Collection[Instance]) -> list[CostWarning]:
    """A warning for each cost fact whose instance is not among ``known`` (``(device, id)`` pairs
    compared as text)."""
    names = {(term_str(d), term_str(i)) for d, i in known}
    return [
        CostWarning(
            f"no instance {term_str(f.key[1])} {term_str(f.key[2])} here (no (funct "
            f"{term_str(f.key[1])} TYPE {term_str(f.key[2])}) fact): its cost is not used",
            f.pos,
        )
        for f in costs
        if (term_str(f.key[1]), term_str(f.key[2])) not in names
    ]


def override_costs(state: State, costs: Iterable[Fact]) -> State:
    """``state`` with the cost facts of the instances ``costs`` names replaced by those facts (a
    fact's ``on``/``off`` flag kept from the state's when the costs file gives none); costs of
    instances the state does not have are left out. The state itself is unchanged."""
    instances = {
        (term_str(f.key[1]), term_str(f.key[3]))
        for f in state.by_pred.get("funct", ())
        if f.value == TRUE and len(f.key) == 4
    }
    given: dict[tuple[str, str], Fact] = {}
    for fact in costs:
        name = (term_str(fact.key[1]), term_str(fact.key[2]))
        if name in instances:
            given.setdefault(name, fact)
    if not given:
        return state
    out: list[Fact] = []
    placed: set[tuple[str, str]] = set()
    for fact in state.facts:
        key = fact.key
        if key[0] != "cost" or len(key) not in (4, 5) or (term_str(key[1]), term_str(key[2])) not in given:
            out.append(fact)
            continue
        name = (term_str(key[1]), term_str(key[2]))
        if name not in placed:
            out.append(_with_flag(given[name], key[4] if len(key) == 5 else None))
            placed.add(name)
    out += [_with_flag(fact, None) for name, fact in given.items() if name not in placed]
    return State(out)


def _with_flag(fact: Fact, flag: Term | None) -> Fact:
    key = fact.key
    if len(key) == 5 or flag is None:
        return Fact(key, TRUE, fact.pos)
    return Fact((*key, flag), TRUE, fact.pos)
