"""Zenoh session configuration: peer mode, explicit endpoints, no multicast scouting, a short lease.

Zenoh's defaults listen on ``tcp/[::]:0`` (every interface) and scout by UDP multicast; peisplan
listens where it is told (``tcp/127.0.0.1:0`` unless given) and finds peers only through the
endpoints it connects to (and the peers those tell it about: gossip over the links it has). The
link lease bounds how long a frozen peer looks alive; a killed one is noticed when its TCP
connection closes, at once.

A session that listens on port 0 gets its port from the system when it binds — nothing probes for a
free port first, so nothing can take it in between — and reads it back from its own admin space
(:func:`listening`), which is turned on for that alone (read-only). ``--zenoh-config FILE`` (a JSON5
Zenoh configuration: TLS certificates, access control, a namespace…) is the base of the session's
configuration; peisplan's own settings above are put over it (``docs/zenoh.md``, *Trust model*).
"""

from __future__ import annotations

import json
import os
import re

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
        raise ValueError(
            f"invalid port {quote(repr(m.group(3)))} in the Zenoh endpoint {quote(endpoint)} (a number from 0 to 65535)"
        )
    return endpoint


def any_port(endpoint: str) -> bool:
    """Does the endpoint leave the port to the system (``…:0``)?"""
    return endpoint.split("#", 1)[0].endswith(":0")


def _base_config(zenoh, path: str | None):
    if path is None:
        return zenoh.Config()
    if not os.path.isfile(path):
        raise ValueError(f"{path}: no such Zenoh configuration file")
    try:
        return zenoh.Config.from_file(path)
    except Exception as exc:  # zenoh.ZError: the file's syntax or an unknown key
        message = " ".join(str(exc).split())
        raise ValueError(f"{path}: not a Zenoh configuration: {message[:300]}") from None


def session_config(
    zenoh, *, listen: str | None = None, connect=(), lease_ms: int = DEFAULT_LEASE_MS, config: str | None = None
):
    """The :class:`zenoh.Config` of a peisplan peer (over the Zenoh configuration file ``config``)."""
    listen = check_endpoint(listen or DEFAULT_LISTEN)
    base = _base_config(zenoh, config)
    base.insert_json5("mode", '"peer"')
    base.insert_json5("listen/endpoints", json.dumps([listen]))
    base.insert_json5("connect/endpoints", json.dumps([check_endpoint(e) for e in connect]))
    base.insert_json5("scouting/multicast/enabled", "false")
    base.insert_json5("transport/link/tx/lease", str(int(lease_ms)))
    if any_port(listen):  # to read back the port the system gave (listening())
        base.insert_json5("adminspace/enabled", "true")
        base.insert_json5("adminspace/permissions", '{"read": true, "write": false}')
    return base


def check_config(path: str) -> str:
    """A Zenoh configuration file ``--zenoh-config`` may name (a ValueError says what is wrong)."""
    session_config(require_zenoh("--zenoh-config"), config=path)
    return path


def listening(session, *, timeout: float = 5.0) -> list:
    """The endpoints ``session`` listens on, with the ports the system gave, from its admin space
    (empty if it is off, or hidden by a ``namespace`` of the configuration file)."""
    key = f"@/{session.zid()}/peer"
    for reply in session.get(key, timeout=timeout):
        if reply.ok is not None and str(reply.ok.key_expr) == key:
            return list(json.loads(reply.ok.payload.to_bytes())["locators"])
    return []


def free_endpoint() -> str:
    """Where a ``--spawn`` process listens: loopback, on the port the system gives when it binds
    (the process reports the one it got)."""
    return DEFAULT_LISTEN
