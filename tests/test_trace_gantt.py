"""The temporal diagram: its row model (what is drawn where) and stable PNG/SVG output."""

from __future__ import annotations

from pathlib import Path

import pytest

from peisplan.trace import TraceWriter, read_trace
from peisplan.trace.gantt import Bar, gantt, gantt_model, render
from peisplan.trace.synthetic import ACTIONS, GOTO, write_synthetic_trace


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("gantt") / "run.mcap"
    write_synthetic_trace(str(path))
    return path


def test_rows_follow_the_thesis_layout(synthetic: Path) -> None:
    model = gantt_model(read_trace(synthetic))
    assert model.title == "synthetic-exp5"
    assert [(r.group, r.label) for r in model.rows] == [
        ("scenario", "scenario events"),
        ("actions", "actions"),
        ("top-level", "top-level process"),
        ("tracker", "ceiling-tracker"),
        ("pippi", "thinking-cap"),
        ("pippi", "camera"),
        ("pippi", "fridge-edge-tracker"),
        ("astrid", "camera"),
        ("astrid", "pippi-tracker"),
        ("fridge", "open-fridge-door"),
        ("fridge", "rfid-reader"),
    ]
    assert model.actions == ACTIONS


def test_bars_marks_and_lines(synthetic: Path) -> None:
    model = gantt_model(read_trace(synthetic))
    tracker = model.row("tracker", "ceiling-tracker")
    assert tracker.bars == [Bar(0.0, 10.0, "failed", GOTO)]
    assert [(m.t, m.kind) for m in tracker.marks] == [(10.0, "failure")], "one cross, not two"
    assert [(b.start, b.end, b.status) for b in model.row("pippi", "thinking-cap").bars] == [
        (0.0, 30.0, "stopped"),
        (40.0, 55.0, "stopped"),
    ]
    assert [(b.start, b.end) for b in model.row("astrid", "pippi-tracker").bars] == [(10.0, 30.0)]
    assert [(m.t, m.label) for m in model.row("scenario", "scenario events").marks] == [(10.0, "Tracker fails")]
    assert [(m.t, m.kind, m.label) for m in model.lines] == [(10.0, "reconfigure", "re-configuration")]
    assert [b.text for b in model.row("actions", "actions").bars] == list(ACTIONS)
    top = [m.kind for m in model.row("top-level", "top-level process").marks]
    assert top.count("deploy") == 5 and top[-1] == "task_end"


def _parallel_trace(path: Path) -> None:
    """Experiment 8's shape: actions overlap, one instance fails without ever being active,
    and the same device has two instances of one type."""
    spans = {
        "(goto astrid kitchen)": (0, 60),
        "(open fridge door)": (0, 20),
        "(pick-up fridge milk)": (20, 50),
        "(goto astrid living-room)": (60, 90),
    }
    with TraceWriter(path, scenario="exp8-get-milk") as w:
        w.event(0.0, "plan")
        for action, (start, _) in spans.items():
            if start == 0:
                w.event(0.0, "action_start", action=action)
        w.functionality(0.0, device="astrid", type="camera", id="c1", status="started")
        w.functionality(0.0, device="astrid", type="camera", id="c2", status="started")
        w.event(20.0, "action_done", action="(open fridge door)")
        w.event(20.0, "action_start", action="(pick-up fridge milk)")
        w.event(25.0, "functionality_failed", device="fridge", id="arm", functionality="gripper")
        w.event(26.0, "replan", reason="no configuration for (pick-up fridge milk)")
        w.event(50.0, "action_done", action="(pick-up fridge milk)")
        w.event(60.0, "action_done", action="(goto astrid kitchen)")
        w.event(60.0, "action_start", action="(goto astrid living-room)")
        w.event(90.0, "action_failed", action="(goto astrid living-room)", reason="blocked")


def test_overlapping_actions_get_lanes_and_unseen_failures_get_rows(tmp_path: Path) -> None:
    path = tmp_path / "parallel.mcap"
    _parallel_trace(path)
    model = gantt_model(read_trace(path))
    lanes = {r.label: [(b.text, b.status) for b in r.bars] for r in model.rows if r.group == "actions"}
    assert lanes == {
        "actions 1": [
            ("(open fridge door)", "done"),
            ("(pick-up fridge milk)", "done"),
            ("(goto astrid living-room)", "failed"),
        ],
        "actions 2": [("(goto astrid kitchen)", "done")],
    }
    assert [(m.t, m.kind) for m in model.row("actions", "actions 1").marks] == [(90.0, "failure")]
    assert [(r.group, r.label) for r in model.rows[4:]] == [
        ("astrid", "camera [c1]"),
        ("astrid", "camera [c2]"),
        ("fridge", "gripper"),
    ]
    assert [(b.end, b.status) for b in model.row("astrid", "camera [c1]").bars] == [(90.0, "running")]
    assert [m.t for m in model.row("fridge", "gripper").marks] == [25.0]
    assert [(m.t, m.label) for m in model.lines] == [(26.0, "re-plan")]


@pytest.mark.parametrize("suffix, signature", [(".png", b"\x89PNG\r\n\x1a\n"), (".svg", b"<?xml")])
def test_images_are_written_and_byte_stable(synthetic: Path, tmp_path: Path, suffix: str, signature: bytes) -> None:
    first, second = tmp_path / f"a{suffix}", tmp_path / f"b{suffix}"
    model = gantt(synthetic, first)
    render(model, second)
    data = first.read_bytes()
    assert data.startswith(signature) and len(data) > 10_000
    assert data == second.read_bytes()
    if suffix == ".svg":
        assert b"<dc:date>" not in data and b"<dc:creator>" not in data, "no time-dependent metadata"


def test_a_label_stops_at_the_next_bar_of_its_row(tmp_path: Path) -> None:
    from peisplan.trace.gantt import GanttModel, Row

    row = Row(
        "actions",
        "actions 1",
        bars=[Bar(0.0, 1.0, "done", "a", "(a long action label that does not fit)"), Bar(1.0, 5.0, "done", "b", "(b)")],
    )
    model = GanttModel("clip", 0.0, 5.0, (row,), (), ("a", "b"))
    render(model, tmp_path / "clip.svg")
    svg = (tmp_path / "clip.svg").read_text()
    # the first label is clipped to [0, 1) of its row; the last one runs on into the free space
    assert svg.count("<clipPath") == 2  # the axes' own clip, and the first label's


def _chars(text: str, size: float) -> float:
    """A text's length on the time axis, for the layout tests: one second per character."""
    return float(len(text))


def test_top_level_events_at_one_instant_are_all_visible() -> None:
    from peisplan.trace.gantt import GanttModel, Mark, Row, plan_drawing

    top = Row(
        "top-level",
        "top-level process",
        marks=[Mark(0.0, "state_acquired"), Mark(0.0, "plan"), Mark(0.0, "deploy"), Mark(5.0, "reduce")],
    )
    drawing = plan_drawing(GanttModel("t", 0.0, 100.0, (top,), (), ()), _chars)
    lanes = drawing.slots[0].lanes
    assert list(lanes) == ["state_acquired", "plan", "deploy", "reduce"]  # a lane per kind, none shared
    assert len(set(lanes.values())) == 4


def test_event_labels_that_would_overlap_take_another_level() -> None:
    from peisplan.trace.gantt import GanttModel, Mark, Row, plan_drawing

    # Experiment 1's protocol: three labels within a few seconds of each other, one well after
    events = Row(
        "scenario",
        "scenario events",
        marks=[
            Mark(11.1, "scenario_event", "Pippi to observe"),
            Mark(12.6, "scenario_event", "Emil to the door"),
            Mark(14.1, "scenario_event", "Emil's task"),
            Mark(60.0, "scenario_event", "late"),
        ],
    )
    drawing = plan_drawing(GanttModel("t", 0.0, 100.0, (events,), (), ()), _chars)
    assert drawing.levels == [0, 1, 2, 0]
    assert len(drawing.slots[0].levels) == 3


def test_the_time_axis_runs_on_until_the_last_label_ends() -> None:
    from peisplan.trace.gantt import GanttModel, Row, plan_drawing

    row = Row(
        "actions",
        "actions",
        bars=[Bar(0.0, 90.0, "done", "a", "(a)"), Bar(90.0, 100.0, "done", "b", "(goto astrid living-room)")],
    )
    drawing = plan_drawing(GanttModel("t", 0.0, 100.0, (row,), (), ("a", "b")), _chars)
    assert drawing.right >= 90.0 + len("(goto astrid living-room)")
    # a label cut off by the next bar of its row does not stretch the axis
    short = Row(
        "actions",
        "actions",
        bars=[Bar(0.0, 1.0, "done", "a", "(a very long label indeed)"), Bar(1.0, 100.0, "done", "b", "(b)")],
    )
    assert plan_drawing(GanttModel("t", 0.0, 100.0, (short,), (), ("a", "b")), _chars).right == 102.0
