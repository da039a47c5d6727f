"""``peisplan agent`` and ``peisplan world-server``: the processes of a distributed run, by hand.

Both load the scenario (the same file as the configurator's), open a session of the network
fabric (``--fabric``, Zenoh unless told) on the endpoints given and serve until interrupted (Ctrl-C,
SIGTERM) or told to exit. Importing this module imports no fabric; running either command without
what the fabric needs is the one-line error naming the optional extra (exit status 2).
"""

from __future__ import annotations

import os
import signal

import click

from .. import fabrics
from ..cli.lazy import input_options
from ..execute.cli import FabricChoice
from ..fabrics.base import DEFAULT_LEASE_MS

# Endpoints in the locator syntax of Zenoh, the default fabric (another fabric checks its own).
AGENT_LISTEN = "tcp/127.0.0.1:0"
WORLD_LISTEN = "tcp/127.0.0.1:7447"


def _endpoints(ctx, spec, listen, connect):
    """``--listen`` and ``--connect`` as the fabric checks them (a bad one is a usage error naming it)."""
    params = {p.name: p for p in ctx.command.params}
    checked = []
    for name, values in (("listen", (listen,)), ("connect", connect)):
        try:
            checked.append(tuple(spec.check_endpoint(v) for v in values))
        except ValueError as exc:
            raise click.BadParameter(str(exc), ctx=ctx, param=params[name]) from None
    return checked[0][0], checked[1]


def _interrupt(_signum, _frame):
    raise KeyboardInterrupt


def _serve(label: str, make, scenario: str, *, fabric, listen, connect, lease, exit_with_parent, hosts=(),
           journal=False):
    from ..execute.scenario import load_execution

    spec = fabrics.get(fabric)
    listen, connect = _endpoints(click.get_current_context(), spec, listen, connect)
    spec.require(f"peisplan {label.split()[0]}")
    execution = load_execution(scenario)
    parent = os.getppid() if exit_with_parent else None
    signal.signal(signal.SIGTERM, _interrupt)
    network = spec.open(listen=listen, connect=connect, hosts=hosts, journal=journal, lease_ms=lease)
    try:
        server = make(execution, network)
        click.echo(f"peisplan {label}: serving {execution.name} on {listen} (session {network.src})", err=True)
        server.serve_forever(parent=parent)
    except KeyboardInterrupt:
        pass
    finally:
        network.close()


def _network_options(default_listen: str):
    def decorate(f):
        f = click.option("--exit-with-parent", is_flag=True, hidden=True,
                         help="Leave when the process that started this one is gone (--spawn).")(f)
        f = click.option("--fabric", type=FabricChoice(separate_processes=True), default=fabrics.DEFAULT_DISTRIBUTED,
                         show_default=True, help="The network fabric (the configurator's --fabric).")(f)
        f = click.option("--lease", type=click.IntRange(min=100), default=DEFAULT_LEASE_MS, show_default=True,
                         metavar="MS", help="Zenoh link lease: how long a frozen peer still looks alive.")(f)
        f = click.option("--connect", multiple=True, metavar="ENDPOINT",
                         help="A peer to connect to, e.g. tcp/192.168.1.10:7447 (repeatable).")(f)
        f = click.option("--listen", default=default_listen, show_default=True,
                         metavar="ENDPOINT", help="Where this process listens.")(f)
        f = input_options(f)
        return click.option("--scenario", required=True, type=click.Path(), metavar="FILE",
                            help="The scenario (the same file as the configurator's).")(f)
    return decorate


@click.command("agent")
@click.option("--device", required=True, metavar="NAME", help="The robot or device whose functionalities run here.")
@_network_options(AGENT_LISTEN)
def agent_command(device, scenario, listen, connect, lease, fabric, exit_with_parent):
    """Run one device's functionalities in this process (a PEIS-kernel on Zenoh)."""
    from .agent import Agent

    device = device.lower()
    _serve(f"agent {device}", lambda ex, network: Agent(ex, device, network), scenario, fabric=fabric, listen=listen,
           connect=connect, lease=lease, exit_with_parent=exit_with_parent, hosts=(device,), journal=True)


@click.command("world-server")
@_network_options(WORLD_LISTEN)
def world_server_command(scenario, listen, connect, lease, fabric, exit_with_parent):
    """Serve the scenario's simulated world (sensors, actuators, the clock) over Zenoh."""
    from .worldserver import WorldServer

    _serve("world-server", WorldServer, scenario, fabric=fabric, listen=listen, connect=connect, lease=lease,
           exit_with_parent=exit_with_parent)
