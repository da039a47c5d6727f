"""Implementations of every functionality type of the bundled domains (importing registers them).

``sensors`` read the simulation, ``perception`` and ``localization`` compute, ``motion`` and
``actuators`` act; ``poses`` is their shared pose algebra.
"""

from . import actuators, localization, motion, perception, sensors  # noqa: F401
