"""The channel fabric: how functionalities, devices and the configurator exchange plain data.

The thesis ran on the PEIS-kernel's tuple space (Section 7.2.1): functionalities publish their
outputs and status, the configurator acquires state by querying what the devices announce, and it
deploys a configuration by creating subscriptions between functionalities. :class:`Fabric` is
that contract, kept small so that an in-process implementation (here) and a Zenoh one
(:mod:`peisplan.fabric_zenoh.fabric`) can both honour it:

* ``publish(key, value)`` / ``subscribe(expr, callback)`` — data on keys;
* ``declare_queryable(expr, handler)`` / ``query(expr)`` — answers computed on request (PEIS-init
  describing the instances of its device);
* ``declare_token(key)`` / ``present(expr)`` / ``watch_presence(expr, callback)`` — liveliness;
* ``deploy_channel(source, target)`` / ``undeploy_channel(source, target)`` — a channel of a
  configuration: what is published on ``source`` is delivered on ``target`` as well.

Keys are ``/``-separated chunks without ``* $ ? #``; expressions use ``*`` (one chunk) and
``**`` (any number of chunks), as Zenoh does. Values are JSON data (dict, list, str, number,
bool, None); receivers must not modify what they are given.
"""

from __future__ import annotations

import abc
import re
from collections.abc import Callable
from typing import Any

Callback = Callable[[str, Any], None]
QueryHandler = Callable[[str], list]
PresenceCallback = Callable[[str, bool], None]

_RESERVED = re.compile(r"[*$?#\s]")


# --------------------------------------------------------------------------- keys

def port_slug(port) -> str:
    """A port ``(desc, dom)`` as one key chunk: ``pose,world,pippi:planar-pose-a``."""
    from ..lang.terms import term_str

    desc, dom = port
    text = term_str(desc)
    if text.startswith("(") and text.endswith(")"):
        text = text[1:-1]
    return f"{text.replace(' ', ',')}:{term_str(dom)}"


def instance_key(device: str, ftype: str, fid: str) -> str:
    """Where a functionality instance lives: ``peis/<device>/<type>/<id>``."""
    return f"peis/{device}/{ftype}/{fid}"


def out_key(device: str, ftype: str, fid: str, port) -> str:
    return f"{instance_key(device, ftype, fid)}/out/{port_slug(port)}"


def in_key(device: str, ftype: str, fid: str, port) -> str:
    return f"{instance_key(device, ftype, fid)}/in/{port_slug(port)}"


def status_key(device: str, ftype: str, fid: str) -> str:
    """Done and fail tuples: ``{"t", "status": "running"|"done"|"failed", "reason"}``."""
    return f"{instance_key(device, ftype, fid)}/status"


def info_key(device: str, ftype: str, fid: str) -> str:
    """What PEIS-init answers about an instance: type, id, cost, active, resources."""
    return f"{instance_key(device, ftype, fid)}/info"


def check_key(key: str) -> str:
    if not key or key.startswith("/") or key.endswith("/") or "//" in key or _RESERVED.search(key):
        raise ValueError(f"not a valid fabric key: {key!r}")
    return key


def key_matches(expr: str, key: str) -> bool:
    """Does ``key`` match the expression (``*`` one chunk, ``**`` zero or more chunks)?"""
    return _match(expr.split("/"), key.split("/"))


def _match(pattern: list, chunks: list) -> bool:
    if not pattern:
        return not chunks
    head = pattern[0]
    if head == "**":
        return any(_match(pattern[1:], chunks[i:]) for i in range(len(chunks) + 1))
    if not chunks:
        return False
    if head == "*" or head == chunks[0]:
        return _match(pattern[1:], chunks[1:])
    return False


# --------------------------------------------------------------------------- the interface

class Fabric(abc.ABC):
    """Publish/subscribe, query, presence and channel deployment on keys (see the module text)."""

    @abc.abstractmethod
    def publish(self, key: str, value: Any) -> None:
        """Put ``value`` on ``key``: every matching subscriber gets it, and so does every channel
        deployed from ``key``."""

    @abc.abstractmethod
    def subscribe(self, expr: str, callback: Callback) -> int:
        """Call ``callback(key, value)`` for what is published on keys matching ``expr``; a handle."""

    @abc.abstractmethod
    def declare_queryable(self, expr: str, handler: QueryHandler) -> int:
        """Answer queries that overlap ``expr``: ``handler(query_expr)`` returns ``[(key, value)]``
        with concrete keys."""

    @abc.abstractmethod
    def query(self, expr: str) -> list:
        """``[(key, value)]`` from every queryable, for keys matching ``expr``, sorted by key."""

    @abc.abstractmethod
    def declare_token(self, key: str) -> int:
        """Announce that ``key`` is alive (a liveliness token) until the handle is undeclared."""

    @abc.abstractmethod
    def present(self, expr: str) -> list:
        """The alive tokens matching ``expr``, sorted."""

    @abc.abstractmethod
    def watch_presence(self, expr: str, callback: PresenceCallback) -> int:
        """Call ``callback(key, alive)`` when a token matching ``expr`` appears or disappears."""

    @abc.abstractmethod
    def deploy_channel(self, source: str, target: str) -> None:
        """Connect a channel: from now on, what is published on ``source`` is also published on
        ``target`` (the input key of the consuming functionality)."""

    @abc.abstractmethod
    def undeploy_channel(self, source: str, target: str) -> None:
        """Disconnect a channel made by :meth:`deploy_channel` (nothing if there is none)."""

    @abc.abstractmethod
    def channels(self) -> list:
        """The deployed channels as sorted ``(source, target)`` pairs."""

    @abc.abstractmethod
    def undeclare(self, handle: int) -> None:
        """End a subscription, queryable, token or presence watch."""

    def close(self) -> None:
        """Release everything this fabric holds."""


# --------------------------------------------------------------------------- in-process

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
            if not (_overlap(declared, expr)):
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


def _overlap(a: str, b: str) -> bool:
    """Could some key match both expressions? (Used to pick the queryables a query reaches.)"""
    return _intersect(a.split("/"), b.split("/"))


def _intersect(p: list, q: list) -> bool:
    if not p and not q:
        return True
    if p and p[0] == "**":
        return _intersect(p[1:], q) or (bool(q) and _intersect(p, q[1:]))
    if q and q[0] == "**":
        return _intersect(p, q[1:]) or (bool(p) and _intersect(p[1:], q))
    if not p or not q:
        return False
    if p[0] == "*" or q[0] == "*" or p[0] == q[0]:
        return _intersect(p[1:], q[1:])
    return False
