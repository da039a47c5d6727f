"""The world server: the scenario's world in a process of its own, owner of simulated time.

It answers ``world/call`` (see :mod:`peisplan.distributed.protocol`): the methods the running world
offers (``LiveWorld.methods`` of its kind, :mod:`peisplan.worlds`: for the pybullet world
:data:`peisplan.execute.worldclient.METHODS`), ``sense`` (a sensor reading), ``facts`` (state
acquisition), ``info``, ``claim`` (a run takes the world: a fresh one with its step and seed) and
``release``, and ``step`` (``n`` steps, one by default), after which it publishes
``{"tick", "t", "run"}`` on ``world/clock`` — the ticks the agents step on. Calls are handled one at
a time in arrival order; in a lock-step run only one party calls at a time, so the world sees the
same sequence of calls as in-process.

Only the run that claimed the world (:class:`~peisplan.distributed.ownership.Ownership`) uses it.
Any other world call — a process that is not a party of the run, or of another run — is an
**external change**: the server keeps a record of it (method, arguments, the tick and simulated
time, whether it was applied), refuses it unless both the run and this server allow external
changes (``--allow-external``), and hands the records to the run's configurator with the reply of
its next ``step`` (or of its ``release``), which writes them to the trace as ``external-change``.
Stepping, claiming and releasing are never external: only the run's configurator does those.
"""

from __future__ import annotations

import os
import socket
import sys

from ..errors import PeisplanError
from .ownership import Ownership
from .protocol import WORLD_CALL, WORLD_CLOCK, spec_digest

ALWAYS_EXTERNAL = frozenset({"sense", "facts"})  # with the world's methods: what an external call may do


class ExternalRefused(PeisplanError):
    """A world call from outside the run, refused."""


class WorldServer:
    """Serves one scenario's world on ``fabric`` (a :class:`~peisplan.fabrics.base.NetworkFabric`);
    ``allow_external``: this server applies external changes to a run that allows them too."""

    def __init__(self, execution, fabric, *, allow_external: bool = False, log=None) -> None:
        self.execution = execution
        self.fabric = fabric
        self.allow_external = allow_external
        self.log = log or (lambda line: print(f"peisplan world-server: {line}", file=sys.stderr, flush=True))
        self.digest = spec_digest(execution.world)
        self.ownership = Ownership(fabric, "the world server")
        self.run_allows_external = False
        self.external: list = []  # records for the run's configurator, not handed over yet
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
        return {
            "tick": self.tick,
            "t": w.time,
            "step": w.step_size,
            "seed": w.seed,
            "digest": self.digest,
            "pid": os.getpid(),
            "host": socket.gethostname(),
            "src": self.fabric.src,
            "busy": self.ownership.run is not None,
            "allow_external": self.allow_external,
        }

    # -- requests ---------------------------------------------------------------------------

    def handle(self, request):
        method = request.get("method") if isinstance(request, dict) else None
        if method == "info":
            return self.info()
        if method == "claim":
            return self._claim({**request.get("kwargs", {}), "run": request.get("run")})
        if not self.ownership.admits(request):
            return self._external(request)
        args, kwargs = request.get("args", []), request.get("kwargs", {})
        if method in self.external_methods:
            return self._apply(method, args, kwargs)
        if method == "step":
            n = int(args[0]) if args else 1
            self.world.step(n)
            self.tick += n
            clock = {"tick": self.tick, "t": self.world.time}
            self.fabric.publish(WORLD_CLOCK, {**clock, "run": self.ownership.run})
            return {**clock, "external": self._hand_over()}
        if method == "release":
            external = self._hand_over()
            if self.ownership.release(request):
                self.log("released by its run")
            return {"external": external}
        if method == "exit":
            self.running = False
            return None
        raise ValueError(f"unknown world method {method!r}")

    @property
    def external_methods(self) -> frozenset:
        """The queries and commands a call may make on the world (an external one too, when allowed):
        the running world's methods, ``sense`` and ``facts``."""
        return frozenset(self.world.methods) | ALWAYS_EXTERNAL

    def _apply(self, method: str, args, kwargs):
        if method in self.world.methods:
            return getattr(self.world, method)(*args, **kwargs)
        if method == "sense":
            return self.world.sense(*args)
        return self.world.facts()

    def _claim(self, request: dict) -> dict:
        """``{run, step, seed, digest, owner, allow_external}``: the run takes the world, fresh at tick 0."""
        if request.get("digest") != self.digest:
            raise ValueError(
                "the world server's scenario describes another world than the configurator's "
                "(give both the same scenario file)"
            )
        wants_external = bool(request.get("allow_external"))
        if wants_external and not self.allow_external:
            raise ExternalRefused(
                "the run allows external changes but the world server does not (start it with --allow-external)"
            )
        self.ownership.claim(request)
        owner = self.ownership.owner
        self.log(
            f"claimed by run {self.ownership.run} (configurator pid {owner.get('pid', '?')} on "
            f"{owner.get('host', '?')}){'; external changes allowed' if wants_external else ''}"
        )
        self.run_allows_external = wants_external
        self.external = []
        self._open(request["step"], request["seed"])
        return self.info()

    # -- external changes -------------------------------------------------------------------

    def _external(self, request):
        """A world call that is not of the run: recorded, applied only if both sides allow it."""
        if isinstance(request, dict):
            method, args, kwargs = request.get("method"), request.get("args", []), request.get("kwargs", {})
        else:
            method, args, kwargs = None, [], {}
        record = {"method": str(method), "args": args, "kwargs": kwargs, "tick": self.tick, "t": self.world.time}
        if self.ownership.run is None:
            reason = "no run is using the world server"
        elif not (self.allow_external and self.run_allows_external):
            reason = "the run takes no external changes (peisplan execute --allow-external)"
        elif method not in self.external_methods or not isinstance(args, list) or not isinstance(kwargs, dict):
            reason = f"{method!r} is not a world query or command an external call may make"
        else:
            try:
                result = self._apply(method, args, kwargs)
            except Exception as exc:  # the caller's mistake, or a WorldError: recorded, not applied
                self._note(record, applied=False, reason=f"{type(exc).__name__}: {exc}")
                raise
            self._note(record, applied=True, reason="")
            return result
        self._note(record, applied=False, reason=reason)
        raise ExternalRefused(f"refused: {reason}")

    def _note(self, record: dict, *, applied: bool, reason: str) -> None:
        record.update(applied=applied, reason=reason)
        self.log(
            f"external call {record['method']} at tick {record['tick']}: "
            f"{'applied' if applied else 'refused: ' + reason}"
        )
        if self.ownership.run is not None:
            self.external.append(record)

    def _hand_over(self) -> list:
        out, self.external = self.external, []
        return out

    def serve_forever(self, *, parent: int | None = None) -> None:
        """Answer calls until ``exit`` (or until the process ``parent`` is gone)."""
        while self.running and (parent is None or os.getppid() == parent):
            self.fabric.dispatch(0.2)

    def close(self) -> None:
        self.world.close()
