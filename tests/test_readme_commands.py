"""The README's two commands are what CI runs, word for word, and name the extras in one place.

A new user runs the README's first code block (install and run Experiment 8; install the test
extras and run the tests); ``.ci/run`` must run exactly those lines, so that what CI checks is what
the user gets. The extras (``.[test,zenoh]``) are named on one line of each file — the test
command's — so adding an extra is a change of one line in each, which this test compares.
"""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
CI_RUN = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
EXTRAS = re.compile(r"\.\[([a-z0-9,_-]+)\]")


def readme_commands() -> list[str]:
    """The lines of the README's first fenced block (the ``sh ci`` block)."""
    block = re.search(r"^```sh ci\n(.*?)^```", README, re.M | re.S)
    assert block, "the README starts with a ```sh ci block holding its two commands"
    return [line for line in block.group(1).splitlines() if line.strip()]


def ci_commands() -> list[str]:
    return [line for line in CI_RUN.splitlines() if line.strip() and not line.startswith(("#", "set ", "cd "))]


def test_ci_runs_the_readme_commands_word_for_word_first():
    readme = readme_commands()
    assert len(readme) == 2, readme
    assert ci_commands()[:2] == readme


def test_the_extras_are_named_on_the_test_command_line_only_and_alike():
    [run, test] = readme_commands()
    assert "pytest" in test and not EXTRAS.search(run)
    named = [line for line in README.splitlines() if EXTRAS.search(line) and "pip install" in line and "pytest" in line]
    assert named == [test], "one README line installs the test extras: the test command"
    ci_named = [line for line in ci_commands() if EXTRAS.search(line)]
    assert ci_named == [test]
    extras = EXTRAS.search(test).group(1).split(",")
    declared = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]["optional-dependencies"]
    assert set(extras) <= set(declared), f"extras not in pyproject.toml: {set(extras) - set(declared)}"
    assert {"test", "zenoh"} <= set(extras)


def test_the_test_command_runs_in_parallel_and_says_why_tests_skip():
    [_, test] = readme_commands()
    pytest_part = test.split("&&")[1]
    assert "-rs" in pytest_part.split() and "-n" in pytest_part.split()
    declared = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]["optional-dependencies"][
        "test"
    ]
    assert any(d.startswith("pytest-xdist") for d in declared) and any(d.startswith("jsonschema") for d in declared)
    assert "peisplan verify --profile ci" in test


def test_ci_then_runs_the_long_checks():
    rest = ci_commands()[2:]
    assert any("pytest" in line and "-m slow" in line for line in rest)
    assert any("peisplan verify --profile thorough" in line for line in rest)
