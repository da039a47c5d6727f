"""Headless pybullet simulation of the PEIS-Home (thesis Chapter 7): world, sensors, state acquisition.

``World`` builds and runs the apartment; ``sensors`` reads it; ``acquire_facts`` turns it into planner
facts; ``navigation`` plans routes and steers; ``peis_home.default_world()`` is the Figure 7.3
apartment. Everything crosses the API as plain data. See docs/world.md for the spec format.
"""

from .acquire import acquire_facts, fact_key
from .errors import WorldError, WorldSpecError
from .navigation import PathFollower, plan_path, steer_to, turn_to, undock_path
from .peis_home import default_world
from .spec import load_world_spec, parse_simulation, validate_world
from .world import World

__all__ = [
    "World",
    "WorldError",
    "WorldSpecError",
    "acquire_facts",
    "fact_key",
    "PathFollower",
    "plan_path",
    "steer_to",
    "turn_to",
    "undock_path",
    "default_world",
    "load_world_spec",
    "parse_simulation",
    "validate_world",
]
