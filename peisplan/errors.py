"""Error types shared by the readers, the planners and the command line.

Input errors carry a location so that every message can name ``file:line:column``.
"""
from __future__ import annotations

from dataclasses import dataclass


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
