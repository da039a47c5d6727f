"""Traces a Foxglove user can rely on: every channel loads, every message validates, a seek shows
the whole scene; and traces written before typed channel values still read (issue 19).

The checks run on every committed trace (``git ls-files '*.mcap'``) and on traces written here:
the synthetic run, Experiments 1 and 8 through the Python API, Experiment 6 with a robot removed
(so the scene loses an entity), and every shape of channel value.
"""

from __future__ import annotations

import dataclasses
import json
import subprocess
from pathlib import Path
from typing import Any

import jsonschema
import pytest
from click.testing import CliRunner
from hypothesis import given
from hypothesis import strategies as st
from mcap.reader import make_reader
from test_execute_cli import copy_scenario

from peisplan.execute.run import execute
from peisplan.execute.scenario import load_execution
from peisplan.trace import TraceWriter, iter_messages, read_trace, recover, scene, schemas, summarize, values
from peisplan.trace import foxglove_schemas as fox
from peisplan.trace.cli import trace as trace_cli
from peisplan.trace.gantt import gantt
from peisplan.trace.mcapio import chunk_compression
from peisplan.trace.rosbag import export_rosbag
from peisplan.trace.synthetic import write_synthetic_run, write_synthetic_trace
from peisplan.trace.writer import encode

REPO = Path(__file__).resolve().parents[1]
VENDORED = REPO / "peisplan" / "trace" / "foxglove_jsonschema"

# ---------------------------------------------------------------- Foxglove's JSON-Schema reading rules

_SCALARS = ("boolean", "string", "number", "integer")


def foxglove_problems(schema: dict[str, Any], where: str = "") -> list[str]:
    """Why Foxglove's JSON-Schema reader (``parseJsonSchema`` of its MCAP support) would reject
    ``schema`` and skip the topic: every field needs one supported ``type`` (or is an enum of
    numeric constants), objects need ``properties``, arrays need typed ``items`` (not arrays)."""
    here = where or "<message>"
    if schema.get("type") != "object":
        return [f"{here}: expected type object, got {schema.get('type')!r}"]
    if not isinstance(schema.get("properties"), dict):
        return [f"{here}: object without properties"]
    problems = []
    for name, field in schema["properties"].items():
        path = f"{where}.{name}" if where else name
        if "oneOf" in field:
            consts = [option.get("const") for option in field["oneOf"]]
            if not all(isinstance(c, (int, float)) and not isinstance(c, bool) for c in consts):
                problems.append(f"{path}: oneOf alternatives must be numeric constants")
            continue
        kind = field.get("type")
        if kind == "object":
            problems += foxglove_problems(field, path)
        elif kind == "array":
            items = field.get("items")
            item_kind = items.get("type") if isinstance(items, dict) else None
            if item_kind == "object":
                problems += foxglove_problems(items, f"{path}[]")
            elif item_kind not in _SCALARS:
                problems.append(f"{path}[]: unsupported item type {item_kind!r}")
            elif items.get("contentEncoding") is not None:
                problems.append(f"{path}[]: contentEncoding in array items")
        elif kind not in _SCALARS:
            problems.append(f"{path}: unsupported type {kind!r}")
        elif field.get("contentEncoding") not in (None, "base64"):
            problems.append(f"{path}: unsupported contentEncoding {field['contentEncoding']!r}")
    return problems


def test_the_checker_rejects_the_untyped_value_of_older_traces() -> None:
    assert foxglove_problems(LEGACY_CHANNEL_SCHEMA) == ["value: unsupported type None"]
    assert foxglove_problems({"type": "object", "properties": {"a": {"type": ["number", "null"]}}})
    assert foxglove_problems(
        {
            "type": "object",
            "properties": {"a": {"type": "array", "items": {"type": "array", "items": {"type": "number"}}}},
        }
    )
    assert foxglove_problems({"type": "object", "properties": {"a": {"type": "object"}}})


# ---------------------------------------------------------------- traces to check


def committed_traces() -> list[Path]:
    try:
        listed = subprocess.run(
            ["git", "ls-files", "-z", "--", "*.mcap"], cwd=REPO, capture_output=True, check=True
        ).stdout.decode()
    except (OSError, subprocess.CalledProcessError):
        return []
    return [REPO / name for name in listed.split("\0") if name]


VALUE_ZOO = [
    0.5,
    -2,
    True,
    False,
    None,
    "everything in it smells fresh",
    [-2.6, 0.0],
    [0.578, 0.01, None],
    [],
    {"angles": [-1.571, 0.0, 1.571], "max_range": 8.0, "ranges": [1.449, 3.0, 0.8]},
    [
        {"bearing": -0.276, "color": [0.85, 0.25, 0.25], "kind": "robot", "name": "pippi", "range": 2.3},
        {"bearing": 0.267, "kind": "door", "name": "door1", "orientation": 0.752, "range": None},
    ],
    [{"object": "fish", "odour": "rotten", "strength": 0.429}, {"object": "milk", "odour": "fresh", "strength": 0.3}],
    [{"object": "book1", "tag": {"color": "red", "item": "book"}}],
    [[1, 2], [3, 4]],
    {"kind": "null", "n": 1},
]


def _write_value_zoo(path: Path) -> None:
    """Every shape of channel value, and a scene that gains and loses an entity."""
    lamp = scene.entity(
        "lamp",
        spheres=[
            {"pose": scene.pose((1, 1, 2)), "size": scene.vector((0.2, 0.2, 0.2)), "color": scene.color((1, 1, 0.5, 1))}
        ],
    )
    wall = scene.entity("wall", cubes=[scene.cube((0, 1, 1), (4, 0.1, 2), (0.5, 0.5, 0.5, 1))])
    with TraceWriter(path, scenario="zoo") as w:
        for t, entities in ((0.0, [wall]), (1.0, [wall, lamp]), (2.0, [lamp]), (3.0, [lamp, wall])):
            w.scene_snapshot(t, entities)
        for i, value in enumerate(VALUE_ZOO):
            w.channel_sample(3.0 + 0.25 * i, source="a/f/out", target="b/g/in", desc=f"(v{i})", dom="any", value=value)


def _scenario(name: str, step: float | None = None):
    x = load_execution(str(REPO / "scenarios" / f"{name}.toml"))
    return x if step is None else dataclasses.replace(x, step=step)


@pytest.fixture(scope="module")
def fresh(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    base = tmp_path_factory.mktemp("fresh")
    paths = {name: base / f"{name}.mcap" for name in ("synthetic", "zoo", "exp8", "exp1", "exp6-removed")}
    write_synthetic_trace(str(paths["synthetic"]))
    _write_value_zoo(paths["zoo"])
    execute(_scenario("exp8-get-milk"), trace=str(paths["exp8"]))
    execute(_scenario("exp1-cross-door", step=0.2), trace=str(paths["exp1"]))
    removed = copy_scenario(
        "exp6-replan",
        base,
        append='\n[[events]]\nlabel = "Astrid leaves"\nkind = "remove-robot"\nrobot = "astrid"\nat = 10.0\n',
    )
    execute(load_execution(removed), trace=str(paths["exp6-removed"]))
    return paths


@pytest.fixture(scope="module")
def traces(fresh: dict[str, Path]) -> list[Path]:
    return committed_traces() + list(fresh.values())


def _channels(path: Path) -> list[tuple[str, str, dict[str, Any]]]:
    """(topic, schema name, schema) of every channel in the file."""
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    out = []
    for channel in sorted(summary.channels.values(), key=lambda c: c.id):
        record = summary.schemas[channel.schema_id]
        assert record.encoding == "jsonschema" and channel.message_encoding == "json", channel.topic
        out.append((channel.topic, record.name, json.loads(record.data)))
    return out


# ---------------------------------------------------------------- every channel loads and every message validates


def test_every_field_of_every_channel_schema_has_a_type(traces: list[Path]) -> None:
    checked = set()
    for path in traces:
        for topic, name, schema in _channels(path):
            assert foxglove_problems(schema) == [], f"{path.name} {topic} ({name})"
            checked.add(topic)
    assert checked == {
        schemas.EVENTS_TOPIC,
        schemas.FUNCTIONALITIES_TOPIC,
        schemas.CHANNELS_TOPIC,
        schemas.TF_TOPIC,
        schemas.SCENE_TOPIC,
        schemas.LOG_TOPIC,
    }


def test_every_message_validates_against_its_channel_schema(traces: list[Path]) -> None:
    for path in traces:
        validators = {}
        for topic, _name, schema in _channels(path):
            jsonschema.Draft202012Validator.check_schema(schema)
            validators[topic] = jsonschema.Draft202012Validator(schema)
        counts: dict[str, int] = {}
        for m in iter_messages(path):
            errors = [e.message for e in validators[m.topic].iter_errors(m.data)]
            assert errors == [], f"{path.name} {m.topic} t={m.t}: {errors[:3]}"
            counts[m.topic] = counts.get(m.topic, 0) + 1
        assert counts == read_trace(path).topic_counts


def test_foxglove_schemas_are_the_vendored_official_ones_with_required_lists(fresh: dict[str, Path]) -> None:
    files = {schemas.TF_TOPIC: "FrameTransform", schemas.SCENE_TOPIC: "SceneUpdate", schemas.LOG_TOPIC: "Log"}
    for topic, name, schema in _channels(fresh["exp8"]):
        if topic in files:
            official = json.loads((VENDORED / f"{files[topic]}.json").read_text())
            assert schema == official and name == official["title"]
    entity = fox.scene_entity()
    assert set(entity["required"]) == set(entity["properties"])
    assert fox.scene_update_schema()["required"] == ["deletions", "entities"]
    assert "foxglove-sdk" in fox.SOURCE and "ca8a1ced" in (VENDORED / "README.md").read_text()


# ---------------------------------------------------------------- a seek shows the whole scene


def _apply(entities: dict[str, dict], update: dict[str, Any]) -> dict[str, dict]:
    """A SceneUpdate applied as Foxglove's 3D panel does: entities replace those with the same id,
    then deletions remove matching entities older than the deletion."""
    for entity in update["entities"]:
        entities[entity["id"]] = entity
    for deletion in update["deletions"]:
        stamp = (deletion["timestamp"]["sec"], deletion["timestamp"]["nsec"])
        for key in [k for k, e in entities.items() if deletion["type"] == 1 or k == deletion["id"]]:
            if (entities[key]["timestamp"]["sec"], entities[key]["timestamp"]["nsec"]) < stamp:
                del entities[key]
    return entities


def _content(entities: dict[str, dict]) -> dict[str, dict]:
    return {key: {k: v for k, v in e.items() if k != "timestamp"} for key, e in entities.items()}


def test_seeking_to_any_message_time_shows_the_complete_scene(traces: list[Path]) -> None:
    for path in traces:
        messages = sorted(iter_messages(path), key=lambda m: m.log_time)  # stable: file order at equal times
        scenes = [m for m in messages if m.topic == schemas.SCENE_TOPIC]
        assert scenes and scenes[0].log_time == messages[0].log_time, f"{path.name}: no scene at the start"
        played: dict[str, dict] = {}
        latest = None
        i = 0
        for m in messages:
            while i < len(scenes) and scenes[i].log_time <= m.log_time:
                latest = scenes[i]
                played = _apply(played, latest.data)
                i += 1
            alone = _apply({}, latest.data)
            assert _content(alone) == _content(played), f"{path.name}: seek to t={m.t}"
            if m.topic == schemas.TF_TOPIC:
                frames = {e["frame_id"] for e in alone.values() if e["frame_locked"]}
                assert m.data["child_frame_id"] in frames, f"{path.name}: no body for a robot at t={m.t}"


def test_executed_traces_have_a_snapshot_in_every_simulated_second(fresh: dict[str, Path]) -> None:
    for name in ("exp8", "exp1", "exp6-removed"):
        trace = read_trace(fresh[name])
        seconds = {int(s.t + 1e-9) for s in trace.scenes}
        assert set(range(int(trace.end))) <= seconds, f"{name}: a second without a scene snapshot"
        robots = {p.child for p in trace.poses}
        first = {e["id"] for e in trace.scenes[0].update["entities"]}
        assert {"walls"} | {f"robot/{r}" for r in robots} <= first, name
    removed = read_trace(fresh["exp6-removed"])
    gone = [(s.t, d["id"]) for s in removed.scenes for d in s.update["deletions"]]
    assert gone == [(10.0, "robot/astrid")]
    assert all(("robot/astrid" in {e["id"] for e in s.update["entities"]}) == (s.t < 10.0) for s in removed.scenes)


def test_snapshots_delete_what_is_gone_and_refuse_duplicate_ids(fresh: dict[str, Path], tmp_path: Path) -> None:
    zoo = read_trace(fresh["zoo"])
    assert [sorted(e["id"] for e in s.update["entities"]) for s in zoo.scenes] == [
        ["wall"],
        ["lamp", "wall"],
        ["lamp"],
        ["lamp", "wall"],
    ]
    assert [[d["id"] for d in s.update["deletions"]] for s in zoo.scenes] == [[], [], ["wall"], []]
    wall = scene.entity("wall")
    with TraceWriter(tmp_path / "dup.mcap", scenario="dup") as w, pytest.raises(ValueError, match="unique"):
        w.scene_snapshot(0.0, [wall, wall])


def _compressions(path: Path) -> set[str]:
    with open(path, "rb") as f:
        return {c.compression for c in make_reader(f).get_summary().chunk_indexes}


def test_executed_traces_have_zstd_chunks_and_recovery_keeps_them(fresh: dict[str, Path], tmp_path: Path) -> None:
    assert _compressions(fresh["exp8"]) == {"zstd"} and chunk_compression(fresh["exp8"]) == "zstd"
    assert _compressions(fresh["synthetic"]) == {""} and chunk_compression(fresh["synthetic"]) == "none"
    out = tmp_path / "recovered.mcap"
    assert recover(fresh["exp8"], out).messages == read_trace(fresh["exp8"]).message_count
    assert _compressions(out) == {"zstd"}
    assert [m.data for m in iter_messages(out)] == [m.data for m in iter_messages(fresh["exp8"])]
    with pytest.raises(ValueError, match="compression"):
        TraceWriter(tmp_path / "x.mcap", scenario="x", compression="gzip")
    assert not (tmp_path / "x.mcap").exists()


# ---------------------------------------------------------------- typed channel values


def test_channel_values_read_back_exactly_and_are_plottable(fresh: dict[str, Path]) -> None:
    zoo = read_trace(fresh["zoo"])
    assert [s.value for s in zoo.samples] == VALUE_ZOO
    raw = [m.data["value"] for m in iter_messages(fresh["zoo"]) if m.topic == schemas.CHANNELS_TOPIC]
    assert [v["kind"] for v in raw[:9]] == [
        "number",
        "number",
        "boolean",
        "boolean",
        "null",
        "text",
        "numbers",
        "structure",
        "structure",
    ]
    assert raw[0]["number"] == 0.5 and raw[6]["numbers"] == [-2.6, 0.0]
    assert [(p["name"], p["numbers"]) for p in raw[7]["series"]] == [("0", [0.578]), ("1", [0.01])]
    scan = {p["name"]: p["numbers"] for p in raw[9]["series"]}
    assert scan == {"angles": [-1.571, 0.0, 1.571], "max_range": [8.0], "ranges": [1.449, 3.0, 0.8]}
    image = {p["name"]: p["numbers"] for p in raw[10]["series"]}
    assert image == {
        "pippi.bearing": [-0.276],
        "pippi.color": [0.85, 0.25, 0.25],
        "pippi.range": [2.3],
        "door1.bearing": [0.267],
        "door1.orientation": [0.752],
    }
    assert [p["name"] for p in raw[11]["series"]] == ["fish.strength", "milk.strength"]
    exp8 = read_trace(fresh["exp8"])
    poses = [s for s in exp8.samples if s.dom == "planar-pose-a"]
    assert poses and all(isinstance(s.value, list) and len(s.value) == 3 for s in poses)


_json = st.recursive(
    st.none()
    | st.booleans()
    | st.integers(-(10**6), 10**6)
    | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner, max_size=4),
    max_leaves=12,
)
_VALUE_VALIDATOR = jsonschema.Draft202012Validator(values.SCHEMA)


@given(_json)
def test_any_json_value_round_trips_through_its_typed_form(value: Any) -> None:
    typed = json.loads(encode(values.encode(value)))
    assert _VALUE_VALIDATOR.is_valid(typed)
    assert values.is_encoded(typed)
    assert values.decode(typed) == value


# ---------------------------------------------------------------- traces written before typed values

LEGACY_CHANNEL_SCHEMA = {
    "title": schemas.CHANNEL_SCHEMA_NAME,
    "description": "A sample of the data flowing on a channel between two functionalities",
    "type": "object",
    "properties": {
        "t": {"type": "number", "minimum": 0, "description": "Simulated time, seconds"},
        "from": {"type": "string"},
        "to": {"type": "string"},
        "desc": {"type": "string"},
        "dom": {"type": "string"},
        "value": {"description": "The sampled value (any JSON)"},
    },
    "required": ["t", "from", "to", "desc", "dom", "value"],
    "additionalProperties": False,
}


class _LegacyWriter(TraceWriter):
    """Writes ``/peisplan/channels`` as traces did before typed values: the untyped schema above
    and the value as plain JSON."""

    def _register_channels(self) -> dict[str, int]:
        channels = super()._register_channels()
        schema_id = self._mcap.register_schema(schemas.CHANNEL_SCHEMA_NAME, "jsonschema", encode(LEGACY_CHANNEL_SCHEMA))
        channels[schemas.CHANNELS_TOPIC] = self._mcap.register_channel(schemas.CHANNELS_TOPIC, "json", schema_id)
        return channels

    def channel_sample(self, t: float, *, source: str, target: str, desc: str, dom: str, value: Any) -> None:
        self._write(
            schemas.CHANNELS_TOPIC, t, {"t": t, "from": source, "to": target, "desc": desc, "dom": dom, "value": value}
        )


def test_traces_with_untyped_channel_values_still_read_summarise_chart_export_and_recover(
    fresh: dict[str, Path], tmp_path: Path
) -> None:
    legacy = tmp_path / "legacy.mcap"
    with _LegacyWriter(legacy, scenario="synthetic-exp5", metadata={"seed": 7, "step": 0.01}) as w:
        write_synthetic_run(w)
        for i, value in enumerate(VALUE_ZOO):
            w.channel_sample(60.0, source="a/f/out", target="b/g/in", desc=f"(v{i})", dom="any", value=value)
    stored = [m.data["value"] for m in iter_messages(legacy) if m.topic == schemas.CHANNELS_TOPIC]
    assert stored[0] == [-3.0, 0.0], "plain values, as older traces have them"
    old, new = read_trace(legacy), read_trace(fresh["synthetic"])
    assert [s.value for s in old.samples] == [s.value for s in new.samples] + VALUE_ZOO
    assert summarize(old)["actions"] == summarize(new)["actions"]
    assert gantt(str(legacy), str(tmp_path / "legacy.svg")).title == "synthetic-exp5"
    report = export_rosbag(legacy, tmp_path / "bag")
    assert report.topics[schemas.CHANNELS_TOPIC] == len(old.samples)
    recovered = tmp_path / "recovered.mcap"
    assert recover(legacy, recovered).messages == old.message_count
    assert [s.value for s in read_trace(recovered).samples] == [s.value for s in old.samples]
    result = CliRunner().invoke(trace_cli, ["summary", str(legacy), "--json"])
    assert result.exit_code == 0 and json.loads(result.output)["outcome"] == "success"
