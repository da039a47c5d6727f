"""``--format dot`` is one Graphviz graph whatever it shows: ``dot -Tpng -o c.png`` draws one picture.

Several configurations (``--all``, ``--top K``, the steps of ``--task``, several tasks) are a cluster
each; ``--parallel`` adds a cluster per phase with its merged configuration (Figure 7.26), whose
shared functionalities name the actions they serve. The text is checked structurally here, parsed
by pydot (a maintained pure-Python DOT parser, in the test extra), and drawn by Graphviz's ``dot``
when it is installed.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import warnings

import pytest
from conftest import DATA, ROOT, run_cli

SCENARIOS = os.path.join(ROOT, "scenarios")
NEWS = ["--domain", os.path.join(DATA, "task-news.dom"), "--state", os.path.join(DATA, "task-news.state")]

CASES = {
    "all": ([os.path.join(SCENARIOS, "sec3.6-cross-door-all.toml"), "--all"], "configuration ", 4),
    "top": ([os.path.join(SCENARIOS, "sec3.6-cross-door-all.toml"), "--top", "3"], "configuration ", 3),
    "task": ([*NEWS, "--task", "(holding johanna paper)"], "step ", 6),
    "parallel": ([os.path.join(SCENARIOS, "exp8-get-milk.toml"), "--parallel"], "phase ", 8),
    "tasks": (
        [os.path.join(SCENARIOS, "sec6.2.3-vacuum.toml"), "--task", "(cleaned bedroom)", "--task", "(cleaned kitchen)"],
        "step ",
        None,
    ),
}


def structure(text: str) -> dict:
    """One top-level graph, braces balanced outside quoted strings, every edge between declared nodes."""
    bare = re.sub(r'"(?:[^"\\]|\\.)*"', '""', text)
    depth, tops = 0, 0
    for ch in bare:
        if ch == "{":
            tops += depth == 0
            depth += 1
        elif ch == "}":
            depth -= 1
            assert depth >= 0, "a brace closes nothing"
    assert depth == 0 and tops == 1, f"{tops} top-level graphs"
    assert len(re.findall(r"^digraph ", bare, re.M)) == 1
    nodes = re.findall(r"^\s*(\w+) \[label=", bare, re.M)
    assert len(nodes) == len(set(nodes)), "a node id used twice"
    for a, b in re.findall(r"^\s*(\w+) -> (\w+)", bare, re.M):
        assert a in nodes and b in nodes, f"edge {a} -> {b} between undeclared nodes"
    numbered = re.findall(r'subgraph cluster_c(\d+) \{\n\s*label="((?:[^"\\]|\\.)*)"; labeljust=l', text)
    return {"nodes": nodes, "clusters": [title for _, title in sorted(numbered, key=lambda kt: int(kt[0]))]}


def plan_dot(capsys, args) -> str:
    code, out, err = run_cli(capsys, "plan", *args, "--format", "dot")
    assert code == 0, err
    return out


@pytest.mark.parametrize("case", CASES)
def test_several_configurations_are_one_graph(case, capsys):
    args, title, count = CASES[case]
    text = plan_dot(capsys, args)
    found = structure(text)
    titled = [t for t in found["clusters"] if t.startswith(title)]
    if count is not None:
        assert len(titled) == count, found["clusters"]
    else:
        assert len(titled) >= 2
    pydot = pytest.importorskip("pydot", reason="pydot (test extra) parses the dot text")
    with warnings.catch_warnings():  # pydot's grammar uses pyparsing's old names
        warnings.simplefilter("ignore", DeprecationWarning)
        [graph] = pydot.graph_from_dot_data(text)
    assert graph.get_type() == "digraph"


def test_a_parallel_schedule_draws_each_merged_configuration_with_the_actions_it_serves(capsys):
    text = plan_dot(capsys, CASES["parallel"][0])
    clusters = structure(text)["clusters"]
    first = next(t for t in clusters if t.startswith("phase 1,"))
    for action in ("(goto astrid kitchen)", "(open fridge door)", "(pick-up fridge milk)"):
        assert action in first  # Figure 7.26: the three actions merged
    # a functionality of the merged configuration names the actions it serves, one per line
    assert re.search(r'label="\(tc astrid id44 goto kitchen world astrid\)\\n\(goto astrid kitchen\)"', text)
    steps = [t for t in clusters if t.startswith("step ")]
    assert len(steps) == 8 and clusters.index(first) == 8  # the steps in order, then the phases
    assert steps[0].startswith("step 1: (goto astrid kitchen)")


def test_one_configuration_stays_the_graph_of_figures_3_2_and_4_12(capsys):
    text = plan_dot(capsys, [os.path.join(SCENARIOS, "sec4.7-cross-door.toml")])
    assert text.startswith('digraph "configuration 1" {') and structure(text)["clusters"] == []


@pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz's dot is not installed (apt install graphviz)")
@pytest.mark.parametrize("case", ["all", "parallel"])
def test_graphviz_draws_one_picture(case, capsys, tmp_path):
    text = plan_dot(capsys, CASES[case][0])
    proc = subprocess.run(["dot", "-Tpng"], input=text.encode(), capture_output=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.count(b"\x89PNG\r\n\x1a\n") == 1
