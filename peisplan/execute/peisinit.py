"""PEIS-init (Section 7.2.1): each device announces its functionality instances on the fabric.

Per instance a liveliness token at ``peis/<device>/<type>/<id>`` and, per device, a queryable that
answers ``peis/<device>/<type>/<id>/info`` with the instance's type, id, cost, whether it is
active, and its resource units. The configurator's state acquisition queries them: a device that
is switched off (Experiment 4) or removed simply stops answering.
"""

from __future__ import annotations

from ..fabrics import keys


def _num(value: float) -> str:
    return str(int(value)) if float(value).is_integer() else repr(float(value))


class PeisInit:
    """The PEIS-init of every robot and device in the world (or of ``devices`` only: a device agent
    announces its own)."""

    def __init__(self, world, fabric, devices=None) -> None:
        self.world = world
        self.fabric = fabric
        self._handles: dict[str, list] = {}
        if devices is None:
            devices = world.robots() + sorted(world.spec["devices"])
        for device in devices:
            self.announce(device)

    def _records(self, device: str) -> list:
        carrier = self.world.carrier(device)
        out = []
        for fid, f in carrier["functionalities"].items():
            out.append(
                (
                    keys.info_key(device, f["type"], fid),
                    {
                        "device": device,
                        "type": f["type"],
                        "id": fid,
                        "cost": f["cost"],
                        "active": f["active"],
                        "units": f["units"],
                        "free": f["free"],
                    },
                )
            )
        return out

    def announce(self, device: str) -> None:
        records = self._records(device)
        handles = [self.fabric.declare_token(key.rsplit("/", 1)[0]) for key, _ in records]
        handles.append(self.fabric.declare_queryable(f"peis/{device}/**", lambda _expr: list(records)))
        self._handles[device] = handles

    def withdraw(self, device: str) -> None:
        """The device left the ecology: its tokens and its queryable go."""
        for handle in self._handles.pop(device, ()):
            self.fabric.undeclare(handle)


def functionality_facts(fabric) -> list:
    """``funct``, ``cost`` and ``re`` facts of every instance whose device answers and is alive."""
    alive = set(fabric.present("peis/*/*/*"))
    facts = []
    for key, info in fabric.query("peis/*/*/*/info"):
        if key.rsplit("/", 1)[0] not in alive:
            continue
        device, ftype, fid = info["device"], info["type"], info["id"]
        facts.append(f"(funct {device} {ftype} {fid})")
        if info["cost"] is not None:
            facts.append(f"(cost {device} {fid} {_num(info['cost'])} {'on' if info['active'] else 'off'})")
        if (info["free"], info["units"]) != (1, 1):
            facts.append(f"(re {ftype} {device} {fid} {info['free']} {info['units']})")
    return facts
