"""The Zenoh fabric between two sessions on loopback: lock-step delivery, replay, channels at the
consumer, queries, calls and liveliness."""

import threading
import time

import pytest

pytest.importorskip("zenoh")

from peisplan.fabrics.base import NoReply, RemoteError  # noqa: E402
from peisplan.fabrics.zenoh.fabric import ZenohFabric  # noqa: E402


class Served:
    """A fabric whose dispatching runs on a thread of its own (the other process, in a real run)."""

    def __init__(self, fabric):
        self.fabric = fabric
        self.stopping = False
        self.thread = threading.Thread(target=self._loop, daemon=True)

    def _loop(self):
        while not self.stopping:
            self.fabric.dispatch(0.02)

    def __enter__(self):
        self.thread.start()
        return self.fabric

    def __exit__(self, *exc):
        self.stopping = True
        self.thread.join()


@pytest.fixture
def pair():
    a = ZenohFabric(listen="tcp/127.0.0.1:0", hosts=("a",), journal=True, timeout=5.0)
    b = ZenohFabric(listen="tcp/127.0.0.1:0", connect=a.endpoints(), hosts=("b",), timeout=5.0)
    a.serve("ping/a", lambda request: request)
    deadline = time.monotonic() + 10
    while True:  # until the two sessions see each other
        try:
            with Served(a):
                b.call("ping/a", 1, timeout=1.0)
            break
        except NoReply:
            assert time.monotonic() < deadline
            time.sleep(0.05)
    yield a, b
    b.close()
    a.close()


def seen(fabric, *exprs, timeout=10.0):
    """Wait until ``fabric``'s session knows a queryable for each expression: a declaration travels
    on its own, so a query right after a declaration in another session may not reach it yet."""
    for expr in exprs:
        querier = fabric.session.declare_querier(expr)
        try:
            deadline = time.monotonic() + timeout
            while not querier.matching_status.matching:
                assert time.monotonic() < deadline, f"no queryable for {expr} reached this session"
                time.sleep(0.01)
        finally:
            querier.undeclare()


OUT = "peis/a/laser/id1/out/laser-ranges,a:laser-data"
IN = "peis/b/localization/id2/in/laser-ranges,a:laser-data"


def test_samples_are_delivered_in_the_reported_order_and_missing_ones_come_from_the_replay(pair):
    a, b = pair
    for n in range(5):  # published before b subscribed: never routed to b
        a.publish(OUT, {"t": n, "value": n})
    early = [[a.src, key, seq] for key, seq in a.journal()]
    got = []
    b.subscribe(OUT, lambda key, value: got.append(value["value"]))
    with Served(a):  # a answers the replay queries
        b.deliver(early)
    assert got == [0, 1, 2, 3, 4]
    for n in range(5, 200):
        a.publish(OUT, {"t": n, "value": n})
    later = [[a.src, key, seq] for key, seq in a.journal()]
    with Served(a):
        b.deliver(later)
    assert got == list(range(200))
    b.deliver(early)  # delivered once: the buffer has nothing left for them
    assert len(got) == 200


def test_a_channel_is_deployed_at_its_consumer_and_carries_what_the_producer_publishes(pair):
    a, b = pair
    got = []
    b.subscribe(IN, lambda key, value: got.append((key, value["value"])))
    b.deploy_channel(OUT, IN)
    assert b.channels() == [(OUT, IN)]
    with Served(a):
        a.publish(OUT, {"t": 0, "value": "scan"})
        b.deliver([[a.src, key, seq] for key, seq in a.journal()])
    assert got == [(IN, "scan")]
    b.undeploy_channel(OUT, IN)
    a.publish(OUT, {"t": 1, "value": "late"})
    b.deliver([[a.src, key, seq] for key, seq in a.journal()])
    assert got == [(IN, "scan")] and b.channels() == []
    with pytest.raises(Exception, match="no agents to ask"):
        a.deploy_channel(OUT, IN)  # a channel into b's device: only b's kernel can do it


def test_queries_calls_and_liveliness_cross_sessions(pair):
    a, b = pair
    a.declare_queryable(
        "peis/a/**", lambda expr: [("peis/a/laser/id1/info", {"id": "id1"}), ("peis/a/laser/id1/other", 2)]
    )
    token = a.declare_token("peis/a/laser/id1")
    a.serve("kernel/a/cmd", lambda request: 1 / request["n"])
    changes = []
    b.watch_presence("peis/**", lambda key, alive: changes.append((key, alive)))
    seen(b, "peis/a/laser/id1/info", "kernel/a/cmd")  # declared after the token: it has arrived too
    with Served(a):
        assert b.query("peis/*/*/*/info") == [("peis/a/laser/id1/info", {"id": "id1"})]
        assert b.call("kernel/a/cmd", {"n": 4}) == 0.25
        with pytest.raises(RemoteError) as err:
            b.call("kernel/a/cmd", {"n": 0})
        assert err.value.kind == "ZeroDivisionError"
        assert b.present("peis/a/*/*") == ["peis/a/laser/id1"]
    assert b.until(lambda: b.mirror("peis/**") == ["peis/a/laser/id1"], 5.0)
    a.undeclare(token)
    assert b.until(lambda: not b.mirror("peis/**"), 5.0)
    assert changes == [("peis/a/laser/id1", True), ("peis/a/laser/id1", False)]
    with pytest.raises(NoReply):
        b.call("kernel/nobody/cmd", {})
