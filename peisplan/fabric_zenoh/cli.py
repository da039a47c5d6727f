"""``peisplan agent`` and ``peisplan world-server``: the processes of a distributed run, by hand.

Both load the scenario (the same file as the configurator's), open a Zenoh peer session on the
endpoints given and serve until interrupted (Ctrl-C, SIGTERM) or told to exit. Importing this
module does not import ``zenoh``; running either command without it is the one-line error naming
the optional extra (exit status 2).
"""

from __future__ import annotations

import os
import signal

import click

from .config import DEFAULT_LEASE_MS, DEFAULT_LISTEN, check_endpoint

WORLD_LISTEN = "tcp/127.0.0.1:7447"


def _endpoint(_ctx, _param, value):
    try:
        if isinstance(value, tuple):
            return tuple(check_endpoint(v) for v in value)
        return None if value is None else check_endpoint(value)
    except ValueError as exc:
        raise click.BadParameter(str(exc)) from None


def _interrupt(_signum, _frame):
    raise KeyboardInterrupt


def _serve(label: str, make, scenario: str, *, listen, connect, lease, exit_with_parent, hosts=(), journal=False):
    from ..execute.scenario import load_execution
    from . import require_zenoh

    require_zenoh(f"peisplan {label.split()[0]}")
    execution = load_execution(scenario)
    from .fabric import ZenohFabric

    parent = os.getppid() if exit_with_parent else None
    signal.signal(signal.SIGTERM, _interrupt)
    fabric = ZenohFabric(listen=listen, connect=connect, hosts=hosts, journal=journal, lease_ms=lease)
    try:
        server = make(execution, fabric)
        click.echo(f"peisplan {label}: serving {execution.name} on {listen} (session {fabric.src})", err=True)
        server.serve_forever(parent=parent)
    except KeyboardInterrupt:
        pass
    finally:
        fabric.close()


def _network_options(default_listen: str):
    def decorate(f):
        f = click.option("--exit-with-parent", is_flag=True, hidden=True,
                         help="Leave when the process that started this one is gone (--spawn).")(f)
        f = click.option("--lease", type=click.IntRange(min=100), default=DEFAULT_LEASE_MS, show_default=True,
                         metavar="MS", help="Zenoh link lease: how long a frozen peer still looks alive.")(f)
        f = click.option("--connect", multiple=True, callback=_endpoint, metavar="ENDPOINT",
                         help="A peer to connect to, e.g. tcp/192.168.1.10:7447 (repeatable).")(f)
        f = click.option("--listen", default=default_listen, show_default=True, callback=_endpoint,
                         metavar="ENDPOINT", help="Where this process listens.")(f)
        return click.option("--scenario", required=True, type=click.Path(), metavar="FILE",
                            help="The scenario (the same file as the configurator's).")(f)
    return decorate


@click.command("agent")
@click.option("--device", required=True, metavar="NAME", help="The robot or device whose functionalities run here.")
@_network_options(DEFAULT_LISTEN)
def agent_command(device, scenario, listen, connect, lease, exit_with_parent):
    """Run one device's functionalities in this process (a PEIS-kernel on Zenoh)."""
    from .agent import Agent

    device = device.lower()
    _serve(f"agent {device}", lambda ex, fabric: Agent(ex, device, fabric), scenario, listen=listen,
           connect=connect, lease=lease, exit_with_parent=exit_with_parent, hosts=(device,), journal=True)


@click.command("world-server")
@_network_options(WORLD_LISTEN)
def world_server_command(scenario, listen, connect, lease, exit_with_parent):
    """Serve the scenario's simulated world (sensors, actuators, the clock) over Zenoh."""
    from .worldserver import WorldServer

    _serve("world-server", WorldServer, scenario, listen=listen, connect=connect, lease=lease,
           exit_with_parent=exit_with_parent)
