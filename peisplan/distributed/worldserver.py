"""The world server: the scenario's world in a process of its own, owner of simulated time.

It answers ``world/call`` (see :mod:`peisplan.distributed.protocol`): the methods the running world
offers (``LiveWorld.methods`` of its kind, :mod:`peisplan.worlds`: for the pybullet world
:data:`peisplan.execute.worldclient.METHODS`), ``sense`` (a sensor reading), ``facts`` (state
acquisition), ``info``, ``reset`` (a fresh world with the configurator's step and seed) and
``step`` (``n`` steps, one by default), after which it publishes ``{"tick", "t"}`` on
``world/clock`` — the ticks the agents step on. Calls are handled one at a time in arrival order; in a lock-step run
only one party calls at a time, so the world sees the same sequence of calls as in-process.
"""

from __future__ import annotations

import os
import socket

from .protocol import WORLD_CALL, WORLD_CLOCK, spec_digest


class WorldServer:
    """Serves one scenario's world on ``fabric`` (a :class:`~peisplan.fabrics.base.NetworkFabric`)."""

    def __init__(self, execution, fabric) -> None:
        self.execution = execution
        self.fabric = fabric
        self.digest = spec_digest(execution.world)
        self.world = None
        self.tick = 0
        self.running = True
        self._open(execution.step, execution.seed)
        fabric.serve(WORLD_CALL, self.handle)

    def _open(self, step: float, seed: int) -> None:
        if self.world is not None:
            self.world.close()
        self.world = self.execution.kind.open(self.execution.world, step=step, seed=seed)
        self.tick = 0

    def info(self) -> dict:
        w = self.world
        return {"tick": self.tick, "t": w.time, "step": w.step_size, "seed": w.seed, "digest": self.digest,
                "pid": os.getpid(), "host": socket.gethostname(), "src": self.fabric.src}

    def handle(self, request: dict):
        method, args, kwargs = request["method"], request.get("args", []), request.get("kwargs", {})
        if method in self.world.methods:
            return getattr(self.world, method)(*args, **kwargs)
        if method == "sense":
            return self.world.sense(*args)
        if method == "facts":
            return self.world.facts()
        if method == "step":
            n = int(args[0]) if args else 1
            self.world.step(n)
            self.tick += n
            clock = {"tick": self.tick, "t": self.world.time}
            self.fabric.publish(WORLD_CLOCK, clock)
            return clock
        if method == "info":
            return self.info()
        if method == "reset":
            if kwargs["digest"] != self.digest:
                raise ValueError("the world server's scenario describes another world than the configurator's "
                                 "(give both the same scenario file)")
            self._open(kwargs["step"], kwargs["seed"])
            return self.info()
        if method == "exit":
            self.running = False
            return None
        raise ValueError(f"unknown world method {method!r}")

    def serve_forever(self, *, parent: int | None = None) -> None:
        """Answer calls until ``exit`` (or until the process ``parent`` is gone)."""
        while self.running and (parent is None or os.getppid() == parent):
            self.fabric.dispatch(0.2)

    def close(self) -> None:
        self.world.close()
