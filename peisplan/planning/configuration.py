"""Configurations (Sections 3.4 and 4.3.4): functionality instances joined by channels."""

from __future__ import annotations

from collections.abc import Collection, Iterable
from dataclasses import dataclass, field
from typing import TypeAlias

from ..lang.model import Effect, Number, Port
from ..lang.terms import Compound, Goal, Term, term_str

InstanceId: TypeAlias = tuple[str, Term, Term, *tuple[Term, ...]]
"""A ground functionality Id ``(type, robot, id, params …)`` (Section 3.4)."""

ChannelTriple: TypeAlias = tuple[str, Port, str]
"""A channel as the configuration planner keeps it: ``(source label, port, target label)``."""

Signature: TypeAlias = tuple[
    frozenset[tuple[InstanceId, tuple[Effect, ...]]], frozenset[tuple[InstanceId, Port, InstanceId]]
]
"""A configuration up to labels: (instances with their postconditions, channels between instances)."""

InformationProblem: TypeAlias = tuple[str, ChannelTriple] | tuple[str, "Instance", Port]
"""What :func:`information_problem` finds wrong: ``(kind, channel)`` or ``("unconnected", instance, port)``."""


@dataclass(frozen=True)
class Instance:
    """A ground functionality instance as the planner added it to a configuration."""

    label: str
    name: InstanceId  # ground Id: (type, robot, id, params …)
    cost: Number
    terminating: bool
    inputs: tuple[Port, ...]  # ground ports (desc, dom)
    outputs: tuple[Port, ...]
    preconditions: tuple[Term, ...]  # ground formula terms
    postconditions: tuple[Effect, ...]  # ground (key, value) effects
    resources: tuple[Compound, ...]  # ground resource terms, one unit each

    @property
    def type(self) -> str:
        return self.name[0]

    @property
    def robot(self) -> Term:
        return self.name[1]

    @property
    def ident(self) -> Term:
        return self.name[2]


@dataclass(frozen=True)
class Channel:
    """Data from ``source``'s output to ``target``'s input of the same port."""

    source: str  # label
    target: str  # label
    port: Port  # (desc, dom)

    @property
    def desc(self) -> Term:
        return self.port[0]

    @property
    def dom(self) -> str:
        return self.port[1]


@dataclass(frozen=True)
class Configuration:
    """An admissible configuration with the attributes of Figure 4.8.

    ``choices`` records the alternatives taken (method index, binding index)
    in expansion order; it fixes the order among configurations of equal cost.
    """

    functionalities: tuple[Instance, ...]  # in the order they were added
    channels: tuple[Channel, ...]  # sorted by (source, target, port text)
    cost: Number
    robot_cost: Number = 10
    channel_cost: Number = 1
    goals: tuple[Goal, ...] = ()
    choices: tuple[tuple[int, ...], ...] = field(default=(), compare=False)
    extra_preconditions: tuple[Term, ...] = ()  # carried from an action (Chapter 5)
    extra_postconditions: tuple[Effect, ...] = ()

    @property
    def robots(self) -> list[Term]:
        seen: list[Term] = []
        for f in self.functionalities:
            if f.robot not in seen:
                seen.append(f.robot)
        return sorted(seen, key=term_str)

    @property
    def terminating(self) -> list[Instance]:
        return [f for f in self.functionalities if f.terminating]

    def by_label(self) -> dict[str, Instance]:
        return {f.label: f for f in self.functionalities}

    @property
    def preconditions(self) -> list[Term]:
        out = list(self.extra_preconditions)
        for f in self.functionalities:
            for p in f.preconditions:
                if p not in out:
                    out.append(p)
        return out

    @property
    def postconditions(self) -> list[Effect]:
        out = list(self.extra_postconditions)
        for f in self.functionalities:
            for p in f.postconditions:
                if p not in out:
                    out.append(p)
        return out

    @property
    def resources(self) -> list[tuple[Compound, int]]:
        """``(resource, units)`` in first-use order."""
        return list(resource_units(self.functionalities).items())

    def signature(self) -> Signature:
        """Identity up to labels: which instances, and which channels between them."""
        name = {f.label: f.name for f in self.functionalities}
        return (
            frozenset((f.name, f.postconditions) for f in self.functionalities),
            frozenset((name[c.source], c.port, name[c.target]) for c in self.channels),
        )


def configuration_cost(
    functionalities: Collection[Instance],
    channels: Collection[object],
    robot_cost: Number = 10,
    channel_cost: Number = 1,
) -> Number:
    """Equation 3.2: robots, channels and the functionalities' own costs."""
    robots = {f.robot for f in functionalities}
    return robot_cost * len(robots) + channel_cost * len(channels) + sum(f.cost for f in functionalities)


def relabel_instance(f: Instance, label: str) -> Instance:
    """``f`` under another label (itself if the label is the same)."""
    if f.label == label:
        return f
    return Instance(
        label=label,
        name=f.name,
        cost=f.cost,
        terminating=f.terminating,
        inputs=f.inputs,
        outputs=f.outputs,
        preconditions=f.preconditions,
        postconditions=f.postconditions,
        resources=f.resources,
    )


def resource_units(functionalities: Iterable[Instance]) -> dict[Compound, int]:
    """Resource -> the units the functionalities take of it (one each), in first-use order."""
    units: dict[Compound, int] = {}
    for f in functionalities:
        for r in f.resources:
            units[r] = units.get(r, 0) + 1
    return units


def information_problem(
    functionalities: Collection[Instance], channels: Iterable[ChannelTriple]
) -> InformationProblem | None:
    """The first violation of information admissibility (Section 4.3.4), or None.

    ``channels`` are ``(source label, port, target label)`` triples. The answer says what is wrong,
    for the caller's message: ``("dangling", channel)`` — an end is no member;
    ``("port", channel)`` — the source does not produce the port or the target does not consume it;
    ``("unconnected", functionality, port)`` — an input no channel feeds.
    """
    members = {f.label: f for f in functionalities}
    fed: set[tuple[str, Port]] = set()
    for channel in channels:
        src, port, dst = channel
        if src not in members or dst not in members:
            return ("dangling", channel)
        if port not in members[src].outputs or port not in members[dst].inputs:
            return ("port", channel)
        fed.add((dst, port))
    for f in functionalities:
        for port in f.inputs:
            if (f.label, port) not in fed:
                return ("unconnected", f, port)
    return None
