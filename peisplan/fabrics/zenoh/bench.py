"""``peisplan bench fabric``: what the Zenoh fabric costs on loopback.

* **detection**: a peer process holding a liveliness token is killed with SIGKILL; the time until
  the token's disappearance is dispatched here (what ``kill-agent`` and a crashed agent cost the
  configurator). Once also for a frozen peer (SIGSTOP), which only the link lease reveals.
* **round trip**: a call (one JSON request, one JSON reply) to a server in another process — the
  unit of the lock-step protocol.
* **throughput**: 64-byte messages published to a subscriber in another process, through
  :meth:`ZenohFabric.publish` (JSON, sequence numbers, replay history) and through a bare Zenoh
  publisher, BLOCK congestion control both.

The peer is this module run as ``python -m peisplan.fabrics.zenoh.bench --serve ENDPOINT``; it listens
on a port the system gives it and says which on its first line (``ready ENDPOINT``).
"""

from __future__ import annotations

import argparse
import os
import signal
import statistics
import subprocess
import sys
import threading
import time

from ..base import NoReply
from .config import DEFAULT_LEASE_MS, DEFAULT_LISTEN, require_zenoh
from .fabric import ZenohFabric, encode

TOKEN = "bench/holder"
PAYLOAD = "x" * 62  # 64 bytes as JSON text


def _peer(lease_ms: int = DEFAULT_LEASE_MS):
    env = dict(os.environ)
    root = os.path.abspath(os.path.join(os.path.dirname(__file__), os.pardir, os.pardir, os.pardir))
    env["PYTHONPATH"] = root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    child = subprocess.Popen(
        [sys.executable, "-m", "peisplan.fabrics.zenoh.bench", "--serve", DEFAULT_LISTEN, "--lease", str(lease_ms)],
        stdout=subprocess.PIPE,
        stdin=subprocess.DEVNULL,
        env=env,
    )
    ready = child.stdout.readline().split()  # "ready ENDPOINT"
    if len(ready) != 2:
        _stop(child)
        raise RuntimeError(f"the benchmark's peer process exited with status {child.returncode} before it was ready")
    return child, ready[1].decode()


def _stop(child) -> None:
    if child.poll() is None:
        child.kill()
    child.wait()
    child.stdout.close()


def _connected(fabric, timeout: float = 10.0) -> None:
    deadline = time.monotonic() + timeout
    while True:
        try:
            fabric.call("bench/echo", 0, timeout=1.0)
            return
        except NoReply:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.02)


def _detection(sig: int, lease_ms: int) -> float:
    child, endpoint = _peer(lease_ms)
    fabric = None
    try:
        fabric = ZenohFabric(connect=[endpoint], lease_ms=lease_ms)
        _connected(fabric)
        fabric.watch_presence(TOKEN, lambda k, a: None)
        fabric.until(lambda: fabric.mirror(TOKEN), 10.0)
        started = time.perf_counter()
        os.kill(child.pid, sig)
        if not fabric.until(lambda: not fabric.mirror(TOKEN), 10.0 + lease_ms / 1000):
            raise RuntimeError("the token did not disappear")
        return time.perf_counter() - started
    finally:
        if sig == signal.SIGSTOP:
            os.kill(child.pid, signal.SIGCONT)
        _stop(child)
        if fabric is not None:
            fabric.close()


def _summary(values: list, scale: float, digits: int = 1) -> dict:
    ordered = sorted(values)
    return {
        "median": round(statistics.median(ordered) * scale, digits),
        "min": round(ordered[0] * scale, digits),
        "max": round(ordered[-1] * scale, digits),
        "n": len(ordered),
    }


def bench_fabric(
    repeat: int = 5, *, calls: int = 2000, messages: int = 20000, lease_ms: int = DEFAULT_LEASE_MS, progress=None
) -> dict:
    """JSON-ready measurements (milliseconds, microseconds, messages per second); ``progress(done,
    total, step)`` is told before each step. Without the Zenoh extra: the InputError naming it, before
    any process starts."""
    require_zenoh("peisplan bench fabric")
    tell = progress or (lambda done, total, item: None)
    total = repeat + 2 + 2 * repeat
    killed = []
    for i in range(repeat):
        tell(i, total, f"detection, SIGKILL {i + 1}/{repeat}")
        killed.append(_detection(signal.SIGKILL, lease_ms))
    tell(repeat, total, "detection, SIGSTOP")
    frozen = _detection(signal.SIGSTOP, lease_ms)
    tell(repeat + 1, total, f"round trip, {calls} calls")
    child, endpoint = _peer(lease_ms)
    fabric = None
    try:
        fabric = ZenohFabric(connect=[endpoint], lease_ms=lease_ms)
        _connected(fabric)
        times = []
        for _ in range(calls):
            started = time.perf_counter()
            fabric.call("bench/echo", PAYLOAD)
            times.append(time.perf_counter() - started)
        rates = {"fabric": [], "zenoh": []}
        raw = fabric.session.declare_publisher("bench/data/raw", congestion_control=fabric._z.CongestionControl.BLOCK)
        for i in range(repeat):
            for kind in rates:
                tell(repeat + 2 + 2 * i + (kind == "zenoh"), total, f"throughput, {kind} {i + 1}/{repeat}")
                fabric.call("bench/reset")
                started = time.perf_counter()
                for _i in range(messages):
                    if kind == "fabric":
                        fabric.publish("bench/data/fabric", PAYLOAD)
                    else:
                        raw.put(encode(PAYLOAD))
                while fabric.call("bench/count") < messages:
                    time.sleep(0.001)
                rates[kind].append(messages / (time.perf_counter() - started))
        raw.undeclare()
    finally:
        _stop(child)
        if fabric is not None:
            fabric.close()
    tell(total, total, None)
    return {
        "benchmark": "fabric",
        "repeat": repeat,
        "lease_ms": lease_ms,
        "detection_ms": {"sigkill": _summary(killed, 1e3), "sigstop_once": round(frozen * 1e3, 1)},
        "round_trip_us": {
            **_summary(times, 1e6, 0),
            "p99": round(sorted(times)[int(0.99 * len(times))] * 1e6),
            "payload_bytes": len(PAYLOAD) + 2,
        },
        "throughput_msgs_per_s": {
            kind: {"median": round(statistics.median(r)), "max": round(max(r))} for kind, r in rates.items()
        },
        "messages": messages,
    }


def _serve(endpoint: str, lease_ms: int) -> None:
    """The bench's peer: a token, an echo server, and a counter of what arrives on bench/data/**."""
    fabric = ZenohFabric(listen=endpoint, lease_ms=lease_ms)
    count = [0]
    lock = threading.Lock()

    def arrived(_sample):
        with lock:
            count[0] += 1

    def reset(_request):
        with lock:
            count[0] = 0

    counter = fabric.session.declare_subscriber("bench/data/**", arrived)
    fabric.declare_token(TOKEN)
    fabric.serve("bench/echo", lambda request: request)
    fabric.serve("bench/count", lambda _request: count[0])
    fabric.serve("bench/reset", reset)
    print("ready", fabric.endpoints()[0], flush=True)
    try:
        while True:
            fabric.dispatch(0.2)
    except KeyboardInterrupt:
        pass
    finally:
        counter.undeclare()
        fabric.close()


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description="The peer process of peisplan's fabric benchmark.")
    parser.add_argument("--serve", required=True, metavar="ENDPOINT")
    parser.add_argument("--lease", type=int, default=DEFAULT_LEASE_MS)
    args = parser.parse_args()
    _serve(args.serve, args.lease)
