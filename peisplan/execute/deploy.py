"""Deploying a configuration (Sections 4.9.3, 6.5.6 and 7.2.1): resources, instances, channels, signals.

:meth:`Deployment.apply` turns the running configuration into a new one: it allocates the new
instances' resources, starts them, connects their channels on the fabric, subscribes to their
done/fail signals, and stops and disconnects what the new configuration no longer has; an instance
whose device's liveliness token disappears from the fabric counts as failed. Instances that are in
both (same ground name) keep running, with their channels rewired — that is how a
re-configuration swaps a failed helper while the navigation goes on, and how a merged
configuration grows and shrinks around running actions. Each step the instances that are due run
in data-flow order (producers first).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..errors import PeisplanError
from ..fabrics import keys
from ..lang.terms import term_str
from .implementations import registry
from .recorder import SAMPLE_PERIOD
from .runtime import Context, atom


class DeployError(PeisplanError):
    """A configuration could not be deployed (its resources are not free, or its type cannot run)."""


@dataclass
class Running:
    functionality: object
    instance: object
    actions: tuple
    start_tick: int
    period: int
    depth: int = 0
    alarms: frozenset = frozenset()  # ticks it steps at besides its period (Functionality.alarms)

    def due(self, tick: int) -> bool:
        return (tick - self.start_tick - 1) % self.period == 0 or tick in self.alarms

    def next_due(self, tick: int) -> int:
        """The first tick after ``tick`` at which it steps."""
        first = self.start_tick + 1
        periodic = first if tick < first else first + ((tick - first) // self.period + 1) * self.period
        return min([periodic] + [a for a in self.alarms if a > tick])


class Runtime:
    """Which class runs a functionality type and what a new instance is told: the answers of the
    run's world kind (:class:`peisplan.worlds.base.WorldKind`), or, without one, the registered
    implementations and nothing."""

    def __init__(self, kind=None, spec=None, *, seed: int = 0, durations: dict | None = None) -> None:
        self.kind, self.spec, self.seed = kind, spec, seed
        self.durations = {} if durations is None else durations  # action key -> :duration (or None)

    def implementation(self, ftype: str):
        if self.kind is None:
            return registry().get(ftype)
        return self.kind.implementation(self.spec, ftype)

    def settings(self, instance, actions: tuple, tick: int) -> dict:
        if self.kind is None:
            return {}
        return self.kind.settings(
            self.spec, instance, actions=actions, durations=self.durations, seed=self.seed, tick=tick
        )


@dataclass(frozen=True)
class Signal:
    """A done or fail signal of a running instance."""

    t: float
    name: str
    device: str
    ftype: str
    fid: str
    status: str
    reason: str
    terminating: bool
    actions: tuple


@dataclass
class Diff:
    started: list = field(default_factory=list)
    stopped: list = field(default_factory=list)
    kept: list = field(default_factory=list)


def instance_label(device: str, fid: str) -> str:
    return f"{device}/{fid}"


def instance_detail(instance) -> dict:
    """``{device, type, id}`` of a ground instance: who it runs on and what it is."""
    return {"device": atom(instance.robot), "type": instance.type, "id": atom(instance.ident)}


def detail_label(detail: dict) -> str:
    """``emil:compass/id22``: the device, the functionality type and the instance id."""
    return f"{detail['device']}:{detail['type']}/{detail['id']}"


class Deployment:
    """The configuration currently running on the ecology."""

    def __init__(self, ctx: Context, recorder) -> None:
        self.ctx = ctx
        self.recorder = recorder
        self.running: dict[str, Running] = {}
        self.signals: list[Signal] = []
        self._channels: dict[tuple, tuple] = {}  # (out key, in key) -> (source name, target name, port)
        self._samplers: dict[str, int] = {}  # out key -> fabric handle
        self._last_sample: dict[tuple, float] = {}
        self._status_handles: dict[str, int] = {}
        self._presence_handles: dict[str, int] = {}
        self._order: list[str] = []
        self.runtime = Runtime()
        self.deployed: tuple = ((), ())  # (functionalities, channels) of the configuration applied last

    # -- applying a configuration -----------------------------------------------------------

    def apply(self, functionalities, channels, actions_of, state) -> Diff:
        """Make ``functionalities`` and ``channels`` (label-based, as in a Configuration) the running
        configuration. ``actions_of(instance)`` gives the action keys an instance serves;
        ``state`` gives the resource availability (``re`` facts)."""
        wanted = {term_str(f.name): f for f in functionalities}
        diff = Diff()
        for name in list(self.running):
            run = self.running[name]
            if name not in wanted or run.functionality.status != "running":
                self._stop(name)
                diff.stopped.append(name)
        self._allocate([f for n, f in wanted.items() if n not in self.running], state)
        for name, f in wanted.items():
            acts = tuple(actions_of(f))
            if name in self.running:
                self.running[name].actions = tuple(dict.fromkeys(self.running[name].actions + acts))
                diff.kept.append(name)
                continue
            cls = self.runtime.implementation(f.type)
            if cls is None:
                raise DeployError(f"no implementation for functionality type {f.type}")
            settings = self.runtime.settings(f, acts, self.ctx.tick)
            func = self.create(cls, f)
            func.settings = settings
            period = max(1, round(1.0 / (func.rate * self.ctx.step)))
            alarms = frozenset(
                self.ctx.tick + max(1, math.ceil(a / self.ctx.step - 1e-6)) for a in cls.alarms(f, settings)
            )
            self.running[name] = Running(func, f, acts, self.ctx.tick, period, alarms=alarms)
            self._status_handles[name] = self.ctx.fabric.subscribe(
                keys.status_key(func.device, func.type, func.id), self._status_receiver(name)
            )
            self._presence_handles[name] = self.ctx.fabric.watch_presence(
                keys.instance_key(func.device, func.type, func.id), self._presence_receiver(name)
            )
            func.start()
            self.recorder.activity(
                self.ctx.time,
                device=func.device,
                ftype=func.type,
                fid=func.id,
                status="started",
                label=func.type,
                actions=acts,
            )
            diff.started.append(name)
        self._connect(functionalities, channels)
        self._sort()
        self.deployed = (tuple(functionalities), tuple(channels))
        return diff

    def create(self, cls, instance):
        """The running functionality object of a new instance (here: the implementation itself; a
        distributed deployment returns a proxy of the instance running in its device's agent)."""
        return cls(instance, self.ctx)

    def _allocate(self, new, state) -> None:
        used: dict = {}
        for run in self.running.values():
            for r in run.instance.resources:
                used[r] = used.get(r, 0) + 1
        for f in new:
            for r in f.resources:
                used[r] = used.get(r, 0) + 1
                avail = state.resource(r)[0]
                if used[r] > avail:
                    raise DeployError(f"resource {term_str(r)} of {term_str(f.name)} is not free ({avail} available)")

    def _connect(self, functionalities, channels) -> None:
        by_label = {f.label: f for f in functionalities}
        wanted = {}
        for ch in channels:
            src, dst = by_label[ch.source], by_label[ch.target]
            s = self.running[term_str(src.name)].functionality
            d = self.running[term_str(dst.name)].functionality
            wanted[(keys.out_key(s.device, s.type, s.id, ch.port), keys.in_key(d.device, d.type, d.id, ch.port))] = (
                s,
                d,
                ch.port,
            )
        fabric = self.ctx.fabric
        for pair in list(self._channels):
            if pair not in wanted:
                fabric.undeploy_channel(*pair)
                del self._channels[pair]
        for pair, (s, d, port) in wanted.items():
            if pair not in self._channels:
                fabric.deploy_channel(*pair)
                self._channels[pair] = (s, d, port)
        sources = {pair[0] for pair in self._channels}
        for source in list(self._samplers):
            if source not in sources:
                fabric.undeclare(self._samplers.pop(source))
        for source in sorted(sources):
            if source not in self._samplers:
                self._samplers[source] = fabric.subscribe(source, self._sampler)

    def _sampler(self, key: str, message) -> None:
        t = message["t"]
        for (source, target), (s, d, port) in self._channels.items():
            if source != key:
                continue
            last = self._last_sample.get((source, target))
            if last is not None and t - last < SAMPLE_PERIOD - 1e-9:
                continue
            self._last_sample[(source, target)] = t
            desc, dom = port
            self.recorder.channel_sample(
                t,
                source=f"{s.device}/{s.id}/out",
                target=f"{d.device}/{d.id}/in",
                desc=term_str(desc),
                dom=term_str(dom),
                value=message["value"],
            )

    def _sort(self) -> None:
        """Data-flow order: an instance runs after the instances that feed it."""
        feeds: dict[str, set] = {name: set() for name in self.running}
        for s, d, _port in self._channels.values():
            if s.name in feeds and d.name in feeds:
                feeds[d.name].add(s.name)
        depth: dict[str, int] = {}

        def level(name, seen=()):
            if name not in depth:
                depth[name] = 1 + max(
                    (level(p, seen + (name,)) for p in sorted(feeds[name]) if p not in seen), default=-1
                )
            return depth[name]

        for name in sorted(self.running):
            self.running[name].depth = level(name)
        self._order = sorted(self.running, key=lambda n: (self.running[n].depth, n))

    def _status_receiver(self, name: str):
        def receive(_key, message):
            status = message["status"]
            run = self.running.get(name)
            if run is None or status not in ("done", "failed"):
                return
            f = run.functionality
            self.signals.append(
                Signal(
                    message["t"],
                    name,
                    f.device,
                    f.type,
                    f.id,
                    status,
                    message["reason"],
                    run.instance.terminating,
                    run.actions,
                )
            )
            self.recorder.activity(
                message["t"], device=f.device, ftype=f.type, fid=f.id, status=status, label=f.type, actions=run.actions
            )

        return receive

    def _presence_receiver(self, name: str):
        def receive(_key, alive):
            run = self.running.get(name)
            if run is not None and not alive:
                run.functionality.fail(f"{run.functionality.device} left the ecology (its PEIS-init is gone)")

        return receive

    def _stop(self, name: str) -> None:
        run = self.running.pop(name)
        f = run.functionality
        was_running = f.status == "running"
        f.stop()
        for handles in (self._status_handles, self._presence_handles):
            handle = handles.pop(name, None)
            if handle is not None:
                self.ctx.fabric.undeclare(handle)
        if was_running:
            self.recorder.activity(
                self.ctx.time,
                device=f.device,
                ftype=f.type,
                fid=f.id,
                status="stopped",
                label=f.type,
                actions=run.actions,
            )

    def clear(self) -> None:
        """Undeploy everything."""
        self.apply((), (), lambda f: (), _NoState())

    # -- running ---------------------------------------------------------------------------

    def tick(self) -> None:
        """Run the instances due at the current tick, producers first."""
        tick = self.ctx.tick
        for name in list(self._order):
            run = self.running.get(name)
            if run is not None and run.due(tick):
                run.functionality.tick()

    def next_due(self, tick: int) -> int | None:
        """The first tick after ``tick`` at which a running instance steps (None if none runs)."""
        due = [run.next_due(tick) for run in self.running.values() if run.functionality.status == "running"]
        return min(due) if due else None

    def take_signals(self) -> list:
        out, self.signals = self.signals, []
        return out

    def inject_failure(self, device: str, fid: str, reason: str) -> bool:
        """A fail tuple set from outside (the operator's, Section 7.3.1 d): True if it was running."""
        for run in self.running.values():
            f = run.functionality
            if f.device == device and f.id == fid and f.status == "running":
                f.fail(reason)
                return True
        return False


class _NoState:
    @staticmethod
    def resource(_r):
        return (0, 0)
