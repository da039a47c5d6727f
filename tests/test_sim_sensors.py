"""Sensor models: laser, sonars, odometry, compass, camera detections, ceiling tracker, nose, RFID, light."""

import math

import pytest

from peisplan.sim import World, WorldError, load_world_spec, sensors


@pytest.fixture
def world():
    w = World(load_world_spec({"base": "peis-home"}), step=0.1, seed=1)
    yield w
    w.close()


def names(reading):
    return {d["name"] for d in reading["detections"]}


def test_laser_measures_the_wall_ahead(world):
    world.set_pose("emil", 1.0, 2.0, math.pi)
    scan = sensors.laser(world, "emil")
    assert len(scan["ranges"]) == 181 and scan["angles"][90] == pytest.approx(0.0)
    assert scan["ranges"][90] == pytest.approx(0.95, abs=0.05)  # inner face of the west wall
    assert all(0.0 <= r <= scan["max_range"] for r in scan["ranges"])


def test_sonars_ring_and_carried_sensors_only(world):
    reading = sensors.sonars(world, "pippi")
    assert len(reading["ranges"]) == 16 and reading["angles"][4] == pytest.approx(math.pi / 2)
    with pytest.raises(WorldError, match="carries no laser"):
        sensors.laser(world, "pippi")


def test_odometry_drifts_from_the_truth_but_stays_close(world):
    world.set_wheel_command("emil", 0.3, 0.2)
    world.step(50)
    odo, truth = sensors.odometry(world, "emil"), world.pose("emil")
    error = math.hypot(odo["x"] - truth[0], odo["y"] - truth[1])
    assert 0.0 < error < 0.1
    assert odo["v"] == pytest.approx(0.3, rel=0.1)


def test_compass_is_noisy_heading(world):
    readings = [sensors.compass(world, "pippi")["heading"] for _ in range(50)]
    assert len(set(readings)) > 1
    assert sum(readings) / len(readings) == pytest.approx(math.radians(45), abs=math.radians(1.5))


def test_camera_sees_the_door_in_view_and_not_through_a_wall(world):
    world.set_pose("pippi", 4.3, 2.6, math.atan2(2.7 - 2.6, 3.6 - 4.3))  # in the kitchen, facing door1
    seen = sensors.camera(world, "pippi")["detections"]
    door = next(d for d in seen if d["name"] == "door1")
    assert door["kind"] == "door" and door["range"] == pytest.approx(0.71, abs=0.05)
    assert abs(door["bearing"]) < math.radians(5)
    world.set_pose("pippi", 4.3, 2.6, math.atan2(1.4 - 2.6, 3.6 - 4.3))  # facing door2, behind the kitchen wall
    assert "door2" not in names(sensors.camera(world, "pippi"))
    world.set_pose("pippi", 4.3, 2.6, 0.0)  # door1 now behind her
    assert "door1" not in names(sensors.camera(world, "pippi"))


def test_camera_min_range_hides_distance_and_light_is_needed():
    w = World(
        load_world_spec({"base": "peis-home", "robots": {"emil": {"sensors": {"camera": {"min_range": 2.0}}}}}),
        step=0.1,
    )
    try:
        w.set_pose("emil", 1.5, 2.4, math.pi)
        w.set_pose("pippi", 0.7, 2.4, 0.0)  # 0.8 m in front of Emil
        pippi = next(d for d in sensors.camera(w, "emil")["detections"] if d["name"] == "pippi")
        assert pippi["range"] is None and abs(pippi["bearing"]) < math.radians(5)
        w.set_lamp("lamp-living-room", False)
        assert sensors.camera(w, "emil")["detections"] == []
    finally:
        w.close()


def test_stereo_camera_gives_positions():
    w = World(load_world_spec({"base": "peis-home", "robots": {"emil": {"sensors": {"stereocamera": {}}}}}), step=0.1)
    try:
        w.set_pose("emil", 1.5, 2.4, math.pi)
        w.set_pose("pippi", 0.7, 2.4, 0.0)
        pippi = next(d for d in sensors.camera(w, "emil", "stereocamera")["detections"] if d["name"] == "pippi")
        assert pippi["position"] == pytest.approx([0.8, 0.0], abs=0.1)
    finally:
        w.close()


def test_tracker_reports_only_robots_in_covered_lit_rooms(world):
    world.set_pose("pippi", 4.8, 1.5, 0.0)  # bedroom: not covered
    world.set_pose("emil", 4.8, 2.6, 0.0)  # kitchen: covered
    tracks = {t["name"]: t for t in sensors.tracker(world, "tracker")["tracks"]}
    assert "pippi" not in tracks and {"emil", "astrid", "alex"} <= set(tracks)
    assert tracks["emil"]["room"] == "kitchen"
    assert (tracks["emil"]["x"], tracks["emil"]["y"]) == pytest.approx((4.8, 2.6), abs=0.15)
    world.set_lamp("lamp-kitchen", False)
    assert "emil" not in {t["name"] for t in sensors.tracker(world, "tracker")["tracks"]}


def test_nose_smells_inside_the_open_fridge_only_when_docked(world):
    world.fridge_door("fridge", "open")
    world.step(30)
    world.set_pose("pippi", 5.6, 2.9, math.pi / 2)
    assert sensors.nose(world, "pippi")["readings"] == []  # not docked
    world.set_pose("pippi", 5.6, 3.3, math.pi / 2)
    readings = {r["object"]: r for r in sensors.nose(world, "pippi")["readings"]}
    assert readings["milk"]["odour"] == "fresh" and readings["fish"]["odour"] == "rotten"
    assert readings["milk"]["strength"] > 0
    world.set_pose("pippi", 5.6, 2.7, math.pi / 2)
    world.fridge_door("fridge", "close")
    world.step(30)
    world.set_pose("pippi", 5.6, 3.3, math.pi / 2)
    assert sensors.nose(world, "pippi")["readings"] == []  # the closed door keeps the smell in


def test_rfid_and_light_sensor(world):
    assert [t["object"] for t in sensors.rfid(world, "fridge")["tags"]] == ["fish", "milk"]
    assert sensors.rfid(world, "table")["tags"] == [{"object": "book1", "tag": {"item": "book", "color": "red"}}]
    assert sensors.light(world, "als") == {"time": 0.0, "room": "living-room", "level": 1.0, "lit": True}
    assert sensors.read(world, "tracker", "tracker")["tracks"]
