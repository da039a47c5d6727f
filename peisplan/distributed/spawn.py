"""``--spawn``: the world server and one agent per device as local processes, on loopback endpoints.

Each process listens on loopback on a port the system gives it when it binds (``tcp/127.0.0.1:0``:
nothing probes for a free port first, so no other process can take it in between) and reports on
its stdout where it listens, one JSON line (``--report-endpoint``). All start at once; the agents
load the scenario and then wait for a line on stdin naming the world server's endpoint, which they
connect to (``--connect-stdin``) — over Zenoh, gossip tells the peers of each other, so every pair
gets a direct link; multicast scouting is off. The children run the
same peisplan and the same fabric as this process, in sessions of their own (a Ctrl-C reaches only
the configurator, which stops them) and leave by themselves if it dies. :meth:`Spawner.stop` ends
them all — SIGTERM, then SIGKILL after a grace period — and reaps them, also after an error or an
interrupt. Their stderr goes to log files, quoted when one of them fails to start.
"""

from __future__ import annotations

import json
import os
import select
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass

from ..errors import PeisplanError
from ..fabrics.base import DEFAULT_LEASE_MS
from ..lang.reader import max_input_bytes

STOP_GRACE = 3.0  # s between SIGTERM and SIGKILL
REPORT_TIMEOUT = 60.0  # s a child may take to report where it listens
ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), os.pardir, os.pardir))  # holds peisplan/


@dataclass
class Child:
    role: str  # "world-server" or "agent"
    device: str | None
    endpoint: str  # where it listens: as asked until it reports the port it got
    process: subprocess.Popen
    log: str

    @property
    def pid(self) -> int:
        return self.process.pid

    @property
    def name(self) -> str:
        return self.role + (f" of {self.device}" if self.device else "")

    def record(self) -> dict:
        return {
            "role": self.role,
            "device": self.device,
            "pid": self.pid,
            "endpoint": self.endpoint,
            "returncode": self.process.returncode,
        }


class Spawner:
    """The processes of one ``--spawn`` run on the network fabric ``fabric`` (a
    :class:`~peisplan.fabrics.base.FabricSpec`): ``with Spawner(path, devices, fabric=spec) as s: … s.connect …``.
    ``listen``: where each child listens (the fabric's loopback endpoint with a system-given port
    unless told); ``config``: the fabric's configuration file (``--zenoh-config``);
    ``allow_external``: the world server applies external changes a run allows."""

    def __init__(
        self,
        scenario_path: str,
        devices,
        *,
        fabric,
        lease_ms: int = DEFAULT_LEASE_MS,
        listen: str | None = None,
        config: str | None = None,
        allow_external: bool = False,
    ) -> None:
        self.scenario_path = os.path.abspath(scenario_path)
        self.devices = list(devices)
        self.fabric = fabric
        self.lease_ms = lease_ms
        self.listen = listen or fabric.free_endpoint()
        self.config = config
        self.allow_external = allow_external
        self.children: list[Child] = []
        self.logdir = tempfile.mkdtemp(prefix="peisplan-spawn-")
        self.world_endpoint: str | None = None

    def _env(self) -> dict:
        env = dict(os.environ)
        env["PYTHONPATH"] = ROOT + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
        env.pop("PEISPLAN_DEBUG", None)
        env["PEISPLAN_MAX_INPUT_BYTES"] = str(max_input_bytes())  # the configurator's --max-input-bytes
        return env

    def _start(self, role: str, device: str | None, *args: str, stdin=subprocess.DEVNULL) -> Child:
        name = role if device is None else f"{role}-{device}"
        log = os.path.join(self.logdir, name + ".log")
        options = ["--zenoh-config", self.config] if self.config else []
        with open(log, "wb") as handle:
            process = subprocess.Popen(
                [
                    sys.executable,
                    "-m",
                    "peisplan.cli",
                    role,
                    "--scenario",
                    self.scenario_path,
                    "--fabric",
                    self.fabric.name,
                    "--listen",
                    self.listen,
                    "--lease",
                    str(self.lease_ms),
                    "--exit-with-parent",
                    "--report-endpoint",
                    *options,
                    *args,
                ],
                stdin=stdin,
                stdout=subprocess.PIPE,
                stderr=handle,
                env=self._env(),
                start_new_session=True,
            )
        child = Child(role, device, self.listen, process, log)
        self.children.append(child)
        return child

    def _reported(self, child: Child, deadline: float) -> str:
        """The endpoint ``child`` reports it listens on (its first line on stdout)."""
        line = b""
        stream = child.process.stdout
        while not line.endswith(b"\n"):
            left = deadline - time.monotonic()
            if left <= 0:
                raise PeisplanError(
                    f"the spawned {child.name} did not tell where it listens within {REPORT_TIMEOUT:g} s"
                )
            ready, _, _ = select.select([stream], [], [], min(left, 0.2))
            if ready:
                chunk = os.read(stream.fileno(), 4096)
                if not chunk:  # it exited before reporting
                    child.process.wait()
                    self.check()
                    raise PeisplanError(f"the spawned {child.name} closed its output without telling where it listens")
                line += chunk
        try:
            endpoints = json.loads(line.decode())["endpoints"]
        except (ValueError, KeyError, TypeError):
            raise PeisplanError(f"the spawned {child.name} reported {line[:200]!r}, not where it listens") from None
        child.endpoint = endpoints[0]
        return child.endpoint

    def start(self) -> None:
        deadline = time.monotonic() + REPORT_TIMEOUT
        world = self._start("world-server", None, *(["--allow-external"] if self.allow_external else []))
        agents = [
            self._start("agent", device, "--device", device, "--connect-stdin", stdin=subprocess.PIPE)
            for device in self.devices
        ]
        self.world_endpoint = self._reported(world, deadline)
        line = (json.dumps({"connect": [self.world_endpoint]}) + "\n").encode()
        for child in agents:
            try:
                child.process.stdin.write(line)
                child.process.stdin.close()
            except OSError:  # it exited already: _reported says how
                pass
        for child in agents:
            self._reported(child, deadline)

    @property
    def connect(self) -> tuple:
        """What the configurator connects to."""
        return (self.world_endpoint,)

    def check(self) -> None:
        """A child that has exited already is an error naming it, with the end of its log."""
        for child in self.children:
            if child.process.poll() is not None:
                tail = open(child.log, encoding="utf-8", errors="replace").read().strip().splitlines()[-3:]
                raise PeisplanError(
                    f"the spawned {child.name} exited with status {child.process.returncode}: "
                    f"{' | '.join(tail) or 'no output'}"
                )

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
            for stream in (child.process.stdin, child.process.stdout):
                if stream is not None:
                    stream.close()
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
