"""The trace summary (text and JSON) and the `trace` CLI commands, including their errors."""

from __future__ import annotations

import inspect
import json
import re
from pathlib import Path

import pytest
from click.testing import CliRunner

from peisplan.trace import format_summary, read_trace, summarize
from peisplan.trace.cli import trace as trace_cli
from peisplan.trace.synthetic import DOCK, GOTO, OPEN, SMELL, write_synthetic_trace


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("summary") / "run.mcap"
    write_synthetic_trace(str(path))
    return path


def _runner() -> CliRunner:
    # click < 8.2 mixes stderr into stdout unless told not to.
    if "mix_stderr" in inspect.signature(CliRunner).parameters:
        return CliRunner(mix_stderr=False)
    return CliRunner()


def test_summary_content(synthetic: Path) -> None:
    s = summarize(read_trace(synthetic))
    assert (s["scenario"], s["complete"], s["duration"]) == ("synthetic-exp5", True, 60.0)
    assert (s["outcome"], s["reason"], s["makespan"]) == ("success", "goal reached", 60.0)
    assert s["actions"] == [
        {"action": GOTO, "start": 0.0, "end": 30.0, "status": "done"},
        {"action": OPEN, "start": 30.0, "end": 40.0, "status": "done"},
        {"action": DOCK, "start": 40.0, "end": 55.0, "status": "done"},
        {"action": SMELL, "start": 55.0, "end": 60.0, "status": "done"},
    ]
    assert s["failures"] == [
        {
            "t": 10.0,
            "device": "tracker",
            "id": "trk",
            "functionality": "ceiling-tracker",
            "reason": "injected by scenario",
        }
    ]
    [reconf] = s["reconfigurations"]
    assert reconf["t"] == 10.0 and reconf["by"] == ["astrid/cam", "astrid/ptrk"]
    assert s["replans"] == []
    assert s["events"]["deploy"] == 5 and s["events"]["action_done"] == 4
    assert s["topics"]["/tf"] == 242 and s["messages"] == sum(s["topics"].values())
    json.dumps(s)  # plain JSON types only


def test_summary_text(synthetic: Path) -> None:
    text = format_summary(summarize(read_trace(synthetic)))
    assert "scenario:  synthetic-exp5" in text
    assert "metadata:  seed=7, step=0.01" in text
    assert "outcome:   success (goal reached), makespan 60.00 s" in text
    assert re.search(r"^  \(goto pippi kitchen\) +0\.00 -> +30\.00  done$", text, re.M)
    assert "reconfigurations (1):" in text and "replans (0):" in text
    assert "truncated" not in text


def test_summary_of_truncated_trace(synthetic: Path, tmp_path: Path) -> None:
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(synthetic.read_bytes()[: synthetic.stat().st_size // 3])
    s = summarize(read_trace(cut))
    assert not s["complete"] and s["outcome"] is None
    assert s["actions"] and s["actions"][-1]["status"] == "running"
    text = format_summary(s)
    assert "truncated" in text and "no task_end event" in text


def test_cli_summary_text_and_json(synthetic: Path) -> None:
    result = _runner().invoke(trace_cli, ["summary", str(synthetic)])
    assert result.exit_code == 0 and "synthetic-exp5" in result.stdout
    result = _runner().invoke(trace_cli, ["summary", str(synthetic), "--json"])
    assert result.exit_code == 0
    assert json.loads(result.stdout)["outcome"] == "success"


def test_cli_gantt_export_recover(synthetic: Path, tmp_path: Path) -> None:
    runner = _runner()
    png = tmp_path / "g.png"
    result = runner.invoke(trace_cli, ["gantt", str(synthetic), "-o", str(png)])
    assert result.exit_code == 0 and png.stat().st_size > 0, result.stderr
    bag = tmp_path / "bag"
    result = runner.invoke(trace_cli, ["export", str(synthetic), "--rosbag", str(bag)])
    assert result.exit_code == 0 and (bag / "metadata.yaml").exists(), result.stderr
    assert "/peisplan/pose/pippi" in result.stdout
    fixed = tmp_path / "fixed.mcap"
    result = runner.invoke(trace_cli, ["recover", str(synthetic), "-o", str(fixed)])
    assert result.exit_code == 0 and "kept 313 messages" in result.stdout
    assert read_trace(fixed).message_count == 313


@pytest.mark.parametrize(
    "args, problem",
    [
        (["summary", "{missing}"], "{missing}: no such file"),
        (["summary", "{garbage}", "--json"], "{garbage}: not an MCAP file"),
        (["gantt", "{missing}", "-o", "{tmp}/x.png"], "{missing}: no such file"),
        (["gantt", "{trace}", "-o", "{tmp}/x.pdf"], "{tmp}/x.pdf: output must end in .png or .svg"),
        (["gantt", "{trace}", "-o", "{tmp}/no/such/dir/x.png"], "{tmp}/no/such/dir/x.png:"),
        (["export", "{garbage}", "--rosbag", "{tmp}/bag"], "{garbage}: not an MCAP file"),
        (["export", "{trace}", "--rosbag", "{tmp}"], "{tmp}: exists already"),
        (["recover", "{missing}", "-o", "{tmp}/r.mcap"], "{missing}: no such file"),
    ],
)
def test_cli_errors_are_one_line_and_exit_2(synthetic: Path, tmp_path: Path, args, problem) -> None:
    garbage = tmp_path / "garbage.mcap"
    garbage.write_text("not a trace\n")
    names = {"missing": tmp_path / "missing.mcap", "garbage": garbage, "trace": synthetic, "tmp": tmp_path}
    result = _runner().invoke(trace_cli, [a.format(**names) for a in args])
    assert result.exit_code == 2
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("peisplan: error: " + problem.format(**names))
    assert "Traceback" not in result.stderr and result.stdout == ""
