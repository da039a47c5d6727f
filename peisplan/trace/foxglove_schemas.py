"""Foxglove's well-known JSON Schemas, vendored from github.com/foxglove/foxglove-sdk.

Foxglove recognises ``/tf``, ``/scene`` and ``/log`` by schema name; the schema text is stored in
the trace so that other tools can decode and validate the messages too. The files in
``foxglove_jsonschema/`` are Foxglove's own, unchanged (origin and version in its README), so the
``required`` lists and field types are exactly what Foxglove publishes.
"""

from __future__ import annotations

import copy
import functools
import json
from importlib import resources
from typing import Any

Schema = dict[str, Any]

FRAME_TRANSFORM = "foxglove.FrameTransform"
SCENE_UPDATE = "foxglove.SceneUpdate"
LOG = "foxglove.Log"

SOURCE = "https://github.com/foxglove/foxglove-sdk/tree/ca8a1ced73b2737d03e2e3f282b57359a1a4cb72/schemas/jsonschema"
"""Where the vendored files come from (commit of 2026-08-17)."""

LOG_LEVELS = {"unknown": 0, "debug": 1, "info": 2, "warning": 3, "error": 4, "fatal": 5}

SCENE_PRIMITIVE_KINDS = ("arrows", "cubes", "spheres", "cylinders", "lines", "triangles", "texts", "models")


@functools.cache
def _load(name: str) -> Schema:
    text = resources.files(__package__).joinpath("foxglove_jsonschema", f"{name}.json").read_text("utf-8")
    return json.loads(text)


def _fresh(name: str) -> Schema:
    """A copy the caller may change without touching the cached schema."""
    return copy.deepcopy(_load(name))


def frame_transform_schema() -> Schema:
    """``foxglove.FrameTransform``: a robot's pose as the transform world → robot."""
    return _fresh("FrameTransform")


def scene_update_schema() -> Schema:
    """``foxglove.SceneUpdate``: walls, furniture and robots for the 3D panel."""
    return _fresh("SceneUpdate")


def log_schema() -> Schema:
    """``foxglove.Log``: human-readable progress lines."""
    return _fresh("Log")


def scene_entity() -> Schema:
    """``foxglove.SceneEntity``, as nested in ``foxglove.SceneUpdate``."""
    return scene_update_schema()["properties"]["entities"]["items"]


def scene_entity_deletion() -> Schema:
    """``foxglove.SceneEntityDeletion``, as nested in ``foxglove.SceneUpdate``."""
    return scene_update_schema()["properties"]["deletions"]["items"]
