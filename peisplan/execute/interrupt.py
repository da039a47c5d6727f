"""SIGINT and SIGTERM during ``peisplan execute``: one handler, installed by :func:`~peisplan.execute.run.execute`
for the whole run, on every fabric.

The first signal raises :class:`peisplan.errors.Interrupted` in the main thread — after the record
the trace writer may be in the middle of (:meth:`~peisplan.trace.TraceWriter.when_idle`), so no
record is cut in half — and the run unwinds as it does from any error: the session stops the
deployment (and records that), the trace is closed once, complete, and the command exits with
128 + the signal number (130 for SIGINT, 143 for SIGTERM). Signals that arrive while it unwinds are
ignored, so the cleanup is not interrupted in its turn; SIGKILL still stops everything, and the
trace is then recoverable (``peisplan trace recover``).
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager

from ..errors import Interrupted

SIGNALS = (signal.SIGINT, signal.SIGTERM)


@contextmanager
def interrupts(writer=None) -> Iterator[None]:
    """Turn SIGINT and SIGTERM into :class:`Interrupted` inside the ``with`` (main thread only; a
    signal the process ignores stays ignored)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    received: list[int] = []

    def stop(signum: int) -> None:
        raise Interrupted(signum)

    def handler(signum, _frame) -> None:
        if received:
            return  # already unwinding: let the cleanup finish
        received.append(signum)
        if writer is not None:
            writer.when_idle(lambda: stop(signum))
        else:
            stop(signum)

    previous = {}
    for signum in SIGNALS:
        if signal.getsignal(signum) is not signal.SIG_IGN:
            previous[signum] = signal.signal(signum, handler)
    try:
        yield
    finally:
        for signum, old in previous.items():
            signal.signal(signum, old if old is not None else signal.SIG_DFL)
