"""The world client over the fabric: every query, command and sensor reading is a call on ``world/call``.

The spec is computed locally from the scenario (it never changes while a run goes on), so that a
functionality reading the map gets the very objects the direct client would give; the world
server's refusals come back as :class:`~peisplan.sim.WorldError`, as in-process. Every call carries
the run's id (``run``): the world server takes the calls of the run that claimed it, and treats any
other as an external change (:mod:`peisplan.distributed.worldserver`).
"""

from __future__ import annotations

from ..errors import InputError, PeisplanError
from ..execute.worldclient import WorldClient
from ..fabrics.base import NoReply, RemoteError
from ..sim.errors import WorldError
from .protocol import WORLD_CALL


class WorldGone(PeisplanError):
    """The world server does not answer."""


class RemoteWorld(WorldClient):
    """The world of a world server, seen through ``fabric`` (a :class:`~peisplan.fabrics.base.NetworkFabric`)
    by a party of the run ``run``; ``on_external(records)`` hears of the external changes the
    server reports."""

    def __init__(self, fabric, spec: dict, *, run: str | None = None, on_external=None) -> None:
        self.fabric = fabric
        self.spec = spec
        self.run = run
        self.on_external = on_external
        self.tick = 0

    def ask(self, method: str, *args, timeout: float | None = None, **kwargs):
        request = {"method": method, "args": list(args), "kwargs": kwargs, "run": self.run}
        try:
            return self.fabric.call(WORLD_CALL, request, timeout=timeout)
        except NoReply:
            raise WorldGone(
                "the world server does not answer (start `peisplan world-server`, or use --spawn)"
            ) from None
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
        reply = self.ask("step") if n == 1 else self.ask("step", n)
        self.tick = reply["tick"]
        self._external(reply)

    def info(self, *, timeout: float | None = None) -> dict:
        return self.ask("info", timeout=timeout)

    def claim(self, *, step: float, seed: int, digest: str, owner: dict, allow_external: bool = False) -> dict:
        """Take the world for this run: a fresh one at tick 0 with this step and seed (refused if the
        server's spec differs, or another run still uses it: an InputError saying so)."""
        try:
            info = self.ask("claim", step=step, seed=seed, digest=digest, owner=owner, allow_external=allow_external)
        except RemoteError as exc:
            if exc.kind in ("RunConflict", "ExternalRefused", "ValueError"):
                raise InputError(exc.message) from None
            raise
        self.tick = info["tick"]
        return info

    def release(self) -> None:
        """The run is over: the server may serve another (the external changes not handed over yet come now)."""
        self._external(self.ask("release", timeout=5.0))

    def _external(self, reply: dict) -> None:
        if reply.get("external") and self.on_external is not None:
            self.on_external(reply["external"])

    def close(self) -> None:
        """Nothing to release: the world server outlives its clients."""
