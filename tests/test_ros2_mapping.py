"""Which ROS 2 type a channel's port domain travels as (peisplan.fabrics.ros2.mapping): the default
table, the encoders, a table of one's own (``--ros-types FILE``) and its located errors."""

import json

import pytest
from conftest import run_cli

from peisplan.errors import InputError
from peisplan.fabrics.ros2 import types
from peisplan.fabrics.ros2.fabric import channel_topic, parse_out_key
from peisplan.fabrics.ros2.mapping import DEFAULT_TABLE, ENCODERS, FALLBACK, NotEncodable, Table, frame_of, load_table


def _message(table, domain, value, t=1.5, frame="map"):
    """The message a value travels as, through CDR and back, as plain data."""
    typename = table.type_of(domain)
    msg = types.message(typename, table.encode(domain, value, t, frame))
    return typename, types.plain(types.deserialize(types.serialize(msg, typename), typename))


def test_every_type_of_the_default_table_is_known_and_written():
    for domain, typename in DEFAULT_TABLE.items():
        assert types.known(typename) and typename in ENCODERS, domain
    assert all(types.known(typename) for typename in ENCODERS)
    assert Table(DEFAULT_TABLE).type_of("no-such-domain") == FALLBACK == "std_msgs/msg/String"


def test_values_become_their_messages():
    table = Table(DEFAULT_TABLE)
    typename, msg = _message(table, "real-coordinates", [1.0, 2.0])
    assert typename == "geometry_msgs/msg/PointStamped"
    assert msg["point"] == {"x": 1.0, "y": 2.0, "z": 0.0}
    assert msg["header"] == {"stamp": {"sec": 1, "nanosec": 500_000_000}, "frame_id": "map"}
    typename, msg = _message(table, "radians", 0.25)
    assert (typename, msg) == ("std_msgs/msg/Float64", {"data": 0.25})
    typename, msg = _message(table, "planar-pose", [1.0, -2.0, 1.2], frame="pippi/odom")
    assert typename == "geometry_msgs/msg/PoseStamped" and msg["header"]["frame_id"] == "pippi/odom"
    assert msg["pose"]["position"]["y"] == -2.0 and abs(types.quaternion_yaw(msg["pose"]["orientation"]) - 1.2) < 1e-12
    typename, msg = _message(table, "planar-vel", [0.3, -0.1])
    assert msg["twist"]["linear"]["x"] == 0.3 and msg["twist"]["angular"]["z"] == -0.1
    typename, msg = _message(table, "tag-info", {"item": "milk", "odour": "fresh"})
    assert typename == FALLBACK and json.loads(msg["data"]) == {"item": "milk", "odour": "fresh"}
    scan = {"angles": [-1.0, 0.0, 1.0], "ranges": [2.0, 3.0, 8.0], "max_range": 8.0}
    typename, msg = _message(table, "distance", scan, frame="astrid/base_link")
    assert typename == "sensor_msgs/msg/LaserScan"
    assert (msg["angle_min"], msg["angle_max"], msg["angle_increment"], msg["range_max"]) == (-1.0, 1.0, 1.0, 8.0)
    assert msg["ranges"] == [2.0, 3.0, 8.0]


def test_values_a_type_cannot_carry_are_not_encodable():
    table = Table(DEFAULT_TABLE)
    for domain, value in (
        ("radians", "north"),
        ("radians", float("nan")),
        ("radians", True),
        ("real-coordinates", [1.0]),
        ("planar-pose", {"x": 1}),
        ("distance", [1.0, 2.0]),
    ):
        with pytest.raises(NotEncodable):
            table.encode(domain, value, 0.0, "map")


def test_a_table_of_ones_own_adds_to_the_default(tmp_path):
    path = tmp_path / "types.toml"
    path.write_text('[domains]\nimage = "sensor_msgs/msg/Image"\nradians = "std_msgs/msg/Float32"\n')
    table = load_table(str(path))
    assert table.type_of("image") == "sensor_msgs/msg/Image" and table.type_of("radians") == "std_msgs/msg/Float32"
    assert table.type_of("real-coordinates") == DEFAULT_TABLE["real-coordinates"]
    image = {"height": 1, "width": 2, "encoding": "mono8", "data": [7, 9]}
    typename, msg = _message(table, "image", image, frame="pippi/base_link")
    assert typename == "sensor_msgs/msg/Image" and msg["data"] == [7, 9] and msg["step"] == 2
    table.check_domains({"image", "radians"})
    with pytest.raises(InputError) as exc:
        table.check_domains({"radians"})
    assert exc.value.pos.line == 2 and "no port of the scenario's domain has the domain 'image'" in str(exc.value)


@pytest.mark.parametrize(
    "text, line, message",
    [
        (
            '[domains]\nradians = "std_msgs/msg/Float64"\nimage = "peis_msgs/msg/Picture"\n',
            3,
            "unknown ROS 2 message type 'peis_msgs/msg/Picture' for the domain 'image'",
        ),
        ('[domains]\nimage = "nav_msgs/msg/Path"\n', 2, "peisplan cannot write a port value as nav_msgs/msg/Path"),
        ("[domains]\nradians = 3\n", 2, "domains.radians must be a ROS 2 type name"),
        ('[types]\nradians = "std_msgs/msg/Float64"\n', 1, "unknown key 'types'"),
        ('title = "mine"\n', 1, "unknown key 'title'"),
        ("[domains]\nradians = \n", 2, "not TOML"),
        ("", 1, "needs a [domains] table"),
    ],
)
def test_mistakes_in_a_table_are_located(tmp_path, text, line, message):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(InputError) as exc:
        load_table(str(path))
    assert exc.value.pos.file == str(path) and exc.value.pos.line == line
    assert message in str(exc.value)


def test_a_bad_table_stops_execute_with_one_located_line(tmp_path, capsys):
    pytest.importorskip("zenoh", reason="the ros2 fabric needs eclipse-zenoh (pip install 'peisplan[zenoh]')")
    pytest.importorskip("xxhash", reason="the ros2 fabric needs xxhash (pip install 'peisplan[zenoh]')")
    path = tmp_path / "bad.toml"
    path.write_text('[domains]\n\nimage = "peis_msgs/msg/Picture"\n')
    code, out, err = run_cli(
        capsys,
        "execute",
        "scenarios/exp3-smell-fridge.toml",
        "--fabric",
        "ros2",
        "--ros-types",
        str(path),
        "--trace",
        str(tmp_path / "t.mcap"),
    )
    assert code == 2 and out == ""
    assert err.startswith(f"peisplan: error: {path}:3:1: unknown ROS 2 message type 'peis_msgs/msg/Picture'")
    assert err.count("\n") == 1
    code, _out, err = run_cli(
        capsys,
        "execute",
        "scenarios/exp3-smell-fridge.toml",
        "--fabric",
        "ros2",
        "--ros-types",
        str(tmp_path / "missing.toml"),
    )
    assert code == 2 and "cannot read the ROS 2 type table" in err


def test_channel_topics_and_frames():
    assert parse_out_key("peis/tracker/tracking-system/id32/out/pose,world,pippi:planar-pose") == (
        "tracker",
        ["pose", "world", "pippi"],
        "planar-pose",
    )
    assert channel_topic("tracker", ["pose", "world", "pippi"]) == "/peisplan/tracker/pose_world_pippi"
    assert channel_topic("lamp-kitchen", ["light", "kitchen"]) == "/peisplan/lamp_kitchen/light_kitchen"
    devices = {"pippi", "fridge"}
    assert frame_of(["world", "pippi"], devices) == "map"
    assert frame_of(["odom", "pippi"], devices) == "pippi/odom"
    assert frame_of(["pippi", "fridge"], devices) == "pippi/base_link"
    assert frame_of(["kitchen"], devices) == "kitchen" and frame_of([], devices) == ""
