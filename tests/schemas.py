"""Validation against the published JSON Schemas of peisplan's outputs (docs/schemas/*.json).

The schemas refer to each other by file name (``"$ref": "configuration.json"``), as a validator
reading them from the folder resolves them; here they are registered under those names.
"""

from __future__ import annotations

import functools
import glob
import json
import os

from conftest import ROOT
from jsonschema import Draft202012Validator
from referencing import Registry, Resource

SCHEMAS = os.path.join(ROOT, "docs", "schemas")


@functools.cache
def registry() -> Registry:
    resources = []
    for path in sorted(glob.glob(os.path.join(SCHEMAS, "*.json"))):
        with open(path, encoding="utf-8") as handle:
            resources.append((os.path.basename(path), Resource.from_contents(json.load(handle))))
    return Registry().with_resources(resources)


def validator(name: str) -> Draft202012Validator:
    with open(os.path.join(SCHEMAS, name), encoding="utf-8") as handle:
        schema = json.load(handle)
    return Draft202012Validator(schema, registry=registry())


def assert_matches(instance, name: str) -> None:
    """Fail with every error's place when ``instance`` does not match ``docs/schemas/NAME``."""
    errors = sorted(validator(name).iter_errors(instance), key=lambda e: list(e.absolute_path))
    assert not errors, f"{name}:\n" + "\n".join(
        f"  at /{'/'.join(map(str, e.absolute_path))}: {e.message[:300]}" for e in errors[:10]
    )
