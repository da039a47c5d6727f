"""The channel fabric: how functionalities, devices and the configurator exchange plain data.

The thesis ran on the PEIS-kernel's tuple space (Section 7.2.1): functionalities publish their
outputs and status, the configurator acquires state by querying what the devices announce, and it
deploys a configuration by creating subscriptions between functionalities. :class:`Fabric` is
that contract, kept small so that an in-process implementation (:mod:`peisplan.fabrics.inprocess`)
and one across processes (:mod:`peisplan.fabrics.zenoh`) can both honour it:

* ``publish(key, value)`` / ``subscribe(expr, callback)`` — data on keys;
* ``declare_queryable(expr, handler)`` / ``query(expr)`` — answers computed on request (PEIS-init
  describing the instances of its device);
* ``declare_token(key)`` / ``present(expr)`` / ``watch_presence(expr, callback)`` — liveliness;
* ``deploy_channel(source, target)`` / ``undeploy_channel(source, target)`` — a channel of a
  configuration: what is published on ``source`` is delivered on ``target`` as well.

Keys and expressions are those of :mod:`peisplan.fabrics.keys`. Values are JSON data (dict, list,
str, number, bool, None); receivers must not modify what they are given.

:class:`NetworkFabric` is what a distributed run (:mod:`peisplan.distributed`) needs beyond that:
calls, dispatching on the caller's thread, and the lock-step delivery of other processes' samples.
:class:`FabricSpec` is how a fabric module tells the registry (:mod:`peisplan.fabrics`) its name,
what it can do and how to open one.

The interface lives here, beside the implementations and not in :mod:`peisplan.execute`, so that a
fabric depends on nothing of the executor: execution and distribution are written against it.
"""

from __future__ import annotations

import abc
import importlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ..errors import InputError, PeisplanError

Callback = Callable[[str, Any], None]
QueryHandler = Callable[[str], list]
PresenceCallback = Callable[[str, bool], None]

DEFAULT_LEASE_MS = 1000  # how long a frozen peer of a network fabric still looks alive


# --------------------------------------------------------------------------- the interface


class Fabric(abc.ABC):
    """Publish/subscribe, query, presence and channel deployment on keys (see the module text)."""

    @abc.abstractmethod
    def publish(self, key: str, value: Any) -> None:
        """Put ``value`` on ``key``: every matching subscriber gets it, and so does every channel
        deployed from ``key``."""

    @abc.abstractmethod
    def subscribe(self, expr: str, callback: Callback) -> int:
        """Call ``callback(key, value)`` for what is published on keys matching ``expr``; a handle."""

    @abc.abstractmethod
    def declare_queryable(self, expr: str, handler: QueryHandler) -> int:
        """Answer queries that overlap ``expr``: ``handler(query_expr)`` returns ``[(key, value)]``
        with concrete keys."""

    @abc.abstractmethod
    def query(self, expr: str) -> list:
        """``[(key, value)]`` from every queryable, for keys matching ``expr``, sorted by key."""

    @abc.abstractmethod
    def declare_token(self, key: str) -> int:
        """Announce that ``key`` is alive (a liveliness token) until the handle is undeclared."""

    @abc.abstractmethod
    def present(self, expr: str) -> list:
        """The alive tokens matching ``expr``, sorted."""

    @abc.abstractmethod
    def watch_presence(self, expr: str, callback: PresenceCallback) -> int:
        """Call ``callback(key, alive)`` when a token matching ``expr`` appears or disappears."""

    @abc.abstractmethod
    def deploy_channel(self, source: str, target: str) -> None:
        """Connect a channel: from now on, what is published on ``source`` is also published on
        ``target`` (the input key of the consuming functionality)."""

    @abc.abstractmethod
    def undeploy_channel(self, source: str, target: str) -> None:
        """Disconnect a channel made by :meth:`deploy_channel` (nothing if there is none)."""

    @abc.abstractmethod
    def channels(self) -> list:
        """The deployed channels as sorted ``(source, target)`` pairs."""

    @abc.abstractmethod
    def undeclare(self, handle: int) -> None:
        """End a subscription, queryable, token or presence watch."""

    def close(self) -> None:  # noqa: B027  (optional: a fabric may hold nothing to release)
        """Release everything this fabric holds."""

    def attach(self, session) -> None:  # noqa: B027  (optional: most fabrics only carry the channels)
        """Called once the session that runs on this fabric is open (its world, recorder and
        deployment at hand): a fabric that shows the run elsewhere (``ros2``: as ROS 2 topics) hooks
        in here. Nothing by default."""


class NoReply(PeisplanError):
    """Nobody answered a call: the server or agent is not there (or no longer)."""


class RemoteError(PeisplanError):
    """The other side answered a call with an error (``kind`` is its exception's class name)."""

    def __init__(self, kind: str, message: str) -> None:
        super().__init__(f"{kind}: {message}" if kind not in ("InputError", "PeisplanError") else message)
        self.kind = kind
        self.message = message


class NetworkFabric(Fabric):
    """A fabric whose parties live in several processes: the configurator, the world server and one
    agent per device (:mod:`peisplan.distributed`), each with a session of its own.

    * Arrivals from other sessions are handled only on the thread that calls :meth:`dispatch`, so
      the executor's code stays single-threaded.
    * **Lock-step delivery**: a sample from another session reaches the subscribers here only
      through :meth:`deliver`, in the order given — the publication order its publisher reported
      with :meth:`journal`.
    * **Channels are deployed at their consumer**: a channel into a device this session ``hosts``
      is routed here; one into another device is handed to ``channel_deployer`` (an object with
      ``connect(source, target)`` and ``disconnect(source, target)``: the configurator's agents).
    * :meth:`serve` / :meth:`call`: one request, one reply (commands, the world server);
      :meth:`listen` is plain pub/sub for data whose latest value is all that counts (the clock).

    ``src`` names this session in journals; :meth:`mirror` is the liveliness seen so far.
    """

    src: str
    hosts: frozenset
    channel_deployer: Any

    @abc.abstractmethod
    def serve(self, key: str, handler: Callable[[Any], Any]) -> int:
        """Answer calls on ``key``: ``handler(request)`` gives the reply (an exception: an error reply)."""

    @abc.abstractmethod
    def call(self, key: str, request: Any = None, *, timeout: float | None = None) -> Any:
        """The reply of the server on ``key`` (in another session) to ``request``: :class:`NoReply`
        if nobody answers, :class:`RemoteError` if it answers with an error."""

    @abc.abstractmethod
    def listen(self, expr: str, callback: Callback) -> int:
        """Call ``callback(key, value)`` for samples from other sessions as they are dispatched."""

    @abc.abstractmethod
    def dispatch(self, timeout: float = 0.0, *, serve: bool = True) -> int:
        """Handle what has arrived, waiting up to ``timeout`` s for a first arrival; how many were.
        ``serve=False`` (while waiting inside a request) leaves calls and queries for later."""

    @abc.abstractmethod
    def until(self, predicate: Callable[[], bool], timeout: float, *, serve: bool = False) -> bool:
        """Dispatch until ``predicate()`` holds (True) or ``timeout`` s passed (False)."""

    @abc.abstractmethod
    def deliver(self, entries) -> None:
        """Hand samples of other sessions to the subscribers here, in this order: ``[src, key, seq]``
        each, as their publishers' journals reported them."""

    @abc.abstractmethod
    def journal(self) -> list:
        """``[key, seq]`` of what this session published since the last call, in order."""

    @abc.abstractmethod
    def mirror(self, expr: str) -> list:
        """The tokens matching ``expr`` as the liveliness changes dispatched so far tell (once watched)."""

    @abc.abstractmethod
    def endpoints(self) -> list:
        """Where this session listens — for an endpoint that left the port to the system, the port it
        got (what a ``--spawn`` child reports to its parent)."""


# --------------------------------------------------------------------------- what the registry knows


def any_endpoint(endpoint: str) -> str:
    return endpoint


def no_config(path: str) -> str:
    raise ValueError("this fabric takes no configuration file")


def require_module(module: str, extra: str, what: str):
    """The module ``module``, or an InputError (exit status 2) saying what to install for ``what``."""
    try:
        return importlib.import_module(module)
    except ImportError:
        raise InputError(f"{what} needs the optional extra: {extra}") from None


@dataclass(frozen=True)
class FabricOption:
    """A command-line option of ``peisplan execute`` that a fabric declares for itself (``--ros-domain-id
    N`` of ``ros2``): the value goes to the fabric's ``open`` as the keyword :attr:`name`; given with
    another ``--fabric`` it is refused."""

    flag: str  # "--ros-domain-id"
    help: str
    type: Any = str  # a Python or click type (ignored for a flag)
    is_flag: bool = False
    default: Any = None
    metavar: str | None = None
    envvar: str | None = None  # its default is read from this environment variable

    def __post_init__(self) -> None:
        if not self.flag.startswith("--") or len(self.flag) < 3 or any(c.isspace() for c in self.flag):
            raise ValueError(f"not a long option: {self.flag!r}")

    @property
    def name(self) -> str:
        """The keyword ``open`` is given: ``--ros-domain-id`` -> ``ros_domain_id``."""
        return self.flag[2:].replace("-", "_")


@dataclass(frozen=True)
class FabricSpec:
    """A fabric as the registry knows it: its ``--fabric`` name, what it can do, and how to open one.

    ``open()`` makes an in-process fabric (``open(connect=, **options)`` for one that ``connects``,
    ``open(**options)`` for one with ``options``); a fabric with ``separate_processes`` is a
    :class:`NetworkFabric` and is opened as ``open(listen=, connect=, hosts=, journal=, lease_ms=)``,
    and with ``config=FILE`` when the run names a configuration file of the fabric (``--zenoh-config``).
    """

    name: str  # the value of --fabric
    summary: str  # one line: what runs where
    open: Callable[..., Fabric]
    separate_processes: bool = False  # device agents and a world server, each a process of its own
    kill_agent: bool = False  # kill-agent events: it can SIGKILL a device's agent
    requires: tuple = ()  # modules it imports when used (an optional dependency)
    extra: str = ""  # how to install them: "pip install 'peisplan[zenoh]'"
    check_endpoint: Callable[[str], str] = any_endpoint  # a ValueError names a bad --connect/--listen
    free_endpoint: Callable[[], str] | None = None  # where a --spawn child listens: loopback, any port
    check_config: Callable[[str], str] = no_config  # a ValueError says what is wrong with a config file
    connects: bool = False  # in this process, but it connects to what --connect names (a router)
    options: tuple = ()  # FabricOption: command-line options of its own, given to open()

    def __post_init__(self) -> None:
        if not self.name or any(c.isspace() or c in "/,|" for c in self.name):
            raise ValueError(f"not a fabric name: {self.name!r}")
        if self.separate_processes and self.free_endpoint is None:
            raise ValueError(f"fabric {self.name}: a fabric of separate processes needs free_endpoint (for --spawn)")
        if not all(isinstance(o, FabricOption) for o in self.options):
            raise ValueError(f"fabric {self.name}: options must be FabricOption")

    @property
    def needs_peers(self) -> bool:
        """A run needs its world server and agents: started here (``--spawn``) or reached (``--connect``)."""
        return self.separate_processes

    def opened_with(self, **options) -> FabricSpec:
        """This fabric, whose ``open`` is given these keywords as well (its own options, ``connect``)."""
        import dataclasses
        import functools

        return dataclasses.replace(self, open=functools.partial(self.open, **options))

    def require(self, what: str) -> None:
        """Import what the fabric needs, or an InputError (exit status 2) saying what to install."""
        for module in self.requires:
            require_module(module, self.extra or module, what)
