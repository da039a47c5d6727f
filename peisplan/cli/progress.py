"""Progress of long commands, on stderr only: a bar on a terminal, plain lines elsewhere.

``peisplan bench`` and ``peisplan verify`` run for minutes; what they print on stdout is their
result (JSON, one line per property), so progress goes to stderr. On a terminal it is tqdm's bar
(maintained, sizes itself to the terminal, shows rate and time left, and clears itself around the
result lines a command prints meanwhile: :meth:`Progress.print`). Anywhere else (a CI log, a file)
a bar's carriage returns would be noise, so it is one plain line when the work starts, at most one
every ``interval`` seconds, and one when it ends::

    peisplan bench table-5.1: 3/8 (exp3-smell-fridge), 21.4 s

``update(done, total, item)`` sets the position absolutely, so a benchmark or the verification
runner only says how far it is. A search cannot say how far it is: :class:`Watch` shows what it
has done so far (the nodes it generated, what it is searching), from a thread of its own, once it
has run ``after`` seconds — ``peisplan plan`` is silent when it answers within two seconds
(``PEISPLAN_PROGRESS_AFTER=S`` sets another threshold; the test suite raises it, so that what a
command prints on stderr does not depend on how loaded the machine is).
"""

from __future__ import annotations

import os
import sys
import threading
import time


class Progress:
    """How far a long command is, on ``stream`` (stderr unless given)."""

    def __init__(
        self, label: str, *, stream=None, interval: float = 5.0, clock=time.monotonic, terminal: bool | None = None
    ) -> None:
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.interval = interval
        self.clock = clock
        self.terminal = (hasattr(self.stream, "isatty") and self.stream.isatty()) if terminal is None else terminal
        self.started = clock()
        self.last_line: float | None = None
        self.done, self.total, self.item = 0, None, None
        self.bar = None

    # -- what the work reports

    def update(self, done: int, total: int | None = None, item: str | None = None) -> None:
        """``done`` of ``total`` units finished; ``item`` is what runs now."""
        self.done, self.item = done, item
        if total is not None:
            self.total = total
        if self.terminal:
            self._draw_bar()
        elif done != self.total and (self.last_line is None or self.clock() - self.last_line >= self.interval):
            self._line()  # the end is close()'s line

    def print(self, text: str, *, err: bool = False) -> None:
        """Print a line of the command's own output (stdout) without tearing the bar."""
        import click

        if self.bar is not None:
            self.bar.clear()
        click.echo(text, err=err)
        if self.bar is not None:
            self.bar.refresh()

    def close(self) -> None:
        """The last line (plain) or the finished bar (terminal)."""
        if self.bar is not None:
            self.bar.close()
            self.bar = None
        elif not self.terminal and self.last_line is not None:
            self._line(final=True)

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- drawing

    def _line(self, final: bool = False) -> None:
        self.last_line = self.clock()
        count = f"{self.done}/{self.total}" if self.total is not None else str(self.done)
        what = "done" if final else (f"({self.item})" if self.item else "")
        self.stream.write(f"{self.label}: {count} {what}".rstrip() + f", {self.last_line - self.started:.1f} s\n")
        self.stream.flush()

    def _draw_bar(self) -> None:
        if self.bar is None:
            from tqdm import tqdm

            self.bar = tqdm(
                total=self.total, desc=self.label, file=self.stream, leave=True, dynamic_ncols=True, mininterval=0.2
            )
        if self.total is not None and self.bar.total != self.total:
            self.bar.total = self.total
        if self.item:
            self.bar.set_postfix_str(self.item, refresh=False)
        if self.done >= self.bar.n:
            self.bar.update(self.done - self.bar.n)  # redraws at most every mininterval
        else:
            self.bar.n = self.done
            self.bar.refresh()


#: seconds a search runs before :class:`Watch` shows it; the environment variable overrides it
DEFAULT_AFTER = 2.0
AFTER_VARIABLE = "PEISPLAN_PROGRESS_AFTER"


class Watch:
    """Progress of work that reports no end: after ``after`` seconds, ``status()`` — a ``(count,
    what)`` pair — shown through a :class:`Progress` every ``interval`` seconds (a terminal's bar a
    few times a second) until the ``with`` block ends::

        peisplan plan: search nodes: 30512 (searching configurations for (boom r)), 2.0 s
    """

    def __init__(
        self,
        label: str,
        status,
        *,
        after: float | None = None,
        interval: float = 5.0,
        stream=None,
        terminal: bool | None = None,
    ) -> None:
        self.status = status
        self.after = after if after is not None else float(os.environ.get(AFTER_VARIABLE) or DEFAULT_AFTER)
        self.progress = Progress(label, stream=stream, interval=interval, terminal=terminal)
        self.every = 0.2 if self.progress.terminal else interval
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._run, name="peisplan-progress", daemon=True)

    def _run(self) -> None:
        if self.stop.wait(self.after):
            return
        while True:
            done, item = self.status()
            self.progress.update(done, None, item)
            if self.stop.wait(self.every):
                return

    def __enter__(self) -> Watch:
        self.thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop.set()
        self.thread.join()
        if self.progress.last_line is not None or self.progress.bar is not None:
            self.progress.done = self.status()[0]  # the last line has the final count
            if self.progress.bar is not None:
                self.progress.update(self.progress.done)
        self.progress.close()
