"""One execution's running parts: the world, the fabric, the devices, the deployment and the clock.

:meth:`Session.run` steps everything — the world, the scenario's events, every deployed
functionality that is due — until a functionality signals done or failed; in a discrete-event
world (``WorldKind.discrete_event``) the clock jumps straight to the next tick at which an instance
or an event is due. :meth:`Session.acquire` is state acquisition (Sections 4.9.1, 5.5.1): what the
world shows, what the devices announce on the fabric, the failure tuples set so far, merged over
the scenario's static facts, and what finished actions achieved that no sensor reports (their
results, as the functionalities posted them) — a world that keeps facts itself
(``WorldKind.records_facts``) is told those instead. A costs file given to the run
(``Execution.costs``, ``peisplan execute --costs``) overrides the instances' announced costs in
every state acquired; the ``state_acquired`` event records the costs before it (``costs``, what
``peisplan costs learn`` takes as the base) and the ones it set (``learned``).
"""

from __future__ import annotations

import math

from .. import fabrics
from ..errors import PeisplanError
from ..fabrics.base import FabricSpec
from ..lang.costs import instance_costs, override_costs
from ..lang.model import TRUE, Fact, State
from ..lang.parser import parse_state
from ..lang.terms import term_str
from .deploy import Deployment, Runtime
from .events import EventQueue
from .peisinit import PeisInit, functionality_facts
from .recorder import Recorder
from .runtime import Context


class TimeUp(Exception):
    """The simulation reached its ``max_time``."""


class Session:
    """The simulated ecology of one ``peisplan execute`` run, on the fabric ``fabric`` (a
    :class:`~peisplan.fabrics.base.FabricSpec` or its registered name)."""

    def __init__(self, execution, *, writer=None, progress=None, fabric: FabricSpec | str = fabrics.DEFAULT) -> None:
        self.execution = execution
        self.kind = execution.kind
        self.fabric_spec = fabric if isinstance(fabric, FabricSpec) else fabrics.get(fabric)
        self.fabric = self.open_fabric()
        self.world = None
        try:
            self.world = self.open_world()
            self.ctx = Context(self.world, self.fabric, step=execution.step)
            self.recorder = Recorder(writer, progress=progress)
            self.durations: dict = {}  # action key -> its :duration (None if it gives none), as planned
            self.deployment = self.open_deployment()
            self.deployment.runtime = Runtime(self.kind, execution.world, seed=execution.seed, durations=self.durations)
            self.devices = self.open_devices()
            self.events = EventQueue(execution.events)
            self.failed: dict[tuple, str] = {}  # (device, id) -> reason: failure tuples that stay set
            self.assignments: list = []  # goals and tasks given by events, not yet started
            self.beliefs: dict = {}  # results of finished actions the world cannot show
            self.retracted: set = set()  # variables unset by events that the world does not report
            self.fact_key = self.kind.fact_key(execution.world)
            self.fabric.attach(self)
            if self.kind.geometry:
                self.recorder.world(0.0, self.world)
        except BaseException:  # a part that fails to open: what is open closes (a ros2 fabric's
            if self.world is not None:  # session would keep the process alive)
                self.world.close()
            self.fabric.close()
            raise

    # The parts of the ecology; a distributed session (peisplan.distributed) opens remote ones.

    def open_fabric(self):
        spec = self.fabric_spec
        if spec.separate_processes:
            raise PeisplanError(
                f"the {spec.name} fabric runs the devices in processes of their own: "
                "run it with peisplan.distributed.run.execute_distributed"
            )
        return spec.open()

    def open_world(self):
        if self.kind.fabrics is not None:  # its world talks over the run's fabric (ros2: topics)
            return self.kind.open(
                self.execution.world, step=self.execution.step, seed=self.execution.seed, fabric=self.fabric
            )
        return self.kind.open(self.execution.world, step=self.execution.step, seed=self.execution.seed)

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
        facts = sorted(set(facts + failed), key=self.fact_key)
        acquired = parse_state("(state " + " ".join(facts) + ")", "<acquired>")
        state = self.execution.static.updated([(f.key, f.value) for f in acquired.facts])
        if self.beliefs:
            state = state.updated(list(self.beliefs.items()))
        if self.retracted:
            state = State([f for f in state.facts if f.key not in self.retracted])
        costs = {
            f"{term_str(d)}/{term_str(i)}": cost
            for (d, i), (_type, cost) in instance_costs(self.execution.scenario.domain, state).items()
        }
        learned = {}
        if self.execution.costs:
            state = override_costs(state, self.execution.costs)
            learned = {
                label: cost
                for label, cost in (
                    (f"{term_str(f.key[1])}/{term_str(f.key[2])}", f.key[3]) for f in self.execution.costs
                )
                if label in costs
            }
        if record:
            instances = sum(1 for f in facts if f.startswith("(funct "))
            extra = {"learned": learned} if learned else {}
            self.recorder.event(
                self.time,
                "state_acquired",
                facts=len(state),
                instances=instances,
                failed=[f[8:-1].replace(" ", "/") for f in failed],
                costs=costs,
                **extra,
            )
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
            if self.kind.discrete_event:
                n = self.ticks_ahead()
                self.world.step(n)
                self.ctx.tick += n
            else:
                self.world.step()
                self.ctx.tick += 1
            if self.kind.robots_leave:
                for robot, reason in self.world.departures():
                    self.lose(robot, reason)
            for event in self.events.due(self.time):
                self.apply(event)
            self.deployment.tick()
            if self.kind.geometry:
                self.recorder.world(self.time, self.world)
            signals = self.deployment.take_signals()
            if signals:
                return signals

    def ticks_ahead(self) -> int:
        """How many ticks until something is due: a running instance steps, an event fires, or
        ``max_time`` is reached (at least one). Nothing changes in a discrete-event world between."""
        tick = self.ctx.tick
        ahead = [_tick_at(self.execution.max_time, self.execution.step)]
        due = self.deployment.next_due(tick)
        if due is not None:
            ahead.append(due)
        t = self.events.next_time()
        if t is not None:
            ahead.append(_tick_at(t, self.execution.step))
        return max(1, min(ahead) - tick)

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
            self.devices.withdraw(f["robot"])  # its deployed instances fail through the fabric's presence
            world.remove_robot(f["robot"])
        elif kind == "kill-agent":  # a distributed run only (events.check_fabric)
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
        elif kind in ("set", "unset"):
            result = self.change(kind, event.fact)
            if not result["ok"]:
                self.recorder.log(t, f"scenario: {event.label}: {result['reason']}", level="warning")

    def lose(self, robot: str, reason: str) -> None:
        """A robot left by itself (a world of real robots: its odometry went silent): its running
        instances fail with the reason, and it leaves the ecology as a removed robot does."""
        self.recorder.log(self.time, f"{robot}: {reason}", level="warning")
        for run in list(self.deployment.running.values()):
            f = run.functionality
            if f.device == robot:
                self.deployment.inject_failure(robot, f.id, reason)
        self.devices.withdraw(robot)

    def change(self, kind: str, fact: tuple) -> dict:
        """A ``set`` or ``unset`` event: the world changes the fact if it keeps facts itself, else
        the session changes what it believes of a predicate the world does not report."""
        key, value = fact
        text = str(Fact(key, value))
        if self.kind.records_facts:
            return self.ctx.world.call("set_fact" if kind == "set" else "unset_fact", text)
        if kind == "set":
            self.beliefs[key] = value
            self.retracted.discard(key)
            return {"ok": True}
        now = None if key in self.retracted else self.beliefs.get(key, self.execution.static.value(key))
        if now != value:
            return {
                "ok": False,
                "reason": f"{text} was not unset: "
                + ("it does not hold" if value == TRUE else "the variable has another value or none"),
            }
        self.beliefs.pop(key, None)
        self.retracted.add(key)
        return {"ok": True}

    def believe(self, effects) -> None:
        """Remember what a finished action achieved where no sensor reports it (``(object-smelled
        fridge)``: the classifier told the HSM); what the world shows is always taken from the world.
        A world that keeps facts itself is told every effect."""
        if self.kind.records_facts:
            if effects:
                self.ctx.world.call("achieved", [str(Fact(key, value)) for key, value in effects])
            return
        for key, value in effects:
            if not self.kind.observes(key[0]):
                self.beliefs[key] = value
                self.retracted.discard(key)

    def notice(self, condition: str, action: str) -> None:
        """Tell the event queue that an action started, finished or failed."""
        self.events.notice(condition, action, self.time)


def _tick_at(t: float, step: float) -> int:
    """The first tick whose time (rounded as the clock rounds it) reaches ``t``."""
    k = max(0, math.ceil(t / step - 1e-6))
    while round(k * step, 9) < t - 1e-9:
        k += 1
    while k > 0 and round((k - 1) * step, 9) >= t - 1e-9:
        k -= 1
    return k
