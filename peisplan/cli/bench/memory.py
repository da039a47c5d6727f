"""``peisplan bench memory``: bytes per fact of a large state, and the peak memory of a plan (issue 13).

Two measurements, each in a fresh interpreter (so that nothing this process has loaded counts):

* **state** — a state file of :data:`FACTS` facts (four shapes, a quarter each: a valued
  variable ``(at o7 = room3)``, a three-argument relation ``(connects room1 room2 door5)``, a
  two-argument relation ``(visible r3 o8)`` and a number ``(weight o9 = 42)``; about 27 bytes of
  text per fact) is written to a temporary directory and read with
  :func:`peisplan.lang.files.load_state`. ``bytes_per_fact`` is what the process holds *after*
  the load (resident set, after garbage collection, minus the resident set before it) divided by
  the number of facts: the state itself, plus whatever the allocator kept of the reading (an
  upper bound of the state's own size). ``peak_bytes_per_fact`` is the same for the peak resident
  set during the load. Target: ``bytes_per_fact`` at most :data:`TARGET_BYTES_PER_FACT`.
  ``load_seconds`` is the wall time of the load (issue 15: the reader's speed; no target, a
  figure to watch).
* **plan** — ``peisplan plan scenarios/sec4.7-cross-door.toml`` as a whole process: its peak
  resident set, next to that of ``python3 -c "import click"`` (what any click command costs).

The resident set is read from ``/proc/self/statm`` where there is one (Linux), else the peak
(``ru_maxrss``) stands for both.
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import tempfile
import time

from . import ROOT

FACTS = 1_000_000
TARGET_BYTES_PER_FACT = 300
SCENARIO = os.path.join("scenarios", "sec4.7-cross-door.toml")


def write_state(path: str, facts: int) -> int:
    """A state file of ``facts`` facts (the shapes of the module docstring); its size in bytes."""
    with open(path, "w", encoding="utf-8") as f:
        f.write("(state\n")
        for i in range(facts):
            shape = i % 4
            if shape == 0:
                f.write(f" (at o{i} = room{i % 997})\n")
            elif shape == 1:
                f.write(f" (connects room{i % 997} room{i * 7 % 997} door{i})\n")
            elif shape == 2:
                f.write(f" (visible r{i % 50} o{i})\n")
            else:
                f.write(f" (weight o{i} = {i % 100})\n")
        f.write(")\n")
    return os.path.getsize(path)


def _resident() -> int | None:
    """The resident set of this process in bytes, None where it cannot be read."""
    try:
        with open("/proc/self/statm", encoding="ascii") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        return None


def _max_resident() -> int:
    """The peak resident set of this process in bytes (``ru_maxrss`` is KiB on Linux, bytes on macOS)."""
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak if sys.platform == "darwin" else peak * 1024


def measure_state(path: str) -> dict:
    """In this process: load the state at ``path`` and report what it holds (run in a fresh one)."""
    import gc

    from ...lang.files import load_state

    gc.collect()
    before, peak_before = _resident(), _max_resident()
    start = time.perf_counter()
    state = load_state(path)
    seconds = time.perf_counter() - start
    gc.collect()
    after, peak = _resident(), _max_resident()
    facts = len(state.values)
    held = (after - before) if after is not None and before is not None else peak - peak_before
    return {
        "facts": facts,
        "load_seconds": round(seconds, 3),
        "bytes_held": held,
        "bytes_per_fact": round(held / facts, 1) if facts else None,
        "peak_bytes": peak,
        "peak_bytes_per_fact": round((peak - peak_before) / facts, 1) if facts else None,
    }


def _child_environment() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([ROOT] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
    return env


def _peak_rss(argv: list[str]) -> dict:
    """Run ``argv`` to its end and report its peak resident set in bytes."""
    start = time.perf_counter()
    proc = subprocess.Popen(
        argv, cwd=ROOT, env=_child_environment(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    seconds = time.perf_counter() - start
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(argv)} exited with {proc.returncode}")
    peak = usage.ru_maxrss if sys.platform == "darwin" else usage.ru_maxrss * 1024
    return {"argv": argv, "seconds": round(seconds, 3), "peak_bytes": peak}


def bench_memory(repeat: int = 1, facts: int = FACTS, progress=None) -> dict:
    """Both measurements (see the module docstring); ``repeat`` is accepted for ``peisplan bench``
    and unused: memory does not vary between runs the way time does. ``progress(done, total, item)``
    is told before each of the four steps."""
    del repeat

    def step(done: int, item: str | None) -> None:
        if progress:
            progress(done, 4, item)

    step(0, f"writing a state of {facts} facts")
    with tempfile.TemporaryDirectory(prefix="peisplan-memory-") as tmp:
        path = os.path.join(tmp, "large.state")
        size = write_state(path, facts)
        step(1, f"reading the {facts}-fact state in a fresh process")
        code = (
            "import json, sys; from peisplan.cli.bench.memory import measure_state; "
            "print(json.dumps(measure_state(sys.argv[1])))"
        )
        proc = subprocess.run(
            [sys.executable, "-c", code, path], cwd=ROOT, env=_child_environment(), capture_output=True, text=True
        )
        if proc.returncode != 0:
            raise RuntimeError(f"reading the large state failed: {proc.stderr.strip()}")
        state = json.loads(proc.stdout)
    state.update(
        file_bytes=size,
        target_bytes_per_fact=TARGET_BYTES_PER_FACT,
        meets_target=state["bytes_per_fact"] is not None and state["bytes_per_fact"] <= TARGET_BYTES_PER_FACT,
    )
    step(2, "planning Section 4.7")
    plan = _peak_rss([sys.executable, "-m", "peisplan.cli", "plan", SCENARIO])
    step(3, "python3 -c 'import click'")
    click = _peak_rss([sys.executable, "-c", "import click"])
    step(4, None)
    return {
        "benchmark": "memory",
        "state": state,
        "plan": {
            "scenario": SCENARIO,
            "peak_bytes": plan["peak_bytes"],
            "seconds": plan["seconds"],
            "click_peak_bytes": click["peak_bytes"],
            "peak_bytes_over_click": plan["peak_bytes"] - click["peak_bytes"],
        },
    }
