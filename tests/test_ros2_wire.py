"""rmw_zenoh's wire format as peisplan writes it (no network): data keys, liveliness tokens, QoS strings,
attachments, GIDs, RIHS01 hashes and CDR -- checked against rmw_zenoh's design document's example, the
format's definition and an independent implementation (zenoh-ros2-sdk) where it has one."""

import math

import pytest
import ros2_client
from hypothesis import given
from hypothesis import strategies as st

from peisplan.fabrics.ros2 import names, types

STRING_HASH = "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"  # rmw_zenoh docs/design.md


@pytest.fixture(scope="module")
def sdk():
    pytest.importorskip("zenoh_ros2_sdk", reason="the ROS 2 tests need zenoh-ros2-sdk (pip install 'peisplan[test]')")
    return ros2_client.sdk()


def test_the_data_key_of_the_design_documents_example():
    key = names.data_key(0, "/chatter", "std_msgs/msg/String", types.type_hash("std_msgs/msg/String"))
    assert key == f"0/chatter/std_msgs::msg::dds_::String_/{STRING_HASH}"
    assert (
        names.data_key(7, "/pippi/cmd_vel", "geometry_msgs/msg/Twist", "H")
        == "7/pippi/cmd_vel/geometry_msgs::msg::dds_::Twist_/H"
    )


def test_type_names_and_topic_names_are_checked():
    assert names.ros_type_name(names.dds_type_name("nav_msgs/msg/Odometry")) == "nav_msgs/msg/Odometry"
    for bad in ("String", "std_msgs/String", "std_msgs/msg/", "1pkg/msg/T"):
        with pytest.raises(ValueError, match="not a ROS 2 type name"):
            names.dds_type_name(bad)
    for bad in ("chatter", "/", "/a//b", "/a/1b", "/a b"):
        with pytest.raises(ValueError, match="not a fully qualified ROS 2 topic name"):
            names.check_topic(bad)
    assert names.topic_token("lamp-kitchen") == "lamp_kitchen" and names.topic_token("3d") == "_3d"
    with pytest.raises(ValueError, match="unknown ROS 2 message type"):
        types.check_type("peisplan_msgs/msg/Nothing")


def test_rihs01_hashes_agree_with_an_independent_implementation(sdk):
    from zenoh_ros2_sdk.message_registry import get_registry
    from zenoh_ros2_sdk.utils import get_type_hash, load_dependencies_recursive

    registry = get_registry()
    assert types.type_hash("std_msgs/msg/String") == STRING_HASH
    for typename in ros2_client.TYPES:
        with open(registry.get_msg_file_path(typename), encoding="utf-8") as handle:
            text = handle.read()
        theirs = get_type_hash(
            typename, msg_definition=text, dependencies=load_dependencies_recursive(typename, text, registry)
        )
        assert types.type_hash(typename) == theirs, typename


def test_liveliness_tokens_are_the_ones_an_independent_implementation_writes(sdk):
    from zenoh_ros2_sdk.entity import EndpointEntity, EntityKind, NodeEntity
    from zenoh_ros2_sdk.keyexpr import endpoint_liveliness_keyexpr, node_liveliness_keyexpr
    from zenoh_ros2_sdk.qos import QosProfile

    zid, twist = "1f2e3d4c5b6a79880123456789abcdef", "geometry_msgs/msg/Twist"
    node = NodeEntity(domain_id=3, session_id=zid, node_id=4, node_name="peisplan_pippi", namespace="/")
    assert names.node_token(3, zid, 4, "/", "peisplan_pippi") == node_liveliness_keyexpr(node)
    h = types.type_hash(twist)
    for kind, theirs in ((names.PUBLISHER, EntityKind.PUBLISHER), (names.SUBSCRIPTION, EntityKind.SUBSCRIPTION)):
        ep = EndpointEntity(
            node=node,
            entity_id=9,
            kind=theirs,
            name="/pippi/cmd_vel",
            dds_type_name=names.dds_type_name(twist),
            type_hash=h,
            qos=QosProfile().encode(default=QosProfile(history_depth=42)),
        )
        assert names.entity_token(
            3, zid, 4, 9, kind, "/", "peisplan_pippi", "/pippi/cmd_vel", twist, h, names.DEFAULT_QOS
        ) == endpoint_liveliness_keyexpr(ep)


def test_qos_strings_leave_rmw_zenohs_defaults_empty():
    assert names.DEFAULT_QOS.keyexpr() == "::,10:,:,:,,"  # reliable, volatile, keep-last 10
    assert names.QoS(depth=42).keyexpr() == "::,:,:,:,,"  # all of rmw_zenoh's defaults
    assert names.SENSOR_QOS.keyexpr() == "2::,5:,:,:,,"
    assert names.LATCHED_QOS.keyexpr() == ":1:,1:,:,:,,"
    assert names.QoS(history="keep_all", depth=42).keyexpr() == "::2,:,:,:,,"


def test_qos_strings_decode_in_an_independent_implementation(sdk):
    from zenoh_ros2_sdk.qos import QosDurability, QosHistoryKind, QosProfile, QosReliability

    def decoded(qos):
        # the SDK's decoder takes rclcpp's defaults for empty fields; rmw_zenoh's depth default is 42
        profile = QosProfile.decode(qos.keyexpr())
        return profile.reliability, profile.durability, profile.history_kind

    assert decoded(names.SENSOR_QOS) == (QosReliability.BEST_EFFORT, QosDurability.VOLATILE, QosHistoryKind.KEEP_LAST)
    assert decoded(names.LATCHED_QOS) == (
        QosReliability.RELIABLE,
        QosDurability.TRANSIENT_LOCAL,
        QosHistoryKind.KEEP_LAST,
    )
    assert QosProfile.decode(names.SENSOR_QOS.keyexpr()).history_depth == 5


def test_tokens_parse_back():
    token = names.entity_token(
        0,
        "abc",
        1,
        2,
        names.PUBLISHER,
        "/",
        "peisplan",
        "/peisplan/events",
        "std_msgs/msg/String",
        STRING_HASH,
        names.LATCHED_QOS,
    )
    entity = names.parse_token(token)
    assert (entity.kind, entity.node, entity.topic, entity.typename, entity.type_hash, entity.qos) == (
        "MP",
        "peisplan",
        "/peisplan/events",
        "std_msgs/msg/String",
        STRING_HASH,
        ":1:,1:,:,:,,",
    )
    node = names.parse_token(names.node_token(0, "abc", 1, "/", "peisplan_sim"))
    assert (node.kind, node.namespace, node.node, node.topic) == ("NN", "/", "peisplan_sim", None)
    assert names.parse_token("peis/pippi/x") is None and names.parse_token("@ros2_lv/x/y") is None


@given(st.integers(0, 2**63 - 1), st.integers(0, 2**63 - 1), st.binary(min_size=16, max_size=16))
def test_attachments_round_trip_and_read_in_an_independent_implementation(sequence, stamp, gid):
    data = names.attachment(sequence, stamp, gid)
    assert len(data) == 8 + 8 + 1 + 16
    assert names.parse_attachment(data) == (sequence, stamp, gid)
    try:
        from zenoh_ros2_sdk.attachment import Attachment
    except ImportError:
        return
    theirs = Attachment.from_bytes(data)
    assert (theirs.sequence_id, theirs.timestamp_ns, theirs.gid) == (sequence, stamp, gid)


def test_bad_attachments_are_refused():
    with pytest.raises(ValueError, match="a GID has 16 bytes"):
        names.attachment(1, 2, b"short")
    with pytest.raises(ValueError, match="at least 17 bytes"):
        names.parse_attachment(b"\0" * 5)
    with pytest.raises(ValueError, match="cut short"):
        names.parse_attachment(names.attachment(1, 2, bytes(16))[:-3])


def test_a_gid_is_the_xxh3_128_of_the_token_low_half_first():
    xxhash = pytest.importorskip("xxhash", reason="the ros2 fabric needs xxhash (pip install 'peisplan[zenoh]')")
    token = names.node_token(0, "abc", 0, "/", "peisplan")
    gid = names.gid(token)
    assert len(gid) == names.GID_SIZE
    value = xxhash.xxh3_128_intdigest(token.encode())
    assert int.from_bytes(gid, "little") == value  # low64 then high64, each little-endian
    assert gid == xxhash.xxh3_128_digest(token.encode())[::-1]
    assert names.gid(token + "x") != gid


def test_cdr_is_little_endian_with_its_encapsulation_header():
    data = types.serialize(types.message("std_msgs/msg/String", {"data": "hello"}), "std_msgs/msg/String")
    assert data == bytes.fromhex("0001000006000000") + b"hello\0"
    msg = types.deserialize(data, "std_msgs/msg/String")
    assert msg.data == "hello"


def test_messages_from_plain_data_and_back():
    twist = types.message("geometry_msgs/msg/Twist", {"linear": {"x": 0.3}, "angular": {"z": -0.5}})
    assert types.plain(twist) == {"linear": {"x": 0.3, "y": 0.0, "z": 0.0}, "angular": {"x": 0.0, "y": 0.0, "z": -0.5}}
    scan = types.message("sensor_msgs/msg/LaserScan", {"ranges": [1.0, 2.5], "range_max": 8.0})
    laser = "sensor_msgs/msg/LaserScan"
    back = types.plain(types.deserialize(types.serialize(scan, laser), laser))
    assert back["ranges"] == [1.0, 2.5] and back["range_max"] == 8.0 and back["header"]["frame_id"] == ""
    with pytest.raises(ValueError, match="has no field"):
        types.message("std_msgs/msg/String", {"text": "x"})
    assert types.seconds(types.stamp(12.25)) == 12.25
    assert math.isclose(types.quaternion_yaw(types.yaw_quaternion(2.5)), 2.5)
