"""Shared by the interop tests: which external planners are installed, and running them on PDDL files."""

from __future__ import annotations

import glob
import importlib.util
import os
import subprocess
import sys

import pytest
from conftest import ROOT

HAVE_UP = importlib.util.find_spec("unified_planning") is not None
HAVE_FD = importlib.util.find_spec("up_fast_downward") is not None
HAVE_PYPERPLAN = importlib.util.find_spec("pyperplan") is not None

needs_up = pytest.mark.skipif(not HAVE_UP, reason="unified-planning is not installed (pip install '.[interop]')")
needs_fd = pytest.mark.skipif(
    not (HAVE_UP and HAVE_FD), reason="up-fast-downward is not installed (pip install '.[interop]')"
)
needs_pyperplan = pytest.mark.skipif(not HAVE_PYPERPLAN, reason="pyperplan is not installed (pip install '.[interop]')")


def task_scenarios() -> list:
    """Every bundled scenario with a task."""
    import peisplan

    out = []
    for path in sorted(glob.glob(os.path.join(ROOT, "scenarios", "*.toml"))):
        if peisplan.load_scenario(path).tasks:
            out.append(path)
    return out


def fast_downward(domain_file: str, problem_file: str, workdir: str, search: str = "astar(blind())") -> list:
    """Fast Downward (the binaries up-fast-downward ships) on PDDL files: the plan's lines."""
    spec = importlib.util.find_spec("up_fast_downward")
    driver = os.path.join(os.path.dirname(spec.origin), "downward", "fast-downward.py")
    plan = os.path.join(workdir, "sas_plan")
    run = subprocess.run(
        [sys.executable, driver, "--plan-file", plan, domain_file, problem_file, "--search", search],
        cwd=workdir,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    with open(plan, encoding="utf-8") as handle:
        return handle.read().splitlines()


def pyperplan(domain_file: str, problem_file: str) -> list:
    """pyperplan (breadth-first search: shortest plans) on PDDL files: the plan's lines."""
    run = subprocess.run(
        [sys.executable, "-m", "pyperplan", "-s", "bfs", domain_file, problem_file],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 0, run.stdout[-2000:] + run.stderr[-2000:]
    with open(problem_file + ".soln", encoding="utf-8") as handle:
        return handle.read().splitlines()
