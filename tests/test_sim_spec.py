"""World spec validation: defaults, merging with the PEIS-Home base, and errors that name the key."""

import copy
import pathlib
import re
import tomllib

import pytest

from peisplan.sim import WorldSpecError, default_world, load_world_spec, parse_simulation, validate_world

DOC = pathlib.Path(__file__).resolve().parents[1] / "docs" / "world.md"


def error_key(table):
    with pytest.raises(WorldSpecError) as info:
        load_world_spec(table)
    return info.value.key_path


def test_default_apartment_validates_and_normalising_is_idempotent():
    spec = load_world_spec({"base": "peis-home"})
    assert set(spec["rooms"]) == {"kitchen", "living-room", "bedroom"}
    assert spec["doors"]["door1"]["between"] == ["kitchen", "living-room"]
    assert spec["places"]["fridge"]["room"] == "kitchen" and spec["places"]["fridge"]["dockable"]
    assert spec["devices"]["tracker"]["rooms"] == ["kitchen", "living-room"]
    assert spec["robots"]["pippi"]["sensors"]["camera"]["height"] == pytest.approx(0.225)
    assert validate_world(spec) == spec
    assert validate_world(default_world()) == spec


def test_override_and_remove_merge_into_the_base():
    spec = load_world_spec(
        {
            "base": "peis-home",
            "remove": ["robots.pippi"],
            "robots": {"astrid": {"max_speed": 0.5}},
            "devices": {"lamp-kitchen": {"on": False}},
        }
    )
    assert "pippi" not in spec["robots"]
    assert spec["robots"]["astrid"]["max_speed"] == 0.5
    assert spec["robots"]["astrid"]["sensors"]["laser"]["beams"] == 181  # untouched parts stay
    assert spec["devices"]["lamp-kitchen"]["on"] is False


@pytest.mark.parametrize(
    "table, key",
    [
        (
            {"base": "peis-home", "robots": {"pippi": {"sensors": {"laser": {"beams": -1}}}}},
            "world.robots.pippi.sensors.laser.beams",
        ),
        ({"base": "peis-home", "robots": {"pippi": {"sensors": {"radar": {}}}}}, "world.robots.pippi.sensors.radar"),
        ({"base": "peis-home", "robots": {"pippi": {"wheels": 2}}}, "world.robots.pippi.wheels"),
        ({"base": "peis-home", "doors": {"door1": {"at": [3.0, 2.7]}}}, "world.doors.door1.at"),
        (
            {"base": "peis-home", "doors": {"door3": {"between": ["kitchen", "attic"], "at": [3.6, 3.5]}}},
            "world.doors.door3.between[1]",
        ),
        ({"base": "peis-home", "robots": {"pippi": {"pose": [0.0, 1.0, 0.0]}}}, "world.robots.pippi.pose"),
        ({"base": "peis-home", "robots": {"pippi": {"pose": [1.5, 2.5, 0.0]}}}, "world.robots.pippi.pose"),
        ({"base": "peis-home", "objects": {"milk": {"at": [1.0, 1.0]}}}, "world.objects.milk"),
        ({"base": "peis-home", "objects": {"milk": {"inside": "table"}}}, "world.objects.milk.inside"),
        ({"base": "peis-home", "objects": {"cup": {"inside": "tracker"}}}, "world.objects.cup.inside"),
        ({"base": "peis-home", "places": {"sofa": {"pose": [9.0, 9.0, 0.0]}}}, "world.places.sofa.pose"),
        ({"base": "peis-home", "devices": {"fridge": {"kind": "toaster"}}}, "world.devices.fridge.kind"),
        ({"base": "peis-home", "devices": {"lamp-kitchen": {"room": "cellar"}}}, "world.devices.lamp-kitchen.room"),
        (
            {"base": "peis-home", "robots": {"pippi": {"functionalities": {"id99": {"cost": 3}}}}},
            "world.robots.pippi.functionalities.id99.type",
        ),
        (
            {"base": "peis-home", "robots": {"pippi": {"functionalities": {"id10": {"units": 1, "free": 2}}}}},
            "world.robots.pippi.functionalities.id10.free",
        ),
        ({"base": "peis-home", "persons": {"kitchen": {"at": [1.0, 2.0]}}}, "world.persons.kitchen"),
        ({"base": "peis-home", "rooms": {"Hall": {"rect": [0, 0, 1, 1]}}}, "world.rooms.Hall"),
        ({"base": "peis-home", "rooms": {"hall": {"rect": [1, 1, 2, 2]}}}, "world.rooms.living-room.rect"),
        ({"base": "mars"}, "world.base"),
        ({"base": "peis-home", "remove": ["robots.bob"]}, "world.remove[0]"),
        ({"rooms": {}}, "world.rooms"),
    ],
)
def test_errors_name_the_offending_key(table, key):
    assert error_key(table) == key


def test_error_message_carries_the_key_path():
    with pytest.raises(WorldSpecError, match=r"^world\.robots\.pippi\.max_speed: must be > 0"):
        load_world_spec({"base": "peis-home", "robots": {"pippi": {"max_speed": 0}}})


def test_simulation_table_defaults_and_errors():
    assert parse_simulation(None) == {"step": 0.05, "seed": 0, "max_time": 600.0}
    assert parse_simulation({"step": 0.1, "seed": 7})["step"] == 0.1
    for table, key in [
        ({"step": 0}, "simulation.step"),
        ({"seed": 1.5}, "simulation.seed"),
        ({"steps": 1}, "simulation.steps"),
        ({"step": 2.0}, "simulation.step"),
    ]:
        with pytest.raises(WorldSpecError) as info:
            parse_simulation(table)
        assert info.value.key_path == key


def test_full_example_in_docs_is_a_valid_scenario():
    text = DOC.read_text()
    blocks = re.findall(r"```toml[^\n]*\n(.*?)```", text, re.S)
    assert blocks, "docs/world.md has no TOML example"
    scenario = tomllib.loads(blocks[-1])
    spec = load_world_spec(scenario["world"])
    sim = parse_simulation(scenario["simulation"])
    assert spec["robots"] and sim["step"] > 0


def test_minimal_world_without_base():
    spec = load_world_spec(
        {
            "rooms": {"r1": {"rect": [0, 0, 3, 3]}, "r2": {"rect": [3, 0, 6, 3]}},
            "doors": {"d": {"between": ["r1", "r2"], "at": [3, 1.5]}},
            "robots": {"bot": {"pose": [1, 1, 0]}},
        }
    )
    assert spec["robots"]["bot"]["actuators"] == {"wheels": {}}
    assert copy.deepcopy(spec) == validate_world(spec)
