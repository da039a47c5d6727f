"""One distributed execution: (spawn the world server and the agents,) run, stop them all.

:func:`execute_distributed` is :func:`peisplan.execute.run.execute` with a
:class:`DistributedSession` on a network fabric (``zenoh`` unless told); with ``spawn`` the
processes are started on loopback first and stopped afterwards whatever happens (an error,
Ctrl-C, SIGTERM); the result then lists them under ``spawned`` (pid, return code). Every run has
an id (``run_id`` in the result and in the trace's metadata; random, so it is the one thing two
traces of the same inputs differ in — every message of them is the same, byte for byte).
"""

from __future__ import annotations

import signal
import threading

from .. import fabrics
from ..errors import Interrupted, PeisplanError
from ..execute.run import execute
from ..fabrics.base import DEFAULT_LEASE_MS, FabricSpec
from .protocol import new_run_id
from .session import DistributedSession, Network, devices_of
from .spawn import Spawner


def _interrupt(signum, _frame):
    raise Interrupted(signum)  # exit 143, as when the run itself is interrupted (peisplan.execute.interrupt)


def execute_distributed(
    execution,
    *,
    fabric: FabricSpec | str = fabrics.DEFAULT_DISTRIBUTED,
    parallel: bool = True,
    seed: int | None = None,
    trace: str | None = None,
    progress=None,
    spawn: bool = False,
    connect=(),
    listen: str | None = None,
    lease_ms: int = DEFAULT_LEASE_MS,
    run_id: str | None = None,
    allow_external: bool = False,
    fabric_config: str | None = None,
) -> dict:
    """Run a loaded scenario on a network fabric: against running world server and agents reached
    through ``connect``, or (``spawn``) against ones started here and stopped afterwards (listening
    like this process if ``listen`` leaves the port to the system, on loopback otherwise). ``run_id``:
    the run's id (a fresh random one unless given); ``allow_external``: world changes from outside
    the run are applied (and recorded) instead of refused (and recorded); ``fabric_config``: the
    fabric's configuration file (for Zenoh a JSON5 session configuration: TLS, access control)."""
    spec = fabric if isinstance(fabric, FabricSpec) else fabrics.get(fabric)
    if not spec.separate_processes:
        raise PeisplanError(
            f"the {spec.name} fabric runs everything in one process: run it with peisplan.execute.run.execute"
        )
    run_id = run_id or new_run_id()
    metadata = {"run_id": run_id, **({"allow_external": True} if allow_external else {})}

    def run(network: Network) -> dict:
        result = execute(
            execution,
            parallel=parallel,
            seed=seed,
            trace=trace,
            progress=progress,
            fabric=spec,
            trace_metadata=metadata,
            open_session=lambda ex, writer, progress: DistributedSession(
                ex,
                fabric=spec,
                network=network,
                writer=writer,
                progress=progress,
                run_id=run_id,
                allow_external=allow_external,
            ),
        )
        result["run_id"] = run_id
        return result

    if not spawn:
        return run(Network(listen=listen, connect=tuple(connect), lease_ms=lease_ms, config=fabric_config))
    main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _interrupt) if main else None
    # a --listen on any port (tls/127.0.0.1:0) is where every spawned process listens too
    like = listen if listen is not None and listen.endswith(":0") else None
    spawner = Spawner(
        execution.scenario.path,
        devices_of(execution.world),
        fabric=spec,
        lease_ms=lease_ms,
        listen=like,
        config=fabric_config,
        allow_external=allow_external,
    )
    try:
        with spawner:
            result = run(
                Network(
                    listen=listen or spec.free_endpoint(),
                    connect=spawner.connect + tuple(connect),
                    lease_ms=lease_ms,
                    check=spawner.check,
                    config=fabric_config,
                )
            )
    finally:
        if main:
            signal.signal(signal.SIGTERM, previous)
    result["spawned"] = [child.record() for child in spawner.children]
    return result
