"""The ``[world]`` table of a symbolic world, validated into its spec, and the parameters of an instance.

```toml
[world]
kind = "symbolic"
name = "warehouse"                      # label for traces (default: the scenario's name)

[world.functionalities.drive]           # per functionality type of the domain
rate = 5                                # samples per second on each output (10)
duration = 4                            # seconds until a terminating instance is done
fail_rate = 0.01                        # failures per second, exponentially distributed (0)

[world.instances.ceiling.c2]            # per instance: DEVICE.ID of a (funct DEVICE TYPE ID) fact
fail_rate = 0.3                         # overrides its type's fail_rate
duration = 2                            # and its duration
```

The spec is JSON data computed from the scenario alone, so that the configurator, the world server
and every device agent of a distributed run compute the same one: the initial facts of the state
files (without the ``funct``, ``cost`` and ``re`` facts of instances, which the devices announce),
the order of the state's facts, the robots and devices with their instances, every type's
parameters with the defaults explicit, and the parameters given per instance.
"""

from __future__ import annotations

import math

from ...lang.terms import term_str
from ..base import WorldConfigError

TOP_KEYS = ("name", "functionalities", "instances")
PARAMETERS = {"rate": 10.0, "duration": None, "fail_rate": 0.0}
INSTANCE_PARAMETERS = ("duration", "fail_rate")  # the rate is the type's: its implementation class has it
DEFAULT_DURATION = 1.0  # s: a terminating instance whose type, functionality and action give none
ANNOUNCED = ("funct", "cost", "re")  # instance facts: the devices' PEIS-init announces them


def load_symbolic_spec(table: dict, scenario) -> dict:
    """The spec of a symbolic ``[world]`` table (``kind`` removed) for ``scenario``."""
    for key in table:
        if key not in TOP_KEYS:
            raise WorldConfigError(
                f"unknown key {key!r} of a symbolic world (known: kind, {', '.join(TOP_KEYS)})", f"world.{key}"
            )
    name = table.get("name", scenario.name)
    if not isinstance(name, str) or not name:
        raise WorldConfigError("must be a non-empty string", "world.name")
    robots, devices, world_facts = _carriers(scenario.state)
    return {
        "kind": "symbolic",
        "name": name,
        "facts": world_facts,
        "order": [variable_of(str(f)) for f in scenario.state.facts],
        "robots": robots,
        "devices": devices,
        "functionalities": _functionalities(table.get("functionalities", {}), scenario.domain),
        "instances": _instances(table.get("instances", {}), {**devices, **robots}),
    }


def _instances(table, carriers: dict) -> dict:
    """``[world.instances.DEVICE.ID]``: parameters of single instances, by device and id."""
    path = "world.instances"
    if not isinstance(table, dict):
        raise WorldConfigError("must be a table of instances: [world.instances.DEVICE.ID]", path)
    out: dict = {}
    for device, ids in sorted(table.items()):
        if device not in carriers:
            first = f".{next(iter(ids))}" if isinstance(ids, dict) and ids else ""  # its first [header] line
            raise WorldConfigError(
                f"the state has no device named {device!r} (devices: {', '.join(sorted(carriers)) or 'none'})",
                f"{path}.{device}{first}",
            )
        if not isinstance(ids, dict):
            raise WorldConfigError("must be a table of instance ids: [world.instances.DEVICE.ID]", f"{path}.{device}")
        known = carriers[device]["functionalities"]
        for fid, params in sorted(ids.items()):
            where = f"{path}.{device}.{fid}"
            if fid not in known:
                raise WorldConfigError(
                    f"{device} has no functionality instance {fid!r} (its instances: {', '.join(known) or 'none'})",
                    where,
                )
            if not isinstance(params, dict):
                raise WorldConfigError(f"must be a table with {', '.join(INSTANCE_PARAMETERS)}", where)
            for key, value in params.items():
                if key not in INSTANCE_PARAMETERS:
                    hint = " (the rate is per type: [world.functionalities.TYPE] rate)" if key == "rate" else ""
                    raise WorldConfigError(
                        f"unknown key {key!r} (known: {', '.join(INSTANCE_PARAMETERS)}){hint}", f"{where}.{key}"
                    )
                _number(key, value, f"{where}.{key}")
            out.setdefault(device, {})[fid] = {key: float(value) for key, value in sorted(params.items())}
    return out


def _functionalities(table, domain) -> dict:
    path = "world.functionalities"
    if not isinstance(table, dict):
        raise WorldConfigError("must be a table of functionality types: [world.functionalities.TYPE]", path)
    for ftype, params in table.items():
        if ftype not in domain.functionalities:
            known = ", ".join(sorted(domain.functionalities)) or "none"
            raise WorldConfigError(
                f"the domain has no functionality type {ftype!r} (its types: {known})", f"{path}.{ftype}"
            )
        if not isinstance(params, dict):
            raise WorldConfigError("must be a table with rate, duration, fail_rate", f"{path}.{ftype}")
        for key, value in params.items():
            where = f"{path}.{ftype}.{key}"
            if key not in PARAMETERS:
                raise WorldConfigError(f"unknown key {key!r} (known: {', '.join(PARAMETERS)})", where)
            _number(key, value, where)
    out = {}
    for ftype, op in sorted(domain.functionalities.items()):
        given = table.get(ftype, {})
        out[ftype] = {key: float(given[key]) if key in given else default for key, default in PARAMETERS.items()}
        if out[ftype]["duration"] is None and op.duration is not None:
            out[ftype]["duration"] = float(op.duration)  # the functionality's own :duration
    return out


def _number(key: str, value, where: str) -> None:
    what = {"rate": "samples per second", "duration": "seconds", "fail_rate": "failures per second"}[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise WorldConfigError(f"must be a number of {what}, got {value!r}", where)
    if not math.isfinite(value):
        raise WorldConfigError(f"must be a finite number of {what}, got {value}", where)
    if key == "rate" and not value > 0:
        raise WorldConfigError(f"must be a positive number of {what}, got {value:g}", where)
    if value < 0:
        raise WorldConfigError(f"must not be negative, got {value:g}", where)


def _carriers(state) -> tuple:
    """The robots and devices of the state with the instances they announce, and the other facts."""
    robots = {term_str(f.key[1]): {"functionalities": {}} for f in state.facts if f.key[0] == "robot"}
    devices: dict = {}
    for f in state.facts:
        if f.key[0] == "funct":
            device, ftype, fid = (term_str(a) for a in f.key[1:])
            carrier = robots.get(device) or devices.setdefault(device, {"functionalities": {}})
            carrier["functionalities"][fid] = {"type": ftype, "cost": None, "active": True, "units": 1, "free": 1}
    for f in state.facts:
        if f.key[0] == "peis" and term_str(f.key[1]) not in robots:
            devices.setdefault(term_str(f.key[1]), {"functionalities": {}})
    instances = {
        (d, fid): info
        for carriers in (robots, devices)
        for d, c in carriers.items()
        for fid, info in c["functionalities"].items()
    }
    facts = []
    for f in state.facts:
        key = f.key
        if key[0] == "funct":
            continue
        if key[0] == "cost":
            info = instances.get((term_str(key[1]), term_str(key[2])))
            if info is not None:
                info["cost"] = key[3]
                info["active"] = len(key) < 5 or key[4] != "off"
                continue
        if key[0] == "re" and len(key) == 6:
            info = instances.get((term_str(key[2]), term_str(key[3])))
            if info is not None and info["type"] == term_str(key[1]):
                info["free"], info["units"] = key[4], key[5]
                continue
        facts.append(str(f))
    return dict(sorted(robots.items())), dict(sorted(devices.items())), facts


def variable_of(fact: str) -> str:
    """The state variable a fact text sets, as text: ``(in rover = dock)`` -> ``(in rover)``; an
    instance's ``cost`` and ``re`` facts without the numbers (PEIS-init writes them its own way)."""
    if fact.startswith("(cost "):
        return " ".join(fact.split(" ")[:3])
    if fact.startswith("(re "):
        return " ".join(fact[:-1].split(" ")[:-2])
    head, sep, _ = fact.partition(" = ")
    return head + ")" if sep else fact


def parameters(spec: dict, device: str, ftype: str, fid: str) -> dict:
    """``rate``, ``duration`` and ``fail_rate`` of one instance: its type's, with what
    ``[world.instances.DEVICE.ID]`` gives for this instance instead."""
    out = dict(spec["functionalities"].get(ftype, PARAMETERS))
    out.update(spec.get("instances", {}).get(device, {}).get(fid, {}))
    return out
