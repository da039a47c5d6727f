"""Zenoh session configuration: peer mode, explicit endpoints, no multicast scouting, a short lease.

Zenoh's defaults listen on ``tcp/[::]:0`` (every interface) and scout by UDP multicast; peisplan
listens where it is told (``tcp/127.0.0.1:0`` unless given) and finds peers only through the
endpoints it connects to (and the peers those tell it about: gossip over the links it has). The
link lease bounds how long a frozen peer looks alive; a killed one is noticed when its TCP
connection closes, at once.
"""

from __future__ import annotations

import json
import re
import socket

from ...errors import quote
from ..base import DEFAULT_LEASE_MS, require_module

EXTRA = "pip install 'peisplan[zenoh]'"
DEFAULT_LISTEN = "tcp/127.0.0.1:0"
_ENDPOINT = re.compile(r"(tcp|udp|tls|quic|ws|unixsock-stream)/\S+\Z")


def require_zenoh(what: str = "--fabric zenoh"):
    """The ``zenoh`` module, or an InputError (exit status 2) naming the extra to install."""
    return require_module("zenoh", EXTRA, what)


_PORTED = re.compile(r"(tcp|udp|tls|quic|ws)/(.+):([^:\]]*)\Z")


def check_endpoint(endpoint: str) -> str:
    """A Zenoh endpoint such as ``tcp/127.0.0.1:7447`` (a ValueError names a bad one: the syntax, or a
    port that is not a number from 0 to 65535)."""
    if not _ENDPOINT.match(endpoint):
        raise ValueError(f"not a Zenoh endpoint: {quote(repr(endpoint))} (e.g. tcp/127.0.0.1:7447)")
    m = _PORTED.match(endpoint.split("#", 1)[0])
    if m is None and not endpoint.startswith("unixsock-stream/"):
        raise ValueError(f"not a Zenoh endpoint: {quote(repr(endpoint))} needs HOST:PORT (e.g. tcp/127.0.0.1:7447)")
    if m is not None and not (m.group(3).isdigit() and int(m.group(3)) <= 65535):
        raise ValueError(f"invalid port {quote(repr(m.group(3)))} in the Zenoh endpoint {quote(endpoint)} "
                         "(a number from 0 to 65535)")
    return endpoint


def session_config(zenoh, *, listen: str | None = None, connect=(), lease_ms: int = DEFAULT_LEASE_MS):
    """The :class:`zenoh.Config` of a peisplan peer."""
    config = zenoh.Config()
    config.insert_json5("mode", '"peer"')
    config.insert_json5("listen/endpoints", json.dumps([check_endpoint(listen or DEFAULT_LISTEN)]))
    config.insert_json5("connect/endpoints", json.dumps([check_endpoint(e) for e in connect]))
    config.insert_json5("scouting/multicast/enabled", "false")
    config.insert_json5("transport/link/tx/lease", str(int(lease_ms)))
    return config


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on right now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def loopback(port: int) -> str:
    return f"tcp/127.0.0.1:{port}"


def free_endpoint() -> str:
    """An endpoint on loopback that nothing listens on right now (for ``--spawn``)."""
    return loopback(free_port())
