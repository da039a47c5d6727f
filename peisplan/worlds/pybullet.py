"""``[world] kind = "pybullet"`` (the default): the simulated PEIS-Home of docs/world.md.

The spec is :func:`peisplan.sim.load_world_spec`'s; the running world is :class:`peisplan.sim.World`
with what the executor asks of every world (facts, sensors); the built-in implementations of
:mod:`peisplan.execute.functionalities` run here. Its sensors report the structure and situation
facts of docs/world.md (*Acquired facts*), so results of finished actions are believed only for the
other predicates, and ``set``/``unset`` events may change only those. A functionality with a
``fail_rate`` (``…functionalities.ID.fail_rate``) fails by itself at random, drawn from the run's seed.
"""

from __future__ import annotations

from ..execute.worldclient import METHODS, read_sensor, world_facts
from ..lang.terms import term_str
from ..sim import World, WorldSpecError, load_world_spec
from ..sim.acquire import PREDICATE_ORDER, fact_key
from .base import LiveWorld, WorldConfigError, WorldKind, random_failure

SENSED = frozenset(PREDICATE_ORDER) | {"failed"}  # what acquisition takes from the world and the devices


class PybulletWorld(World, LiveWorld):
    """The apartment in pybullet, as a running world of the executor."""

    methods = METHODS

    def facts(self) -> list:
        return world_facts(self)

    def sense(self, sensor: str, carrier: str) -> dict:
        return read_sensor(self, sensor, carrier)


class Pybullet(WorldKind):
    name = "pybullet"
    summary = "the PEIS-Home apartment simulated in pybullet: rooms, doors, robots, sensors (docs/world.md)"
    events = frozenset(
        {"light-off", "light-on", "remove-robot", "block-door", "unblock-door", "place-robot", "set", "unset"}
    )
    geometry = True

    def load(self, table: dict, scenario) -> dict:
        try:
            return load_world_spec(table)
        except WorldSpecError as exc:
            raise WorldConfigError(exc.message, exc.key_path) from None

    def open(self, spec: dict, *, step: float, seed: int) -> PybulletWorld:
        return PybulletWorld(spec, step=step, seed=seed)

    def check_event(self, event, spec: dict, scenario) -> tuple | None:
        """The robots, devices, lamps and doors an event names must exist; set/unset only what the
        world does not sense."""
        f = event.fields
        if event.kind in ("set", "unset"):
            predicate = event.fact[0][0]
            if predicate in SENSED:
                hint = {
                    "light": "light-on or light-off",
                    "conn": "block-door or unblock-door",
                    "blocked": "block-door or unblock-door",
                    "at": "place-robot",
                    "in": "place-robot",
                }
                instead = f": use a {hint[predicate]} event" if predicate in hint else ""
                return "fact", (
                    f"the pybullet world senses {predicate} facts itself, a '{event.kind}' event cannot "
                    f"change them{instead}"
                )
            return None
        where = {
            "fail": "device",
            "kill-agent": "device",
            "light-off": "lamp",
            "light-on": "lamp",
            "remove-robot": "robot",
            "place-robot": "robot",
            "block-door": "door",
            "unblock-door": "door",
        }.get(event.kind)
        if where is None:
            return None
        name = f[where]
        ok = {
            "device": name in spec["robots"] or name in spec["devices"],
            "lamp": spec["devices"].get(name, {}).get("kind") == "lamp",
            "robot": name in spec["robots"],
            "door": name in spec["doors"],
        }[where]
        if not ok:
            return where, f"the world has no {where} named {name!r}"
        if event.kind == "fail":
            carrier = spec["robots"].get(name) or spec["devices"][name]
            if f["id"] not in carrier["functionalities"]:
                return "id", f"{name} has no functionality instance {f['id']!r}"
        return None

    def settings(self, spec: dict, instance, *, actions: tuple, durations: dict, seed: int, tick: int) -> dict:
        """When the instance fails at random, if its ``fail_rate`` says it does (nothing otherwise)."""
        device, fid = term_str(instance.robot), term_str(instance.ident)
        carrier = spec["robots"].get(device) or spec["devices"].get(device) or {}
        rate = carrier.get("functionalities", {}).get(fid, {}).get("fail_rate", 0.0)
        return random_failure(seed, instance, tick, rate) if rate > 0 else {}

    def fact_key(self, spec: dict):
        return fact_key

    def observes(self, predicate: str) -> bool:
        return predicate in SENSED


WORLD = Pybullet()
