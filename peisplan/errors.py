"""Error types shared by the readers, the planners and the command line.

Input errors carry a location so that every message can name ``file:line:column``. Every message
shown to a user goes through :func:`one_line` (one line, at most :data:`MAX_LINE` characters), and a
datum of the input is shown through :func:`quote` (at most :data:`MAX_QUOTE` characters), so a
10 MB atom never becomes a 10 MB error line.
"""

from __future__ import annotations

from dataclasses import dataclass

MAX_QUOTE = 40
"""Characters of an offending token or datum that a message quotes."""

MAX_LINE = 500
"""Characters of an error line, prefix included."""


def quote(text: object, limit: int = MAX_QUOTE) -> str:
    """At most the first ``limit`` characters of ``text`` (a datum of the input), ``…`` when cut."""
    shown = str(text)
    return shown if len(shown) <= limit else shown[:limit] + "…"


def one_line(text: str, limit: int = MAX_LINE) -> str:
    """``text`` as one line of at most ``limit`` characters (line breaks become spaces)."""
    flat = " ".join(str(text).splitlines())
    return flat if len(flat) <= limit else flat[: limit - 1] + "…"


@dataclass(frozen=True)
class Pos:
    """A place in an input file (1-based line and column)."""

    file: str
    line: int
    col: int

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.col}"


class PeisplanError(Exception):
    """Base class of every error peisplan reports to its user."""


class InputError(PeisplanError):
    """Bad input: syntax, unknown names, unbound variables, inconsistent facts."""

    def __init__(self, message: str, pos: Pos | None = None):
        super().__init__(message)
        self.message = message
        self.pos = pos

    def __str__(self) -> str:
        return f"{self.pos}: {self.message}" if self.pos else self.message


class UnsolvableError(PeisplanError):
    """A well-formed problem that has no solution (exit status 1)."""


class Interrupted(BaseException):
    """SIGINT or SIGTERM stopped a run after it closed what it was writing (exit status 128 + signal).

    A :class:`BaseException`, like :class:`KeyboardInterrupt`, so that no ``except Exception`` on
    the way up swallows it; ``detail`` says what was kept (e.g. the trace file)."""

    def __init__(self, signum: int, detail: str = ""):
        super().__init__(signum, detail)
        self.signum = signum
        self.detail = detail

    @property
    def exit_status(self) -> int:
        return 128 + self.signum
