"""The running symbolic world: the state's facts, changed only by finished actions and scenario events.

There is nothing to simulate between those changes, so the world is a clock and a set of facts:
:meth:`SymbolicWorld.facts` is what state acquisition reads (in the order the state files gave,
new facts after), :meth:`~SymbolicWorld.achieved` applies what a finished action or configuration
achieved, ``set_fact``/``unset_fact`` are the ``set`` and ``unset`` scenario events, and
``remove_robot`` takes a robot out together with every fact that names it. Commands answer
``{"ok": …, "reason": …}`` like the simulator's, and every method takes and gives plain data, so the
world serves a distributed run unchanged.
"""

from __future__ import annotations

from ...lang.model import TRUE, Fact
from ...lang.parser import parse_fact
from ...sim.errors import WorldError
from ..base import LiveWorld
from .spec import ANNOUNCED


def _mentions(term, name: str) -> bool:
    if isinstance(term, tuple):
        return any(_mentions(t, name) for t in term)
    return isinstance(term, str) and term == name


class SymbolicWorld(LiveWorld):
    """The facts of a symbolic world's spec at time 0, and its clock."""

    methods = ("robots", "carrier", "remove_robot", "set_fact", "unset_fact", "achieved", "scene")

    def __init__(self, spec: dict, *, step: float = 0.05, seed: int = 0) -> None:
        self.spec = spec
        self.step_size = float(step)
        self.seed = int(seed)
        self._ticks = 0
        self._removed: set = set()
        self.values: dict = {}
        for text in spec["facts"]:
            fact = parse_fact(text, "<world>")
            self.values[fact.key] = fact.value

    @property
    def time(self) -> float:
        return round(self._ticks * self.step_size, 9)

    def step(self, n: int = 1) -> None:
        self._ticks += int(n)

    def facts(self) -> list:
        return [str(Fact(key, value)) for key, value in self.values.items()]

    def robots(self) -> list:
        return [r for r in self.spec["robots"] if r not in self._removed]

    def carrier(self, name: str) -> dict:
        if name in self._removed or (name not in self.spec["robots"] and name not in self.spec["devices"]):
            raise WorldError(f"no robot or device named {name!r}")
        return super().carrier(name)

    def scene(self) -> list:
        """No bodies."""
        return []

    # -- changes -------------------------------------------------------------------------------

    def achieved(self, effects: list) -> dict:
        """Apply effects given as fact texts (``(P a = f)`` for a false one); those of the instance
        facts the devices announce are not the world's and are left alone."""
        for text in effects:
            fact = parse_fact(text, "<effect>")
            if fact.key[0] not in ANNOUNCED:
                self.values[fact.key] = fact.value
        return {"ok": True}

    def set_fact(self, text: str) -> dict:
        fact = parse_fact(text, "<event>")
        self.values[fact.key] = fact.value
        return {"ok": True}

    def unset_fact(self, text: str) -> dict:
        """Remove a fact's variable if it has that value (a boolean: if it holds)."""
        fact = parse_fact(text, "<event>")
        if self.values.get(fact.key) != fact.value:
            now = self.values.get(fact.key)
            why = (
                "it does not hold"
                if fact.value == TRUE
                else ("the variable has no value" if now is None else f"its value is {str(Fact(fact.key, now))}")
            )
            return {"ok": False, "reason": f"{text} was not unset: {why}"}
        del self.values[fact.key]
        return {"ok": True}

    def remove_robot(self, robot: str) -> dict:
        """The robot leaves the world: it is no robot any more and no fact names it."""
        if robot not in self.robots():
            raise WorldError(f"no robot named {robot!r}")
        self._removed.add(robot)
        self.values = {k: v for k, v in self.values.items() if not _mentions(k, robot) and not _mentions(v, robot)}
        return {"ok": True}
