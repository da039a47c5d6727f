"""What the executor needs from a world: a world kind (:class:`WorldKind`) and a running world
(:class:`LiveWorld`).

A scenario's ``[world] kind`` names the kind; the registry (:mod:`peisplan.worlds`) finds it. The
kind reads the rest of the ``[world]`` table into a *spec* — JSON data, computed the same way by
every process of a distributed run from the same scenario file — and answers what the top-level
process asks of a world:

* **state acquisition** — :meth:`LiveWorld.facts` (what the world shows) and the devices whose
  PEIS-init announces their functionality instances: ``spec["robots"]`` and ``spec["devices"]``,
  each ``NAME -> {"functionalities": {ID: {"type", "cost", "active", "units", "free"}}, …}``;
  :meth:`WorldKind.fact_key` orders the acquired facts (the order decides ties among equal-cost
  configurations);
* **the clock** — :meth:`LiveWorld.step` advances it by whole steps; a kind with
  :attr:`~WorldKind.discrete_event` lets the session jump to the next tick at which something is
  due instead of stepping every tick;
* **functionality runtime** — :meth:`WorldKind.implementation` says which class runs a type there,
  :meth:`WorldKind.settings` what a deployed instance is told besides its ground description (JSON:
  it travels to a device agent); implementations run against the world through its client
  (:mod:`peisplan.execute.worldclient`), which may call the :attr:`LiveWorld.methods`;
* **events** — :attr:`WorldKind.events` are the scenario event kinds that change this world (the
  executor's own, ``fail``, ``goal``, ``task`` and ``kill-agent``, run in every world), and
  :meth:`WorldKind.check_event` refuses names the world does not have.

Nothing here imports a simulator: a kind's module imports what it needs.
"""

from __future__ import annotations

import abc
import importlib
import random
from typing import Any

from ..errors import InputError, PeisplanError
from ..lang.terms import term_str

COMMON_EVENTS = frozenset({"fail", "goal", "task", "kill-agent"})  # the executor's: every world runs them


class WorldConfigError(PeisplanError):
    """A ``[world]`` table a kind refuses: the message and the dotted key path it is about
    (``world.functionalities.drive.rate``), which the scenario loader turns into a line."""

    def __init__(self, message: str, key_path: str) -> None:
        super().__init__(f"{key_path}: {message}")
        self.key_path = key_path


class LiveWorld(abc.ABC):
    """A running world: in the configurator's process, or in a world server of a distributed run
    (whose clients call the same methods by name over the fabric)."""

    spec: dict
    methods: tuple = ()  # the queries and commands a client may call by name (plain data in and out)

    @property
    @abc.abstractmethod
    def time(self) -> float:
        """Simulated seconds since the start."""

    @abc.abstractmethod
    def step(self, n: int = 1) -> None:
        """Advance the world by ``n`` steps of the run's step size."""

    @abc.abstractmethod
    def facts(self) -> list:
        """What state acquisition reads from the world, as fact texts (the functionality instances
        are not among them: the devices announce those on the fabric)."""

    @abc.abstractmethod
    def robots(self) -> list:
        """The robots in the world now (a removed one is gone)."""

    def carrier(self, name: str) -> dict:
        """The spec of a robot or device (its ``functionalities``: what its PEIS-init announces)."""
        return self.spec["robots"].get(name) or self.spec["devices"][name]

    def sense(self, sensor: str, carrier: str) -> dict:
        """A sensor reading; a world without sensors refuses."""
        from ..sim.errors import WorldError

        raise WorldError(f"the {self.spec.get('kind', 'world')} world has no sensors (asked for {sensor} of {carrier})")

    def departures(self) -> list:
        """``(robot, reason)`` of the robots that left by themselves since the last call (asked after
        every step when the kind says :attr:`~WorldKind.robots_leave`)."""
        return []

    def close(self) -> None:  # noqa: B027  (optional: a world may hold nothing to release)
        """Release what the world holds."""


class WorldKind(abc.ABC):
    """One kind of world as the registry knows it (a module of :mod:`peisplan.worlds`, or an entry
    point of the group ``peisplan.worlds``, defines ``WORLD``, an instance)."""

    name: str = ""  # the value of [world] kind
    summary: str = ""  # one line
    events: frozenset = frozenset()  # scenario event kinds it runs besides COMMON_EVENTS
    geometry: bool = False  # it has bodies: traces get robot poses (/tf) and scene snapshots (/scene)
    discrete_event: bool = False  # the session may jump the clock to the next tick at which something is due
    records_facts: bool = False  # the world keeps finished actions' results and set/unset changes itself
    requires: tuple = ()  # modules it imports when used (an optional dependency)
    extra: str = ""  # how to install them
    fabrics: tuple | None = None  # the fabrics it runs on (None: any); such a kind is opened with fabric=
    robots_leave: bool = False  # robots may leave by themselves (their middleware goes silent): departures()

    @abc.abstractmethod
    def load(self, table: dict, scenario) -> dict:
        """The validated spec of a ``[world]`` table (without ``kind``) for a scenario
        (:class:`peisplan.lang.scenario.Scenario`); :class:`WorldConfigError` on bad input."""

    @abc.abstractmethod
    def open(self, spec: dict, *, step: float, seed: int) -> LiveWorld:
        """The running world of a spec, at time 0 (a kind that names its :attr:`fabrics` is also given
        ``fabric=``, the run's open fabric: its world talks over it)."""

    def check_event(self, event, spec: dict, scenario) -> tuple | None:
        """``(key, message)`` when a scenario event names something this world lacks, else None."""
        return None

    def implementation(self, spec: dict, ftype: str) -> type | None:
        """The class that runs functionality type ``ftype`` here (None: none can): by default the
        registered implementation (built-in or plug-in) if it runs in this kind of world."""
        from ..execute.implementations import registry

        cls = registry().get(ftype)
        return cls if cls is not None and runs_in(cls, self.name) else None

    def settings(self, spec: dict, instance, *, actions: tuple, durations: dict, seed: int, tick: int) -> dict:
        """What a new instance is told besides its ground description (JSON data): nothing by
        default. ``actions`` are the keys of the actions it serves, ``durations`` the actions'
        ``:duration`` by key (None when they give none), ``tick`` the tick it starts at."""
        return {}

    def fact_key(self, spec: dict):
        """The sort key of acquired fact texts (by default their text)."""
        return str

    def observes(self, predicate: str) -> bool:
        """Whether the world reports facts of ``predicate`` itself (else the session believes what
        finished actions achieved, unless :attr:`records_facts`)."""
        return self.records_facts

    def require(self, what: str) -> None:
        """Import what the kind needs, or an InputError (exit status 2) saying what to install."""
        for module in self.requires:
            try:
                importlib.import_module(module)
            except ImportError:
                raise InputError(f"{what} needs the optional extra: {self.extra or module}") from None

    def __repr__(self) -> str:
        return f"<world kind {self.name}>"


def random_failure(seed: int, instance, tick: int, rate: float) -> dict:
    """The settings of an instance that fails at random at ``rate`` failures per second of running:
    ``fail_rate`` and, for a positive rate, ``fail_after``, the seconds after its start at which it
    fails (exponential). The draw depends on the run's seed, the ground instance and the tick it
    starts at only, so every process of a run and every run with that seed draw the same."""
    out: dict = {"fail_rate": float(rate)}
    if rate > 0:
        out["fail_after"] = random.Random(f"{seed}:{term_str(instance.name)}:{tick}").expovariate(rate)
    return out


def runs_in(cls: Any, kind: str) -> bool:
    """Whether an implementation class runs in worlds of ``kind``: its ``worlds`` (None: any)."""
    worlds = getattr(cls, "worlds", None)
    return worlds is None or kind in worlds
