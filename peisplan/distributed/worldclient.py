"""The world client over the fabric: every query, command and sensor reading is a call on ``world/call``.

The spec is computed locally from the scenario (it never changes while a run goes on), so that a
functionality reading the map gets the very objects the direct client would give; the world
server's refusals come back as :class:`~peisplan.sim.WorldError`, as in-process.
"""

from __future__ import annotations

from ..errors import PeisplanError
from ..execute.worldclient import WorldClient
from ..fabrics.base import NoReply, RemoteError
from ..sim.errors import WorldError
from .protocol import WORLD_CALL


class WorldGone(PeisplanError):
    """The world server does not answer."""


class RemoteWorld(WorldClient):
    """The world of a world server, seen through ``fabric`` (a :class:`~peisplan.fabrics.base.NetworkFabric`)."""

    def __init__(self, fabric, spec: dict) -> None:
        self.fabric = fabric
        self.spec = spec
        self.tick = 0

    def ask(self, method: str, *args, timeout: float | None = None, **kwargs):
        try:
            return self.fabric.call(WORLD_CALL, {"method": method, "args": list(args), "kwargs": kwargs},
                                    timeout=timeout)
        except NoReply:
            raise WorldGone("the world server does not answer (start `peisplan world-server`, or use --spawn)") \
                from None
        except RemoteError as exc:
            if exc.kind == "WorldError":
                raise WorldError(exc.message) from None
            raise

    def call(self, method: str, *args, **kwargs):
        return self.ask(method, *args, **kwargs)

    def sense(self, sensor: str, carrier: str) -> dict:
        return self.ask("sense", sensor, carrier)

    def facts(self) -> list:
        return self.ask("facts")

    def step(self, n: int = 1) -> None:
        """``n`` simulation steps on the server (it publishes the new tick on ``world/clock``)."""
        self.tick = (self.ask("step") if n == 1 else self.ask("step", n))["tick"]

    def info(self, *, timeout: float | None = None) -> dict:
        return self.ask("info", timeout=timeout)

    def reset(self, *, step: float, seed: int, digest: str) -> dict:
        """A fresh world at tick 0 with this step and seed (refused if the server's spec differs)."""
        info = self.ask("reset", step=step, seed=seed, digest=digest)
        self.tick = info["tick"]
        return info

    def close(self) -> None:
        """Nothing to release: the world server outlives its clients."""
