"""The one exception the trace layer raises, so callers (and the CLI) can report it in one line."""

from __future__ import annotations

import os


class TraceError(Exception):
    """A trace file (or an output path) cannot be read, written or converted.

    ``path`` names the file the problem is about, so the CLI can print ``FILE: message``.
    """

    def __init__(self, path: str | os.PathLike[str], message: str) -> None:
        super().__init__(f"{os.fspath(path)}: {message}")
        self.path = os.fspath(path)
        self.message = message
