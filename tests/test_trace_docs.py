"""docs/traces.md must document every event type (with its required fields) and every topic."""

from __future__ import annotations

import re
from pathlib import Path

from peisplan.trace import EVENT_TYPES, schemas

DOC = (Path(__file__).resolve().parents[1] / "docs" / "traces.md").read_text()


def test_every_event_type_is_documented_with_its_required_fields() -> None:
    rows = {m.group(1): m.group(2) for m in re.finditer(r"^\| `([\w-]+)` \| ([^|]*) \|", DOC, re.M)}
    for name, spec in EVENT_TYPES.items():
        assert name in rows, f"event type {name} missing from docs/traces.md"
        for field in spec.required:
            assert f"`{field}`" in rows[name], f"{name}: required field {field} not documented"


def test_every_topic_and_schema_is_documented() -> None:
    for topic in (
        schemas.EVENTS_TOPIC,
        schemas.FUNCTIONALITIES_TOPIC,
        schemas.CHANNELS_TOPIC,
        schemas.TF_TOPIC,
        schemas.SCENE_TOPIC,
        schemas.LOG_TOPIC,
    ):
        assert f"`{topic}`" in DOC
    for name in (schemas.EVENTS_SCHEMA_NAME, schemas.FUNCTIONALITY_SCHEMA_NAME, schemas.CHANNEL_SCHEMA_NAME):
        assert f"`{name}`" in DOC
    for status in schemas.FUNCTIONALITY_STATUSES:
        assert f"`{status}`" in DOC
