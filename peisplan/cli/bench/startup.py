"""``peisplan bench startup``: a whole ``peisplan plan`` process against ``python3 -c "import click"``.

Target (issues 11 and 15): ``peisplan plan scenarios/sec4.7-cross-door.toml`` as a process takes at
most 2.5 times as long as a Python process that imports click. Each round runs every command once,
one after the other, so load from other processes falls on all of them alike; the medians over
``repeat`` rounds are reported. The commands:

* ``python``: ``python3 -c pass``, the interpreter alone (what no command can go below);
* ``click``: ``python3 -c "import click"``, the baseline of the target;
* ``peisplan``: the real command, the console script next to ``sys.executable`` (else the one on
  ``PATH``), planning Section 4.7 from the repository's root;
* ``python -m peisplan.cli``: the same without the console script's wrapper;
* ``peisplan (PATH)``: only when ``PATH`` finds another ``peisplan`` (e.g. a pyenv shim).

Every command runs under two bytecode settings. ``cached``: compiled modules are reused, as after
``pip install`` or any second run in a writable checkout; the children write them under a
temporary ``PYTHONPYCACHEPREFIX`` (not into the tree) in one untimed warm-up round. ``environment``:
the environment as given; where it sets ``PYTHONDONTWRITEBYTECODE``, peisplan's modules are
compiled at every start while the standard library and click come compiled with Python. The
target is judged on ``cached``; ``environment`` shows what compiling costs.
"""

from __future__ import annotations

import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

from . import ROOT

SCENARIO = os.path.join("scenarios", "sec4.7-cross-door.toml")
TARGET_RATIO = 2.5
BYTECODE = ("cached", "environment")


def peisplan_command() -> str | None:
    """The ``peisplan`` console script of this interpreter: next to ``sys.executable``, else on ``PATH``."""
    beside = os.path.join(os.path.dirname(sys.executable), "peisplan")
    if os.path.isfile(beside) and os.access(beside, os.X_OK):
        return beside
    return shutil.which("peisplan")


def commands() -> dict[str, list[str]]:
    """Name -> argv of the processes compared (see the module docstring)."""
    python = sys.executable
    plan = ["plan", SCENARIO]
    script = peisplan_command()
    out = {"python": [python, "-c", "pass"], "click": [python, "-c", "import click"]}
    out["peisplan"] = [script, *plan] if script else [python, "-m", "peisplan.cli", *plan]
    out["python -m peisplan.cli"] = [python, "-m", "peisplan.cli", *plan]
    on_path = shutil.which("peisplan")
    if script and on_path and os.path.realpath(on_path) != os.path.realpath(script):
        out["peisplan (PATH)"] = [on_path, *plan]
    return out


def _environment(bytecode: str, prefix: str) -> dict[str, str]:
    env = dict(os.environ)
    if bytecode == "cached":
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        env["PYTHONPYCACHEPREFIX"] = prefix
    return env


def _run(argv: list[str], env: dict[str, str]) -> float:
    """Wall time of one process; a failing command is an error (its time would mean nothing)."""
    start = time.perf_counter()
    proc = subprocess.run(argv, cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    seconds = time.perf_counter() - start
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(argv)} exited with {proc.returncode}: {proc.stderr.decode().strip()}")
    return seconds


def _optimal_cost(argv: list[str]) -> float:
    """The plan's cost, so that the timed runs are known to plan (not to fail early)."""
    proc = subprocess.run(argv, cwd=ROOT, capture_output=True, text=True, check=True)
    return json.loads(proc.stdout)["configurations"][0]["cost"]


def bench_startup(repeat: int = 21, bytecode: tuple[str, ...] = BYTECODE, progress=None) -> dict:
    """Medians of ``repeat`` interleaved rounds per command and bytecode setting, and the ratios to click;
    ``progress(done, total, round)`` is told before each round."""
    cmds = commands()
    times: dict[tuple[str, str], list[float]] = {(b, name): [] for b in bytecode for name in cmds}
    tell = progress or (lambda done, total, item: None)
    with tempfile.TemporaryDirectory(prefix="peisplan-pycache-") as prefix:
        envs = {b: _environment(b, prefix) for b in bytecode}
        for b in bytecode:  # warm-up: fills the bytecode cache, not timed
            for argv in cmds.values():
                _run(argv, envs[b])
        for i in range(repeat):
            tell(i, repeat, f"round {i + 1}")
            for b in bytecode:
                for name, argv in cmds.items():
                    times[b, name].append(_run(argv, envs[b]))
        tell(repeat, repeat, None)
    cases = []
    ratio = {}
    for b in bytecode:
        click_median = statistics.median(times[b, "click"])
        for name, argv in cmds.items():
            median = statistics.median(times[b, name])
            case = {
                "case": name,
                "bytecode": b,
                "argv": argv,
                "seconds_median": round(median, 4),
                "seconds_min": round(min(times[b, name]), 4),
                "ratio_to_click": round(median / click_median, 3),
            }
            if name == "peisplan":
                ratio[b] = median / click_median
                case.update(target_ratio=TARGET_RATIO, meets_target=ratio[b] <= TARGET_RATIO)
            cases.append(case)
    headline = "cached" if "cached" in ratio else bytecode[0]
    return {
        "benchmark": "startup",
        "scenario": SCENARIO,
        "command": cmds["peisplan"][0],
        "optimal_cost": _optimal_cost(cmds["peisplan"]),
        "repeat": repeat,
        "dont_write_bytecode": bool(os.environ.get("PYTHONDONTWRITEBYTECODE")),
        "target_ratio": TARGET_RATIO,
        "ratio": round(ratio[headline], 3),
        "ratio_bytecode": headline,
        "meets_target": ratio[headline] <= TARGET_RATIO,
        "cases": cases,
    }
