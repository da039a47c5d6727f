"""Route planning over rooms and doors, detours around furniture, and the pose-driven controllers."""

import math

import numpy as np
import pytest

from peisplan.sim import PathFollower, WorldError, load_world_spec, plan_path, steer_to, undock_path
from peisplan.sim.geometry import segment_free
from peisplan.sim.spec import static_footprints


@pytest.fixture
def spec():
    return load_world_spec({"base": "peis-home"})


def test_route_passes_door_centres_straight(spec):
    path = plan_path(spec, (0.7, 0.7), "bed", radius=0.2)
    points = [tuple(round(v, 6) for v in wp[:2]) for wp in path]
    k = points.index((3.6, 1.4))  # door2's centre, after a detour around the sofa and Alex
    assert points[k - 1 : k + 2] == [(3.1, 1.4), (3.6, 1.4), (4.1, 1.4)]
    assert k > 1
    assert path[-1] == pytest.approx([5.0, 1.45, -math.pi / 2])


def test_dockable_place_adds_an_aligned_approach(spec):
    path = plan_path(spec, (1.0, 2.0), "fridge", radius=0.25)
    assert path[-2] == pytest.approx([5.6, 2.7, math.pi / 2]) and path[-1] == pytest.approx([5.6, 3.3, math.pi / 2])
    (back,) = undock_path(spec, "fridge")
    assert back[:2] == pytest.approx([5.6, 2.7]) and back[2] is None


def test_detours_around_furniture(spec):
    path = plan_path(spec, (1.0, 1.0), (3.2, 0.3), radius=0.2)
    assert len(path) > 1
    fps = static_footprints(spec)
    legs = [(1.0, 1.0)] + [tuple(wp[:2]) for wp in path]
    assert all(segment_free(a, b, fps, 0.2) for a, b in zip(legs, legs[1:]))


def test_blocked_doors_and_unknown_targets(spec):
    with pytest.raises(WorldError, match="no open way"):
        plan_path(spec, (0.7, 0.7), "kitchen", radius=0.2, blocked=["door1"])
    with pytest.raises(WorldError):
        plan_path(spec, (0.7, 0.7), "attic", radius=0.2)
    with pytest.raises(WorldError):
        plan_path(spec, (-5.0, 0.7), "kitchen", radius=0.2)


def test_steer_turns_on_the_spot_then_drives():
    v, omega = steer_to((0.0, 0.0, 0.0), (0.0, 1.0), max_speed=0.3, max_turn=1.0)
    assert v == 0.0 and omega == 1.0
    v, omega = steer_to((0.0, 0.0, math.pi / 2), (0.0, 1.0), max_speed=0.3, max_turn=1.0)
    assert v == pytest.approx(0.3) and omega == pytest.approx(0.0)
    v, _ = steer_to((0.0, 0.0, -math.pi / 2), (0.0, 1.0), max_speed=0.3, max_turn=1.0, reverse=True)
    assert v == pytest.approx(-0.3)


def test_follower_reaches_a_pose_with_a_simulated_unicycle():
    follower = PathFollower([[1.0, 0.0, None], [1.0, 1.0, math.pi]], max_speed=0.3)
    pose = np.array([0.0, 0.0, 0.0])
    for _ in range(600):
        v, omega = follower.command(pose)
        if follower.done:
            break
        pose += [v * 0.05 * math.cos(pose[2]), v * 0.05 * math.sin(pose[2]), omega * 0.05]
    assert follower.done
    assert pose[:2] == pytest.approx([1.0, 1.0], abs=0.05)
    assert math.cos(pose[2] - math.pi) > math.cos(math.radians(4))
