"""The channel fabric: keys, publish/subscribe, channels, queries and presence (in-process)."""

import pytest

from peisplan.fabrics.inprocess import InProcessFabric
from peisplan.fabrics.keys import check_key, in_key, instance_key, key_matches, out_key, port_slug, status_key

POSE = (("pose", "world", "pippi"), "planar-pose-a")


def test_keys_are_chunks_without_reserved_characters():
    assert port_slug(POSE) == "pose,world,pippi:planar-pose-a"
    assert instance_key("tracker", "tracking-system", "id32") == "peis/tracker/tracking-system/id32"
    assert (
        out_key("tracker", "tracking-system", "id32", POSE)
        == "peis/tracker/tracking-system/id32/out/pose,world,pippi:planar-pose-a"
    )
    assert in_key("pippi", "tc", "id13", POSE).endswith("/in/pose,world,pippi:planar-pose-a")
    assert status_key("pippi", "tc", "id13") == "peis/pippi/tc/id13/status"
    for bad in ("", "/a", "a/", "a//b", "a/*", "a b", "a/$x"):
        with pytest.raises(ValueError):
            check_key(bad)


@pytest.mark.parametrize(
    "expr,key,ok",
    [
        ("peis/*/tc/*/status", "peis/pippi/tc/id13/status", True),
        ("peis/*/tc/*/status", "peis/pippi/tc/id13/out/x", False),
        ("peis/**", "peis/pippi/tc/id13/status", True),
        ("peis/**/status", "peis/status", True),
        ("peis/pippi/**/out/**", "peis/pippi/laser/id1/out/scan", True),
        ("peis/emil/**", "peis/pippi/laser/id1", False),
    ],
)
def test_key_expressions_follow_zenoh(expr, key, ok):
    assert key_matches(expr, key) is ok


def test_publish_reaches_subscribers_in_order_and_channels_deliver_on_the_target_key():
    f = InProcessFabric()
    got = []
    f.subscribe("peis/pippi/tc/id13/in/x", lambda k, v: got.append(("exact", k, v)))
    f.subscribe("peis/*/tc/*/in/*", lambda k, v: got.append(("pattern", k, v)))
    f.publish("peis/tracker/ts/id32/out/x", {"t": 0.0, "value": 1})
    assert got == []  # no channel yet
    f.deploy_channel("peis/tracker/ts/id32/out/x", "peis/pippi/tc/id13/in/x")
    f.deploy_channel("peis/tracker/ts/id32/out/x", "peis/pippi/tc/id13/in/x")  # idempotent
    f.publish("peis/tracker/ts/id32/out/x", {"t": 0.1, "value": 2})
    assert got == [
        ("exact", "peis/pippi/tc/id13/in/x", {"t": 0.1, "value": 2}),
        ("pattern", "peis/pippi/tc/id13/in/x", {"t": 0.1, "value": 2}),
    ]
    assert f.channels() == [("peis/tracker/ts/id32/out/x", "peis/pippi/tc/id13/in/x")]
    f.undeploy_channel("peis/tracker/ts/id32/out/x", "peis/pippi/tc/id13/in/x")
    f.publish("peis/tracker/ts/id32/out/x", {"t": 0.2, "value": 3})
    assert len(got) == 2 and f.channels() == []


def test_undeclared_subscription_gets_nothing_more():
    f = InProcessFabric()
    got = []
    h = f.subscribe("a/b", lambda k, v: got.append(v))
    f.publish("a/b", 1)
    f.undeclare(h)
    f.publish("a/b", 2)
    assert got == [1]


def test_query_asks_the_queryables_whose_expression_overlaps():
    f = InProcessFabric()
    f.declare_queryable(
        "peis/fridge/**",
        lambda e: [("peis/fridge/door/id21/info", {"cost": 40}), ("peis/fridge/rfid-reader/id22/info", {"cost": 35})],
    )
    f.declare_queryable("peis/lamp/**", lambda e: [("peis/lamp/lamp/id51/info", {"cost": 1})])
    assert f.query("peis/*/*/*/info") == [
        ("peis/fridge/door/id21/info", {"cost": 40}),
        ("peis/fridge/rfid-reader/id22/info", {"cost": 35}),
        ("peis/lamp/lamp/id51/info", {"cost": 1}),
    ]
    assert f.query("peis/lamp/**") == [("peis/lamp/lamp/id51/info", {"cost": 1})]
    assert f.query("peis/pippi/**") == []


def test_presence_tokens_and_their_watchers():
    f = InProcessFabric()
    seen = []
    f.watch_presence("peis/astrid/**", lambda k, alive: seen.append((k, alive)))
    a = f.declare_token("peis/astrid/camera/id41")
    b = f.declare_token("peis/pippi/camera/id10")
    assert f.present("peis/*/camera/*") == ["peis/astrid/camera/id41", "peis/pippi/camera/id10"]
    f.undeclare(a)
    f.undeclare(b)
    assert seen == [("peis/astrid/camera/id41", True), ("peis/astrid/camera/id41", False)]
    assert f.present("peis/**") == []
