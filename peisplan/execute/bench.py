"""``peisplan bench execute``: how much faster than real time the experiments run, traces included.

Each of the eight experiment scenarios (Experiment 8 also ``--sequential``) runs ``repeat`` times at
its own step with its trace written to a temporary file; the median wall time gives the real-time
factor (simulated seconds per wall second) and the trace rate (messages per wall second).
"""

from __future__ import annotations

import os
import statistics
import tempfile

from .run import execute
from .scenario import load_execution

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CASES = [
    ("exp1-cross-door", True),
    ("exp2-carry-bar", True),
    ("exp3-smell-fridge", True),
    ("exp4-smell-fridge-astrid", True),
    ("exp5-reconfigure", True),
    ("exp6-replan", True),
    ("exp7-fetch-book", True),
    ("exp8-get-milk", True),
    ("exp8-get-milk", False),
]


def bench_execute(repeat: int = 3, scenarios_dir: str | None = None, progress=None) -> dict:
    """JSON-ready timings: one entry per case, and the Experiment 8 makespans and their ratio;
    ``progress(done, total, case)`` is told before each case."""
    directory = scenarios_dir or os.path.join(ROOT, "scenarios")
    tell = progress or (lambda done, total, item: None)
    cases = []
    makespans = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, parallel in CASES:
            tell(len(cases), len(CASES), f"{name}{'' if parallel else ' --sequential'}")
            execution = load_execution(os.path.join(directory, name + ".toml"))
            runs = [
                execute(execution, parallel=parallel, trace=os.path.join(tmp, f"{name}-{i}.mcap"))
                for i in range(repeat)
            ]
            wall = statistics.median(r["wall_time"] for r in runs)
            r = runs[0]
            mode = "parallel" if parallel else "sequential"
            cases.append(
                {
                    "scenario": name,
                    "mode": mode,
                    "outcome": r["outcome"],
                    "step": execution.step,
                    "sim_time": r["sim_time"],
                    "makespan": r["makespan"],
                    "wall_time": wall,
                    "real_time_factor": r["sim_time"] / wall,
                    "trace_messages": r["messages"],
                    "messages_per_second": r["messages"] / wall,
                }
            )
            if name == "exp8-get-milk":
                makespans[mode] = r["makespan"]
    tell(len(CASES), len(CASES), None)
    out = {"benchmark": "execute", "repeat": repeat, "cases": cases}
    if len(makespans) == 2:  # both runs of Experiment 8 (every case by default)
        out["exp8"] = {
            **makespans,
            "ratio": makespans["parallel"] / makespans["sequential"],
            "thesis": {"parallel": 230, "sequential": 270, "ratio": 230 / 270},
        }
    out["min_real_time_factor"] = min(c["real_time_factor"] for c in cases)
    return out
