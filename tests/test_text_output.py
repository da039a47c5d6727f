"""``plan --format text`` ends with exactly one newline, whatever it prints (a shell prompt starts on a line
of its own, and ``> file`` gives a proper text file)."""

from __future__ import annotations

import os
import re

import pytest
from conftest import DATA, ROOT, run_cli

SCENARIOS = os.path.join(ROOT, "scenarios")
DOOR = ["--domain", os.path.join(DATA, "door.dom"), "--state", os.path.join(DATA, "door.state")]

CASES = {
    "goal": ([os.path.join(SCENARIOS, "sec4.7-cross-door.toml")], 0),
    "all": ([os.path.join(SCENARIOS, "sec3.6-cross-door-all.toml"), "--all"], 0),
    "no configuration": ([*DOOR, "--goal", "(do-cross-door emil door1)"], 1),
    "task": ([os.path.join(SCENARIOS, "exp3-smell-fridge.toml")], 0),
    "no plan": ([os.path.join(SCENARIOS, "exp3-smell-fridge.toml"), "--task", "(robot nobody)"], 1),
    "parallel": ([os.path.join(SCENARIOS, "exp8-get-milk.toml"), "--parallel"], 0),
    "two tasks": (
        [os.path.join(SCENARIOS, "sec6.2.3-vacuum.toml"), "--task", "(cleaned bedroom)", "--task", "(cleaned kitchen)"],
        0,
    ),
}


def timeless(text: str) -> str:
    """The text without the planning time (the one part that varies between runs)."""
    return re.sub(r"\d+\.\d+ s\b", "T s", text)


@pytest.mark.parametrize("case", CASES)
def test_text_ends_with_one_newline(case, capsys, tmp_path):
    args, status = CASES[case]
    code, out, _ = run_cli(capsys, "plan", *args, "--format", "text")
    assert code == status
    assert out.endswith("\n") and not out.endswith("\n\n"), repr(out[-40:])
    target = tmp_path / "out.txt"
    run_cli(capsys, "plan", *args, "--format", "text", "--out", str(target))
    assert timeless(target.read_text()) == timeless(out)
