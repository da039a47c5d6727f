"""The Experiment 8 story ("get the milk", thesis 7.5.1) driven directly on the world, as a benchmark.

Astrid undocks from the charger, drives to the kitchen and docks at the fridge while the fridge opens
its door and its manipulator picks up the milk; the fridge hands the milk over, Astrid undocks, the
door closes while she returns to the sofa and gives the milk to the person there. Sensors are read
at a few Hz as a deployed configuration would. ``python -m peisplan.sim.story`` prints the
measured real-time factor as JSON; the story runs at the thesis robots' modest speed so that it
lasts about as long as the thesis run (230 s).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import time

from . import sensors
from .acquire import acquire_facts
from .navigation import PathFollower, undock_path
from .spec import load_world_spec
from .world import World

PHASES = ("undock-charger", "goto-kitchen", "dock-fridge", "handover", "undock-fridge", "goto-sofa", "deliver")


def _drive(world: World, robot: str, follower: PathFollower, tick, limit: float) -> bool:
    """Step until the follower is done (True) or ``limit`` simulated seconds pass (False)."""
    end = world.time + limit
    while world.time < end:
        v, omega = follower.command(world.pose(robot))
        world.set_wheel_command(robot, v, omega)
        if follower.done:
            world.stop(robot)
            return True
        world.step()
        tick()
    world.stop(robot)
    return False


def run_get_milk(
    *, step: float = 0.1, seed: int = 0, sensor_hz: float = 5.0, speed: float = 0.06, world_table: dict | None = None
) -> dict:
    """Run the story; return timings, phase end times, the final facts and a trajectory digest."""
    spec = load_world_spec(world_table or {"base": "peis-home"})
    robot = "astrid"
    started = time.perf_counter()
    world = World(spec, step=step, seed=seed)
    every = max(1, round(1.0 / (sensor_hz * step)))
    reads = {"n": 0, "ticks": 0}
    trajectory: list[tuple[float, float, float]] = []

    def tick() -> None:
        reads["ticks"] += 1
        if reads["ticks"] % every:
            return
        sensors.laser(world, robot)
        sensors.odometry(world, robot)
        sensors.camera(world, robot)
        sensors.tracker(world, "tracker")
        sensors.sonars(world, robot)
        reads["n"] += 5
        trajectory.append(world.pose(robot))

    def wait(seconds: float, until=lambda: False) -> None:
        end = world.time + seconds
        while world.time < end and not until():
            world.step()
            tick()

    phases: dict[str, float] = {}
    ok = True
    turn = math.radians(45)
    follow = dict(max_speed=speed, max_turn=turn)
    try:
        ok &= _drive(world, robot, PathFollower(undock_path(spec, "charger"), reverse=True, **follow), tick, 60)
        phases["undock-charger"] = world.time
        world.fridge_door("fridge", "open")  # door and manipulator work in parallel with the drive
        ok &= world.pick("fridge", "milk")["ok"]
        path = world.plan_path(robot, "kitchen")
        ok &= _drive(world, robot, PathFollower(path, **follow), tick, 200)
        phases["goto-kitchen"] = world.time
        ok &= _drive(world, robot, PathFollower(world.plan_path(robot, "fridge"), **follow), tick, 120)
        ok &= world.docked_at(robot) == "fridge"
        phases["dock-fridge"] = world.time
        wait(5.0)  # the manipulator reaches out
        ok &= world.give("fridge", robot, "milk")["ok"]
        phases["handover"] = world.time
        ok &= _drive(world, robot, PathFollower(undock_path(spec, "fridge"), reverse=True, **follow), tick, 60)
        phases["undock-fridge"] = world.time
        world.fridge_door("fridge", "close")
        ok &= _drive(world, robot, PathFollower(world.plan_path(robot, "sofa"), **follow), tick, 200)
        phases["goto-sofa"] = world.time
        ok &= world.give(robot, "alex", "milk")["ok"]
        phases["deliver"] = world.time
        facts = acquire_facts(world)
    finally:
        world.close()
    wall = time.perf_counter() - started
    return {
        "ok": bool(ok),
        "step": step,
        "seed": seed,
        "sensor_hz": sensor_hz,
        "sim_time": phases["deliver"],
        "wall_time": wall,
        "real_time_factor": phases["deliver"] / wall,
        "sensor_reads": reads["n"],
        "phases": phases,
        "facts": facts,
        "trajectory_digest": hashlib.sha256(repr(trajectory).encode()).hexdigest()[:16],
        "final_pose": list(trajectory[-1]),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="Benchmark the Experiment 8 story on the simulated PEIS-Home.")
    parser.add_argument("--step", type=float, default=0.1)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--sensor-hz", type=float, default=5.0)
    parser.add_argument("--speed", type=float, default=0.06)
    args = parser.parse_args(argv)
    result = run_get_milk(step=args.step, seed=args.seed, sensor_hz=args.sensor_hz, speed=args.speed)
    result.pop("facts")
    print(json.dumps(result, indent=2, allow_nan=False))
    return 0 if result["ok"] else 1


if __name__ == "__main__":
    raise SystemExit(main())
