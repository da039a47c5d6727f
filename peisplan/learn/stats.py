"""What the traces say about each functionality instance: runs, running time, failures, time to done.

A *run* of an instance is one activity interval of ``/peisplan/functionalities``: from ``started``
to the ``stopped`` (undeployed), ``done`` (a terminating instance finished) or ``failed`` that
closes it. Its *running time* is the interval's length; a run that ended ``done`` or ``stopped`` is
a *use* that was not cut short by a failure (its length is how long the instance was needed).
A run still open where a trace ends (a trace cut off mid-write) counts as running up to the last
message read, and as neither a failure nor a use.

Each trace also says what the planner took as the instance's cost before any learned cost
(``state_acquired`` events, field ``costs``) and the failure weight of the domain that ran
(metadata ``failure_weight``, absent when it is the default). Statistics of many traces — of
different scenarios and seeds — add up (:func:`combine`).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field, replace

from ..lang.model import DEFAULT_FAILURE_COST
from ..trace.errors import TraceError
from ..trace.mcapio import FORMAT
from ..trace.reader import Trace


@dataclass(frozen=True)
class InstanceStats:
    """Per instance (device, id): counts and seconds summed over runs, and where its cost came from."""

    device: str
    id: str
    type: str
    runs: int = 0
    running: float = 0.0  # s, over all runs (the exposure to failure)
    failures: int = 0  # runs that ended failed
    done: int = 0  # runs that ended done
    done_time: float = 0.0  # s, over the runs that ended done
    uses: int = 0  # runs that ended done or stopped (not cut short by a failure)
    use_time: float = 0.0  # s, over those runs
    base: float | None = None  # the cost the planner gave it before learning (None: no trace recorded one)
    weight: float = DEFAULT_FAILURE_COST  # the failure weight of the domain that ran it (the last trace's)
    traces: int = 0  # traces it ran in

    @property
    def key(self) -> tuple[str, str]:
        return (self.device, self.id)

    @property
    def mean_time_to_done(self) -> float | None:
        return self.done_time / self.done if self.done else None

    @property
    def mean_use(self) -> float | None:
        """How long one use of the instance lasts: the mean length of the runs no failure cut short;
        without any, the mean length of all its runs (a lower bound); None without runs."""
        if self.uses:
            return self.use_time / self.uses
        return self.running / self.runs if self.runs else None

    def plus(self, other: InstanceStats) -> InstanceStats:
        """Both sets of runs; the cost and weight of ``other`` (the later evidence)."""
        return replace(
            self,
            type=other.type or self.type,
            runs=self.runs + other.runs,
            running=self.running + other.running,
            failures=self.failures + other.failures,
            done=self.done + other.done,
            done_time=self.done_time + other.done_time,
            uses=self.uses + other.uses,
            use_time=self.use_time + other.use_time,
            base=other.base if other.base is not None else self.base,
            weight=other.weight,
            traces=self.traces + other.traces,
        )


@dataclass(frozen=True)
class TraceStats:
    """The statistics of one trace, and what a reader should know about it."""

    path: str
    scenario: str
    seed: int | None
    complete: bool
    end: float
    open_runs: int  # runs still open at the end (a cut trace)
    instances: dict[tuple[str, str], InstanceStats] = field(default_factory=dict)


def trace_stats(trace: Trace) -> TraceStats:
    """The per-instance statistics of one trace read with :func:`peisplan.trace.read_trace`
    (complete or cut off). Refuses a file that is not a peisplan trace."""
    if trace.format != FORMAT:
        raise TraceError(
            trace.path,
            f"not a peisplan trace (no peisplan metadata record with format {FORMAT})"
            if not trace.format
            else f"not a peisplan trace (format {trace.format!r}, expected {FORMAT})",
        )
    weight = trace.metadata.get("failure_weight", DEFAULT_FAILURE_COST)
    if isinstance(weight, bool) or not isinstance(weight, (int, float)):
        raise TraceError(trace.path, f"metadata failure_weight is not a number: {weight!r}")
    base: dict[str, float] = {}
    for event in trace.events_of("state_acquired"):
        costs = event.get("costs")
        if isinstance(costs, dict):
            base.update(
                {k: float(v) for k, v in costs.items() if isinstance(v, (int, float)) and not isinstance(v, bool)}
            )
    runs: dict[tuple[str, str], dict] = {}
    opened: dict[tuple[str, str], float] = {}
    for a in trace.activities:
        key = (a.device, a.id)
        acc = runs.setdefault(
            key,
            {
                "type": a.type,
                "runs": 0,
                "running": 0.0,
                "failures": 0,
                "done": 0,
                "done_time": 0.0,
                "uses": 0,
                "use_time": 0.0,
            },
        )
        if a.status == "started":
            opened.setdefault(key, a.t)
            continue
        if key not in opened:  # a close without a start: nothing ran
            continue
        length = max(0.0, a.t - opened.pop(key))
        acc["runs"] += 1
        acc["running"] += length
        if a.status == "failed":
            acc["failures"] += 1
        else:
            acc["uses"] += 1
            acc["use_time"] += length
            if a.status == "done":
                acc["done"] += 1
                acc["done_time"] += length
    for key, start in opened.items():  # cut off while running: exposure up to the last message
        runs[key]["runs"] += 1
        runs[key]["running"] += max(0.0, trace.end - start)
    instances = {}
    for key, acc in sorted(runs.items()):
        if not acc["runs"]:
            continue
        instances[key] = InstanceStats(
            device=key[0],
            id=key[1],
            type=acc.pop("type"),
            **acc,
            base=base.get(f"{key[0]}/{key[1]}"),
            weight=float(weight),
            traces=1,
        )
    seed = trace.metadata.get("seed")
    return TraceStats(
        path=trace.path,
        scenario=trace.scenario,
        seed=seed if isinstance(seed, int) else None,
        complete=trace.complete,
        end=trace.end,
        open_runs=len(opened),
        instances=instances,
    )


def combine(parts: Iterable[Iterable[InstanceStats]]) -> dict[tuple[str, str], InstanceStats]:
    """Per instance, the sum of its statistics over every part (later parts give its cost and weight)."""
    out: dict[tuple[str, str], InstanceStats] = {}
    for part in parts:
        for s in part:
            out[s.key] = out[s.key].plus(s) if s.key in out else s
    return dict(sorted(out.items()))
