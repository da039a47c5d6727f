"""Which run a world server or an agent serves: the run whose configurator claimed it.

A world server and its agents outlive runs (by hand, the same processes serve several runs in a
row), so they belong to no run until a configurator claims them, and to that run until it releases
them or its configurator is gone — its liveliness token (:func:`~peisplan.distributed.protocol.configurator_token`)
no longer seen. A claim by another run while the owner is still there is refused with
:class:`RunConflict`, so that a second configurator can no longer reset a world under a running one.
"""

from __future__ import annotations

from ..errors import InputError
from .protocol import configurator_token


class RunConflict(InputError):
    """Another run, still going, owns this world server or agent."""


class Ownership:
    """The run ``what`` (``"the world server"``, ``"pippi's agent"``) serves on ``fabric``, if any."""

    def __init__(self, fabric, what: str) -> None:
        self.fabric = fabric
        self.what = what
        self.run: str | None = None
        self.owner: dict = {}

    def admits(self, request) -> bool:
        """Is ``request`` one of the run this serves?"""
        return self.run is not None and isinstance(request, dict) and request.get("run") == self.run

    def owner_alive(self) -> bool:
        return self.run is not None and bool(self.fabric.present(configurator_token(self.run)))

    def claim(self, request: dict) -> bool:
        """Serve the run of ``request`` from now on (True if it was another's or nobody's before);
        RunConflict if another run is still going."""
        run = request.get("run")
        if not isinstance(run, str) or not run:
            raise InputError(f"a claim of {self.what} names no run")
        if run == self.run:
            return False
        if self.run is not None and self.owner_alive():
            by = self.owner
            raise RunConflict(
                f"{self.what} is in use by another run (its configurator is pid {by.get('pid', '?')} "
                f"on {by.get('host', '?')}): wait until that run ends, or start another "
                f"world server and agents"
            )
        self.run = run
        owner = request.get("owner")
        self.owner = dict(owner) if isinstance(owner, dict) else {}
        return True

    def release(self, request: dict) -> bool:
        """The run of ``request`` is over here (True if it was the owner)."""
        if not self.admits(request):
            return False
        self.run, self.owner = None, {}
        return True
