"""``--fabric inprocess`` (the default): the configurator, the devices and the world share one process."""

from __future__ import annotations

from typing import Any

from .base import Callback, Fabric, FabricSpec, PresenceCallback, QueryHandler
from .keys import check_key, expressions_overlap, key_matches


class InProcessFabric(Fabric):
    """All parties in one process: delivery is synchronous, in subscription order, so a run is
    deterministic. Exact-key subscriptions are indexed; expressions are matched on publish."""

    def __init__(self) -> None:
        self._next = 1
        self._exact: dict[str, dict[int, Callback]] = {}
        self._patterns: dict[int, tuple[str, Callback]] = {}
        self._queryables: dict[int, tuple[str, QueryHandler]] = {}
        self._tokens: dict[int, str] = {}
        self._watches: dict[int, tuple[str, PresenceCallback]] = {}
        self._routes: dict[str, list[str]] = {}
        self._where: dict[int, str] = {}

    def _handle(self, kind: str) -> int:
        handle = self._next
        self._next += 1
        self._where[handle] = kind
        return handle

    def publish(self, key: str, value: Any) -> None:
        self._deliver(key, value)
        for target in self._routes.get(key, ()):
            self._deliver(target, value)

    def _deliver(self, key: str, value: Any) -> None:
        exact = self._exact.get(key)
        if exact:
            for callback in list(exact.values()):
                callback(key, value)
        for expr, callback in list(self._patterns.values()):
            if key_matches(expr, key):
                callback(key, value)

    def subscribe(self, expr: str, callback: Callback) -> int:
        handle = self._handle("subscription")
        if "*" in expr:
            self._patterns[handle] = (expr, callback)
        else:
            self._exact.setdefault(check_key(expr), {})[handle] = callback
        return handle

    def declare_queryable(self, expr: str, handler: QueryHandler) -> int:
        handle = self._handle("queryable")
        self._queryables[handle] = (expr, handler)
        return handle

    def query(self, expr: str) -> list:
        found: dict[str, Any] = {}
        for declared, handler in list(self._queryables.values()):
            if not (expressions_overlap(declared, expr)):
                continue
            for key, value in handler(expr):
                if key_matches(expr, key):
                    found.setdefault(check_key(key), value)
        return sorted(found.items())

    def declare_token(self, key: str) -> int:
        handle = self._handle("token")
        self._tokens[handle] = check_key(key)
        self._notify(key, True)
        return handle

    def present(self, expr: str) -> list:
        return sorted({k for k in self._tokens.values() if key_matches(expr, k)})

    def watch_presence(self, expr: str, callback: PresenceCallback) -> int:
        handle = self._handle("watch")
        self._watches[handle] = (expr, callback)
        return handle

    def _notify(self, key: str, alive: bool) -> None:
        for expr, callback in list(self._watches.values()):
            if key_matches(expr, key):
                callback(key, alive)

    def deploy_channel(self, source: str, target: str) -> None:
        targets = self._routes.setdefault(check_key(source), [])
        if check_key(target) not in targets:
            targets.append(target)

    def undeploy_channel(self, source: str, target: str) -> None:
        targets = self._routes.get(source)
        if targets and target in targets:
            targets.remove(target)
            if not targets:
                del self._routes[source]

    def channels(self) -> list:
        return sorted((s, t) for s, targets in self._routes.items() for t in targets)

    def undeclare(self, handle: int) -> None:
        kind = self._where.pop(handle, None)
        if kind == "subscription":
            if handle in self._patterns:
                del self._patterns[handle]
            else:
                for key, subs in list(self._exact.items()):
                    if subs.pop(handle, None) is not None and not subs:
                        del self._exact[key]
        elif kind == "queryable":
            del self._queryables[handle]
        elif kind == "token":
            key = self._tokens.pop(handle)
            if key not in self._tokens.values():
                self._notify(key, False)
        elif kind == "watch":
            del self._watches[handle]

    def close(self) -> None:
        for handle in sorted(self._where):
            self.undeclare(handle)
        self._routes.clear()


FABRIC = FabricSpec(name="inprocess", summary="everything in this process", open=InProcessFabric)
