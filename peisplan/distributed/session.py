"""The session of a distributed run: the world, the devices and the deployment behind a network fabric.

The top-level process and the simulation loop are the in-process ones
(:class:`~peisplan.execute.session.Session`); here the fabric is a
:class:`~peisplan.fabrics.base.NetworkFabric`, the world is a :class:`RemoteWorld` of the world
server, the devices are the :class:`Agents`, and the deployment runs instances in the agents. On
opening, the session holds its run's liveliness token, waits for the world server and every
device's agent, then claims them all for its run — which resets them to tick 0 with its step and
seed, so that a run starts from the same world as in-process — and releases them when it closes.
External changes the world server reports are written to the trace as ``external-change`` events.
"""

from __future__ import annotations

import os
import socket
import time
from dataclasses import dataclass, field

from ..errors import PeisplanError
from ..execute.session import Session
from ..fabrics.base import DEFAULT_LEASE_MS, NoReply, RemoteError
from ..trace.errors import TraceError
from .agents import READY_TIMEOUT, Agents
from .deployment import RemoteDeployment
from .protocol import configurator_token, new_run_id, spec_digest
from .worldclient import RemoteWorld, WorldGone


@dataclass(frozen=True)
class Network:
    """Where the configurator's session listens and what it connects to."""

    listen: str | None = None
    connect: tuple = field(default_factory=tuple)
    lease_ms: int = DEFAULT_LEASE_MS
    ready_timeout: float = READY_TIMEOUT
    check: object = None  # called while waiting for the others: raises if one cannot come
    config: str | None = None  # the fabric's configuration file (--zenoh-config)


def devices_of(spec: dict) -> list:
    """The robots and devices of a world that have functionalities: one agent each (the others have
    nothing to announce)."""
    return [
        name for kind in ("robots", "devices") for name in sorted(spec[kind]) if spec[kind][name]["functionalities"]
    ]


class DistributedSession(Session):
    """A :class:`Session` whose world, devices and functionalities live in other processes, reached
    through the network fabric ``fabric`` (a :class:`~peisplan.fabrics.base.FabricSpec` or its name),
    for the run ``run_id`` (a fresh one unless given); ``allow_external``: the world server applies
    changes from outside the run (it must allow them too)."""

    def __init__(
        self,
        execution,
        *,
        fabric,
        network: Network,
        writer=None,
        progress=None,
        run_id: str | None = None,
        allow_external: bool = False,
    ) -> None:
        self.network = network
        self.run_id = run_id or new_run_id()
        self.allow_external = allow_external
        self.spec = execution.world  # validated by its world kind
        try:
            super().__init__(execution, writer=writer, progress=progress, fabric=fabric)
        except BaseException:
            if "fabric" in self.__dict__:
                try:
                    self._release()
                finally:
                    self.fabric.close()
            raise

    def open_fabric(self):
        net = self.network
        extra = {"config": net.config} if net.config else {}
        fabric = self.fabric_spec.open(listen=net.listen, connect=net.connect, lease_ms=net.lease_ms, **extra)
        self._token = fabric.declare_token(configurator_token(self.run_id))
        self.agents = Agents(fabric, devices_of(self.spec), run=self.run_id, log=self._log)
        return fabric

    def _log(self, message: str, level: str = "info") -> None:
        if "recorder" in self.__dict__:
            self.recorder.log(self.time, message, level=level)

    def _external(self, records: list) -> None:
        """World calls from outside the run, as the world server reports them: events of the trace."""
        if "recorder" not in self.__dict__:  # none can come before the session is complete
            return
        for r in records:
            self.recorder.event(
                r["t"],
                "external-change",
                method=r["method"],
                args=r["args"],
                kwargs=r["kwargs"],
                applied=r["applied"],
                reason=r["reason"],
            )
            self.recorder.log(
                r["t"],
                f"external change {r['method']} {r['args']}: "
                f"{'applied' if r['applied'] else 'refused: ' + r['reason']}",
                level="warning",
            )

    def open_world(self):
        world = RemoteWorld(self.fabric, self.spec, run=self.run_id, on_external=self._external)
        deadline = time.monotonic() + self.network.ready_timeout
        while True:
            try:
                world.info(timeout=2.0)
                break
            except WorldGone:
                if self.network.check is not None:
                    self.network.check()
                if time.monotonic() > deadline:
                    raise PeisplanError(
                        f"no world server answers after {self.network.ready_timeout:g} s "
                        "(start `peisplan world-server`, or use --spawn)"
                    ) from None
                time.sleep(0.05)
        self.agents.wait_ready(max(1.0, deadline - time.monotonic()), check=self.network.check)
        digest = spec_digest(self.spec)
        owner = {"pid": os.getpid(), "host": socket.gethostname()}
        world.claim(
            step=self.execution.step,
            seed=self.execution.seed,
            digest=digest,
            owner=owner,
            allow_external=self.allow_external,
        )
        self._claimed = world
        self.agents.claim(step=self.execution.step, digest=digest, owner=owner)
        return world

    def close(self) -> None:
        """Undeploy what still runs (as far as the agents answer), release the world server and the
        agents for the next run, and leave the network."""
        try:
            self.deployment.clear()
        except (PeisplanError, TraceError):  # an agent gone, or the trace closed by a signal
            pass
        finally:
            try:
                self._release()
            finally:
                self.fabric.close()

    def _release(self) -> None:
        try:
            self.agents.release()
            world = self.__dict__.get("_claimed")
            if world is not None:
                world.release()
        except (PeisplanError, NoReply, RemoteError, TraceError):  # gone already, or the trace closed
            pass

    def open_deployment(self):
        return RemoteDeployment(self.ctx, self.recorder, self.agents)

    def open_devices(self):
        return self.agents
