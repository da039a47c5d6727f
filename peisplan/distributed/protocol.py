"""What the configurator, the world server and the device agents say to each other over the fabric.

Besides the instance keys of :mod:`peisplan.fabrics.keys` (``peis/<device>/<type>/<id>/…``,
liveliness ``peis/<device>/<type>/<id>``), there are:

* ``peis/<device>`` — the liveliness token of a device's agent (the PEIS-kernel being up);
* ``kernel/<device>/cmd`` — the agent's commands, one JSON request and one JSON reply each
  (:data:`COMMANDS`);
* ``world/call`` — the world server: ``{"method", "args", "kwargs", "run"}`` for the methods of the
  running world (``LiveWorld.methods`` of its kind; for the pybullet world
  :data:`peisplan.execute.worldclient.METHODS`) and ``sense``, ``facts``, ``step`` (``n`` steps),
  ``info``, ``claim``, ``release``; ``world/clock`` — ``{"tick", "t", "run"}`` published on every step;
* ``run/<run id>/configurator`` — the liveliness token of a run's configurator.

**Runs.** Every distributed run has an id (:func:`new_run_id`, random). The configurator *claims*
the world server and the agents for its run (``claim``, which also resets them to tick 0); from then
on they take requests only with that id under ``"run"`` (:data:`OPEN` excepted) until the run
releases them or its configurator's token is gone. A second configurator's claim is refused. A
world call without the run's id is an *external change*: recorded, and refused unless both the run
and the world server allow external changes (:mod:`peisplan.distributed.worldserver`).

Requests and replies are JSON data (how they travel is the fabric's business). Ground terms travel
as JSON with tuples as lists (:func:`encode_term`).
"""

from __future__ import annotations

import hashlib
import json
import secrets

from ..lang.terms import Str, Var
from ..planning.configuration import Instance

WORLD_CALL = "world/call"
WORLD_CLOCK = "world/clock"
COMMANDS = (
    "hello",
    "claim",
    "release",
    "start",
    "stop",
    "fail",
    "connect",
    "disconnect",
    "run",
    "sync",
    "withdraw",
    "exit",
)
OPEN = ("hello", "info", "claim")  # what an agent or the world server answers without the run's id
RUN_ID_BYTES = 8  # 64 random bits: 16 hex digits, one key chunk


def new_run_id() -> str:
    """A fresh run id (:mod:`secrets`: not guessable, never the same twice in practice)."""
    return secrets.token_hex(RUN_ID_BYTES)


def configurator_token(run: str) -> str:
    """The liveliness token a run's configurator holds while it runs."""
    return f"run/{run}/configurator"


def device_token(device: str) -> str:
    return f"peis/{device}"


def kernel_key(device: str) -> str:
    return f"kernel/{device}/cmd"


def spec_digest(spec: dict) -> str:
    """A fingerprint of a world spec: the world server, the agents and the configurator must agree."""
    return hashlib.sha256(json.dumps(spec, sort_keys=True, default=str).encode()).hexdigest()[:16]


# --------------------------------------------------------------------------- terms and instances


def encode_term(term):
    if isinstance(term, tuple):
        return [encode_term(t) for t in term]
    if isinstance(term, Str):
        return {"str": term.text}
    if isinstance(term, Var):  # bound by a quantifier of a precondition
        return {"var": term.name}
    if isinstance(term, bool) or not isinstance(term, (str, int, float)):
        raise TypeError(f"not a term: {term!r}")
    return term


def decode_term(data):
    if isinstance(data, list):
        return tuple(decode_term(t) for t in data)
    if isinstance(data, dict):
        return Str(data["str"]) if "str" in data else Var(data["var"])
    return data


_TERM_FIELDS = ("name", "inputs", "outputs", "preconditions", "postconditions", "resources")


def encode_instance(instance: Instance) -> dict:
    """A ground functionality instance as JSON data (what a ``start`` command carries)."""
    out = {"label": instance.label, "cost": instance.cost, "terminating": instance.terminating}
    for name in _TERM_FIELDS:
        out[name] = encode_term(getattr(instance, name))
    return out


def decode_instance(data: dict) -> Instance:
    return Instance(
        label=data["label"],
        cost=data["cost"],
        terminating=bool(data["terminating"]),
        **{name: decode_term(data[name]) for name in _TERM_FIELDS},
    )
