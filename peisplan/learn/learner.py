"""Traces (and an earlier costs file) in, learned costs out: what ``peisplan costs learn`` and
``peisplan execute --learn`` do, with the warnings a user should read.

Traces of different scenarios and seeds combine: the statistics of an instance (device, id) add
up over every trace it ran in. Its base cost and failure weight are the latest evidence's (the
last trace given that recorded them); when traces disagree, a warning says which value is used.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

from .costfile import CostFile, fact_instance, format_cost_file
from .estimate import DEFAULT_PRIOR_RUNS, Learned, Prior, learn, pooled_prior
from .stats import InstanceStats, TraceStats, trace_stats


@dataclass
class Learning:
    """The combined statistics, the prior, each instance's learned cost, and what to warn about."""

    prior: Prior
    learned: list[Learned]
    traces: int
    scenarios: dict[str, int]
    kept: list = field(default_factory=list)  # facts of the earlier file without statistics
    warnings: list[str] = field(default_factory=list)

    def text(self) -> str:
        """The costs file."""
        return format_cost_file(self.learned, self.prior, traces=self.traces, scenarios=self.scenarios, kept=self.kept)


def read_traces(paths: Iterable[str | os.PathLike[str]]) -> tuple[list[TraceStats], list[str]]:
    """The statistics of each trace (a ``TraceError`` for a file that is not a readable peisplan
    trace), and a warning for each cut-off or empty one."""
    from ..trace.reader import read_trace

    parts, warnings = [], []
    for path in paths:
        part = trace_stats(read_trace(path))
        parts.append(part)
        if not part.complete:
            warnings.append(
                f"{part.path}: the trace is cut off (no footer): learning from what is readable, "
                f"up to {part.end:.2f} s"
                + (
                    f"; {part.open_runs} run(s) still open there count as running up to that time"
                    if part.open_runs
                    else ""
                )
            )
        if not part.instances:
            warnings.append(f"{part.path}: no functionality instance ran in this trace")
    return parts, warnings


def learn_costs(
    parts: Sequence[TraceStats],
    *,
    prior_runs: float | None = None,
    weight: float | None = None,
    previous: CostFile | None = None,
) -> Learning:
    """Learned costs from the statistics of traces, added to those of an earlier costs file (whose
    prior runs are kept unless ``prior_runs`` is given). ``weight`` overrides every instance's
    failure weight."""
    warnings: list[str] = []
    combined: dict[tuple[str, str], InstanceStats] = {}
    where: dict[tuple[str, str], dict[str, tuple[float, str]]] = {}
    sources = [("the earlier costs file", previous.stats)] if previous else []
    sources += [(p.path, list(p.instances.values())) for p in parts]
    for source, stats in sources:
        for s in stats:
            seen = where.setdefault(s.key, {})
            for what, value in (("base cost", s.base), ("failure weight", s.weight)):
                if value is None:
                    continue
                if what in seen and seen[what][0] != value:
                    warnings.append(
                        f"{s.device} {s.id}: {what} {_n(seen[what][0])} in {seen[what][1]} but "
                        f"{_n(value)} in {source}; using {_n(value)}"
                    )
                seen[what] = (value, source)
            combined[s.key] = combined[s.key].plus(s) if s.key in combined else s
    if prior_runs is None:
        prior_runs = previous.prior_runs if previous else DEFAULT_PRIOR_RUNS
    stats = [combined[k] for k in sorted(combined)]
    prior = pooled_prior(stats, prior_runs)
    learned = [learn(s, prior, weight) for s in stats]
    for item in learned:
        if item.cost is None:
            warnings.append(
                f"{item.stats.device} {item.stats.id}: no trace recorded its base cost (traces of "
                "an older peisplan): statistics kept, no cost written"
            )
    scenarios = dict(previous.scenarios) if previous else {}
    for p in parts:
        scenarios[p.scenario] = scenarios.get(p.scenario, 0) + 1
    kept = []
    if previous:
        learned_keys = {item.stats.key for item in learned}
        kept = [f for f in previous.facts if fact_instance(f) not in learned_keys]
    return Learning(
        prior=prior,
        learned=learned,
        traces=(previous.traces if previous else 0) + len(parts),
        scenarios=scenarios,
        kept=kept,
        warnings=warnings,
    )


def _n(value: float) -> str:
    return f"{value:g}"
