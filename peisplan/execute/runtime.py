"""The functionality runtime: what a deployed functionality instance is while it runs.

A configuration names ground functionality instances (:class:`peisplan.planning.configuration.Instance`);
deploying one creates an object of the class registered for its type. The object reads its
input channels from the fabric, writes its outputs there at its own rate, and signals ``done``
(a terminating functionality that reached its goal) or ``failed`` on its status key, as the
PEIS functionalities post done and fail tuples (Section 7.2.1). An input that stops arriving for
``timeout`` seconds is a failure of the consumer, so broken producers are noticed even when
they cannot say so themselves (the first value may take longer: ``first_timeout``). An instance
whose world gives it a ``fail_rate`` (:func:`peisplan.worlds.base.random_failure`) fails by itself
``fail_after`` seconds after its start, whatever its implementation, with a reason that says
``random failure``.

``@implements("laser")`` registers an implementation; :mod:`peisplan.execute.implementations` says
which types can run (the built-ins of :mod:`peisplan.execute.functionalities` and the plug-ins).
"""

from __future__ import annotations

from typing import Any

from ..fabrics import keys
from ..lang.terms import term_str
from ..sim.errors import WorldError
from .worldclient import world_client

REGISTRY: dict[str, type] = {}  # type name -> implementation, as registered so far (see implementations.registry)
RANDOM_FAILURE = "random failure"  # in the reason of every failure drawn from a fail_rate
EPS = 1e-9


def implements(*types: str):
    """Class decorator: register an implementation (a :class:`Functionality` subclass) for the
    functionality types given."""

    def register(cls):
        if not (isinstance(cls, type) and issubclass(cls, Functionality)):
            raise TypeError(f"@implements{types!r} decorates {cls!r}, which is not a Functionality subclass")
        for t in types:
            if t in REGISTRY:
                raise ValueError(f"functionality type {t!r} is implemented twice")
            REGISTRY[t] = cls
        return cls

    return register


def atom(value) -> str:
    """A term parameter as plain text (symbols, numbers)."""
    return value if isinstance(value, str) else term_str(value)


class Context:
    """What a running functionality may use: the world it senses and acts on (a
    :class:`~peisplan.execute.worldclient.WorldClient`; a simulator given here is wrapped in a direct
    one), the fabric, the clock."""

    def __init__(self, world, fabric, *, step: float) -> None:
        self.world = world_client(world)
        self.fabric = fabric
        self.step = step
        self.tick = 0
        self.cache: dict[str, Any] = {}

    @property
    def time(self) -> float:
        return round(self.tick * self.step, 9)


class Functionality:
    """A running functionality instance. Subclasses implement :meth:`step` (and maybe
    :meth:`on_start` / :meth:`on_stop`); they read inputs with :meth:`get` and write outputs with
    :meth:`put`, then call :meth:`done` or :meth:`fail`."""

    rate = 5.0  # Hz at which step() runs
    timeout = 2.0  # seconds an input may stay silent before this instance fails
    first_timeout = 10.0  # seconds the first value of an input may take (producers may need to find things)
    worlds: tuple | None = None  # the world kinds it runs in (peisplan.worlds); None: any

    def __init__(self, instance, ctx: Context) -> None:
        self.instance = instance
        self.ctx = ctx
        self.device = atom(instance.robot)
        self.type = instance.type
        self.id = atom(instance.ident)
        self.params = tuple(atom(p) for p in instance.name[3:])
        self.name = term_str(instance.name)
        self.inputs = tuple(dict.fromkeys(instance.inputs))
        self.outputs = tuple(dict.fromkeys(instance.outputs))
        self.status = "idle"
        self.reason = ""
        self.started_at = 0.0
        self.settings: dict = {}  # what the world kind tells this instance (WorldKind.settings), JSON data
        self._values: dict = {}
        self._received: dict = {}
        self._handles: list = []

    @classmethod
    def alarms(cls, instance, settings: dict) -> tuple:
        """Seconds after its start at which an instance must step besides its ``rate`` (a
        discrete-event implementation's own events): by default when it fails at random, if it does."""
        fail_after = settings.get("fail_after")
        return () if fail_after is None else (fail_after,)

    # -- life cycle (called by the deployment) -------------------------------------------

    def start(self) -> None:
        self.started_at = self.ctx.time
        for port in self.inputs:
            self._handles.append(
                self.ctx.fabric.subscribe(keys.in_key(self.device, self.type, self.id, port), self._receiver(port))
            )
        self.status = "running"
        self._announce()
        self.on_start()

    def _receiver(self, port):
        def receive(_key, message):
            self._values[port] = message["value"]
            self._received[port] = message["t"]

        return receive

    def stop(self) -> None:
        for handle in self._handles:
            self.ctx.fabric.undeclare(handle)
        self._handles.clear()
        if self.status == "running":
            self.on_stop()
            self.status = "stopped"

    def tick(self) -> None:
        """One due step: check that every input keeps arriving, then :meth:`step`."""
        if self.status != "running":
            return
        now = self.ctx.time
        fail_after = self.settings.get("fail_after")
        if fail_after is not None and now - self.started_at >= fail_after - EPS:
            self.fail(
                f"failed by itself after {fail_after:.2f} s: {RANDOM_FAILURE} "
                f"(fail_rate {self.settings.get('fail_rate', 0):g}/s)"
            )
            return
        for port in self.inputs:
            if port in self._received:
                silent, limit, what = now - self._received[port], self.timeout, "stopped arriving"
            else:
                silent, limit, what = now - self.started_at, self.first_timeout, "never arrived"
            if silent > limit + 1e-9:
                self.fail(f"input {term_str(port[0])} {what} ({limit:g} s)")
                return
        try:
            self.step()
        except WorldError as exc:  # the world refused: a device gone, an object out of reach
            self.fail(str(exc))

    def on_start(self) -> None:
        """Set-up when deployed (inputs are connected, nothing has arrived yet)."""

    def step(self) -> None:
        raise NotImplementedError

    def on_stop(self) -> None:
        """Clean-up when undeployed while running (e.g. stop the wheels)."""

    # -- helpers for implementations -------------------------------------------------------

    @property
    def now(self) -> float:
        return self.ctx.time

    @property
    def world(self):
        return self.ctx.world

    def port_in(self, head: str, *args) -> tuple | None:
        """The input port whose descriptor is ``(head args…)``: with args, exactly that many, ``None``
        matching anything; without, the first with that head."""
        return _find(self.inputs, head, args)

    def port_out(self, head: str, *args) -> tuple | None:
        return _find(self.outputs, head, args)

    def get(self, port):
        """The latest value on an input port (``None`` until one arrived)."""
        return None if port is None else self._values.get(port)

    def put(self, port, value) -> None:
        """Publish a value on an output port (and so on every channel deployed from it)."""
        if port is None:
            return
        self.ctx.fabric.publish(keys.out_key(self.device, self.type, self.id, port), {"t": self.now, "value": value})

    def put_all(self, head: str, value) -> None:
        """Publish the same value on every output port with this descriptor head."""
        for port in self.outputs:
            if _desc(port)[0] == head:
                self.put(port, value)

    def done(self, note: str = "") -> None:
        if self.status == "running":
            self.status, self.reason = "done", note
            self.on_stop()
            self._announce()

    def fail(self, reason: str) -> None:
        if self.status == "running":
            self.status, self.reason = "failed", reason
            self.on_stop()
            self._announce()

    def _announce(self) -> None:
        self.ctx.fabric.publish(
            keys.status_key(self.device, self.type, self.id),
            {"t": self.now, "status": self.status, "reason": self.reason, "name": self.name},
        )

    def postcondition_value(self, predicate: str):
        """The value this instance's postconditions give a ``predicate`` variable (or None)."""
        for key, value in self.instance.postconditions:
            if key[0] == predicate:
                return atom(value)
        return None


def _desc(port) -> tuple:
    desc = port[0]
    return desc if isinstance(desc, tuple) else (desc,)


def _find(ports, head, args):
    for port in ports:
        desc = _desc(port)
        if desc[0] != head or (args and len(desc) - 1 != len(args)):
            continue
        if all(a is None or atom(d) == a for a, d in zip(args, desc[1:])):
            return port
    return None
