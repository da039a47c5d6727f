"""``[world] kind = "symbolic"``: a discrete-event world in which any domain runs, without geometry.

The state acquired is the scenario's state files, updated by every finished action's results and
configuration's postconditions and by the scenario's events; the devices are those of the state
(every ``funct`` fact is an instance its device announces, with its ``cost`` and ``re`` facts).
Every functionality type runs the generic implementation (:mod:`.generic`) unless it has one of its
own that runs here (``worlds = None`` or naming ``"symbolic"``). The clock jumps from one tick at
which something is due to the next. Events: ``fail``, ``goal``, ``task``, ``kill-agent`` (on a
fabric of separate processes), ``remove-robot``, ``set`` and ``unset``. See docs/scenarios.md.
"""

from __future__ import annotations

from ...lang.terms import term_str
from ..base import WorldConfigError, WorldKind, random_failure, runs_in
from .generic import generic_class
from .spec import DEFAULT_DURATION, load_symbolic_spec, parameters, variable_of
from .world import SymbolicWorld

__all__ = ["WORLD", "Symbolic", "SymbolicWorld"]


class Symbolic(WorldKind):
    name = "symbolic"
    summary = "a discrete-event world of facts: any domain, no geometry (docs/scenarios.md)"
    events = frozenset({"remove-robot", "set", "unset"})
    discrete_event = True
    records_facts = True

    def load(self, table: dict, scenario) -> dict:
        spec = load_symbolic_spec(table, scenario)
        for ftype in table.get("functionalities", {}):
            own = self._own(ftype)
            if own is not None:
                raise WorldConfigError(
                    f"{ftype} runs its own implementation here "
                    f"({own.__module__}.{own.__qualname__}); rate, duration and fail_rate are "
                    "those of the generic one",
                    f"world.functionalities.{ftype}",
                )
        carriers = {**spec["devices"], **spec["robots"]}
        for device, ids in spec["instances"].items():
            for fid, params in ids.items():
                ftype = carriers[device]["functionalities"][fid]["type"]
                own = self._own(ftype)
                if own is not None and "duration" in params:
                    raise WorldConfigError(
                        f"{device}/{fid} is a {ftype}, which runs its own implementation here "
                        f"({own.__module__}.{own.__qualname__}); a duration is the generic one's",
                        f"world.instances.{device}.{fid}.duration",
                    )
        return spec

    def open(self, spec: dict, *, step: float, seed: int) -> SymbolicWorld:
        return SymbolicWorld(spec, step=step, seed=seed)

    def check_event(self, event, spec: dict, scenario) -> tuple | None:
        f = event.fields
        carriers = {**spec["devices"], **spec["robots"]}
        if event.kind in ("fail", "kill-agent"):
            if f["device"] not in carriers:
                return "device", (
                    f"the state has no device named {f['device']!r} (devices: {', '.join(sorted(carriers))})"
                )
            instances = carriers[f["device"]]["functionalities"]
            if event.kind == "fail" and f["id"] not in instances:
                return "id", (
                    f"{f['device']} has no functionality instance {f['id']!r} "
                    f"(its instances: {', '.join(instances) or 'none'})"
                )
        elif event.kind == "remove-robot" and f["robot"] not in spec["robots"]:
            return "robot", (
                f"the state has no robot named {f['robot']!r} (robots: {', '.join(spec['robots']) or 'none'})"
            )
        return None

    def _own(self, ftype: str):
        from ...execute.implementations import registry

        cls = registry().get(ftype)
        return cls if cls is not None and runs_in(cls, self.name) else None

    def implementation(self, spec: dict, ftype: str) -> type:
        own = self._own(ftype)
        if own is not None:
            return own
        rates = [p["rate"] for p in spec["functionalities"].values()] or [10.0]
        timeout = max(2.0, 2.5 / min(rates))
        return generic_class(ftype, spec["functionalities"].get(ftype, {}).get("rate", 10.0), timeout)

    def settings(self, spec: dict, instance, *, actions: tuple, durations: dict, seed: int, tick: int) -> dict:
        """The duration of a terminating instance — its own or its type's ``duration``, else the
        functionality's ``:duration``, else the longest ``:duration`` of the actions it serves, else
        1 s — and, with a ``fail_rate`` (its own or its type's), when it fails by itself."""
        device, fid = term_str(instance.robot), term_str(instance.ident)
        params = parameters(spec, device, instance.type, fid)
        out: dict = random_failure(seed, instance, tick, params["fail_rate"])
        if instance.terminating:
            duration = params["duration"]
            if duration is None:
                given = [durations[a] for a in actions if durations.get(a) is not None]
                duration = max(given) if given else DEFAULT_DURATION
            out["duration"] = float(duration)
        return out

    def fact_key(self, spec: dict):
        rank = {}
        for i, variable in enumerate(spec["order"]):
            rank.setdefault(variable, i)
        last = len(rank)

        def key(fact: str):
            return (rank.get(variable_of(fact), last), fact)

        return key


WORLD = Symbolic()
