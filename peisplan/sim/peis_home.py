"""The default PEIS-Home apartment (thesis Section 7.2.2, Figure 7.3) as a world spec to start from.

About 25 m²: a living-room on the west, a small kitchen (north-east) and a bedroom (south-east),
each opening onto the living-room (Figure 7.2: Door1 kitchen/living-room, Door2
living-room/bedroom). The devices are those of Section 7.2.2; functionality instances, ids and costs
follow Figure 7.17 (the Experiment 3 state), extended where later experiments need more: Astrid's
gripper, odour classifier and active anchoring (Experiments 4 and 7), Pippi's RFID reader and
dead-reckoning localization (Experiment 3's options), the Fridge manipulator (Experiment 8), the
lamps, the ambient light sensor and the Table's RFID reader. Scenarios start from it with
``base = "peis-home"`` and override any part.
"""

from __future__ import annotations

import copy

_MAGELLAN_SENSORS = {
    "sonars": {"beams": 16, "range": 3.0},
    "bumpers": {"segments": 16},
    "compass": {},
    "odometer": {},
    "camera": {"fov": 60.0, "range": 5.0},
}

PEIS_HOME: dict = {
    "name": "peis-home",
    "wall_height": 2.4,
    "wall_thickness": 0.1,
    "rooms": {
        "living-room": {"rect": [0.0, 0.0, 3.6, 4.2]},
        "kitchen": {"rect": [3.6, 2.0, 6.0, 4.2]},
        "bedroom": {"rect": [3.6, 0.0, 6.0, 2.0]},
    },
    "doors": {
        "door1": {"between": ["kitchen", "living-room"], "at": [3.6, 2.7], "width": 0.8},
        "door2": {"between": ["living-room", "bedroom"], "at": [3.6, 1.4], "width": 0.8},
    },
    "places": {
        "entrance": {"pose": [0.7, 0.7, 45.0]},
        "charger": {"pose": [0.45, 3.6, 180.0], "dockable": True},
        "sofa": {"pose": [2.1, 1.35, -90.0]},
        "fridge": {"pose": [5.6, 3.3, 90.0], "dockable": True},
        "table": {"pose": [4.4, 3.15, 90.0], "radius": 0.6},
        "bed": {"pose": [5.0, 1.45, -90.0], "radius": 0.6},
    },
    "furniture": {
        "sofa": {"rect": [1.4, 0.05, 2.8, 0.85], "height": 0.45, "color": [0.35, 0.45, 0.3]},
        "table": {"rect": [4.0, 3.5, 4.8, 4.15], "height": 0.75, "color": [0.6, 0.45, 0.3]},
        "bed": {"rect": [3.95, 0.05, 5.95, 0.95], "height": 0.5, "color": [0.75, 0.75, 0.85]},
    },
    "devices": {
        "fridge": {
            "kind": "fridge",
            "at": [5.6, 3.865],
            "facing": -90.0,
            "hinge": "left",
            "place": "fridge",
            "sensors": {"rfid": {}},
            "actuators": {"manipulator": {}},
            "functionalities": {
                "id21": {"type": "door", "cost": 40},
                "id22": {"type": "rfid-reader", "cost": 35, "active": False},
                "id23": {"type": "manipulator", "cost": 10},
            },
        },
        "tracker": {
            "kind": "tracker",
            "rooms": ["kitchen", "living-room"],
            "functionalities": {
                "id31": {"type": "cameras", "cost": 20},
                "id32": {"type": "tracking-system", "cost": 20},
            },
        },
        "lamp-kitchen": {"kind": "lamp", "room": "kitchen", "functionalities": {"id51": "lamp"}},
        "lamp-living-room": {"kind": "lamp", "room": "living-room", "functionalities": {"id52": "lamp"}},
        "lamp-bedroom": {"kind": "lamp", "room": "bedroom", "functionalities": {"id53": "lamp"}},
        "charger": {"kind": "charger", "place": "charger", "rect": [0.05, 3.45, 0.15, 3.75], "height": 0.2},
        "table": {
            "kind": "peis",
            "place": "table",
            "sensors": {"rfid": {"range": 0.8}},
            "functionalities": {"id61": "rfid-reader"},
        },
        "als": {
            "kind": "peis",
            "room": "living-room",
            "sensors": {"light": {}},
            "functionalities": {"id71": "light-sensor"},
        },
        "hsm": {"kind": "peis", "room": "living-room"},
    },
    "objects": {
        "milk": {"inside": "fridge", "size": [0.07, 0.07, 0.2], "odour": "fresh", "tag": {"item": "milk"}},
        "fish": {"inside": "fridge", "size": [0.15, 0.08, 0.06], "odour": "rotten", "tag": {"item": "fish"}},
        "book1": {
            "at": [4.4, 3.7],
            "on": "table",
            "size": [0.15, 0.21, 0.03],
            "color": [0.8, 0.1, 0.1],
            "tag": {"item": "book", "color": "red"},
        },
    },
    "persons": {
        "alex": {"at": [2.1, 0.45], "yaw": 90.0, "place": "sofa"},
    },
    "robots": {
        "pippi": {
            "pose": [0.7, 0.7, 45.0],
            "radius": 0.2,
            "height": 0.25,
            "max_speed": 0.3,
            "color": [0.85, 0.25, 0.25],
            "sensors": {**copy.deepcopy(_MAGELLAN_SENSORS), "nose": {}, "rfid": {}},
            "actuators": {"wheels": {}},
            "functionalities": {
                "id10": {"type": "camera", "cost": 40},
                "id11": {"type": "object-tracker", "cost": 130},
                "id12": {"type": "odometer", "cost": 100},
                "id13": {"type": "tc", "cost": 20},
                "id14": {"type": "e-nose", "cost": 50},
                "id15": {"type": "odor-classifier", "cost": 40},
                "id16": {"type": "wheel-actuators", "cost": 60},
                "id17": {"type": "odometry-localization"},
                "id18": {"type": "rfid-reader", "cost": 60},
            },
        },
        "emil": {
            "pose": [1.5, 2.4, 0.0],
            "radius": 0.2,
            "height": 0.25,
            "max_speed": 0.3,
            "color": [0.25, 0.6, 0.3],
            "sensors": {**copy.deepcopy(_MAGELLAN_SENSORS), "laser": {"beams": 181, "fov": 180.0, "range": 8.0}},
            "actuators": {"wheels": {}},
            "functionalities": {
                "id20": {"type": "sonars", "cost": 5},
                "id21": {"type": "odometer", "cost": 5},
                "id22": {"type": "laser", "cost": 100},
                "id23": {"type": "camera", "cost": 40},
                "id24": {"type": "compass", "cost": 5},
                "id25": {"type": "tc", "cost": 20},
                "id26": {"type": "wheel-actuators", "cost": 60},
                "id27": {"type": "self-localization", "cost": 20},
            },
        },
        "astrid": {
            "pose": [0.45, 3.6, 180.0],
            "radius": 0.25,
            "height": 1.12,
            "max_speed": 0.3,
            "color": [0.3, 0.3, 0.35],
            "sensors": {
                "sonars": {"beams": 24, "range": 3.0},
                "bumpers": {"segments": 16},
                "odometer": {},
                "camera": {"fov": 60.0, "range": 6.0, "height": 1.05},
                "laser": {"beams": 181, "fov": 180.0, "range": 8.0, "height": 0.3},
                "nose": {},
            },
            "actuators": {"wheels": {}, "gripper": {"reach": 0.5}},
            "functionalities": {
                "id41": {"type": "camera", "cost": 100},
                "id42": {"type": "laser", "cost": 100, "active": False},
                "id43": {"type": "odometer", "cost": 10},
                "id44": {"type": "tc", "cost": 20},
                "id45": {"type": "object-tracker", "cost": 130},
                "id46": {"type": "self-localization", "cost": 20},
                "id47": {"type": "wheel-actuators", "cost": 55},
                "id48": {"type": "gripper", "cost": 10},
                "id49": {"type": "e-nose", "cost": 50},
                "id50": {"type": "odor-classifier", "cost": 40},
                "id55": {"type": "active-anchoring", "cost": 1},
            },
        },
    },
}


def default_world() -> dict:
    """A fresh, mutable copy of the PEIS-Home spec (unvalidated, as a scenario would write it)."""
    return copy.deepcopy(PEIS_HOME)
