"""``--fabric ros2``: peisplan as a ROS 2 participant over rmw_zenoh's wire format (docs/ros2.md).

``names`` is rmw_zenoh's naming on the wire (data keys, liveliness tokens, QoS, attachments),
``types`` the message types, CDR and RIHS01 hashes (from rosbags), ``rmw`` the context, nodes,
publishers and subscriptions over a Zenoh session, ``mapping`` which ROS 2 type a port domain
travels as, ``robots`` a simulated world's robots as topics, ``fabric`` the fabric itself. No ROS 2
installation is needed. Importing this package does not import ``zenoh``: opening the fabric does.
"""

from __future__ import annotations

import re

import click

from ..base import FabricOption, FabricSpec
from .fabric import Ros2Fabric
from .rmw import DEFAULT_ROUTER, EXTRA

__all__ = ["FABRIC", "OPTIONS", "Ros2Fabric", "check_endpoint"]

_ENDPOINT = re.compile(r"(tcp|udp|tls|quic|ws|unixsock-stream)/\S+\Z")


def check_endpoint(endpoint: str) -> str:
    """A Zenoh endpoint such as ``tcp/127.0.0.1:7447`` (a ValueError names a bad one)."""
    if not _ENDPOINT.match(endpoint):
        raise ValueError(f"not a Zenoh endpoint: {endpoint!r} (e.g. {DEFAULT_ROUTER})")
    return endpoint


OPTIONS = (
    FabricOption(
        "--spawn-router",
        "be the Zenoh router (on the --connect endpoint) when none answers there.",
        is_flag=True,
        default=False,
    ),
    FabricOption(
        "--ros-domain-id",
        "the ROS 2 domain (default: ROS_DOMAIN_ID, else 0).",
        type=click.IntRange(0, 232),
        default=0,
        metavar="N",
        envvar="ROS_DOMAIN_ID",
    ),
    FabricOption(
        "--ros-types", "a TOML table of port domain -> ROS 2 message type of your own (docs/ros2.md).", metavar="FILE"
    ),
)

FABRIC = FabricSpec(
    name="ros2",
    summary="everything in this process, shown on ROS 2 over rmw_zenoh",
    open=Ros2Fabric,
    requires=("zenoh", "xxhash"),
    extra=EXTRA,
    check_endpoint=check_endpoint,
    connects=True,
    options=OPTIONS,
)
