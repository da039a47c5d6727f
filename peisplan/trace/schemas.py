"""Topic names and the JSON Schemas of peisplan's own trace channels.

Every channel in a trace carries JSON with a ``jsonschema`` schema, so Foxglove and ``mcap info``
can show the fields without peisplan installed. Every field has a single JSON type (Foxglove's
JSON-Schema reader skips a whole topic over one untyped field); a channel sample's value is typed
by ``values``.
"""

from __future__ import annotations

from . import values
from .events import EVENT_TYPES

EVENTS_TOPIC = "/peisplan/events"
FUNCTIONALITIES_TOPIC = "/peisplan/functionalities"
CHANNELS_TOPIC = "/peisplan/channels"
TF_TOPIC = "/tf"
SCENE_TOPIC = "/scene"
LOG_TOPIC = "/log"

EVENTS_SCHEMA_NAME = "peisplan.Event"
FUNCTIONALITY_SCHEMA_NAME = "peisplan.FunctionalityActivity"
CHANNEL_SCHEMA_NAME = "peisplan.ChannelSample"

FUNCTIONALITY_STATUSES = ("started", "stopped", "done", "failed")

_T = {"type": "number", "minimum": 0, "description": "Simulated time, seconds"}

EVENT_SCHEMA = {
    "title": EVENTS_SCHEMA_NAME,
    "description": "One event of the top-level process or of the scenario",
    "type": "object",
    "properties": {
        "t": _T,
        "type": {"type": "string", "enum": list(EVENT_TYPES), "description": "Event type"},
    },
    "required": ["t", "type"],
    "additionalProperties": True,
}

FUNCTIONALITY_SCHEMA = {
    "title": FUNCTIONALITY_SCHEMA_NAME,
    "description": "A change in the activity of a functionality instance on a device",
    "type": "object",
    "properties": {
        "t": _T,
        "device": {"type": "string", "description": "Device (PEIS) the instance runs on"},
        "type": {"type": "string", "description": "Functionality type"},
        "id": {"type": "string", "description": "Instance id"},
        "label": {"type": "string", "description": "Name shown in diagrams"},
        "status": {"type": "string", "enum": list(FUNCTIONALITY_STATUSES)},
        "actions": {
            "type": "array",
            "items": {"type": "string"},
            "description": "Actions whose configuration uses this instance",
        },
    },
    "required": ["t", "device", "type", "id", "label", "status", "actions"],
    "additionalProperties": False,
}

CHANNEL_SCHEMA = {
    "title": CHANNEL_SCHEMA_NAME,
    "description": "A sample of the data flowing on a channel between two functionalities",
    "type": "object",
    "properties": {
        "t": _T,
        "from": {"type": "string", "description": "Producing port, device/instance"},
        "to": {"type": "string", "description": "Consuming port, device/instance"},
        "desc": {"type": "string", "description": "Information description, e.g. (pos pippi door)"},
        "dom": {"type": "string", "description": "Information domain, e.g. real-coordinates"},
        "value": values.SCHEMA,
    },
    "required": ["t", "from", "to", "desc", "dom", "value"],
    "additionalProperties": False,
}
