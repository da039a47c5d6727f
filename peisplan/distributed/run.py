"""One distributed execution: (spawn the world server and the agents,) run, stop them all.

:func:`execute_distributed` is :func:`peisplan.execute.run.execute` with a
:class:`DistributedSession` on a network fabric (``zenoh`` unless told); with ``spawn`` the
processes are started on loopback first and stopped afterwards whatever happens (an error,
Ctrl-C, SIGTERM); the result then lists them under ``spawned`` (pid, return code).
"""

from __future__ import annotations

import signal
import threading

from .. import fabrics
from ..errors import PeisplanError
from ..execute.run import execute
from ..fabrics.base import DEFAULT_LEASE_MS, FabricSpec
from .session import DistributedSession, Network, devices_of
from .spawn import Spawner


def _interrupt(_signum, _frame):
    raise KeyboardInterrupt


def execute_distributed(execution, *, fabric: FabricSpec | str = fabrics.DEFAULT_DISTRIBUTED, parallel: bool = True,
                        seed: int | None = None, trace: str | None = None, progress=None, spawn: bool = False,
                        connect=(), listen: str | None = None, lease_ms: int = DEFAULT_LEASE_MS) -> dict:
    """Run a loaded scenario on a network fabric: against running world server and agents reached
    through ``connect``, or (``spawn``) against ones started here and stopped afterwards."""
    spec = fabric if isinstance(fabric, FabricSpec) else fabrics.get(fabric)
    if not spec.separate_processes:
        raise PeisplanError(f"the {spec.name} fabric runs everything in one process: run it with "
                            "peisplan.execute.run.execute")

    def run(network: Network) -> dict:
        return execute(execution, parallel=parallel, seed=seed, trace=trace, progress=progress, fabric=spec,
                       open_session=lambda ex, writer, progress: DistributedSession(
                           ex, fabric=spec, network=network, writer=writer, progress=progress))

    if not spawn:
        return run(Network(listen=listen, connect=tuple(connect), lease_ms=lease_ms))
    main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _interrupt) if main else None
    spawner = Spawner(execution.scenario.path, devices_of(execution.world), fabric=spec,
                      lease_ms=lease_ms)
    try:
        with spawner:
            result = run(Network(listen=listen or spec.free_endpoint(), connect=spawner.connect + tuple(connect),
                                 lease_ms=lease_ms, check=spawner.check))
    finally:
        if main:
            signal.signal(signal.SIGTERM, previous)
    result["spawned"] = [child.record() for child in spawner.children]
    return result
