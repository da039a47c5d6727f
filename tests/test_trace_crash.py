"""Crash safety: SIGKILL leaves a readable, recoverable prefix; SIGTERM and SIGINT close the file."""

from __future__ import annotations

import functools
import os
import signal
import struct
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader

from peisplan.trace import TraceError, TraceWriter, iter_messages, read_trace, recover
from peisplan.trace.mcapio import measure
from peisplan.trace.synthetic import write_synthetic_trace

REPO = Path(__file__).resolve().parents[1]

# The child writes poses and events in a loop; after READY_AT iterations it flushes and says so,
# then keeps writing (or, for the signal tests, keeps writing slowly) until it is stopped.
CHILD = """
import itertools, sys, time
from peisplan.trace import TraceWriter
path, ready_at, pause = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
w = TraceWriter(path, scenario="child", metadata={"pid": 0}, chunk_size=1024)
try:
    for i in itertools.count():
        t = i * 0.01
        w.pose(t, "pippi", (i * 0.001, 0.0, 0.0))
        w.event(t, "scenario_event", label=f"tick {i}")
        if i == ready_at:
            w.flush()
            print("ready", flush=True)
        if i >= ready_at and pause:
            time.sleep(pause)
except KeyboardInterrupt:
    print("interrupted", w.closed, flush=True)
    sys.exit(130)
"""


def _start_child(path: Path, ready_at: int, pause: float) -> subprocess.Popen[str]:
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(path), str(ready_at), str(pause)],
        cwd=REPO,
        env={**os.environ, "PYTHONPATH": str(REPO)},
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert child.stdout.readline().strip() == "ready", child.stderr.read()
    return child


def _assert_seekable_and_complete(path: Path) -> int:
    with open(path, "rb") as f:
        summary = make_reader(f, validate_crcs=True).get_summary()
    assert summary is not None and measure(path).complete
    return summary.statistics.message_count


def test_sigkill_mid_write_then_recover(tmp_path: Path) -> None:
    killed, recovered = tmp_path / "killed.mcap", tmp_path / "recovered.mcap"
    child = _start_child(killed, ready_at=400, pause=0.0)
    os.kill(child.pid, signal.SIGKILL)
    child.communicate(timeout=5)
    assert child.returncode == -signal.SIGKILL

    assert not measure(killed).complete
    truncated = read_trace(killed)
    assert not truncated.complete and truncated.scenario == "child"
    assert len(truncated.poses) >= 401 and len(truncated.events) >= 401, "flushed part survives"

    report = recover(killed, recovered)
    assert not report.was_complete and report.channels == 6
    assert report.messages == truncated.message_count
    assert _assert_seekable_and_complete(recovered) == report.messages
    again = read_trace(recovered)
    assert again.complete and again.events == truncated.events and again.poses == truncated.poses
    assert report.last_time == pytest.approx(truncated.end)


@pytest.mark.parametrize("signum, returncode", [(signal.SIGTERM, 128 + signal.SIGTERM), (signal.SIGINT, 130)])
def test_signal_closes_the_file_properly(tmp_path: Path, signum: int, returncode: int) -> None:
    path = tmp_path / "signalled.mcap"
    child = _start_child(path, ready_at=50, pause=0.01)
    os.kill(child.pid, signum)
    out, err = child.communicate(timeout=5)
    assert child.returncode == returncode, err
    if signum == signal.SIGINT:
        assert out.strip() == "interrupted True", "KeyboardInterrupt raised after closing"
    count = _assert_seekable_and_complete(path)
    trace = read_trace(path)
    assert trace.complete and count == trace.message_count >= 102


def test_in_process_sigint_closes_and_restores_handlers(tmp_path: Path) -> None:
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    path = tmp_path / "interrupted.mcap"
    w = TraceWriter(path, scenario="interrupted")
    assert signal.getsignal(signal.SIGINT) != before[0]
    with pytest.raises(KeyboardInterrupt):
        w.event(0.0, "plan")
        signal.raise_signal(signal.SIGINT)
    assert w.closed
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before
    assert read_trace(path).complete and len(read_trace(path).events) == 1


def test_handlers_restored_after_normal_close(tmp_path: Path) -> None:
    before = signal.getsignal(signal.SIGTERM)
    with TraceWriter(tmp_path / "n.mcap", scenario="n"):
        assert signal.getsignal(signal.SIGTERM) != before
    assert signal.getsignal(signal.SIGTERM) == before


def test_writer_without_signal_handling_leaves_handlers_alone(tmp_path: Path) -> None:
    before = signal.getsignal(signal.SIGTERM)
    with TraceWriter(tmp_path / "q.mcap", scenario="q", handle_signals=False):
        assert signal.getsignal(signal.SIGTERM) == before


@functools.lru_cache(maxsize=1)
def _reference() -> tuple[bytes, int, list]:
    """A complete trace (tiny chunks, so cuts land everywhere), where its header record ends,
    and its messages."""
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "ref.mcap")
        write_synthetic_trace(path, chunk_size=512)
        data = Path(path).read_bytes()
        messages = [(m.topic, m.log_time, m.data) for m in iter_messages(path)]
    header_end = 8 + 9 + struct.unpack_from("<Q", data, 9)[0]
    return data, header_end, messages


@settings(max_examples=60, deadline=None)
@given(fraction=st.floats(min_value=0.0, max_value=1.0))
def test_any_truncation_reads_a_prefix_of_the_messages(fraction: float) -> None:
    data, header_end, full = _reference()
    cut = int(len(data) * fraction)
    with tempfile.TemporaryDirectory() as d:
        path, fixed = os.path.join(d, "cut.mcap"), os.path.join(d, "fixed.mcap")
        with open(path, "wb") as f:
            f.write(data[:cut])
        if cut < 8:
            with pytest.raises(TraceError):
                list(iter_messages(path))
            return
        got = [(m.topic, m.log_time, m.data) for m in iter_messages(path)]
        assert got == full[: len(got)]
        assert measure(path).complete == (cut == len(data))
        if cut < header_end:
            with pytest.raises(TraceError, match="nothing to recover"):
                recover(path, fixed)
            return
        report = recover(path, fixed)
        assert report.messages == len(got)
        assert [(m.topic, m.log_time, m.data) for m in iter_messages(fixed)] == got


def test_recover_refuses_to_overwrite_its_source(tmp_path: Path) -> None:
    path = tmp_path / "src.mcap"
    write_synthetic_trace(str(path))
    with pytest.raises(TraceError, match="new file"):
        recover(path, path)
