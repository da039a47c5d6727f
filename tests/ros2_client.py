"""The independent ROS 2 client of the ROS 2 tests: zenoh-ros2-sdk (PyPI), an rmw_zenoh implementation
that shares no code with peisplan's (its own key expressions, liveliness tokens, attachments and
RIHS01 hashing). It reads message definitions from ``.msg`` files; offline, they are written here
from rosbags' definitions (``generate_msgdef``) -- the SDK still computes every hash itself.

Besides the SDK: a Zenoh router started with eclipse-zenoh directly (as ``rmw_zenohd`` is one), on a
port the system chooses; :class:`Inbox`, a subscription that keeps what arrives; and
:class:`UnicycleRobot`, a robot that lives only on ROS 2 (it takes ``cmd_vel``, integrates a
unicycle and publishes ``/clock``, ``odom`` and ``/tf``), to drive a ``[world] kind = "ros2"`` run.
"""

from __future__ import annotations

import functools
import json
import math
import os
import socket
import tempfile
import threading
import time

SEPARATOR = "\n" + "=" * 80 + "\nMSG: "
TYPES = (
    "std_msgs/msg/String",
    "std_msgs/msg/Float64",
    "geometry_msgs/msg/Twist",
    "nav_msgs/msg/Odometry",
    "sensor_msgs/msg/LaserScan",
    "tf2_msgs/msg/TFMessage",
    "rosgraph_msgs/msg/Clock",
    "geometry_msgs/msg/PointStamped",
    "geometry_msgs/msg/PoseStamped",
    "geometry_msgs/msg/TwistStamped",
)


def write_definitions(directory: str, typenames=TYPES) -> str:
    """``<package>/msg/<Type>.msg`` for every type and what it uses, as the SDK's registry reads them."""
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    for typename in typenames:
        text, _digest = store.generate_msgdef(typename, ros_version=2)
        sections = text.split(SEPARATOR)
        package, _msg, name = typename.split("/")
        found = [(package, name, sections[0])]
        for section in sections[1:]:
            head, _, body = section.partition("\n")
            dep_package, dep_name = head.strip().split("/")[0], head.strip().split("/")[-1]
            found.append((dep_package, dep_name, body))
        for pkg, msg_name, body in found:
            folder = os.path.join(directory, pkg, "msg")
            os.makedirs(folder, exist_ok=True)
            with open(os.path.join(folder, msg_name + ".msg"), "w", encoding="utf-8") as handle:
                handle.write(body.rstrip("\n") + "\n")
    return directory


@functools.cache
def definitions() -> str:
    """The directory of the definitions, written once per process (the SDK's registry is process-wide)."""
    return write_definitions(tempfile.mkdtemp(prefix="ros2-msgs-"))


def sdk(directory: str | None = None):
    """The SDK, reading its definitions from ``directory`` (default :func:`definitions`; its registry
    is process-wide: the first directory stays)."""
    import zenoh_ros2_sdk
    from zenoh_ros2_sdk import message_registry

    directory = directory or definitions()
    if message_registry._registry is None:
        zenoh_ros2_sdk.get_registry(directory)
    assert str(message_registry._registry.messages_dir) == directory
    return zenoh_ros2_sdk


def unanswered_endpoint():
    """A loopback endpoint where nothing answers, and the socket that keeps it so (bound, not listening)."""
    held = socket.socket()
    held.bind(("127.0.0.1", 0))
    return f"tcp/127.0.0.1:{held.getsockname()[1]}", held


def start_router():
    """A Zenoh router on loopback, on a port the system gives: ``(session, endpoint, port)``."""
    import zenoh

    config = zenoh.Config()
    config.insert_json5("mode", '"router"')
    config.insert_json5("listen/endpoints", '["tcp/127.0.0.1:0"]')
    config.insert_json5("scouting/multicast/enabled", "false")
    config.insert_json5("adminspace/enabled", "true")
    router = zenoh.open(config)
    zid = str(router.zid())
    for reply in router.get(f"@/{zid}/router", timeout=5.0):
        if reply.ok is not None:
            for locator in json.loads(reply.ok.payload.to_string())["locators"]:
                if locator.startswith("tcp/127.0.0.1:"):
                    return router, locator, int(locator.rsplit(":", 1)[1])
    router.close()
    raise RuntimeError("the router does not say where it listens")


class Client:
    """The SDK connected to a router (its session is a process-wide singleton: one client at a time)."""

    def __init__(self, directory: str | None, port: int, domain_id: int = 0) -> None:
        self.sdk = sdk(directory)
        self.port = port
        self.domain_id = domain_id
        self.session = self.sdk.ZenohSession.get_instance("127.0.0.1", port)
        assert self.session.router_port == port, "another test left the SDK's session open"
        self._entities: list = []

    def subscribe(self, topic: str, typename: str, qos=None) -> Inbox:
        inbox = Inbox()
        self._entities.append(
            self.sdk.ROS2Subscriber(
                topic, typename, inbox.put, router_port=self.port, domain_id=self.domain_id, qos=qos
            )
        )
        return inbox

    def publisher(self, topic: str, typename: str, node: str, qos=None):
        pub = self.sdk.ROS2Publisher(
            topic, typename, node_name=node, router_port=self.port, domain_id=self.domain_id, qos=qos
        )
        self._entities.append(pub)
        return pub

    def message(self, typename: str, **fields):
        """A message of the SDK's own type store (its classes come from the .msg files)."""
        return self.session.store.types[typename](**fields)

    def topics(self, timeout: float = 0.5) -> dict:
        """``ros2 topic list -t``: topic -> its types."""
        found = self.sdk.get_topic_names_and_types(domain_id=self.domain_id, router_port=self.port, timeout=timeout)
        return {topic: tuple(types) for topic, types in found}

    def nodes(self, timeout: float = 0.5) -> set:
        """``ros2 node list``: the names of the nodes whose NN tokens are alive in the domain."""
        found = set()
        for reply in self.session.liveliness.get(f"@ros2_lv/{self.domain_id}/*/*/*/NN/**", timeout=timeout):
            if reply.ok is not None:
                found.add(str(reply.ok.key_expr).split("/")[-1].replace("%", "/").lstrip("/"))
        return found

    def history(self, topic: str, typename: str, depth: int = 1, timeout: float = 2.0) -> list:
        """What a late ``transient_local`` subscription gets: the cached samples of the topic's
        publishers (their Zenoh advanced publishers' caches, queried as rmw_zenoh's advanced
        subscribers do). The SDK's own late-joining query mangles only a topic's first ``/``, so
        nested topics are queried here, with the SDK's key expressions, hash and type store."""
        from zenoh_ros2_sdk.keyexpr import topic_keyexpr
        from zenoh_ros2_sdk.utils import mangle_name, ros2_to_dds_type

        self.subscribe(topic, typename)  # registers the type and computes its hash
        sub = self._entities[-1]
        dds = ros2_to_dds_type(typename)
        pattern = f"@ros2_lv/{self.domain_id}/*/*/*/MP/*/*/*/{mangle_name(topic)}/{dds}/{sub.type_hash}/*"
        zids = {
            str(r.ok.key_expr).split("/")[2]
            for r in self.session.liveliness.get(pattern, timeout=timeout)
            if r.ok is not None
        }
        key = topic_keyexpr(self.domain_id, topic, dds, sub.type_hash)
        out = []
        for zid in sorted(zids):
            for reply in self.session.session.get(f"{key}/@adv/pub/{zid}/**?_anyke;_max={depth}", timeout=timeout):
                if reply.ok is not None:
                    out.append(self.session.store.deserialize_cdr(reply.ok.payload.to_bytes(), typename))
        return out

    def close(self) -> None:
        for entity in reversed(self._entities):
            entity.close()
        self._entities.clear()


class Inbox:
    """What a subscription received, in order."""

    def __init__(self) -> None:
        self.messages: list = []
        self._lock = threading.Lock()

    def put(self, msg) -> None:
        with self._lock:
            self.messages.append(msg)

    def __len__(self) -> int:
        with self._lock:
            return len(self.messages)

    def snapshot(self) -> list:
        with self._lock:
            return list(self.messages)


class UnicycleRobot:
    """A robot that exists only on ROS 2: it follows ``/<name>/cmd_vel`` (a unicycle, at most
    ``max_speed``), and publishes ``/clock`` (simulated time, ``factor`` times real time),
    ``/<name>/odom`` and ``/tf`` (``map -> <name>/odom -> <name>/base_link``) every ``period`` s of
    simulated time, starting at ``pose`` (x, y, yaw in radians) in the map. ``silent_after``: how long
    (simulated s) after its first wheel command its odometry falls silent (the clock goes on)."""

    def __init__(
        self,
        client: Client,
        name: str,
        pose,
        *,
        period: float = 0.05,
        factor: float = 5.0,
        max_speed: float = 0.3,
        silent_after: float | None = None,
    ) -> None:
        from zenoh_ros2_sdk.qos import QosProfile, QosReliability

        self.client = client
        self.name = name
        self.start = tuple(pose)
        self.odom = [0.0, 0.0, 0.0]  # in <name>/odom, which starts at ``pose``
        self.period, self.factor, self.max_speed = period, factor, max_speed
        self.silent_after = silent_after
        self.first_command = None  # the simulated time of the first wheel command
        self.t = 0.0
        self.command = (0.0, 0.0)
        self.commands = Inbox()
        node = f"{name}_driver"
        self._clock = client.publisher(
            "/clock",
            "rosgraph_msgs/msg/Clock",
            node,
            qos=QosProfile(reliability=QosReliability.BEST_EFFORT, history_depth=1),
        )
        self._odom = client.publisher(f"/{name}/odom", "nav_msgs/msg/Odometry", node)
        self._tf = client.publisher("/tf", "tf2_msgs/msg/TFMessage", node, qos=QosProfile(history_depth=100))
        self._sub = client.sdk.ROS2Subscriber(
            f"/{name}/cmd_vel",
            "geometry_msgs/msg/Twist",
            self._on_command,
            node_name=node,
            router_port=client.port,
            domain_id=client.domain_id,
        )
        client._entities.append(self._sub)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name=f"{name}-driver", daemon=True)

    def _on_command(self, msg) -> None:
        self.commands.put(msg)
        if self.first_command is None:
            self.first_command = self.t
        self.command = (float(msg.linear.x), float(msg.angular.z))

    @property
    def silent(self) -> bool:
        """Whether its odometry has stopped."""
        return (
            self.silent_after is not None
            and self.first_command is not None
            and self.t > self.first_command + self.silent_after
        )

    def pose(self) -> tuple:
        """Where the robot is in the map."""
        x0, y0, th0 = self.start
        x, y, th = self.odom
        c, s = math.cos(th0), math.sin(th0)
        return (x0 + c * x - s * y, y0 + s * x + c * y, th0 + th)

    def __enter__(self) -> UnicycleRobot:
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join(timeout=5.0)

    def _run(self) -> None:
        started = time.monotonic()
        while not self._stop.is_set():
            v, omega = self.command
            v = max(-self.max_speed, min(self.max_speed, v))
            x, y, th = self.odom
            self.odom = [
                x + v * math.cos(th) * self.period,
                y + v * math.sin(th) * self.period,
                th + omega * self.period,
            ]
            self.t += self.period
            self._publish(v, omega)
            ahead = started + self.t / self.factor - time.monotonic()
            if ahead > 0:
                self._stop.wait(ahead)

    def _stamp(self):
        sec = math.floor(self.t)
        return self.client.message(
            "builtin_interfaces/msg/Time", sec=int(sec), nanosec=min(int(round((self.t - sec) * 1e9)), 999_999_999)
        )

    def _pose(self, x, y, th):
        m = self.client.message
        return m(
            "geometry_msgs/msg/Pose",
            position=m("geometry_msgs/msg/Point", x=x, y=y, z=0.0),
            orientation=m("geometry_msgs/msg/Quaternion", x=0.0, y=0.0, z=math.sin(th / 2), w=math.cos(th / 2)),
        )

    def _transform(self, parent: str, child: str, x, y, th):
        m = self.client.message
        return m(
            "geometry_msgs/msg/TransformStamped",
            header=m("std_msgs/msg/Header", stamp=self._stamp(), frame_id=parent),
            child_frame_id=child,
            transform=m(
                "geometry_msgs/msg/Transform",
                translation=m("geometry_msgs/msg/Vector3", x=x, y=y, z=0.0),
                rotation=m("geometry_msgs/msg/Quaternion", x=0.0, y=0.0, z=math.sin(th / 2), w=math.cos(th / 2)),
            ),
        )

    def _publish(self, v: float, omega: float) -> None:
        import numpy as np

        m = self.client.message
        self._clock.publish(clock=self._stamp())
        if self.silent:
            return
        x, y, th = self.odom
        vector = m("geometry_msgs/msg/Vector3", x=v, y=0.0, z=0.0)
        turn = m("geometry_msgs/msg/Vector3", x=0.0, y=0.0, z=omega)
        self._odom.publish(
            header=m("std_msgs/msg/Header", stamp=self._stamp(), frame_id=f"{self.name}/odom"),
            child_frame_id=f"{self.name}/base_link",
            pose=m("geometry_msgs/msg/PoseWithCovariance", pose=self._pose(x, y, th), covariance=np.zeros(36)),
            twist=m(
                "geometry_msgs/msg/TwistWithCovariance",
                twist=m("geometry_msgs/msg/Twist", linear=vector, angular=turn),
                covariance=np.zeros(36),
            ),
        )
        self._tf.publish(
            transforms=[
                self._transform("map", f"{self.name}/odom", *self.start),
                self._transform(f"{self.name}/odom", f"{self.name}/base_link", x, y, th),
            ]
        )
