"""The world: building the apartment, motion and walls, devices, manipulation, doors, determinism."""

import math

import pytest

from peisplan.sim import PathFollower, World, WorldError, acquire_facts, load_world_spec, sensors, undock_path


@pytest.fixture
def spec():
    return load_world_spec({"base": "peis-home"})


@pytest.fixture
def world(spec):
    w = World(spec, step=0.1, seed=3)
    yield w
    w.close()


def drive(world, robot, path, *, reverse=False, limit=120.0, speed=0.3):
    follower = PathFollower(path, max_speed=speed, reverse=reverse)
    end = world.time + limit
    while world.time < end:
        v, omega = follower.command(world.pose(robot))
        world.set_wheel_command(robot, v, omega)
        if follower.done:
            return True
        world.step()
    return False


def test_default_apartment_builds_and_worlds_coexist(spec):
    a, b = World(spec, step=0.1), World(spec, step=0.05)
    try:
        assert a.robots() == ["astrid", "emil", "pippi"]
        a.set_wheel_command("pippi", 0.3, 0.0)
        a.step(10)
        assert a.time == pytest.approx(1.0)
        assert b.time == 0.0 and b.pose("pippi") == pytest.approx((0.7, 0.7, math.radians(45)))
        assert a.pose("pippi")[0] > 0.9
        kinds = {item["kind"] for item in a.scene()}
        assert {"wall", "furniture", "device", "lamp", "person", "object", "robot"} <= kinds
    finally:
        a.close()
        b.close()


def test_walls_stop_motion(world):
    world.set_pose("emil", 1.0, 2.0, math.pi)  # facing the west wall (inner face at x = 0.05)
    world.set_wheel_command("emil", 0.3, 0.0)
    world.step(60)
    x, y, _ = world.pose("emil")
    assert x == pytest.approx(0.25, abs=0.01) and y == pytest.approx(2.0)
    assert world.is_blocked("emil")
    contacts = sensors.bumpers(world, "emil")["contacts"]
    assert contacts[0] and not any(contacts[4:13])  # segment 0 is straight ahead
    world.set_wheel_command("emil", 0.0, 1.0)  # turning against a wall is always possible
    world.step(5)
    assert abs(world.pose("emil")[2]) == pytest.approx(math.pi - 0.5, abs=1e-6)
    assert world.pose("emil")[0] == pytest.approx(x)


def test_robot_drives_from_living_room_to_kitchen_through_the_door(world):
    path = world.plan_path("pippi", "kitchen")
    assert [3.6, 2.7] in [[round(w[0], 6), round(w[1], 6)] for w in path]  # through door1's centre
    assert drive(world, "pippi", path)
    facts = acquire_facts(world)
    assert "(in pippi = kitchen)" in facts and "(in pippi = living-room)" not in facts


def test_docking_and_undocking(world):
    assert world.docked_at("astrid") == "charger"
    assert drive(world, "astrid", undock_path(world.spec, "charger"), reverse=True)
    assert world.docked_at("astrid") is None
    assert drive(world, "astrid", world.plan_path("astrid", "fridge"), limit=200)
    assert world.docked_at("astrid") == "fridge"
    facts = acquire_facts(world)
    assert "(docked astrid fridge)" in facts and "(at astrid = fridge)" in facts


def test_fridge_door_opens_and_closes_over_time(world):
    assert "(open fridge)" not in acquire_facts(world)
    assert world.fridge_door("fridge", "open")["ok"]
    world.step(10)
    assert 0 < world.door_angle("fridge") < 110 and not world.is_open("fridge")
    world.step(20)
    assert world.is_open("fridge") and "(open fridge)" in acquire_facts(world)
    world.fridge_door("fridge", "close")
    world.step(30)
    assert world.door_angle("fridge") == 0.0 and "(open fridge)" not in acquire_facts(world)
    assert not world.fridge_door("fridge", "wobble")["ok"]


def test_fridge_door_stalls_against_a_robot(world):
    world.set_pose("pippi", 5.45, 3.3, 0.0)  # in the door's swing
    world.fridge_door("fridge", "open")
    world.step(40)
    assert 0 < world.door_angle("fridge") < 110


def test_lamp_off_darkens_the_kitchen(world):
    assert "(light kitchen)" in acquire_facts(world)
    world.set_lamp("lamp-kitchen", False)
    facts = acquire_facts(world)
    assert "(light kitchen)" not in facts and "(light living-room)" in facts
    assert world.light_level("kitchen") == 0.0
    world.set_lamp("lamp-kitchen", True)
    assert "(light kitchen)" in acquire_facts(world)


def test_gripper_pick_give_and_put_down(world):
    assert not world.pick("astrid", "book1")["ok"]  # far away in the living-room
    assert world.set_pose("astrid", 4.4, 3.15, math.pi / 2)["ok"]  # at the kitchen table
    assert not world.pick("pippi", "book1")["ok"]  # no gripper
    assert world.pick("astrid", "book1")["ok"]
    assert "(have-object astrid book1)" in acquire_facts(world)
    world.set_wheel_command("astrid", -0.2, 0.0)
    world.step(5)
    bx, by, bz = world.position("book1")
    ax, ay, _ = world.pose("astrid")
    assert (bx, by) == pytest.approx((ax, ay)) and bz > 1.12
    assert world.put_down("astrid", "book1")["ok"]
    assert world.holder_of("book1") is None and world.position("book1")[2] == pytest.approx(0.015)


def test_fridge_manipulator_hands_milk_to_a_docked_robot(world):
    assert world.pick("fridge", "milk")["ok"]  # the manipulator reaches inside, door or not
    assert world.set_pose("astrid", 5.6, 3.3, math.pi / 2)["ok"]
    assert world.docked_at("astrid") == "fridge"
    refused = world.give("fridge", "astrid", "milk")
    assert not refused["ok"] and "closed" in refused["reason"]
    world.set_pose("astrid", 5.6, 2.7, math.pi / 2)  # the door cannot swing through a docked robot
    world.fridge_door("fridge", "open")
    world.step(30)
    assert world.set_pose("astrid", 5.6, 3.3, math.pi / 2)["ok"]
    assert world.give("fridge", "astrid", "milk")["ok"]
    facts = acquire_facts(world)
    assert "(have-object astrid milk)" in facts and "(have-object fridge milk)" not in facts


def test_blocked_door_stops_robots_and_planning(world):
    world.block_door("door1")
    facts = acquire_facts(world)
    assert "(blocked door1)" in facts and "(conn kitchen living-room)" not in facts
    assert "(connects door1 kitchen living-room)" in facts
    with pytest.raises(WorldError, match="no open way"):
        world.plan_path("pippi", "kitchen")
    world.set_pose("pippi", 3.2, 2.7, 0.0)
    world.set_wheel_command("pippi", 0.3, 0.0)
    world.step(30)
    assert world.pose("pippi")[0] < 3.6 - 0.05 - 0.2 + 1e-3 and world.room_of("pippi") == "living-room"
    world.unblock_door("door1")
    assert world.plan_path("pippi", "kitchen")


def test_remove_robot(world):
    world.remove_robot("pippi")
    facts = acquire_facts(world)
    assert not any("pippi" in f for f in facts)
    with pytest.raises(WorldError):
        world.pose("pippi")


def test_unknown_names_raise_world_error(world):
    for call in (
        lambda: world.pose("bob"),
        lambda: world.set_lamp("sun", True),
        lambda: world.fridge_door("tracker", "open"),
        lambda: sensors.laser(world, "pippi"),
        lambda: world.block_door("door9"),
    ):
        with pytest.raises(WorldError):
            call()


def run(spec, seed, step=0.1):
    with World(spec, step=step, seed=seed) as w:
        out = []
        follower = PathFollower(w.plan_path("emil", "bedroom"), max_speed=0.3)
        for _ in range(150):
            odo = sensors.odometry(w, "emil")
            v, omega = follower.command((odo["x"], odo["y"], odo["theta"]))
            w.set_wheel_command("emil", v, omega)
            w.step()
            out.append(
                (w.pose("emil"), odo, sensors.laser(w, "emil")["ranges"][::30], sensors.camera(w, "emil")["detections"])
            )
        return out, acquire_facts(w)


def test_same_seed_and_step_give_identical_runs(spec):
    first, second = run(spec, 5), run(spec, 5)
    assert first == second
    other, _ = run(spec, 6)
    assert other != first[0]  # noise (here odometry-driven control) depends on the seed
