"""``--fabric ros2``: the in-process fabric, and the run shown on ROS 2 over rmw_zenoh's wire format.

Within the process it is the in-process fabric (the run is the same, event for event); besides, a
ROS 2 context (:class:`.rmw.Context`) connected to the Zenoh router shows it to ROS 2:

* one node per robot and device, ``peisplan_<device>``, and ``peisplan`` for the configurator;
* every trace event on ``/peisplan/events`` (``std_msgs/msg/String``: the event's JSON, as in
  ``Recorder.events``), and the configuration deployed on ``/peisplan/configuration`` (String: its
  functionalities and channels as ``peisplan plan`` prints them, with the actions it serves; kept
  for late subscribers, transient-local);
* each channel of the deployed configuration as ``/peisplan/<device>/<port descriptor>`` of the
  producing device, typed by its port domain (:mod:`.mapping`);
* in a world that peisplan simulates itself (pybullet): the robots' ``odom``, ``scan``, ``/tf`` and
  ``/clock`` (:class:`.robots.RobotTopics`) and every wheel command on ``/<robot>/cmd_vel``. In a
  ``[world] kind = "ros2"`` world those are the world's own business: it reads them.
"""

from __future__ import annotations

import json
from typing import Any

from ...cli.render import channel_to_json, functionality_to_json
from ...lang.terms import term_str
from ..inprocess import InProcessFabric
from . import names, rmw
from .mapping import NotEncodable, frame_of, load_table
from .robots import CommandMirror, RobotTopics

STRING = "std_msgs/msg/String"
EVENTS_QOS = names.QoS(history="keep_all", depth=42)  # reliable and blocking: no event is dropped


def node_name(device: str) -> str:
    return f"peisplan_{names.topic_token(device)}"


def channel_topic(device: str, descriptor: list) -> str:
    """``/peisplan/<device>/<descriptor tokens joined by _>``: ``(pose world pippi)`` of the Tracker
    is ``/peisplan/tracker/pose_world_pippi``."""
    return f"/peisplan/{names.topic_token(device)}/{names.topic_token('_'.join(descriptor))}"


def parse_out_key(key: str) -> tuple:
    """``(device, descriptor chunks, domain)`` of an output key ``peis/<device>/<type>/<id>/out/<slug>``."""
    parts = key.split("/")
    slug = parts[-1]
    desc, _, domain = slug.rpartition(":")
    return parts[1], desc.split(","), domain


class Ros2Fabric(InProcessFabric):
    """Everything in this process, shown on ROS 2 (see the module text). ``connect``: the router's
    endpoints (default ``tcp/127.0.0.1:7447``); ``ros_domain_id``; ``spawn_router``: be the router if
    none listens there; ``ros_types``: a port-domain table of one's own (a TOML file)."""

    def __init__(
        self,
        *,
        connect=(),
        ros_domain_id: int = 0,
        spawn_router: bool = False,
        ros_types: str | None = None,
        router_wait: float = rmw.ROUTER_WAIT,
    ) -> None:
        super().__init__()
        self.table = load_table(ros_types)
        endpoints = tuple(connect) or (rmw.DEFAULT_ROUTER,)
        self.ros = rmw.Context(
            connect=endpoints[0], domain_id=ros_domain_id, spawn_router=spawn_router, wait=router_wait
        )
        self._nodes: dict = {}
        self._cmd: dict = {}
        self._channels_out: dict = {}  # out key -> [publisher, domain, frame, deployed channels]
        self.session = None
        self._configurator = self.node(None)
        self._events = self._configurator.publisher("/peisplan/events", STRING, EVENTS_QOS)
        self._configuration = self._configurator.publisher("/peisplan/configuration", STRING, names.LATCHED_QOS)
        self._deployed = None
        self._robots = None

    def node(self, device: str | None):
        """The node of a device (``peisplan_<device>``), or the configurator's (``peisplan``)."""
        node = self._nodes.get(device)
        if node is None:
            node = self._nodes[device] = self.ros.node("peisplan" if device is None else node_name(device))
        return node

    def cmd_vel(self, robot: str):
        """The publisher of ``/<robot>/cmd_vel`` (on the robot's node)."""
        pub = self._cmd.get(robot)
        if pub is None:
            pub = self._cmd[robot] = self.node(robot).publisher(
                f"/{names.topic_token(robot)}/cmd_vel", "geometry_msgs/msg/Twist"
            )
        return pub

    # -- the session ---------------------------------------------------------------------------

    def attach(self, session) -> None:
        """Nodes for the world's robots and devices, the events and configuration topics, and — for a
        world simulated here — the robots' topics."""
        self.session = session
        self.table.check_domains(
            {
                term_str(dom)
                for f in _functionalities(session.execution.scenario.domain)
                for _desc, dom in list(f.inputs) + list(f.outputs)
            }
        )
        spec = session.execution.world
        self.devices = set(spec["robots"]) | set(spec["devices"])
        for device in sorted(self.devices):
            self.node(device)
        self._deployed = session.deployment.deployed
        session.recorder.observers.append(self)
        if session.kind.geometry and session.kind.fabrics is None:
            self._robots = RobotTopics(
                session.world, lambda robot: self.node(robot), scan_stream=lambda robot: f"{robot}/laser/ros2"
            )
            session.ctx.world = CommandMirror(session.ctx.world, self.cmd_vel)

    def event(self, t: float, event_type: str, fields: dict) -> None:
        """A trace event (the recorder tells every one): on ``/peisplan/events``; a new deployment on
        ``/peisplan/configuration``."""
        self._events.publish({"data": json.dumps({"t": t, "type": event_type, **fields}, separators=(",", ":"))})
        deployment = self.session.deployment if self.session is not None else None
        if deployment is not None and deployment.deployed is not self._deployed:
            self._deployed = deployment.deployed
            self._configuration.publish({"data": json.dumps(self.configuration_json(t), separators=(",", ":"))})

    def configuration_json(self, t: float) -> dict:
        functionalities, channels = self.session.deployment.deployed
        running = self.session.deployment.running
        return {
            "t": t,
            "robots": sorted({term_str(f.robot) for f in functionalities}),
            "functionalities": [functionality_to_json(f) for f in functionalities],
            "channels": [channel_to_json(ch) for ch in channels],
            "actions": sorted({a for name in running for a in running[name].actions}),
        }

    def world(self, t: float, world) -> None:
        """A world step (the recorder tells every one of a world with geometry)."""
        if self._robots is not None:
            self._robots.step(t)

    # -- channels as topics ----------------------------------------------------------------------

    def publish(self, key: str, value: Any) -> None:
        super().publish(key, value)
        out = self._channels_out.get(key)
        if out is not None:
            publisher, domain, frame, _count = out
            try:
                data = self.table.encode(domain, value["value"], value["t"], frame)
            except NotEncodable:
                return  # this value cannot travel as the domain's type
            publisher.publish(data)

    def deploy_channel(self, source: str, target: str) -> None:
        fresh = (source, target) not in self.channels()
        super().deploy_channel(source, target)
        if not fresh:
            return
        out = self._channels_out.get(source)
        if out is None:
            device, descriptor, domain = parse_out_key(source)
            publisher = self.node(device).publisher(channel_topic(device, descriptor), self.table.type_of(domain))
            out = self._channels_out[source] = [publisher, domain, frame_of(descriptor[1:], self._devices()), 0]
        out[3] += 1

    def undeploy_channel(self, source: str, target: str) -> None:
        was = (source, target) in self.channels()
        super().undeploy_channel(source, target)
        out = self._channels_out.get(source)
        if was and out is not None:
            out[3] -= 1
            if out[3] == 0:
                out[0].close()
                del self._channels_out[source]

    def _devices(self) -> set:
        return getattr(self, "devices", set())

    def close(self) -> None:
        super().close()
        self.ros.close()


def _functionalities(domain):
    for value in domain.functionalities.values():
        yield from (value if isinstance(value, (list, tuple)) else [value])
