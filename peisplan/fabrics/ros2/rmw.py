"""A ROS 2 participant over Zenoh, as rmw_zenoh is one: context, nodes, publishers, subscriptions.

A :class:`Context` is one Zenoh session configured as rmw_zenoh configures its sessions (peer mode,
connected to the Zenoh router at ``tcp/127.0.0.1:7447`` unless told otherwise, listening on
loopback, multicast scouting off, gossip on: the router tells the peers of each other and data goes
peer to peer). Opening one waits a bounded time for the router (:data:`ROUTER_WAIT`); with
``spawn_router`` it first tries to be that router itself: a Zenoh session in router mode listening
on the endpoint (if something listens there already, it connects to it instead). Nodes,
publishers and subscriptions declare the liveliness tokens of :mod:`.names`; a publisher puts CDR
samples with the rmw_zenoh attachment. Subscriptions call back on Zenoh's threads: callers that
must stay single-threaded queue what they get. :meth:`Context.graph` is what the liveliness tokens
of the domain say (``ros2 node list`` / ``ros2 topic list -t`` read the same).
"""

from __future__ import annotations

import itertools
import json
import threading
import time

from ...errors import InputError
from ..base import require_module
from . import names, types

EXTRA = "pip install 'peisplan[zenoh]'"  # zenoh and xxhash: the extra of both Zenoh fabrics
DEFAULT_ROUTER = "tcp/127.0.0.1:7447"  # where rmw_zenohd listens
LISTEN = "tcp/127.0.0.1:0"
ROUTER_WAIT = 5.0  # s a context waits for the router to answer


def require_zenoh(what: str = "--fabric ros2"):
    return require_module("zenoh", EXTRA, what)


def _config(zenoh, mode: str, *, connect=(), listen=()):
    config = zenoh.Config()
    config.insert_json5("mode", json.dumps(mode))
    config.insert_json5("connect/endpoints", json.dumps(list(connect)))
    config.insert_json5("listen/endpoints", json.dumps(list(listen)))
    config.insert_json5("scouting/multicast/enabled", "false")
    config.insert_json5("scouting/gossip/enabled", "true")
    config.insert_json5("timestamping/enabled", "true")  # rmw_zenoh's default (advanced publishers need it)
    if mode == "router":
        config.insert_json5("adminspace/enabled", "true")
    else:
        config.insert_json5("connect/retry", "{period_init_ms: 100, period_max_ms: 1000, period_increase_factor: 2}")
    return config


def start_router(endpoint: str):
    """A Zenoh router in this process, listening on ``endpoint`` (as ``rmw_zenohd`` does): its session,
    or None when something listens there already. ``router_endpoints`` tells where it listens (for
    ``tcp/127.0.0.1:0``: the port the system gave)."""
    zenoh = require_zenoh()
    try:
        return zenoh.open(_config(zenoh, "router", listen=[endpoint]))
    except Exception as exc:  # zenoh.ZError: the address is taken
        if "ddress already in use" in str(exc) or "Can not create a new listener" in str(exc):
            return None
        raise InputError(f"cannot start a Zenoh router on {endpoint}: {exc}") from None


def router_endpoints(router) -> list:
    """The endpoints a router session listens on, from its admin space."""
    zid = str(router.zid())
    for reply in router.get(f"@/{zid}/router", timeout=5.0):
        if reply.ok is not None:
            return json.loads(reply.ok.payload.to_string())["locators"]
    return []


class Context:
    """One ROS 2 context: a Zenoh session, its domain, its nodes (``peisplan_<device>`` ...)."""

    def __init__(
        self,
        *,
        connect: str = DEFAULT_ROUTER,
        domain_id: int = 0,
        spawn_router: bool = False,
        wait: float = ROUTER_WAIT,
    ) -> None:
        zenoh = require_zenoh()
        self._z = zenoh
        self.endpoint = connect
        self.domain_id = int(domain_id)
        self.router = start_router(connect) if spawn_router else None
        self.session = zenoh.open(_config(zenoh, "peer", connect=[connect], listen=[LISTEN]))
        self.zid = str(self.session.zid())
        self._ids = itertools.count()
        self._lock = threading.Lock()
        self._entities: list = []
        self._closed = False
        deadline = time.monotonic() + wait
        while not list(self.session.info.routers_zid()):
            if time.monotonic() > deadline:
                self.close()
                raise InputError(
                    f"no Zenoh router answers at {connect} after {wait:g} s: start one "
                    "(`ros2 run rmw_zenoh_cpp rmw_zenohd`), or give --spawn-router"
                )
            time.sleep(0.02)

    def next_id(self) -> int:
        """Nodes and entities are numbered by one counter per context, as in rmw_zenoh."""
        with self._lock:
            return next(self._ids)

    def node(self, name: str, namespace: str = "/") -> Node:
        return Node(self, name, namespace)

    def graph(self, timeout: float = 1.0) -> list:
        """The entities of this domain whose liveliness tokens are alive (this context's included)."""
        replies = self.session.liveliness().get(f"{names.ADMIN_SPACE}/{self.domain_id}/**", timeout=timeout)
        found = {str(r.ok.key_expr) for r in replies if r.ok is not None}
        return [e for e in (names.parse_token(key) for key in sorted(found)) if e is not None]

    @property
    def closed(self) -> bool:
        return self._closed

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        for entity in reversed(self._entities):
            entity.close()
        self.session.close()
        if self.router is not None:
            self.router.close()


class Node:
    """A node: its ``NN`` token, and the publishers and subscriptions declared on it."""

    def __init__(self, context: Context, name: str, namespace: str = "/") -> None:
        self.context = context
        self.name = name
        self.namespace = namespace
        self.id = context.next_id()
        self.token_key = names.node_token(context.domain_id, context.zid, self.id, namespace, name)
        self._token = context.session.liveliness().declare_token(self.token_key)
        self._entities: list = []
        context._entities.append(self)

    def publisher(self, topic: str, typename: str, qos: names.QoS = names.DEFAULT_QOS) -> Publisher:
        entity = Publisher(self, topic, typename, qos)
        self._entities.append(entity)
        return entity

    def subscription(self, topic: str, typename: str, callback, qos: names.QoS = names.DEFAULT_QOS) -> Subscription:
        """``callback(message, info)`` on Zenoh's threads for every sample: ``info`` is
        ``{"sequence", "timestamp_ns", "gid"}`` from its attachment (empty without one)."""
        entity = Subscription(self, topic, typename, callback, qos)
        self._entities.append(entity)
        return entity

    def close(self) -> None:
        for entity in reversed(self._entities):
            entity.close()
        self._entities.clear()
        if self._token is not None:
            self._token.undeclare()
            self._token = None


class _Entity:
    kind = ""

    def __init__(self, node: Node, topic: str, typename: str, qos: names.QoS) -> None:
        context = node.context
        self.node = node
        self.topic = names.check_topic(topic)
        self.typename = types.check_type(typename)
        self.type_hash = types.type_hash(typename)
        self.qos = qos
        self.key = names.data_key(context.domain_id, topic, typename, self.type_hash)
        self.id = context.next_id()
        self.token_key = names.entity_token(
            context.domain_id,
            context.zid,
            node.id,
            self.id,
            self.kind,
            node.namespace,
            node.name,
            topic,
            typename,
            self.type_hash,
            qos,
        )
        self.gid = names.gid(self.token_key)
        self._token = context.session.liveliness().declare_token(self.token_key)

    def close(self) -> None:
        if self._token is not None:
            self._token.undeclare()
            self._token = None


class Publisher(_Entity):
    """Puts CDR samples on the topic's key, each with its attachment. Reliable keep-all blocks under
    congestion (as in rmw_zenoh); a transient-local publisher keeps its last ``depth`` samples for late
    subscriptions (a Zenoh advanced publisher with a cache)."""

    kind = names.PUBLISHER

    def __init__(self, node: Node, topic: str, typename: str, qos: names.QoS) -> None:
        super().__init__(node, topic, typename, qos)
        z = node.context._z
        session = node.context.session
        block = qos.reliability == "reliable" and qos.history == "keep_all"
        congestion = z.CongestionControl.BLOCK if block else z.CongestionControl.DROP
        if qos.durability == "transient_local":
            import zenoh.ext

            self._publisher = zenoh.ext.declare_advanced_publisher(
                session,
                self.key,
                congestion_control=congestion,
                cache=zenoh.ext.CacheConfig(qos.depth),
                publisher_detection=True,
            )
        else:
            self._publisher = session.declare_publisher(self.key, congestion_control=congestion)
        self.sequence = 0

    def publish(self, msg) -> None:
        """Publish a message (or plain data for one: see :func:`.types.message`)."""
        if not hasattr(msg, "__msgtype__"):
            msg = types.message(self.typename, msg)
        self.sequence += 1
        self._publisher.put(
            types.serialize(msg, self.typename), attachment=names.attachment(self.sequence, time.time_ns(), self.gid)
        )

    def close(self) -> None:
        if self._publisher is not None:
            self._publisher.undeclare()
            self._publisher = None
        super().close()


class Subscription(_Entity):
    """Deserializes the samples of the topic's key and hands them to a callback."""

    kind = names.SUBSCRIPTION

    def __init__(self, node: Node, topic: str, typename: str, callback, qos: names.QoS) -> None:
        super().__init__(node, topic, typename, qos)
        self.callback = callback
        self._subscriber = node.context.session.declare_subscriber(self.key, self._on_sample)

    def _on_sample(self, sample) -> None:  # a Zenoh thread
        info = {}
        if sample.attachment is not None:
            try:
                sequence, stamp, source = names.parse_attachment(sample.attachment.to_bytes())
                info = {"sequence": sequence, "timestamp_ns": stamp, "gid": source}
            except ValueError:
                pass
        try:
            msg = types.deserialize(sample.payload.to_bytes(), self.typename)
        except Exception:  # not CDR of this type: a foreign publisher's fault
            return
        self.callback(msg, info)

    def close(self) -> None:
        if self._subscriber is not None:
            self._subscriber.undeclare()
            self._subscriber = None
        super().close()
