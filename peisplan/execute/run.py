"""One execution from start to end: the session, the top-level process and the trace file.

:func:`execute` is what ``peisplan execute`` and ``peisplan bench execute`` call. The trace's
metadata and content depend on the scenario, the seed, the step and the mode only — never on the
wall clock — so the same inputs give the same events.
"""

from __future__ import annotations

import dataclasses
import functools
import os
import signal
import time

from .. import fabrics, worlds
from ..errors import InputError, Interrupted
from ..fabrics.base import FabricSpec
from ..lang.model import DEFAULT_FAILURE_COST
from ..trace import TraceWriter
from .events import check_fabric
from .implementations import check_domain_implemented
from .interrupt import interrupts
from .process import TopLevel
from .scenario import key_path_pos
from .session import Session


def default_trace_path(name: str, directory: str = "traces") -> str:
    """``traces/<scenario>-<local time>.mcap`` (only the file name carries the wall clock)."""
    return os.path.join(directory, f"{name}-{time.strftime('%Y%m%d-%H%M%S')}.mcap")


def check_world_fabric(execution, spec: FabricSpec) -> None:
    """A world kind that talks over its fabric (``ros2``) runs on the fabrics it names only."""
    kind = execution.kind
    if kind.fabrics is not None and spec.name not in kind.fabrics:
        raise InputError(
            f'a [world] kind = "{kind.name}" world runs on --fabric {" or ".join(kind.fabrics)} '
            f"(its robots are reached through it), not on --fabric {spec.name}",
            key_path_pos(execution.scenario.path, execution.text, "world.kind"),
        )


def execute(
    execution,
    *,
    parallel: bool = True,
    seed: int | None = None,
    trace: str | None = None,
    progress=None,
    fabric: FabricSpec | str = fabrics.DEFAULT,
    open_session=None,
    trace_metadata: dict | None = None,
) -> dict:
    """Run a loaded scenario (:func:`peisplan.execute.scenario.load_execution`); the ``--json`` result
    plus ``sim_time``, ``wall_time``, ``messages`` and the run's ``events``. ``fabric`` is a registered
    fabric (its name or spec); ``open_session(execution, writer=, progress=)`` makes the session (a
    :class:`Session` on that fabric unless given: a distributed run gives its own); ``trace_metadata``:
    more entries of the trace's metadata (a distributed run's id)."""
    spec = fabric if isinstance(fabric, FabricSpec) else fabrics.get(fabric)
    check_domain_implemented(execution.scenario.domain, execution)
    check_fabric(execution, spec)
    check_world_fabric(execution, spec)
    if open_session is None:
        open_session = functools.partial(Session, fabric=spec)
    if seed is not None:
        execution = dataclasses.replace(execution, seed=seed)
    writer = None
    if trace is not None:
        os.makedirs(os.path.dirname(os.path.abspath(trace)), exist_ok=True)
        metadata = {
            "seed": execution.seed,
            "step": execution.step,
            "mode": "parallel" if parallel else "sequential",
            "scenario": execution.name,
        }
        if spec.name != fabrics.DEFAULT:
            metadata["fabric"] = spec.name
        if execution.world_kind != worlds.DEFAULT:
            metadata["world"] = execution.world_kind
        if execution.scenario.domain.failure_cost != DEFAULT_FAILURE_COST:  # (costs :failure W), for costs learn
            metadata["failure_weight"] = execution.scenario.domain.failure_cost
        metadata.update(trace_metadata or {})
        # zstd: a run writes a complete scene snapshot every simulated second (docs/traces.md)
        # the run's signal handler (below) closes the trace, not the writer's own
        writer = TraceWriter(
            trace, scenario=execution.name, metadata=metadata, compression="zstd", handle_signals=False
        )
    started = time.perf_counter()
    session = None
    try:
        with interrupts(writer):
            try:
                session = open_session(execution, writer=writer, progress=progress)
                try:
                    outcome = TopLevel(session, parallel=parallel).run()
                    sim_time = session.time
                    messages = session.recorder.messages
                    events = session.recorder.events
                except Interrupted as exc:
                    name = signal.Signals(exc.signum).name
                    session.recorder.log(session.time, f"interrupted by {name}", level="error")
                    raise
                finally:
                    session.close()
            finally:
                if writer is not None:
                    writer.close()
    except Interrupted as exc:
        at = f" at {session.time:.1f} s simulated" if session is not None else ""
        exc.detail = f"stopped{at}" + (f"; the trace {trace} is complete" if trace is not None else "")
        raise
    wall = time.perf_counter() - started
    result = outcome.as_dict()
    result["trace"] = trace
    result.update(sim_time=sim_time, wall_time=wall, messages=messages, events=events)
    return result
