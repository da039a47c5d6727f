"""One execution's running parts: the world, the fabric, the devices, the deployment and the clock.

:meth:`Session.run` steps the simulation — the world, the scenario's events, every deployed
functionality that is due — until a functionality signals done or failed. :meth:`Session.acquire`
is state acquisition (Sections 4.9.1, 5.5.1): what the world shows, what the devices announce on
the fabric, the failure tuples set so far, merged over the scenario's static facts, and what
finished actions achieved that no sensor reports (their results, as the functionalities posted
them).
"""

from __future__ import annotations

import math

from .. import fabrics
from ..errors import PeisplanError
from ..fabrics.base import FabricSpec
from ..lang.parser import parse_state
from ..sim import World
from ..sim.acquire import PREDICATE_ORDER, fact_key
from .deploy import Deployment
from .events import EventQueue
from .peisinit import PeisInit, functionality_facts
from .recorder import Recorder
from .runtime import Context

OBSERVED = frozenset(PREDICATE_ORDER) | {"failed"}


class TimeUp(Exception):
    """The simulation reached its ``max_time``."""


class Session:
    """The simulated ecology of one ``peisplan execute`` run, on the fabric ``fabric`` (a
    :class:`~peisplan.fabrics.base.FabricSpec` or its registered name)."""

    def __init__(self, execution, *, writer=None, progress=None, fabric: FabricSpec | str = fabrics.DEFAULT) -> None:
        self.execution = execution
        self.fabric_spec = fabric if isinstance(fabric, FabricSpec) else fabrics.get(fabric)
        self.fabric = self.open_fabric()
        self.world = self.open_world()
        self.ctx = Context(self.world, self.fabric, step=execution.step)
        self.recorder = Recorder(writer, progress=progress)
        self.deployment = self.open_deployment()
        self.devices = self.open_devices()
        self.events = EventQueue(execution.events)
        self.failed: dict[tuple, str] = {}       # (device, id) -> reason: failure tuples that stay set
        self.assignments: list = []              # goals and tasks given by events, not yet started
        self.beliefs: dict = {}                  # results of finished actions the world cannot show
        self.recorder.world(0.0, self.world)

    # The parts of the ecology; a distributed session (peisplan.distributed) opens remote ones.

    def open_fabric(self):
        spec = self.fabric_spec
        if spec.separate_processes:
            raise PeisplanError(f"the {spec.name} fabric runs the devices in processes of their own: "
                                "run it with peisplan.distributed.run.execute_distributed")
        return spec.open()

    def open_world(self):
        return World(self.execution.world, step=self.execution.step, seed=self.execution.seed)

    def open_deployment(self):
        return Deployment(self.ctx, self.recorder)

    def open_devices(self):
        return PeisInit(self.world, self.fabric)

    @property
    def time(self) -> float:
        return self.ctx.time

    def close(self) -> None:
        self.deployment.clear()
        self.fabric.close()
        self.world.close()

    # -- state acquisition ------------------------------------------------------------------

    def acquire(self, *, record: bool = True):
        """The current state: world facts, announced instances, failure tuples, over the static facts."""
        world = self.ctx.world
        facts = world.facts() + functionality_facts(self.fabric)
        alive = set(world.robots()) | set(world.spec["devices"])
        failed = [f"(failed {d} {i})" for (d, i) in sorted(self.failed) if d in alive]
        facts = sorted(set(facts + failed), key=fact_key)
        acquired = parse_state("(state " + " ".join(facts) + ")", "<acquired>")
        state = self.execution.static.updated([(f.key, f.value) for f in acquired.facts])
        if self.beliefs:
            state = state.updated(list(self.beliefs.items()))
        if record:
            instances = sum(1 for f in facts if f.startswith("(funct "))
            self.recorder.event(self.time, "state_acquired", facts=len(state), instances=instances,
                                failed=[f[8:-1].replace(" ", "/") for f in failed])
        return state

    # -- running ---------------------------------------------------------------------------

    def run(self, *, idle: bool = False) -> list:
        """Step until a deployed functionality signals done or failed (``idle``: until an event
        assigns a goal or task, or no event is left to wait for). Returns the signals."""
        while True:
            if idle:
                if self.assignments:
                    return []
                nxt = self.events.next_time()
                if nxt is None:
                    return []
            if self.time >= self.execution.max_time - 1e-9:
                raise TimeUp(f"the simulation reached max_time = {self.execution.max_time:g} s")
            self.world.step()
            self.ctx.tick += 1
            for event in self.events.due(self.time):
                self.apply(event)
            self.deployment.tick()
            self.recorder.world(self.time, self.world)
            signals = self.deployment.take_signals()
            if signals:
                return signals

    def apply(self, event) -> None:
        """What the experimenter does (see :mod:`peisplan.execute.events`)."""
        t, world, f = self.time, self.ctx.world, event.fields
        self.recorder.event(t, "scenario_event", **event.record())
        self.recorder.log(t, f"scenario: {event.label}")
        kind = event.kind
        if kind == "fail":
            self.failed[(f["device"], f["id"])] = f.get("reason", "failure injected by the scenario")
            self.deployment.inject_failure(f["device"], f["id"], f.get("reason", "failure injected by the scenario"))
        elif kind in ("light-off", "light-on"):
            world.set_lamp(f["lamp"], kind == "light-on")
        elif kind == "remove-robot":
            self.devices.withdraw(f["robot"])     # its deployed instances fail through the fabric's presence
            world.remove_robot(f["robot"])
        elif kind == "kill-agent":                # a distributed run only (events.check_fabric)
            self.devices.kill(f["device"])
        elif kind == "block-door":
            world.block_door(f["door"])
        elif kind == "unblock-door":
            world.unblock_door(f["door"])
        elif kind == "place-robot":
            x, y, heading = f["pose"]
            result = world.set_pose(f["robot"], x, y, math.radians(heading))
            if not result["ok"]:
                self.recorder.log(t, f"scenario: {event.label}: {result['reason']}", level="warning")
        elif kind in ("goal", "task"):
            self.assignments.append(event)

    def believe(self, effects) -> None:
        """Remember what a finished action achieved where no sensor reports it (``(object-smelled
        fridge)``: the classifier told the HSM); what the world shows is always taken from the world."""
        for key, value in effects:
            if key[0] not in OBSERVED:
                self.beliefs[key] = value

    def notice(self, condition: str, action: str) -> None:
        """Tell the event queue that an action started, finished or failed."""
        self.events.notice(condition, action, self.time)
