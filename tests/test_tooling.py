"""The static checks as tests: ruff (lint and format) on the code, mypy --strict on the pure core (configured in
pyproject.toml).

Each runs the tool as a developer would, from the repository root, and fails with its report. A test
is skipped only when its tool is not installed (``pip install -e '.[test]'`` installs both).
"""

import importlib.util
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _command(tool: str) -> list[str]:
    """How to run ``tool``: as a module of this interpreter if it has one, else from PATH; skip if neither."""
    if importlib.util.find_spec(tool) is not None:
        return [sys.executable, "-m", tool]
    exe = shutil.which(tool)
    if exe is None:
        pytest.skip(f"{tool} not installed (pip install -e '.[test]' installs it)")
    return [exe]


def _check(tool: str, *args: str) -> None:
    command = _command(tool) + list(args)
    proc = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=900)
    if proc.returncode != 0:
        shown = " ".join([tool, *args])
        pytest.fail(f"`{shown}` exited with {proc.returncode}:\n{proc.stdout}{proc.stderr}", pytrace=False)


def test_ruff_check_is_clean():
    _check("ruff", "check", "peisplan", "tests", "verify")


def test_ruff_format_is_clean():
    """The code is as ``ruff format`` writes it (line length and style from [tool.ruff])."""
    _check("ruff", "format", "--check", "peisplan", "tests", "verify")


def test_mypy_is_clean():
    """``mypy`` with no arguments: the files and the strictness come from [tool.mypy]."""
    _check("mypy")


def test_the_core_is_configured_strict_and_the_tools_are_test_dependencies():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())
    mypy = project["tool"]["mypy"]
    assert mypy["strict"] is True
    assert {"peisplan/errors.py", "peisplan/lang", "peisplan/planning"} <= set(mypy["files"])
    test_extra = project["project"]["optional-dependencies"]["test"]
    assert {re.match(r"[A-Za-z0-9_.-]+", req).group() for req in test_extra} >= {"ruff", "mypy"}
