"""The session of a distributed run: the world, the devices and the deployment behind a network fabric.

The top-level process and the simulation loop are the in-process ones
(:class:`~peisplan.execute.session.Session`); here the fabric is a
:class:`~peisplan.fabrics.base.NetworkFabric`, the world is a :class:`RemoteWorld` of the world
server, the devices are the :class:`Agents`, and the deployment runs instances in the agents. On
opening, the session waits for the world server and every device's agent, then resets them all
to tick 0 with its step and seed, so that a run starts from the same world as in-process.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from ..errors import PeisplanError
from ..execute.session import Session
from ..fabrics.base import DEFAULT_LEASE_MS
from ..trace.errors import TraceError
from .agents import READY_TIMEOUT, Agents
from .deployment import RemoteDeployment
from .protocol import spec_digest
from .worldclient import RemoteWorld, WorldGone


@dataclass(frozen=True)
class Network:
    """Where the configurator's session listens and what it connects to."""

    listen: str | None = None
    connect: tuple = field(default_factory=tuple)
    lease_ms: int = DEFAULT_LEASE_MS
    ready_timeout: float = READY_TIMEOUT
    check: object = None          # called while waiting for the others: raises if one cannot come


def devices_of(spec: dict) -> list:
    """The robots and devices of a world that have functionalities: one agent each (the others have
    nothing to announce)."""
    return [name for kind in ("robots", "devices") for name in sorted(spec[kind])
            if spec[kind][name]["functionalities"]]


class DistributedSession(Session):
    """A :class:`Session` whose world, devices and functionalities live in other processes, reached
    through the network fabric ``fabric`` (a :class:`~peisplan.fabrics.base.FabricSpec` or its name)."""

    def __init__(self, execution, *, fabric, network: Network, writer=None, progress=None) -> None:
        self.network = network
        self.spec = execution.world            # validated by its world kind
        try:
            super().__init__(execution, writer=writer, progress=progress, fabric=fabric)
        except BaseException:
            if "fabric" in self.__dict__:
                self.fabric.close()
            raise

    def open_fabric(self):
        net = self.network
        fabric = self.fabric_spec.open(listen=net.listen, connect=net.connect, lease_ms=net.lease_ms)
        self.agents = Agents(fabric, devices_of(self.spec), log=self._log)
        return fabric

    def _log(self, message: str, level: str = "info") -> None:
        self.recorder.log(self.time, message, level=level)

    def open_world(self):
        world = RemoteWorld(self.fabric, self.spec)
        deadline = time.monotonic() + self.network.ready_timeout
        while True:
            try:
                world.info(timeout=2.0)
                break
            except WorldGone:
                if self.network.check is not None:
                    self.network.check()
                if time.monotonic() > deadline:
                    raise PeisplanError(f"no world server answers after {self.network.ready_timeout:g} s "
                                        "(start `peisplan world-server`, or use --spawn)") from None
                time.sleep(0.05)
        self.agents.wait_ready(max(1.0, deadline - time.monotonic()), check=self.network.check)
        digest = spec_digest(self.spec)
        self.agents.reset(step=self.execution.step, digest=digest)
        world.reset(step=self.execution.step, seed=self.execution.seed, digest=digest)
        return world

    def close(self) -> None:
        """Undeploy what still runs (as far as the agents answer) and leave the network."""
        try:
            self.deployment.clear()
        except (PeisplanError, TraceError):     # an agent gone, or the trace closed by a signal
            pass
        finally:
            self.fabric.close()

    def open_deployment(self):
        return RemoteDeployment(self.ctx, self.recorder, self.agents)

    def open_devices(self):
        return self.agents
