"""The configurator's side of the device agents: commands, the lock-step relay, withdrawals and kills.

Every command is a call on ``kernel/<device>/cmd`` with the run's id (``run``): the agents take
the commands of the run that claimed them only. It carries, under ``deliver``, the samples of
other sessions the agent consumes and has not been given yet, in publication order; its reply
reports what the agent published meanwhile (``published``, its journal) and its instances'
statuses. The configurator hands the reply's samples to its own subscribers (done and fail
tuples, channel samples for the trace) and queues them for the agents whose channels consume
them, to go with their next command. Only one command is under way in the whole ecology at a
time, so each process sees the same data in the same order as in-process: that is the lock-step.

A device whose ``peis/<device>`` token (or one of its instance tokens) disappears is lost: all its
running instances fail (:meth:`Agents.settle` tells the deployment, at a point where it may act).
"""

from __future__ import annotations

import collections
import os
import signal
import socket
import time

from ..errors import InputError, PeisplanError
from ..fabrics.base import NoReply, RemoteError
from ..fabrics.keys import device_of
from .protocol import device_token, kernel_key

FLUSH = 256  # queued samples after which an agent is given them without waiting for its next run
READY_TIMEOUT = 60.0
GONE_TIMEOUT = 15.0  # s for a withdrawn or killed device's tokens to disappear (a frozen one: the lease)


class AgentGone(PeisplanError):
    """The agent of a device does not answer (killed, crashed, or unreachable)."""


class Agents:
    """The agents of ``devices`` as the configurator of the run ``run`` sees them; the
    ``channel_deployer`` of its fabric and the session's ``devices`` (``withdraw`` / ``kill``)."""

    def __init__(self, fabric, devices, *, run: str | None = None, log=None) -> None:
        self.fabric = fabric
        self.devices = list(devices)
        self.run = run
        self.log = log or (lambda message, level="info": None)
        self.hello: dict[str, dict] = {}
        self.pending: dict[str, list] = {d: [] for d in self.devices}
        self.consumers: dict[str, collections.Counter] = {}
        self.gone: set = set()
        self.withdrawn: set = set()
        self.claimed: list = []
        self.on_status = None  # callback(statuses) of the deployment
        self.on_lost = None  # callback(device) of the deployment
        self._lost: list = []
        fabric.channel_deployer = self
        self._watch = None

    # -- joining ------------------------------------------------------------------------------

    def wait_ready(self, timeout: float = READY_TIMEOUT, *, check=None) -> None:
        """Until every device's agent answers and its tokens are seen (their order does not matter);
        ``check()`` is called while waiting (it raises when an agent cannot come)."""
        deadline = time.monotonic() + timeout
        missing = set(self.devices)
        while missing:
            for device in sorted(missing):
                try:
                    self.hello[device] = self.fabric.call(
                        kernel_key(device), {"op": "hello", "run": self.run}, timeout=2.0
                    )
                    missing.discard(device)
                except NoReply:
                    pass
            if missing and time.monotonic() > deadline:
                raise PeisplanError(
                    f"no agent answers for {', '.join(sorted(missing))} after {timeout:g} s "
                    "(start `peisplan agent --device NAME` for each, or use --spawn)"
                )
            if missing:
                if check is not None:
                    check()
                time.sleep(0.05)
        self._watch = self.fabric.watch_presence("peis/*", self._device_presence)
        tokens = [device_token(d) for d in self.devices]
        if not self.fabric.until(
            lambda: all(t in self.fabric.mirror("peis/*") for t in tokens), max(1.0, deadline - time.monotonic())
        ):
            raise PeisplanError("the agents answer but their liveliness tokens are not seen")

    def claim(self, *, step: float, digest: str, owner: dict) -> None:
        """Take every agent for this run: back to no instances and no channels, at tick 0 with this
        step (an InputError if another run still uses one)."""
        for device in self.devices:
            try:
                self.call(device, "claim", step=step, digest=digest, owner=owner)
            except RemoteError as exc:
                if exc.kind in ("RunConflict", "InputError"):
                    raise InputError(exc.message) from None
                raise
            self.claimed.append(device)

    def release(self) -> None:
        """The run is over: every agent it claimed may serve another (as far as they answer)."""
        for device in self.claimed:
            if device not in self.gone:
                try:
                    self.call(device, "release")
                except (AgentGone, RemoteError):
                    pass
        self.claimed = []

    # -- commands -----------------------------------------------------------------------------

    def alive(self, device: str) -> bool:
        return device not in self.gone

    def call(self, device: str, op: str, **fields) -> dict:
        """Send a command (with the samples the agent is owed); AgentGone if it does not answer."""
        if device in self.gone:
            raise AgentGone(f"{device}'s agent is gone")
        request = {"op": op, **fields, "run": self.run, "deliver": self.pending[device]}
        self.pending[device] = []
        try:
            reply = self.fabric.call(kernel_key(device), request)
        except NoReply:
            self._lose(device)
            raise AgentGone(f"{device}'s agent does not answer") from None
        self._absorb(device, reply)
        return reply

    def _absorb(self, device: str, reply: dict) -> None:
        if reply.get("refused"):  # {op: count} since its last reply to the run
            refused = reply["refused"]
            self.log(
                f"{device}'s agent refused {sum(refused.values())} command(s) from outside the run: "
                + ", ".join(op if n == 1 else f"{op} x{n}" for op, n in refused.items()),
                level="warning",
            )
        if self.on_status is not None and reply.get("statuses"):
            self.on_status(reply["statuses"])
        src = self.hello[device]["src"]
        entries = [[src, key, seq] for key, seq in reply.get("published", ())]
        if not entries:
            return
        self.fabric.deliver(entries)
        for entry in entries:
            for target in self.consumers.get(entry[1], ()):
                if target != device:
                    self.pending[target].append(entry)
        for target in sorted(self.pending):
            if len(self.pending[target]) > FLUSH and target not in self.gone:
                self.call(target, "sync")

    # -- channels (the fabric's channel_deployer) ---------------------------------------------

    def connect(self, source: str, target: str) -> None:
        device = device_of(target)
        self.call(device, "connect", source=source, target=target)
        self.consumers.setdefault(source, collections.Counter())[device] += 1

    def disconnect(self, source: str, target: str) -> None:
        device = device_of(target)
        counter = self.consumers.get(source)
        if counter is not None:
            counter[device] -= 1
            if counter[device] <= 0:
                del counter[device]
        try:
            self.call(device, "disconnect", source=source, target=target)
        except AgentGone:
            pass

    # -- leaving the ecology --------------------------------------------------------------------

    def _tokens_of(self, device: str) -> list:
        return self.fabric.mirror(device_token(device)) + self.fabric.mirror(f"{device_token(device)}/**")

    def _device_presence(self, key: str, alive: bool) -> None:
        if not alive:
            self._lose(key.split("/")[1])

    def _lose(self, device: str) -> None:
        if device not in self.withdrawn:
            self.gone.add(device)
        if device not in self._lost:
            self._lost.append(device)

    def lost(self, device: str) -> None:
        """An instance token of ``device`` disappeared (the deployment's presence watch)."""
        self._lose(device)

    def settle(self) -> None:
        """Tell the deployment of the devices lost since the last time."""
        while self._lost:
            device = self._lost.pop(0)
            if self.on_lost is not None:
                self.on_lost(device)

    def withdraw(self, device: str) -> None:
        """The device leaves the ecology (remove-robot): its agent withdraws its tokens and queryable."""
        self.withdrawn.add(device)
        self.call(device, "withdraw")
        if not self.fabric.until(lambda: not self._tokens_of(device), GONE_TIMEOUT):
            raise PeisplanError(f"{device}'s tokens did not disappear within {GONE_TIMEOUT:g} s")
        self._lose(device)
        self.settle()

    def kill(self, device: str) -> float:
        """SIGKILL the device's agent process and wait until its liveliness tokens disappear; the
        detection latency in seconds."""
        info = self.hello[device]
        if info["host"] != socket.gethostname():
            raise PeisplanError(f"kill-agent: {device}'s agent runs on {info['host']}, not on this machine")
        self.gone.add(device)
        started = time.perf_counter()
        os.kill(info["pid"], signal.SIGKILL)
        if not self.fabric.until(lambda: not self._tokens_of(device), GONE_TIMEOUT):
            raise PeisplanError(f"{device}'s liveliness tokens did not disappear within {GONE_TIMEOUT:g} s")
        latency = time.perf_counter() - started
        self.log(
            f"killed {device}'s agent (pid {info['pid']}); its liveliness tokens disappeared after "
            f"{latency * 1000:.1f} ms",
            level="warning",
        )
        self._lose(device)
        self.settle()
        return latency
