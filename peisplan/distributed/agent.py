"""The device agent: one device's PEIS-kernel, running its functionality instances in this process.

It announces its device with a liveliness token at ``peis/<device>`` and every instance as PEIS-init
does in-process (a token at ``peis/<device>/<type>/<id>``, a queryable answering ``…/info``), and
obeys the commands on ``kernel/<device>/cmd`` (:data:`~peisplan.distributed.protocol.COMMANDS`):

* ``claim``: a run takes the agent (back to no instances and no channels, at tick 0), ``release``;
* ``start`` an instance (its ground description travels with the command), ``stop`` or ``fail`` it;
* ``connect`` / ``disconnect`` a channel: an input key of one of its instances to a source key;
* ``run`` the instances named, in that order, at a tick of the world's clock;
* ``withdraw`` from the ecology (its tokens and queryable go), ``hello``, ``sync``, ``exit``.

Only ``hello`` and ``claim`` are taken from anyone; every other command must carry the id of the
run that claimed the agent (:class:`~peisplan.distributed.ownership.Ownership`). A command from
outside the run is refused, and the run's configurator hears of it with its next reply (``refused``).

Every command first takes the samples of other sessions it carries under ``deliver`` (the
lock-step: the agent sees what it would see in-process), and waits for the world's clock to reach
the command's tick; the reply reports what the agent published meanwhile (its journal) and the
status of each instance. Outputs stream on ``peis/<device>/<type>/<id>/out/<port>``, done and fail
tuples on ``…/status``; sensors and actuators are calls to the world server, with the run's id.
"""

from __future__ import annotations

import collections
import os
import socket

from ..errors import InputError, PeisplanError
from ..execute.peisinit import PeisInit
from ..execute.runtime import Context
from ..lang.terms import term_str
from .ownership import Ownership
from .protocol import COMMANDS, OPEN, WORLD_CLOCK, decode_instance, device_token, kernel_key, spec_digest
from .worldclient import RemoteWorld

CLOCK_WAIT = 0.05  # s a command waits for the world's clock to show its tick before asking the world


class LockStepError(RuntimeError):
    """A command came for a tick the world's clock does not show."""


class _Carriers:
    """The spec's robots and devices, for announcing them before the world server is asked anything."""

    def __init__(self, spec: dict) -> None:
        self.spec = spec

    def carrier(self, name: str) -> dict:
        return self.spec["robots"].get(name) or self.spec["devices"][name]


class Agent:
    """The kernel of ``device`` on ``fabric`` (a :class:`~peisplan.fabrics.base.NetworkFabric` that hosts
    it and keeps a journal)."""

    def __init__(self, execution, device: str, fabric) -> None:
        self.spec = execution.world  # validated by its world kind
        self.kind = execution.kind
        if device not in self.spec["robots"] and device not in self.spec["devices"]:
            raise InputError(f"the scenario's world has no robot or device named {device!r}")
        self.device = device
        self.fabric = fabric
        self.digest = spec_digest(self.spec)
        self.world = RemoteWorld(fabric, self.spec)
        self.ctx = Context(self.world, fabric, step=execution.step)
        self.clock = 0
        self.instances: dict = {}
        self.running = True
        self.ownership = Ownership(fabric, f"{device}'s agent")
        self.refused = collections.Counter()  # op -> commands from outside the run, for its configurator
        self._announced = None
        self._clock = None
        self.announce()
        fabric.serve(kernel_key(device), self.command)

    # -- presence ---------------------------------------------------------------------------

    def announce(self) -> None:
        """Join the ecology: the device token, then PEIS-init's instance tokens and queryable."""
        if self._announced is None:
            token = self.fabric.declare_token(device_token(self.device))
            self._announced = (token, PeisInit(_Carriers(self.spec), self.fabric, devices=[self.device]))

    def withdraw(self) -> None:
        if self._announced is not None:
            token, peisinit = self._announced
            peisinit.withdraw(self.device)
            self.fabric.undeclare(token)
            self._announced = None

    # -- commands ---------------------------------------------------------------------------

    def _on_clock(self, _key, value) -> None:
        if isinstance(value, dict) and value.get("run") == self.ownership.run:
            self.clock = value["tick"]

    def _listen_to_clock(self) -> None:
        """Hear the world's ticks while instances run here (an idle agent is not woken every step)."""
        if self.instances and self._clock is None:
            self._clock = self.fabric.listen(WORLD_CLOCK, self._on_clock)
        elif not self.instances and self._clock is not None:
            self.fabric.undeclare(self._clock)
            self._clock = None

    def _at(self, tick: int) -> None:
        """Wait for the world's clock to show ``tick``: the agents step on the world server's ticks."""
        if self.clock != tick and not (
            self._clock is not None and self.fabric.until(lambda: self.clock == tick, CLOCK_WAIT)
        ):
            self.clock = self.world.info()["tick"]  # not listening, or the tick still on its way
        if self.clock != tick:
            raise LockStepError(f"{self.device}: a command for tick {tick} but the world's clock shows {self.clock}")
        self.ctx.tick = tick

    def command(self, request: dict) -> dict:
        op = request.get("op") if isinstance(request, dict) else None
        if op not in COMMANDS:
            raise ValueError(f"unknown command {op!r} (known: {', '.join(COMMANDS)})")
        if op not in OPEN and not self.ownership.admits(request):
            self.refused[op] += 1
            raise PeisplanError(f"refused: {op} is not a command of the run {self.device}'s agent serves")
        self.fabric.deliver(request.get("deliver", ()))
        if "tick" in request:
            self._at(request["tick"])
        result = getattr(self, "_" + op)(request) or {}
        self._listen_to_clock()
        result["published"] = self.fabric.journal()
        result["statuses"] = {name: [f.status, f.reason] for name, f in self.instances.items()}
        if self.refused and self.ownership.admits(request):
            result["refused"], self.refused = dict(sorted(self.refused.items())), collections.Counter()
        return result

    def _hello(self, _request) -> dict:
        return {
            "device": self.device,
            "pid": os.getpid(),
            "host": socket.gethostname(),
            "src": self.fabric.src,
            "digest": self.digest,
            "busy": self.ownership.run is not None,
        }

    def _claim(self, request) -> None:
        """A run takes this agent: nothing running, no channels, tick 0 with the run's step."""
        if request["digest"] != self.digest:
            raise InputError(
                f"{self.device}'s agent runs another world than the configurator's (give both the same scenario file)"
            )
        self.ownership.claim(request)
        self.refused.clear()
        self._clear()
        self.world.run = self.ownership.run
        self.ctx = Context(self.world, self.fabric, step=request["step"])
        self.clock = 0
        self.announce()

    def _release(self, request) -> None:
        self._clear()
        self.ownership.release(request)

    def _clear(self) -> None:
        for name in list(self.instances):
            self.instances.pop(name).stop()
        for source, target in self.fabric.channels():
            self.fabric.undeploy_channel(source, target)

    def _start(self, request) -> None:
        instance = decode_instance(request["instance"])
        name = term_str(instance.name)
        if name in self.instances:
            self.instances.pop(name).stop()
        functionality = self.kind.implementation(self.spec, instance.type)(instance, self.ctx)
        functionality.settings = request.get("settings", {})
        self.instances[name] = functionality
        functionality.start()

    def _stop(self, request) -> None:
        functionality = self.instances.pop(request["name"], None)
        if functionality is not None:
            functionality.stop()

    def _fail(self, request) -> None:
        functionality = self.instances.get(request["name"])
        if functionality is not None:
            functionality.fail(request["reason"])

    def _connect(self, request) -> None:
        self.fabric.deploy_channel(request["source"], request["target"])

    def _disconnect(self, request) -> None:
        self.fabric.undeploy_channel(request["source"], request["target"])

    def _run(self, request) -> None:
        for name in request["names"]:
            functionality = self.instances.get(name)
            if functionality is not None:
                functionality.tick()

    def _sync(self, _request) -> None:
        """Only take the samples delivered (a long queue of them, between two runs)."""

    def _withdraw(self, _request) -> None:
        self.withdraw()

    def _exit(self, _request) -> None:
        self.running = False

    def serve_forever(self, *, parent: int | None = None) -> None:
        """Answer commands until ``exit`` (or until the process ``parent`` is gone)."""
        while self.running and (parent is None or os.getppid() == parent):
            self.fabric.dispatch(0.2)
