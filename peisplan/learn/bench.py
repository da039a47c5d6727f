"""``peisplan bench learning``: do learned costs take the system away from what fails?

Per scenario — Experiment 5 with a flaky Tracker (``scenarios/exp5-flaky-tracker.toml``, the
pybullet world) and the warehouse with a flaky ceiling camera system
(``examples/warehouse/flaky-ceiling.toml``, the symbolic world) — it runs K seeded episodes with
the fixed costs (seeds 1 … K), learns costs from their traces (``peisplan costs learn`` with its
defaults), and runs K new episodes with the learned costs (seeds 1001 … 1000 + K). Reported before
and after: re-configurations and functionality failures per run (means over the K runs), the mean
makespan of the successful runs (null if none succeeded) and the share of runs that succeeded.
The seeds are fixed, so the result is the same every time; progress goes to stderr.
"""

from __future__ import annotations

import os
import statistics
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCENARIOS = {
    "exp5-flaky-tracker": os.path.join("scenarios", "exp5-flaky-tracker.toml"),
    "warehouse-flaky-ceiling": os.path.join("examples", "warehouse", "flaky-ceiling.toml"),
}
EPISODES = 20
BEFORE_SEED = 1  # the episodes with the fixed costs: seeds 1 … K
AFTER_SEED = 1001  # the episodes with the learned costs: seeds 1001 … 1000 + K
METRICS = ("reconfigurations_per_run", "failures_per_run", "makespan", "success_rate")


def _phase(runs: list[dict]) -> dict:
    """The four figures of one phase, rounded to 1e-4 (simulated seconds for the makespan)."""
    made = [r["makespan"] for r in runs if r["outcome"] == "success"]
    return {
        "reconfigurations_per_run": round(statistics.fmean(len(r["reconfigurations"]) for r in runs), 4),
        "failures_per_run": round(
            statistics.fmean(sum(e["type"] == "functionality_failed" for e in r["events"]) for r in runs), 4
        ),
        "makespan": round(statistics.fmean(made), 4) if made else None,
        "success_rate": round(sum(r["outcome"] == "success" for r in runs) / len(runs), 4),
    }


def _episodes(execution, name: str, phase: str, seeds: range, directory: str, progress) -> tuple[list, list]:
    from ..execute.run import execute

    runs, traces = [], []
    for n, seed in enumerate(seeds, start=1):
        trace = os.path.join(directory, f"{name}-{phase}-{seed}.mcap")
        r = execute(execution, seed=seed, trace=trace)
        runs.append(r)
        traces.append(trace)
        if progress:
            failures = sum(e["type"] == "functionality_failed" for e in r["events"])
            progress(
                f"[learning] {name} {phase} {n}/{len(seeds)} seed {seed}: {r['outcome']}, "
                f"{len(r['reconfigurations'])} re-configuration(s), {failures} failure(s), "
                f"makespan {r['makespan']:.1f} s"
            )
    return runs, traces


def run_scenario(name: str, path: str, *, episodes: int = EPISODES, progress=None) -> dict:
    """One scenario's entry: K runs before, learning, K runs after."""
    import dataclasses

    from ..execute.scenario import load_execution
    from ..lang.files import load_costs
    from .learner import learn_costs, read_traces

    execution = load_execution(path)
    with tempfile.TemporaryDirectory(prefix="peisplan-learning-") as tmp:
        before, traces = _episodes(execution, name, "before", range(BEFORE_SEED, BEFORE_SEED + episodes), tmp, progress)
        parts, _warnings = read_traces(traces)
        learned_file = os.path.join(tmp, f"{name}-learned.state")
        learning = learn_costs(parts)
        with open(learned_file, "w", encoding="utf-8") as handle:
            handle.write(learning.text())
        facts, _ignored = load_costs(learned_file)
        if progress:
            top = sorted(learning.learned, key=lambda item: (-item.penalty, item.stats.key))[:3]
            progress(
                f"[learning] {name}: learned {len(facts)} cost(s) from {len(traces)} trace(s); the largest "
                "penalties: "
                + ", ".join(
                    f"{i.stats.device} {i.stats.id} {i.stats.failures}/{i.stats.runs} "
                    f"failed, p {i.p_fail:.2f}, +{i.penalty:.1f}"
                    for i in top
                )
            )
        after, _ = _episodes(
            dataclasses.replace(execution, costs=tuple(facts)),
            name,
            "after",
            range(AFTER_SEED, AFTER_SEED + episodes),
            tmp,
            progress,
        )
    return {"name": name, "runs": episodes, "before": _phase(before), "after": _phase(after)}


def bench_learning(
    *,
    episodes: int = EPISODES,
    scenarios: list[str] | None = None,
    out_png: str | None = None,
    progress=None,
    root: str = ROOT,
) -> dict:
    """The benchmark's JSON; with ``out_png`` also its bar chart (:mod:`peisplan.learn.chart`)."""
    if progress is None:

        def progress(line: str) -> None:
            print(line, file=sys.stderr, flush=True)

    names = list(SCENARIOS) if scenarios is None else scenarios
    result = {
        "scenarios": [
            run_scenario(n, os.path.join(root, SCENARIOS[n]), episodes=episodes, progress=progress) for n in names
        ]
    }
    if out_png:
        from .chart import learning_chart

        learning_chart(result, out_png)
        progress(f"[learning] wrote {out_png}")
    return result
