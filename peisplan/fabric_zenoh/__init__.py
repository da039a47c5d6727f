"""Live distributed execution over Eclipse Zenoh (issue 7): one process per device, real failures.

``fabric`` is the Zenoh implementation of :class:`peisplan.execute.fabric.Fabric`; ``agent`` runs
one device's functionalities, ``worldserver`` the simulated world, ``agents``, ``deployment`` and
``session`` are the configurator's side, ``spawn`` starts them all on loopback, ``run`` ties a run
together, ``bench`` measures the fabric. Importing this package does not import ``zenoh``: only
:func:`require_zenoh` does, with a message naming the optional extra when it is missing.
"""

from __future__ import annotations

from ..errors import InputError

EXTRA = "pip install 'peisplan[zenoh]'"


def require_zenoh(what: str = "--fabric zenoh"):
    """The ``zenoh`` module, or an InputError (exit status 2) naming the extra to install."""
    try:
        import zenoh
    except ImportError:
        raise InputError(f"{what} needs the optional extra: {EXTRA}") from None
    return zenoh
