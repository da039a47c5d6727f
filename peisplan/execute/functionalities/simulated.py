"""The base of the built-in implementations: they read and drive the simulated PEIS-Home, so they run
in the pybullet world only (the symbolic world runs its generic implementation for their types)."""

from __future__ import annotations

from ..runtime import Functionality


class Simulated(Functionality):
    """A functionality that senses or acts on the pybullet world through its client."""

    worlds = ("pybullet",)
