"""``peisplan ros2-sim SCENARIO``: serve the scenario's pybullet world as ROS 2 topics (docs/ros2.md)."""

from __future__ import annotations

import signal
import threading

import click

from ...fabrics.ros2 import OPTIONS, check_endpoint
from ...fabrics.ros2.rmw import DEFAULT_ROUTER

_DOMAIN = next(o for o in OPTIONS if o.flag == "--ros-domain-id")


@click.command("ros2-sim")
@click.argument("scenario", type=click.Path())
@click.option(
    "--connect",
    metavar="ENDPOINT",
    default=DEFAULT_ROUTER,
    show_default=True,
    help="The Zenoh router (rmw_zenohd) to connect to.",
)
@click.option(
    "--spawn-router", is_flag=True, help="Be the Zenoh router (on the --connect endpoint) when none answers there."
)
@click.option(
    "--ros-domain-id",
    type=_DOMAIN.type,
    default=0,
    envvar="ROS_DOMAIN_ID",
    show_envvar=True,
    metavar="N",
    help="The ROS 2 domain (default: ROS_DOMAIN_ID, else 0).",
)
@click.option(
    "--real-time-factor",
    type=click.FloatRange(min=0, min_open=True),
    default=1.0,
    show_default=True,
    help="Simulated seconds per second of this machine's clock.",
)
@click.option("--seed", type=click.IntRange(min=0), help="Seed of the sensor noise (overrides [simulation] seed).")
@click.option(
    "--duration",
    type=click.FloatRange(min=0, min_open=True),
    metavar="SECONDS",
    help="Stop after this much simulated time (default: run until interrupted).",
)
def ros2_sim_command(scenario, connect, spawn_router, ros_domain_id, real_time_factor, seed, duration):
    """Serve a scenario's simulated world as ROS 2 topics (cmd_vel in; odom, scan, /tf, /clock out) over rmw_zenoh."""
    from ...execute.scenario import load_execution
    from ...fabrics.base import require_module
    from ...fabrics.ros2.rmw import EXTRA, Context
    from .sim import Simulator, describe

    try:
        endpoint = check_endpoint(connect)
    except ValueError as exc:
        raise click.UsageError(str(exc)) from None
    execution = load_execution(scenario)
    for module in ("zenoh", "xxhash"):
        require_module(module, EXTRA, "peisplan ros2-sim")
    try:
        from .sim import pybullet_spec

        pybullet_spec(execution)
    except ValueError as exc:
        raise click.UsageError(str(exc)) from None
    context = Context(connect=endpoint, domain_id=ros_domain_id, spawn_router=spawn_router)
    stop = threading.Event()
    previous = signal.signal(signal.SIGTERM, lambda *_: stop.set())
    try:
        simulator = Simulator(execution, context, real_time_factor=real_time_factor, seed=seed)
        click.echo(describe(execution, context) + "; Ctrl-C stops it", err=True)
        try:
            reached = simulator.run(duration=duration, stop=stop)
        except KeyboardInterrupt:
            reached = simulator.world.time
        finally:
            simulator.close()
        click.echo(
            f"ros2-sim: stopped at {reached:.1f} s simulated, {simulator.commands} wheel commands taken", err=True
        )
    finally:
        signal.signal(signal.SIGTERM, previous)
        context.close()
