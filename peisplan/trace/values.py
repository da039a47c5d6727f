"""The typed form of a channel sample's value, so Foxglove can load and plot ``/peisplan/channels``.

A port's domain (``real-coordinates``, ``radians``, ``image`` …) is a symbol of the domain file,
not a fixed vocabulary, so the form follows the JSON shape of the value rather than its domain:

- ``kind`` says which shape the value has, and exactly one field holds it:
  ``number`` (a scalar: radians, meters, m/s), ``numbers`` (a flat list of numbers: coordinates
  ``[x, y]``, poses ``[x, y, θ]``, velocities ``[v, ω]``), ``text``, ``boolean``; ``null`` has none;
- anything else is a ``structure`` (images, range scans, odour signatures …): ``json`` holds it
  as canonical JSON text, and ``series`` lists its numeric parts by name (``ranges``,
  ``pippi.bearing``) so they can be plotted too.

Every field has one JSON type, as Foxglove's JSON-Schema reader requires (no ``null``, no unions,
no untyped values). :func:`decode` gives back exactly the value that was sampled.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

KINDS = ("number", "numbers", "text", "boolean", "null", "structure")

_FIELD = {"number": "number", "numbers": "numbers", "text": "text", "boolean": "boolean"}
_KEYS = frozenset(("kind", "number", "numbers", "text", "boolean", "json", "series"))
_IDENTITY_KEYS = ("name", "object", "id")

SCHEMA = {
    "title": "peisplan.ChannelValue",
    "description": "The sampled value: `kind` says which one of the other fields holds it",
    "type": "object",
    "properties": {
        "kind": {
            "type": "string",
            "enum": list(KINDS),
            "description": "Shape of the value: number, numbers, text, boolean, null or structure",
        },
        "number": {"type": "number", "description": "A scalar value (kind number), e.g. radians or meters"},
        "numbers": {
            "type": "array",
            "items": {"type": "number"},
            "description": "A flat list of numbers (kind numbers), e.g. [x, y] or [x, y, theta]",
        },
        "text": {"type": "string", "description": "A string value (kind text)"},
        "boolean": {"type": "boolean", "description": "A truth value (kind boolean)"},
        "json": {"type": "string", "description": "Any other value (kind structure) as canonical JSON text"},
        "series": {
            "type": "array",
            "description": "The numeric parts of a structure, by name (e.g. ranges, pippi.bearing)",
            "items": {
                "type": "object",
                "properties": {
                    "name": {"type": "string", "description": "Path of the part: keys and list entries, joined by '.'"},
                    "numbers": {
                        "type": "array",
                        "items": {"type": "number"},
                        "description": "The part's number, or its list of numbers",
                    },
                },
                "required": ["name", "numbers"],
                "additionalProperties": False,
            },
        },
    },
    "required": ["kind"],
    "additionalProperties": False,
}


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _canonical(value: Any) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"), ensure_ascii=False, allow_nan=False)


def kind_of(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "boolean"
    if _is_number(value):
        return "number"
    if isinstance(value, str):
        return "text"
    if isinstance(value, (list, tuple)) and value and all(_is_number(v) for v in value):
        return "numbers"
    return "structure"


def _labels(items: list[Any] | tuple[Any, ...]) -> list[str]:
    """Names for list entries: an entry's own ``name``/``object``/``id`` when unique, else its index,
    so ``pippi.range`` stays the same series while the entries of an image come and go."""
    for key in _IDENTITY_KEYS:
        names = [item.get(key) if isinstance(item, Mapping) else None for item in items]
        if all(isinstance(n, str) and n for n in names) and len(set(names)) == len(names):
            return names
    return [str(i) for i in range(len(items))]


def series(value: Any, name: str = "") -> list[dict[str, Any]]:
    """The numeric parts of ``value`` in document order (dict keys sorted)."""
    if _is_number(value):
        return [{"name": name, "numbers": [value]}]
    if isinstance(value, (list, tuple)):
        if value and all(_is_number(v) for v in value):
            return [{"name": name, "numbers": list(value)}]
        out: list[dict[str, Any]] = []
        for label, item in zip(_labels(value), value):
            out += series(item, f"{name}.{label}" if name else label)
        return out
    if isinstance(value, Mapping):
        out = []
        for key in sorted(value):
            out += series(value[key], f"{name}.{key}" if name else str(key))
        return out
    return []


def encode(value: Any) -> dict[str, Any]:
    """The typed form of a sampled JSON value."""
    kind = kind_of(value)
    if kind in _FIELD:
        return {"kind": kind, _FIELD[kind]: list(value) if kind == "numbers" else value}
    if kind == "null":
        return {"kind": kind}
    return {"kind": kind, "json": _canonical(value), "series": series(value)}


def is_encoded(value: Any) -> bool:
    """True for a typed value; False for a plain value of a trace written before typed values."""
    if not isinstance(value, Mapping) or not _KEYS.issuperset(value):
        return False
    kind = value.get("kind")
    if kind == "null":
        return True
    if kind == "structure":
        return isinstance(value.get("json"), str)
    return kind in _FIELD and _FIELD[kind] in value


def decode(value: Any) -> Any:
    """The sampled value; a plain value (older traces) is returned as it is."""
    if not is_encoded(value):
        return value
    kind = value["kind"]
    if kind == "null":
        return None
    if kind == "structure":
        return json.loads(value["json"])
    return value[_FIELD[kind]]
