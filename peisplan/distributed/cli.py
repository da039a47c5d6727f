"""``peisplan agent`` and ``peisplan world-server``: the processes of a distributed run, by hand.

Both load the scenario (the same file as the configurator's), open a session of the network
fabric (``--fabric``, Zenoh unless told) on the endpoints given and serve runs, one at a time, until
interrupted (Ctrl-C, SIGTERM) or told to exit. They say on stderr where they listen (with the port
the system gave, for ``…:0``) — and with ``--report-endpoint`` also on stdout, as one JSON line
``{"endpoints": [...], "src": ...}``; ``--connect-stdin`` reads more endpoints to connect to from a
line on stdin, once the scenario is loaded. ``--spawn`` uses both (hidden options). Importing this
module imports no fabric; running either command without what the fabric needs is the one-line
error naming the optional extra (exit status 2).
"""

from __future__ import annotations

import json
import os
import signal
import sys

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


def _config(ctx, spec, config):
    """``--zenoh-config`` as the fabric checks it (a bad file is a usage error naming it)."""
    if config is None:
        return None
    try:
        return spec.check_config(config)
    except ValueError as exc:
        params = {p.name: p for p in ctx.command.params}
        raise click.BadParameter(str(exc), ctx=ctx, param=params["zenoh_config"]) from None


def _endpoints_from_stdin(ctx, spec) -> tuple:
    """``--connect-stdin``: the endpoints of one JSON line ``{"connect": [...]}`` on stdin (--spawn)."""
    line = sys.stdin.readline()
    try:
        endpoints = json.loads(line)["connect"]
        return tuple(spec.check_endpoint(e) for e in endpoints)
    except (ValueError, KeyError, TypeError):
        raise click.UsageError(
            f'--connect-stdin: expected a line {{"connect": [ENDPOINT, ...]}}, got {line[:80]!r}', ctx=ctx
        ) from None


def _serve(
    label: str,
    make,
    scenario: str,
    *,
    fabric,
    listen,
    connect,
    lease,
    exit_with_parent,
    report_endpoint,
    connect_stdin,
    zenoh_config,
    hosts=(),
    journal=False,
):
    from ..execute.scenario import load_execution

    spec = fabrics.get(fabric)
    ctx = click.get_current_context()
    listen, connect = _endpoints(ctx, spec, listen, connect)
    spec.require(f"peisplan {label.split()[0]}")
    config = _config(ctx, spec, zenoh_config)
    parent = os.getppid() if exit_with_parent else None
    signal.signal(signal.SIGTERM, _interrupt)
    try:
        execution = None
        if connect_stdin:  # load the scenario while the world server starts, then hear where it is
            execution = load_execution(scenario)
            connect += _endpoints_from_stdin(ctx, spec)
        network = spec.open(
            listen=listen,
            connect=connect,
            hosts=hosts,
            journal=journal,
            lease_ms=lease,
            **({"config": config} if config else {}),
        )
    except KeyboardInterrupt:
        return
    try:
        endpoints = network.endpoints()
        if report_endpoint:  # the world server, before it loads the scenario (~1 s)
            sys.stdout.write(json.dumps({"endpoints": endpoints, "src": network.src}) + "\n")
            sys.stdout.flush()
        execution = execution or load_execution(scenario)
        server = make(execution, network)
        click.echo(
            f"peisplan {label}: serving {execution.name} on {', '.join(endpoints)} (session {network.src})", err=True
        )
        server.serve_forever(parent=parent)
    except KeyboardInterrupt:
        pass
    finally:
        network.close()


def _network_options(default_listen: str):
    def decorate(f):
        f = click.option(
            "--exit-with-parent",
            is_flag=True,
            hidden=True,
            help="Leave when the process that started this one is gone (--spawn).",
        )(f)
        f = click.option(
            "--report-endpoint",
            is_flag=True,
            hidden=True,
            help="Print where this process listens on stdout, as one JSON line (--spawn).",
        )(f)
        f = click.option(
            "--connect-stdin",
            is_flag=True,
            hidden=True,
            help="Also connect to the endpoints of a JSON line read from stdin (--spawn).",
        )(f)
        f = click.option(
            "--zenoh-config",
            type=click.Path(dir_okay=False),
            metavar="FILE",
            help="A Zenoh configuration file (JSON5): TLS, access control… (docs/zenoh.md).",
        )(f)
        f = click.option(
            "--fabric",
            type=FabricChoice(separate_processes=True),
            default=fabrics.DEFAULT_DISTRIBUTED,
            show_default=True,
            help="The network fabric (the configurator's --fabric).",
        )(f)
        f = click.option(
            "--lease",
            type=click.IntRange(min=100),
            default=DEFAULT_LEASE_MS,
            show_default=True,
            metavar="MS",
            help="Zenoh link lease: how long a frozen peer still looks alive.",
        )(f)
        f = click.option(
            "--connect",
            multiple=True,
            metavar="ENDPOINT",
            help="A peer to connect to, e.g. tcp/192.168.1.10:7447 (repeatable).",
        )(f)
        f = click.option(
            "--listen",
            default=default_listen,
            show_default=True,
            metavar="ENDPOINT",
            help="Where this process listens.",
        )(f)
        f = input_options(f)
        return click.option(
            "--scenario",
            required=True,
            type=click.Path(),
            metavar="FILE",
            help="The scenario (the same file as the configurator's).",
        )(f)

    return decorate


@click.command("agent")
@click.option("--device", required=True, metavar="NAME", help="The robot or device whose functionalities run here.")
@_network_options(AGENT_LISTEN)
def agent_command(
    device, scenario, listen, connect, lease, fabric, exit_with_parent, report_endpoint, connect_stdin, zenoh_config
):
    """Run one device's functionalities in this process (a PEIS-kernel on Zenoh)."""
    from .agent import Agent

    device = device.lower()
    _serve(
        f"agent {device}",
        lambda ex, network: Agent(ex, device, network),
        scenario,
        fabric=fabric,
        listen=listen,
        connect=connect,
        lease=lease,
        exit_with_parent=exit_with_parent,
        report_endpoint=report_endpoint,
        connect_stdin=connect_stdin,
        zenoh_config=zenoh_config,
        hosts=(device,),
        journal=True,
    )


@click.command("world-server")
@click.option(
    "--allow-external",
    is_flag=True,
    help="Apply world changes from outside a run that allows them too (execute --allow-external); "
    "they are recorded in the trace either way.",
)
@_network_options(WORLD_LISTEN)
def world_server_command(
    scenario,
    listen,
    connect,
    lease,
    fabric,
    exit_with_parent,
    report_endpoint,
    connect_stdin,
    zenoh_config,
    allow_external,
):
    """Serve the scenario's simulated world (sensors, actuators, the clock) over Zenoh."""
    from .worldserver import WorldServer

    _serve(
        "world-server",
        lambda ex, network: WorldServer(ex, network, allow_external=allow_external),
        scenario,
        fabric=fabric,
        listen=listen,
        connect=connect,
        lease=lease,
        exit_with_parent=exit_with_parent,
        report_endpoint=report_endpoint,
        connect_stdin=connect_stdin,
        zenoh_config=zenoh_config,
    )
