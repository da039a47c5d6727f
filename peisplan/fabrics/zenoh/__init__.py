"""``--fabric zenoh``: device agents and a world server in processes of their own, over Eclipse Zenoh.

``fabric`` is :class:`~peisplan.fabrics.zenoh.fabric.ZenohFabric`, the
:class:`~peisplan.fabrics.base.NetworkFabric` over Zenoh peer sessions; ``config`` its session
configuration and endpoints; ``bench`` measures it (``peisplan bench fabric``). The agents, the
world server and the configurator's side are transport-neutral: :mod:`peisplan.distributed`.
Importing this package does not import ``zenoh``: only opening the fabric does
(:func:`~peisplan.fabrics.zenoh.config.require_zenoh`), with a message naming the optional extra
when it is missing.
"""

from __future__ import annotations

from ..base import FabricSpec
from .config import EXTRA, check_config, check_endpoint, free_endpoint, require_zenoh
from .fabric import ZenohFabric

__all__ = ["EXTRA", "FABRIC", "ZenohFabric", "require_zenoh"]

FABRIC = FabricSpec(
    name="zenoh",
    summary="device agents and a world server over Zenoh",
    open=ZenohFabric,
    separate_processes=True,
    kill_agent=True,
    requires=("zenoh",),
    extra=EXTRA,
    check_endpoint=check_endpoint,
    free_endpoint=free_endpoint,
    check_config=check_config,
)
