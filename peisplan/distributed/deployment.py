"""The deployment of a distributed run: the in-process one, with each instance running in its agent.

:class:`RemoteDeployment` keeps everything :class:`~peisplan.execute.deploy.Deployment` decides —
resources, which instances start and stop, channels, data-flow order, done/fail signals — and only
replaces the instance objects by :class:`RemoteInstance` handles and the step of the due instances
by ``run`` commands: the due instances in data-flow order, cut into runs of consecutive instances
of one device, one command each, in that order. That is the in-process order exactly, so a
producer's output reaches a consumer on another device within the same tick, as it does in-process.
"""

from __future__ import annotations

import itertools

from ..execute.deploy import Deployment
from ..execute.runtime import atom
from ..fabrics import keys
from ..lang.terms import term_str
from .agents import AgentGone
from .protocol import encode_instance


def lost_reason(device: str) -> str:
    """The reason a lost device's instances fail with (the in-process presence reason)."""
    return f"{device} left the ecology (its PEIS-init is gone)"


class RemoteInstance:
    """What the deployment holds of an instance that runs in its device's agent: its identity, the
    rate of its implementation, and its status as the agent last reported it."""

    def __init__(self, instance, ctx, rate: float, agents) -> None:
        self.instance = instance
        self.ctx = ctx
        self.rate = rate
        self.agents = agents
        self.device = atom(instance.robot)
        self.type = instance.type
        self.id = atom(instance.ident)
        self.name = term_str(instance.name)
        self.status = "idle"
        self.reason = ""
        self.settings: dict = {}  # what the world kind tells the instance: it goes with the start command

    def _command(self, op: str, **fields) -> bool:
        try:
            self.agents.call(self.device, op, tick=self.ctx.tick, **fields)
            return True
        except AgentGone:
            return False

    def start(self) -> None:
        if not self._command("start", instance=encode_instance(self.instance), settings=self.settings):
            self.status = "running"
            self.lost(lost_reason(self.device))

    def stop(self) -> None:
        if self.agents.alive(self.device):
            self._command("stop", name=self.name)
        if self.status == "running":
            self.status = "stopped"

    def fail(self, reason: str) -> None:
        if self.status != "running":
            return
        if not (self.agents.alive(self.device) and self._command("fail", name=self.name, reason=reason)):
            self.lost(reason)

    def lost(self, reason: str) -> None:
        """Its agent is gone: the configurator sets the fail tuple in its stead."""
        if self.status == "running":
            self.status, self.reason = "failed", reason
            self.ctx.fabric.publish(
                keys.status_key(self.device, self.type, self.id),
                {"t": self.ctx.time, "status": "failed", "reason": reason, "name": self.name},
            )


class RemoteDeployment(Deployment):
    """The running configuration, its instances in the agents of ``agents``."""

    def __init__(self, ctx, recorder, agents) -> None:
        super().__init__(ctx, recorder)
        self.agents = agents
        self._proxies: dict[str, RemoteInstance] = {}
        agents.on_status = self._statuses
        agents.on_lost = self._device_lost

    def create(self, cls, instance):
        proxy = RemoteInstance(instance, self.ctx, cls.rate, self.agents)
        self._proxies[proxy.name] = proxy
        return proxy

    def _statuses(self, statuses: dict) -> None:
        for name, (status, reason) in statuses.items():
            proxy = self._proxies.get(name)
            if proxy is not None:
                proxy.status, proxy.reason = status, reason

    def _presence_receiver(self, name: str):
        def receive(key, alive):
            if not alive:
                self.agents.lost(key.split("/")[1])

        return receive

    def _device_lost(self, device: str) -> None:
        """Every running instance of a lost device fails, in the order PEIS-init announced them."""
        carrier = self.ctx.world.spec["robots"].get(device) or self.ctx.world.spec["devices"].get(device, {})
        order = {fid: i for i, fid in enumerate(carrier.get("functionalities", {}))}
        mine = [run.functionality for run in self.running.values() if run.functionality.device == device]
        for proxy in sorted(mine, key=lambda p: (order.get(p.id, len(order)), p.name)):
            proxy.fail(lost_reason(device))

    def tick(self) -> None:
        """Run the due instances, producers first: one ``run`` command per run of one device's."""
        self.ctx.fabric.dispatch()
        self.agents.settle()
        tick = self.ctx.tick
        due = []
        for name in self._order:
            run = self.running.get(name)
            if run is not None and run.functionality.status == "running" and run.due(tick):
                due.append(name)
        for device, names in itertools.groupby(due, key=lambda n: self.running[n].functionality.device):
            try:
                self.agents.call(device, "run", tick=tick, names=list(names))
            except AgentGone:
                self._device_lost(device)
