"""Fabric keys: their syntax, how key expressions match them, and the keys of the PEIS layer.

Keys are ``/``-separated chunks without ``* $ ? #`` or white space; expressions use ``*`` (one
chunk) and ``**`` (any number of chunks), as Zenoh does. A functionality instance lives at
``peis/<device>/<type>/<id>``: its outputs, inputs, status and PEIS-init record are below it.
"""

from __future__ import annotations

import re

from ..lang.terms import term_str

_RESERVED = re.compile(r"[*$?#\s]")


# --------------------------------------------------------------------------- syntax and matching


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


def expressions_overlap(a: str, b: str) -> bool:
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


# --------------------------------------------------------------------------- the PEIS layer's keys


def port_slug(port) -> str:
    """A port ``(desc, dom)`` as one key chunk: ``pose,world,pippi:planar-pose-a``."""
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


def device_of(key: str) -> str:
    """The device an instance key belongs to: ``peis/<device>/…``."""
    parts = key.split("/")
    if len(parts) < 2 or parts[0] != "peis":
        raise ValueError(f"not an instance key: {key!r}")
    return parts[1]
