"""Writing a trace and reading it back: contents, schemas, determinism, validation."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest
from mcap.reader import make_reader

from peisplan.trace import TraceError, TraceWriter, read_info, read_trace, scene
from peisplan.trace import foxglove_schemas as fox
from peisplan.trace.synthetic import ACTIONS, END_TIME, write_synthetic_trace

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture()
def synthetic(tmp_path: Path) -> Path:
    path = tmp_path / "run.mcap"
    write_synthetic_trace(str(path))
    return path


def test_roundtrip_of_every_topic(tmp_path: Path) -> None:
    path = tmp_path / "t.mcap"
    wall = scene.entity("wall", cubes=[scene.cube((0, 1, 1), (4, 0.1, 2), (0.5, 0.5, 0.5, 1))])
    with TraceWriter(path, scenario="roundtrip", metadata={"seed": 3, "rooms": ["r1", "r2"]}) as w:
        w.scene(0.0, [wall])
        w.event(0.5, "action_start", action="(goto pippi r2)")
        w.functionality(
            0.5, device="pippi", type="laser", id="las", status="started", label="Laser", actions=["(goto pippi r2)"]
        )
        w.channel_sample(
            0.75,
            source="pippi/las/out",
            target="pippi/loc/in",
            desc="(scan pippi)",
            dom="ranges",
            value={"n": 3, "r": [1.0, 2.5, 3.0]},
        )
        w.pose(1.0, "pippi", (1.0, 2.0, 0.0), scene.yaw_quaternion(math.pi / 2))
        w.log(1.25, "laser running", level="warning", name="executor", file="x.py", line=12)
    trace = read_trace(path)

    assert trace.complete
    assert (trace.scenario, trace.metadata) == ("roundtrip", {"seed": 3, "rooms": ["r1", "r2"]})
    assert [(e.t, e.type, dict(e.fields)) for e in trace.events] == [
        (0.5, "action_start", {"action": "(goto pippi r2)"})
    ]
    [a] = trace.activities
    assert (a.device, a.type, a.id, a.label, a.status, a.actions) == (
        "pippi",
        "laser",
        "las",
        "Laser",
        "started",
        ("(goto pippi r2)",),
    )
    [s] = trace.samples
    assert (s.source, s.target, s.desc, s.dom, s.value) == (
        "pippi/las/out",
        "pippi/loc/in",
        "(scan pippi)",
        "ranges",
        {"n": 3, "r": [1.0, 2.5, 3.0]},
    )
    [p] = trace.poses
    assert (p.t, p.stamp_ns, p.parent, p.child, p.position) == (1.0, 10**9, "world", "pippi", (1.0, 2.0, 0.0))
    assert p.orientation == pytest.approx((0.0, 0.0, math.sqrt(0.5), math.sqrt(0.5)))
    [log] = trace.logs
    assert (log.level, log.message, log.name, log.file, log.line) == (3, "laser running", "executor", "x.py", 12)
    [update] = trace.scenes
    entity = update.update["entities"][0]
    assert entity["id"] == "wall" and entity["timestamp"] == {"sec": 0, "nsec": 0}
    assert entity["cubes"][0]["size"] == {"x": 4.0, "y": 0.1, "z": 2.0}
    assert trace.topic_counts == {
        "/log": 1,
        "/peisplan/channels": 1,
        "/peisplan/events": 1,
        "/peisplan/functionalities": 1,
        "/scene": 1,
        "/tf": 1,
    }
    assert (trace.start, trace.end) == (0.0, 1.25)


def test_synthetic_run_reads_back(synthetic: Path) -> None:
    trace = read_trace(synthetic)
    starts = [e.get("action") for e in trace.events_of("action_start")]
    assert starts == list(ACTIONS)
    assert trace.end == END_TIME
    assert {p.child for p in trace.poses} == {"pippi", "astrid"}
    assert trace.library == "peisplan.trace/1" and trace.format == "peisplan-trace/1"


def test_file_is_a_valid_indexed_mcap_with_json_schemas(synthetic: Path) -> None:
    with open(synthetic, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        header = reader.get_header()
    assert header.profile == "" and header.library == "peisplan.trace/1"
    assert summary.statistics.message_count == read_trace(synthetic).message_count
    assert summary.statistics.chunk_count > 1, "small chunks, so a crash loses little"
    by_topic = {c.topic: summary.schemas[c.schema_id] for c in summary.channels.values()}
    assert {t: s.name for t, s in by_topic.items()} == {
        "/peisplan/events": "peisplan.Event",
        "/peisplan/functionalities": "peisplan.FunctionalityActivity",
        "/peisplan/channels": "peisplan.ChannelSample",
        "/tf": "foxglove.FrameTransform",
        "/scene": "foxglove.SceneUpdate",
        "/log": "foxglove.Log",
    }
    assert all(s.encoding == "jsonschema" for s in by_topic.values())
    assert all(c.message_encoding == "json" for c in summary.channels.values())
    assert summary.statistics.message_end_time == int(END_TIME * 1e9), "simulated time, in ns"


def _undeclared_keys(value: object, schema: dict, where: str = "") -> list[str]:
    """Keys in ``value`` that ``schema`` does not declare, recursively."""
    if isinstance(value, dict) and "properties" in schema:
        problems = []
        for key, item in value.items():
            if key not in schema["properties"]:
                problems.append(f"{where}.{key}")
            else:
                problems += _undeclared_keys(item, schema["properties"][key], f"{where}.{key}")
        return problems
    if isinstance(value, list) and "items" in schema:
        return [p for i, item in enumerate(value) for p in _undeclared_keys(item, schema["items"], f"{where}[{i}]")]
    return []


def test_foxglove_messages_use_only_schema_fields(synthetic: Path) -> None:
    trace = read_trace(synthetic)
    from peisplan.trace.reader import iter_messages

    schemas = {"/tf": fox.frame_transform_schema(), "/scene": fox.scene_update_schema(), "/log": fox.log_schema()}
    checked = 0
    for m in iter_messages(synthetic):
        if m.topic in schemas:
            assert _undeclared_keys(m.data, schemas[m.topic]) == [], m.topic
            checked += 1
    assert checked == trace.topic_counts["/tf"] + trace.topic_counts["/scene"] + trace.topic_counts["/log"]
    tf = fox.frame_transform_schema()["properties"]
    assert set(tf) == {"timestamp", "parent_frame_id", "child_frame_id", "translation", "rotation"}
    entity = fox.scene_entity()["properties"]
    assert {"cubes", "cylinders", "frame_locked", "lifetime", "metadata"} <= set(entity)


def test_two_writes_give_identical_bytes(tmp_path: Path) -> None:
    a, b = tmp_path / "a.mcap", tmp_path / "b.mcap"
    write_synthetic_trace(str(a))
    write_synthetic_trace(str(b))
    assert a.read_bytes() == b.read_bytes()


def test_identical_bytes_across_processes_and_hash_seeds(tmp_path: Path) -> None:
    outputs = []
    for seed in ("1", "2"):
        out = tmp_path / f"p{seed}.mcap"
        code = (
            "import sys; from peisplan.trace.synthetic import write_synthetic_trace; write_synthetic_trace(sys.argv[1])"
        )
        subprocess.run(
            [sys.executable, "-c", code, str(out)],
            check=True,
            cwd=REPO,
            env={"PYTHONPATH": str(REPO), "PYTHONHASHSEED": seed},
        )
        outputs.append(out.read_bytes())
    assert outputs[0] == outputs[1]


def test_exception_inside_with_still_closes_the_file(tmp_path: Path) -> None:
    path = tmp_path / "failing.mcap"
    with pytest.raises(RuntimeError, match="simulator exploded"):
        with TraceWriter(path, scenario="failing") as w:
            w.event(1.0, "action_start", action="(goto pippi r2)")
            raise RuntimeError("simulator exploded")
    trace = read_trace(path)
    assert trace.complete and len(trace.events) == 1


def test_close_is_idempotent_and_writes_after_close_fail(tmp_path: Path) -> None:
    path = tmp_path / "closed.mcap"
    w = TraceWriter(path, scenario="closed")
    w.event(0.0, "plan")
    w.close()
    size = path.stat().st_size
    w.close()
    assert path.stat().st_size == size and w.closed
    with pytest.raises(TraceError, match="closed"):
        w.event(1.0, "plan")


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda w: w.event(0.0, "plannen"), "unknown event type 'plannen'"),
        (lambda w: w.event(0.0, "action_start"), "needs field"),
        (lambda w: w.event(0.0, "task_end", outcome="maybe"), "outcome"),
        (lambda w: w.event(0.0, "plan", t=3), "may not be named"),
        (lambda w: w.event(-1.0, "plan"), ">= 0"),
        (lambda w: w.event(float("nan"), "plan"), "finite"),
        (lambda w: w.event(0.0, "plan", cost=float("inf")), "not plain JSON"),
        (lambda w: w.event(0.0, "plan", obj=object()), "not plain JSON"),
        (lambda w: w.functionality(0.0, device="d", type="x", id="i", status="paused"), "status"),
        (lambda w: w.log(0.0, "m", level="loud"), "log level"),
    ],
)
def test_invalid_messages_are_refused(tmp_path: Path, call, message: str) -> None:
    with TraceWriter(tmp_path / "v.mcap", scenario="v") as w:
        with pytest.raises(ValueError, match=message):
            call(w)
    assert read_trace(tmp_path / "v.mcap").message_count == 0


def test_scene_entity_rejects_unknown_primitive_kind() -> None:
    with pytest.raises(ValueError, match="boxes"):
        scene.entity("x", boxes=[])


def test_reading_a_missing_or_foreign_file_raises_trace_error(tmp_path: Path) -> None:
    with pytest.raises(TraceError, match="no such file"):
        read_trace(tmp_path / "missing.mcap")
    (tmp_path / "notes.txt").write_text("hello")
    with pytest.raises(TraceError, match="not an MCAP file"):
        read_info(tmp_path / "notes.txt")
    (tmp_path / "empty.mcap").write_bytes(b"")
    with pytest.raises(TraceError, match="empty"):
        read_trace(tmp_path / "empty.mcap")


def test_corrupt_chunk_is_reported(synthetic: Path, tmp_path: Path) -> None:
    data = bytearray(synthetic.read_bytes())
    needle = json.dumps("(smell pippi fridge)").encode()
    at = data.index(needle)
    data[at + 2] ^= 0x20
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(data))
    with pytest.raises(TraceError, match="corrupt"):
        read_trace(bad)
