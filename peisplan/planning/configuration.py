"""Configurations (Sections 3.4 and 4.3.4): functionality instances joined by channels."""
from __future__ import annotations

from dataclasses import dataclass, field

from ..lang.terms import term_str


@dataclass(frozen=True)
class Instance:
    """A ground functionality instance as the planner added it to a configuration."""

    label: str
    name: tuple                      # ground Id: (type, robot, id, params …)
    cost: float | int
    terminating: bool
    inputs: tuple                    # ground ports (desc, dom)
    outputs: tuple
    preconditions: tuple             # ground formula terms
    postconditions: tuple            # ground (key, value) effects
    resources: tuple                 # ground resource terms, one unit each

    @property
    def type(self) -> str:
        return self.name[0]

    @property
    def robot(self):
        return self.name[1]

    @property
    def ident(self):
        return self.name[2]


@dataclass(frozen=True)
class Channel:
    """Data from ``source``'s output to ``target``'s input of the same port."""

    source: str                      # label
    target: str                      # label
    port: tuple                      # (desc, dom)

    @property
    def desc(self):
        return self.port[0]

    @property
    def dom(self):
        return self.port[1]


@dataclass(frozen=True)
class Configuration:
    """An admissible configuration with the attributes of Figure 4.8.

    ``choices`` records the alternatives taken (method index, binding index)
    in expansion order; it fixes the order among configurations of equal cost.
    """

    functionalities: tuple           # Instance, in the order they were added
    channels: tuple                  # Channel, sorted by (source, target, port text)
    cost: float | int
    robot_cost: float | int = 10
    channel_cost: float | int = 1
    goals: tuple = ()
    choices: tuple = field(default=(), compare=False)
    extra_preconditions: tuple = ()  # carried from an action (Chapter 5)
    extra_postconditions: tuple = ()

    @property
    def robots(self) -> list:
        seen = []
        for f in self.functionalities:
            if f.robot not in seen:
                seen.append(f.robot)
        return sorted(seen, key=term_str)

    @property
    def terminating(self) -> list:
        return [f for f in self.functionalities if f.terminating]

    def by_label(self) -> dict:
        return {f.label: f for f in self.functionalities}

    @property
    def preconditions(self) -> list:
        out = list(self.extra_preconditions)
        for f in self.functionalities:
            for p in f.preconditions:
                if p not in out:
                    out.append(p)
        return out

    @property
    def postconditions(self) -> list:
        out = list(self.extra_postconditions)
        for f in self.functionalities:
            for p in f.postconditions:
                if p not in out:
                    out.append(p)
        return out

    @property
    def resources(self) -> list:
        """``(resource, units)`` in first-use order."""
        return list(resource_units(self.functionalities).items())

    def signature(self) -> tuple:
        """Identity up to labels: which instances, and which channels between them."""
        name = {f.label: f.name for f in self.functionalities}
        return (frozenset((f.name, f.postconditions) for f in self.functionalities),
                frozenset((name[c.source], c.port, name[c.target]) for c in self.channels))


def configuration_cost(functionalities, channels, robot_cost=10, channel_cost=1):
    """Equation 3.2: robots, channels and the functionalities' own costs."""
    robots = {f.robot for f in functionalities}
    return robot_cost * len(robots) + channel_cost * len(channels) + sum(f.cost for f in functionalities)


def relabel_instance(f: Instance, label: str) -> Instance:
    """``f`` under another label (itself if the label is the same)."""
    if f.label == label:
        return f
    return Instance(label=label, name=f.name, cost=f.cost, terminating=f.terminating, inputs=f.inputs,
                    outputs=f.outputs, preconditions=f.preconditions, postconditions=f.postconditions,
                    resources=f.resources)


def resource_units(functionalities) -> dict:
    """Resource -> the units the functionalities take of it (one each), in first-use order."""
    units: dict = {}
    for f in functionalities:
        for r in f.resources:
            units[r] = units.get(r, 0) + 1
    return units


def information_problem(functionalities, channels):
    """The first violation of information admissibility (Section 4.3.4), or None.

    ``channels`` are ``(source label, port, target label)`` triples. The answer says what is wrong,
    for the caller's message: ``("dangling", channel)`` — an end is no member;
    ``("port", channel)`` — the source does not produce the port or the target does not consume it;
    ``("unconnected", functionality, port)`` — an input no channel feeds.
    """
    members = {f.label: f for f in functionalities}
    fed = set()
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
