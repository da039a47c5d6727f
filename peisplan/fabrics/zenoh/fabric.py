"""The Zenoh fabric: a :class:`~peisplan.fabrics.base.NetworkFabric` over Zenoh peer sessions.

Within its process it is the in-process fabric (what is published here reaches local subscribers at
once, in order); across processes it bridges through Zenoh, so that each process still sees exactly
what it would see in-process:

* Zenoh calls back on its own threads; every arrival is queued and handled only on the thread that
  calls :meth:`ZenohFabric.dispatch`, so the executor's code stays single-threaded.
* **Lock-step delivery.** A sample from another session is kept when it arrives and handed to the
  subscribers only by :meth:`ZenohFabric.deliver`, in the order given — the publication order the
  publisher reported (:meth:`ZenohFabric.journal`). Zenoh keeps no history, and a publisher may not
  know a new subscription yet: a sample missing after :data:`GRACE` seconds is fetched from the
  publisher's replay queryable (its last :data:`HISTORY` samples per key).
* **Channels are deployed at their consumer** (as the PEIS meta-tuples are): a channel into a device
  this session hosts is routed here and its source subscribed; one into another device is handed to
  ``channel_deployer`` (the configurator's :class:`~peisplan.distributed.agents.Agents`).
* **Presence** is Zenoh liveliness; one liveliness subscriber keeps a mirror of the tokens, and the
  watchers hear of changes when those are dispatched.
* :meth:`ZenohFabric.serve` / :meth:`ZenohFabric.call`: one JSON request, one JSON reply (commands,
  the world server). :meth:`ZenohFabric.listen` is plain pub/sub for data whose latest value is all
  that counts (the world clock).

Payloads are JSON (UTF-8); a published sample carries ``<session id>/<seq>`` as its attachment,
``seq`` counting the session's publications on that key. ``replay/<session id>/<key>`` answers what
a session published on ``<key>`` lately. Control traffic uses BLOCK congestion control: nothing of a
lock-step run may be dropped.
"""

from __future__ import annotations

import collections
import json
import queue
import re
import sys
import time
import traceback
from typing import Any

from ...errors import InputError, PeisplanError
from ..base import NetworkFabric, NoReply, RemoteError
from ..inprocess import InProcessFabric
from ..keys import check_key, device_of, key_matches
from .config import DEFAULT_LEASE_MS, DEFAULT_LISTEN, any_port, listening, require_zenoh, session_config

GRACE = 0.02  # s a reported sample may take to arrive before it is fetched from the replay
HISTORY = 512  # samples per key a publisher keeps for replays
CALL_TIMEOUT = 30.0  # s a call waits for its reply


def replay_key(src: str, key: str) -> str:
    return f"replay/{src}/{key}"


def _plain(value):
    """numpy scalars and arrays as plain JSON data."""
    if hasattr(value, "tolist"):
        return value.tolist()
    raise TypeError(f"cannot send {type(value).__name__} over the fabric")


def _reason(message: str) -> str:
    """A Zenoh error message without its source locations (`` at /…/file.rs:61.``)."""
    return re.sub(r" at /\S+\.rs:\d+\.?", "", message).strip().rstrip(".")[:300]


def encode(value) -> bytes:
    return json.dumps(value, separators=(",", ":"), default=_plain).encode()


def decode(payload) -> object:
    return json.loads(bytes(payload))


def open_session(zenoh, *, listen, connect, lease_ms, config=None):
    """A Zenoh session on these endpoints; a port already in use, or an endpoint (a host, a
    certificate file) Zenoh cannot open, is an input error naming it (one line, exit status 2), not
    Zenoh's error with its Rust sources."""
    try:
        settings = session_config(zenoh, listen=listen, connect=connect, lease_ms=lease_ms, config=config)
    except ValueError as exc:
        raise InputError(str(exc)) from None
    try:
        return zenoh.open(settings)
    except zenoh.ZError as exc:
        reason = _reason(str(exc)).strip(" .[]")
        endpoint = listen or DEFAULT_LISTEN
        if "Address already in use" in reason:
            raise InputError(
                f"cannot listen on {endpoint}: port {endpoint.rpartition(':')[2]} is already in use "
                "(another process listens there)"
            ) from None
        raise InputError(f"cannot open a Zenoh session listening on {endpoint}: {reason}") from None


class ZenohFabric(InProcessFabric, NetworkFabric):
    """One Zenoh peer session as a fabric. ``hosts``: the devices whose instances run in this process
    (their keys stay local); ``journal``: record what is published, for :meth:`journal`; ``config``: a
    Zenoh configuration file under peisplan's settings (:func:`~peisplan.fabrics.zenoh.config.session_config`)."""

    def __init__(
        self,
        *,
        listen: str | None = None,
        connect=(),
        hosts=(),
        lease_ms: int = DEFAULT_LEASE_MS,
        journal: bool = False,
        timeout: float = CALL_TIMEOUT,
        config: str | None = None,
    ) -> None:
        zenoh = require_zenoh()
        super().__init__()
        self._z = zenoh
        self.session = open_session(zenoh, listen=listen, connect=connect, lease_ms=lease_ms, config=config)
        self.src = str(self.session.zid())
        self._listen = listen or DEFAULT_LISTEN
        self._endpoints: list | None = None
        self.hosts = frozenset(hosts)
        self.timeout = timeout
        self.channel_deployer = None
        self._inbox: queue.SimpleQueue = queue.SimpleQueue()
        self._deferred: collections.deque = collections.deque()
        self._entities: dict[int, Any] = {}  # handle -> Zenoh subscriber, queryable or token
        self._remote_exprs: dict[int, str] = {}  # handle -> expression bridged from other sessions
        self._bridges: dict[str, list] = {}  # channel source key -> [Zenoh subscriber, channels]
        self._buffer: dict[str, dict] = {}  # key -> {(src, seq): payload} not delivered yet
        self._delivered: dict[str, tuple] = {}  # key -> (src, seq) delivered last
        self._publishers: dict[str, Any] = {}
        self._seq: dict[str, int] = {}
        self._history: dict[str, collections.deque] = {}
        self._journal: list | None = [] if journal else None
        self._servers: dict[int, Any] = {}
        self._listeners: dict[int, Any] = {}
        self._alive: set | None = None
        self._liveliness = None
        self._remote_channels: list = []
        self._closed = False
        self._replay = self.session.declare_queryable(
            replay_key(self.src, "**"),
            lambda q: self._inbox.put(("replay", None, q)),
            allowed_origin=zenoh.Locality.REMOTE,
        )

    def endpoints(self) -> list:
        """Where this session listens, with the port the system gave for a ``…:0`` endpoint."""
        if self._endpoints is None:
            found = listening(self.session) if any_port(self._listen) else [self._listen]
            if not found:
                raise PeisplanError(
                    f"cannot read back the port of {self._listen} (a namespace in the Zenoh "
                    "configuration hides the admin space): listen on a port of your choice"
                )
            self._endpoints = found
        return list(self._endpoints)

    # -- publish / subscribe -------------------------------------------------------------------

    def publish(self, key: str, value: Any) -> None:
        InProcessFabric.publish(self, key, value)
        payload = encode(value)
        seq = self._seq[key] = self._seq.get(key, 0) + 1
        history = self._history.get(key)
        if history is None:
            history = self._history[key] = collections.deque(maxlen=HISTORY)
        history.append((seq, payload))
        if self._journal is not None:
            self._journal.append([key, seq])
        self._publisher(key).put(payload, attachment=f"{self.src}/{seq}".encode())

    def _publisher(self, key: str):
        pub = self._publishers.get(key)
        if pub is None:
            pub = self._publishers[key] = self.session.declare_publisher(
                check_key(key), congestion_control=self._z.CongestionControl.BLOCK
            )
        return pub

    def journal(self) -> list:
        """``[key, seq]`` of what this session published since the last call, in order."""
        out, self._journal = self._journal, []
        return out

    def subscribe(self, expr: str, callback) -> int:
        handle = super().subscribe(expr, callback)
        if not self._hosted(expr):
            self._entities[handle] = self.session.declare_subscriber(
                expr, self._on_sample, allowed_origin=self._z.Locality.REMOTE
            )
            self._remote_exprs[handle] = expr
        return handle

    def listen(self, expr: str, callback) -> int:
        """Call ``callback(key, value)`` for samples from other sessions as they are dispatched (no
        ordering with the rest: for data whose latest value is all that counts)."""
        handle = self._handle("listen")
        self._listeners[handle] = callback
        self._entities[handle] = self.session.declare_subscriber(
            expr,
            lambda s, h=handle: self._inbox.put(("listen", h, str(s.key_expr), s.payload.to_bytes())),
            allowed_origin=self._z.Locality.REMOTE,
        )
        return handle

    def _hosted(self, expr: str) -> bool:
        return any(expr == f"peis/{d}" or expr.startswith(f"peis/{d}/") for d in self.hosts)

    def _on_sample(self, sample) -> None:  # a Zenoh thread
        tag = sample.attachment
        if tag is None:
            return
        src, _, seq = tag.to_bytes().decode().rpartition("/")
        self._inbox.put(("sample", str(sample.key_expr), (src, int(seq)), sample.payload.to_bytes()))

    def _wants(self, key: str) -> bool:
        return key in self._bridges or any(key_matches(e, key) for e in self._remote_exprs.values())

    def deliver(self, entries) -> None:
        """Hand samples of other sessions to the subscribers here, in this order: ``[src, key, seq]``
        each, as their publishers' journals reported them; keys nobody here wants are skipped."""
        entries = list(entries)
        for i, (src, key, seq) in enumerate(entries):
            last = self._delivered.get(key)
            if not self._wants(key) or (last is not None and last[0] == src and seq <= last[1]):
                continue  # not wanted here, or delivered already
            payload = self._take(src, key, seq, entries, i)
            self._delivered[key] = (src, seq)
            if payload is not None:
                InProcessFabric.publish(self, key, decode(payload))

    def _take(self, src: str, key: str, seq: int, entries: list, i: int):
        tag = (src, seq)
        deadline = time.monotonic() + GRACE
        while True:
            box = self._buffer.get(key)
            if box and tag in box:
                return self._pop(box, tag)
            left = deadline - time.monotonic()
            if left <= 0:
                break
            self.dispatch(left, serve=False)
        last = max(s for (r, k, s) in entries[i:] if r == src and k == key)
        try:
            found = self.call(replay_key(src, key), {"from": seq, "to": last})
        except (NoReply, RemoteError):
            found = []
        box = self._buffer.setdefault(key, {})
        for s, text in found:
            box.setdefault((src, s), text.encode())
        return self._pop(box, tag) if tag in box else None

    @staticmethod
    def _pop(box: dict, tag: tuple):
        payload = box.pop(tag)
        for old in [t for t in box if t[0] == tag[0] and t[1] < tag[1]]:
            del box[old]
        return payload

    # -- queries and calls -----------------------------------------------------------------------

    def declare_queryable(self, expr: str, handler) -> int:
        handle = super().declare_queryable(expr, handler)
        self._entities[handle] = self.session.declare_queryable(
            expr, lambda q, h=handle: self._inbox.put(("query", h, q)), allowed_origin=self._z.Locality.REMOTE
        )
        return handle

    def query(self, expr: str) -> list:
        found = dict(super().query(expr))
        replies = self.session.get(
            expr,
            target=self._z.QueryTarget.ALL,
            consolidation=self._z.ConsolidationMode.NONE,
            timeout=self.timeout,
            allowed_destination=self._z.Locality.REMOTE,
        )
        for reply in replies:
            if reply.ok is not None:
                key = str(reply.ok.key_expr)
                if key_matches(expr, key):
                    found.setdefault(key, decode(reply.ok.payload.to_bytes()))
        return sorted(found.items())

    def serve(self, key: str, handler) -> int:
        """Answer calls on ``key``: ``handler(request)`` gives the reply (an exception: an error reply)."""
        handle = self._handle("server")
        self._servers[handle] = handler
        self._entities[handle] = self.session.declare_queryable(
            check_key(key), lambda q, h=handle: self._inbox.put(("call", h, q)), allowed_origin=self._z.Locality.REMOTE
        )
        return handle

    def call(self, key: str, request: Any = None, *, timeout: float | None = None) -> Any:
        """The reply of the server on ``key`` (in another session) to ``request``."""
        replies = self.session.get(
            key,
            payload=encode(request),
            timeout=timeout or self.timeout,
            congestion_control=self._z.CongestionControl.BLOCK,
            allowed_destination=self._z.Locality.REMOTE,
        )
        for reply in replies:
            if reply.ok is None:
                raise RemoteError("zenoh", reply.err.payload.to_string())
            answer = decode(reply.ok.payload.to_bytes())
            if "error" in answer:
                raise RemoteError(answer["error"], answer["message"])
            return answer["ok"]
        raise NoReply(f"nobody answers on {key}")

    # -- presence ---------------------------------------------------------------------------------

    def declare_token(self, key: str) -> int:
        handle = self._handle("liveliness-token")
        self._entities[handle] = self.session.liveliness().declare_token(check_key(key))
        return handle

    def present(self, expr: str) -> list:
        replies = self.session.liveliness().get(expr, timeout=self.timeout)
        return sorted({str(r.ok.key_expr) for r in replies if r.ok is not None})

    def watch_presence(self, expr: str, callback) -> int:
        handle = self._handle("watch")
        self._watches[handle] = (expr, callback)
        if self._liveliness is None:
            self._alive = set()
            put = self._z.SampleKind.PUT
            self._liveliness = self.session.liveliness().declare_subscriber(
                "**", lambda s: self._inbox.put(("alive", str(s.key_expr), s.kind == put)), history=True
            )
        return handle

    def mirror(self, expr: str) -> list:
        """The tokens matching ``expr`` as the liveliness changes dispatched so far tell (once watched)."""
        return sorted(k for k in self._alive or () if key_matches(expr, k))

    def _presence(self, key: str, alive: bool) -> None:
        if alive == (key in self._alive):
            return
        (self._alive.add if alive else self._alive.discard)(key)
        for expr, callback in list(self._watches.values()):
            if key_matches(expr, key):
                callback(key, alive)

    # -- channels ---------------------------------------------------------------------------------

    def deploy_channel(self, source: str, target: str) -> None:
        device = device_of(target)
        if device not in self.hosts:
            if self.channel_deployer is None:
                raise PeisplanError(f"cannot deploy a channel into {device}: this session has no agents to ask")
            if (source, target) not in self._remote_channels:
                self.channel_deployer.connect(source, target)
                self._remote_channels.append((source, target))
            return
        if target in self._routes.get(source, ()):
            return
        super().deploy_channel(source, target)
        if device_of(source) not in self.hosts:
            bridge = self._bridges.get(source)
            if bridge is None:
                bridge = self._bridges[source] = [
                    self.session.declare_subscriber(source, self._on_sample, allowed_origin=self._z.Locality.REMOTE),
                    0,
                ]
            bridge[1] += 1

    def undeploy_channel(self, source: str, target: str) -> None:
        if (source, target) in self._remote_channels:
            self._remote_channels.remove((source, target))
            self.channel_deployer.disconnect(source, target)
            return
        if target not in self._routes.get(source, ()):
            return
        super().undeploy_channel(source, target)
        bridge = self._bridges.get(source)
        if bridge is not None:
            bridge[1] -= 1
            if bridge[1] == 0:
                bridge[0].undeclare()
                del self._bridges[source]
                self._buffer.pop(source, None)

    def channels(self) -> list:
        return sorted(super().channels() + self._remote_channels)

    # -- dispatching ------------------------------------------------------------------------------

    def dispatch(self, timeout: float = 0.0, *, serve: bool = True) -> int:
        """Handle what has arrived, waiting up to ``timeout`` s for a first arrival; how many were.
        ``serve=False`` (while waiting inside a request) leaves calls and queries for later."""
        handled = 0
        if serve:
            while self._deferred:
                self._handle_item(self._deferred.popleft())
                handled += 1
        wait = timeout > 0
        while True:
            try:
                item = self._inbox.get(timeout=timeout) if wait else self._inbox.get_nowait()
            except queue.Empty:
                return handled
            wait = False
            if not serve and item[0] in ("call", "query"):
                self._deferred.append(item)
                continue
            self._handle_item(item)
            handled += 1

    def until(self, predicate, timeout: float, *, serve: bool = False) -> bool:
        """Dispatch until ``predicate()`` holds (True) or ``timeout`` s passed (False)."""
        deadline = time.monotonic() + timeout
        while not predicate():
            left = deadline - time.monotonic()
            if left <= 0:
                return False
            self.dispatch(min(left, 0.05), serve=serve)
        return True

    def _handle_item(self, item) -> None:
        kind = item[0]
        if kind == "sample":
            _, key, tag, payload = item
            if self._wants(key):
                self._buffer.setdefault(key, {})[tag] = payload
        elif kind == "listen":
            _, handle, key, payload = item
            callback = self._listeners.get(handle)
            if callback is not None:
                callback(key, decode(payload))
        elif kind == "alive":
            self._presence(item[1], item[2])
        elif kind == "query":
            self._answer_query(item[1], item[2])
        elif kind == "call":
            self._answer_call(item[1], item[2])
        elif kind == "replay":
            self._answer_replay(item[2])

    def _answer_query(self, handle: int, q) -> None:
        try:
            entry = self._queryables.get(handle)
            if entry is None:
                return
            expr = str(q.key_expr)
            for key, value in entry[1](expr):
                if key_matches(expr, key):
                    q.reply(key, encode(value))
        finally:
            q.drop()

    def _answer_call(self, handle: int, q) -> None:
        try:
            handler = self._servers.get(handle)
            if handler is None:
                return
            try:
                request = decode(q.payload.to_bytes()) if q.payload is not None else None
                answer = encode({"ok": handler(request)})
            except Exception as exc:  # the caller gets the error; a bug also leaves its traceback here
                if not isinstance(exc, (PeisplanError, KeyError, ValueError)):
                    traceback.print_exc(file=sys.stderr)
                answer = encode({"error": type(exc).__name__, "message": str(exc)})
            q.reply(str(q.key_expr), answer)
        finally:
            q.drop()

    def _answer_replay(self, q) -> None:
        try:
            name = str(q.key_expr)
            key = name[len(replay_key(self.src, "")) :]
            wanted = decode(q.payload.to_bytes()) if q.payload is not None else {}
            lo, hi = wanted.get("from", 0), wanted.get("to", float("inf"))
            found = [[s, p.decode()] for s, p in self._history.get(key, ()) if lo <= s <= hi]
            q.reply(name, encode({"ok": found}))
        finally:
            q.drop()

    # -- undeclaring and closing ----------------------------------------------------------------

    def undeclare(self, handle: int) -> None:
        entity = self._entities.pop(handle, None)
        if entity is not None:
            entity.undeclare()
        expr = self._remote_exprs.pop(handle, None)
        self._servers.pop(handle, None)
        self._listeners.pop(handle, None)
        super().undeclare(handle)
        if expr is not None:
            for key in [k for k in self._buffer if not self._wants(k)]:
                del self._buffer[key]

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        super().close()
        for entity in (
            [b[0] for b in self._bridges.values()]
            + list(self._publishers.values())
            + [e for e in (self._liveliness, self._replay) if e is not None]
        ):
            entity.undeclare()
        self._bridges.clear()
        self._publishers.clear()
        for item in list(self._deferred) + _drain(self._inbox):
            if item[0] in ("call", "query", "replay"):
                item[2].drop()
        self.session.close()


def _drain(inbox: queue.SimpleQueue) -> list:
    out = []
    while True:
        try:
            out.append(inbox.get_nowait())
        except queue.Empty:
            return out
