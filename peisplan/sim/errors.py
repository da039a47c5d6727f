"""Errors raised by the simulation, kept apart so callers can catch them without importing pybullet."""

from __future__ import annotations


class WorldSpecError(ValueError):
    """A world or simulation description is invalid; ``key_path`` names the offending key."""

    def __init__(self, message: str, key_path: str) -> None:
        super().__init__(f"{key_path}: {message}" if key_path else message)
        self.message = message
        self.key_path = key_path


class WorldError(KeyError):
    """A query or command named something the world does not have (or no longer has)."""

    def __str__(self) -> str:  # KeyError would print the repr of its argument
        return str(self.args[0]) if self.args else ""
