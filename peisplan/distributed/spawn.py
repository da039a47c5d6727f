"""``--spawn``: the world server and one agent per device as local processes, on loopback endpoints.

Each process listens on a free loopback endpoint of the fabric and connects to the world server's
(over Zenoh, gossip tells the peers of each other, so every pair gets a direct link; multicast
scouting is off). The children run the same peisplan and the same fabric as this process, in
sessions of their own (a Ctrl-C reaches only the configurator, which stops them) and leave by
themselves if it dies. :meth:`Spawner.stop`
ends them all — SIGTERM, then SIGKILL after a grace period — and reaps them, also after an
error or an interrupt. Their stderr goes to log files, quoted when one of them fails to start.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import tempfile
from dataclasses import dataclass

from ..errors import PeisplanError
from ..fabrics.base import DEFAULT_LEASE_MS
from ..lang.reader import max_input_bytes

STOP_GRACE = 3.0     # s between SIGTERM and SIGKILL
ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), os.pardir, os.pardir))   # holds peisplan/


@dataclass
class Child:
    role: str            # "world-server" or "agent"
    device: str | None
    endpoint: str
    process: subprocess.Popen
    log: str

    @property
    def pid(self) -> int:
        return self.process.pid

    def record(self) -> dict:
        return {"role": self.role, "device": self.device, "pid": self.pid, "endpoint": self.endpoint,
                "returncode": self.process.returncode}


class Spawner:
    """The processes of one ``--spawn`` run on the network fabric ``fabric`` (a
    :class:`~peisplan.fabrics.base.FabricSpec`): ``with Spawner(path, devices, fabric=spec) as s: … s.connect …``."""

    def __init__(self, scenario_path: str, devices, *, fabric, lease_ms: int = DEFAULT_LEASE_MS) -> None:
        self.scenario_path = os.path.abspath(scenario_path)
        self.devices = list(devices)
        self.fabric = fabric
        self.lease_ms = lease_ms
        self.children: list[Child] = []
        self.logdir = tempfile.mkdtemp(prefix="peisplan-spawn-")
        self.world_endpoint = fabric.free_endpoint()

    def _env(self) -> dict:
        env = dict(os.environ)
        env["PYTHONPATH"] = ROOT + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
        env.pop("PEISPLAN_DEBUG", None)
        env["PEISPLAN_MAX_INPUT_BYTES"] = str(max_input_bytes())    # the configurator's --max-input-bytes
        return env

    def _start(self, role: str, device: str | None, endpoint: str, *args: str) -> None:
        name = role if device is None else f"{role}-{device}"
        log = os.path.join(self.logdir, name + ".log")
        with open(log, "wb") as handle:
            process = subprocess.Popen(
                [sys.executable, "-m", "peisplan.cli", role, "--scenario", self.scenario_path, "--fabric",
                 self.fabric.name, "--listen", endpoint, "--lease", str(self.lease_ms), "--exit-with-parent", *args],
                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=handle, env=self._env(),
                start_new_session=True)
        self.children.append(Child(role, device, endpoint, process, log))

    def start(self) -> None:
        self._start("world-server", None, self.world_endpoint)
        for device in self.devices:
            self._start("agent", device, self.fabric.free_endpoint(), "--device", device,
                        "--connect", self.world_endpoint)

    @property
    def connect(self) -> tuple:
        """What the configurator connects to."""
        return (self.world_endpoint,)

    def check(self) -> None:
        """A child that has exited already is an error naming it, with the end of its log."""
        for child in self.children:
            if child.process.poll() is not None:
                tail = open(child.log, encoding="utf-8", errors="replace").read().strip().splitlines()[-3:]
                raise PeisplanError(f"the spawned {child.role}{' of ' + child.device if child.device else ''} "
                                    f"exited with status {child.process.returncode}: {' | '.join(tail) or 'no output'}")

    def stop(self) -> list:
        """End every child and reap it; their records (pid, return code)."""
        for child in self.children:
            if child.process.poll() is None:
                child.process.send_signal(signal.SIGTERM)
        for child in self.children:
            try:
                child.process.wait(timeout=STOP_GRACE)
            except subprocess.TimeoutExpired:
                child.process.kill()
                child.process.wait()
        shutil.rmtree(self.logdir, ignore_errors=True)
        return [child.record() for child in self.children]

    def __enter__(self) -> Spawner:
        try:
            self.start()
        except BaseException:
            self.stop()
            raise
        return self

    def __exit__(self, *exc) -> None:
        self.stop()
