"""``peisplan execute SCENARIO``: run a scenario's goal or task in its world (``[world] kind``: the
simulated PEIS-Home by default, or the symbolic world, :mod:`peisplan.worlds`).

Progress goes to stderr (a line per action, failure, re-configuration, re-plan and scenario event;
on a terminal also a status line with the simulated time and the running actions); ``--json``
prints the outcome on stdout. Exit status 0 when every goal and task was achieved, 1 when one
failed, 2 on bad input (one ``peisplan: error: FILE:LINE:COL: message`` line). ``--fabric`` is one
of the registered fabrics (:mod:`peisplan.fabrics`); one whose devices run in processes of their own
(``zenoh``, docs/zenoh.md) has them started here with ``--spawn``, or reached through ``--connect``.
``--costs FILE`` runs with learned costs over the announced ones, ``--learn FILE`` adds the run's
trace to a learned costs file afterwards (docs/learning.md).
"""

from __future__ import annotations

import sys

import click

from .. import fabrics
from ..cli.lazy import Seconds, force_option, input_options
from ..errors import InputError, UnsolvableError


def _instances(labels, details) -> str:
    """``device:type/id`` for every instance, from the detail lists (``device/id`` without them)."""
    if details:
        return ", ".join(f"{d['device']}:{d['type']}/{d['id']}" for d in details)
    return ", ".join(labels) or "nothing"


def _deployed(f: dict) -> str:
    """Who helps whom in a deployed configuration, or whose functionalities it is when none helps."""
    helps = f.get("helps")
    if helps:
        return "; ".join(f"{h['from']} → {h['to']}" for h in helps)
    devices = sorted({label.split("/", 1)[0] for label in f.get("instances", [])})
    n = len(f.get("instances", []))
    return (
        f"{', '.join(devices) or 'nothing'} on {'its' if len(devices) == 1 else 'their'} own "
        f"({n} instance{'' if n == 1 else 's'})"
    )


LINE_EVENTS = {
    "action_start": lambda f: f"start   {f['action']}",
    "action_done": lambda f: f"done    {f['action']}",
    "action_failed": lambda f: f"FAILED  {f['action']}: {f.get('reason', '')}",
    "functionality_failed": lambda f: (
        f"failure {f['device']}/{f['id']} ({f.get('functionality', '')}): {f.get('reason', '')}"
    ),
    "reconfigure": lambda f: (
        f"re-configure {f.get('action', '')}: "
        + (
            f"{_instances(f['replaced'], f.get('replaced_detail'))} → {_instances(f['by'], f.get('by_detail'))}"
            if f.get("replaced") or f.get("by")
            else "the same instances, started again"
        )
    ),
    "deploy": lambda f: f"deploy  {', '.join(f.get('actions', []))}: {_deployed(f)}",
    "replan": lambda f: f"re-plan: {' '.join(f.get('actions', []))}",
    "plan": lambda f: f"plan    {' '.join(f.get('actions', []))}",
    "scenario_event": lambda f: f"event   {f['label']}" + (f": {f['kind']} {f['fact']}" if "fact" in f else ""),
    "task_end": lambda f: f"task    {f['outcome']}: {f.get('reason', '')}",
    "external-change": lambda f: (
        f"EXTERNAL {f['method']} {'applied' if f['applied'] else 'refused'}"
        f"{': ' + f['reason'] if f.get('reason') else ''}"
    ),
}


class Progress:
    """The stderr display: one line per event worth reading, and a status line on a terminal."""

    def __init__(self, stream=None) -> None:
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.running: list = []

    def event(self, t: float, kind: str, fields: dict) -> None:
        if kind == "action_start" and fields["action"] not in self.running:
            self.running.append(fields["action"])
        elif kind in ("action_done", "action_failed") and fields["action"] in self.running:
            self.running.remove(fields["action"])
        line = LINE_EVENTS.get(kind)
        if line is None:
            return
        clear = "\r\x1b[K" if self.tty else ""
        self.stream.write(f"{clear}[{t:8.1f} s] {line(fields)}\n")
        if self.tty and self.running:
            self.stream.write(f"[{t:8.1f} s] running: {', '.join(self.running)}")
        self.stream.flush()

    def finish(self) -> None:
        if self.tty:
            self.stream.write("\r\x1b[K")
            self.stream.flush()


class FabricChoice(click.Choice):
    """The names of the registered fabrics (those of separate processes only, if asked), read from the
    registry when first shown or checked: building the command line imports no fabric."""

    def __init__(self, *, separate_processes: bool | None = None) -> None:
        self.separate_processes = separate_processes
        super().__init__((), case_sensitive=True)

    @property
    def choices(self):
        return tuple(fabrics.names(separate_processes=self.separate_processes))

    @choices.setter
    def choices(self, _ignored) -> None:
        pass


def with_costs(execution, costs_file: str):
    """The execution with the cost facts of a costs file over the announced costs; a fact naming an
    instance no device announces is a warning."""
    import dataclasses

    from ..lang.costs import unknown_instances
    from ..lang.files import load_costs

    facts, warnings = load_costs(costs_file)
    for w in warnings + unknown_instances(facts, execution.instances()):
        click.echo(f"peisplan: warning: {w}", err=True)
    return dataclasses.replace(execution, costs=tuple(facts))


def _runner(fabric: str, spawn: bool, connect, listen, given=None, allow_external: bool = False, zenoh_config=None):
    """How to run on ``fabric``: the distributed ``execute`` for a fabric of separate processes, the
    in-process one otherwise; the options are checked first. ``given`` are the fabrics' own options
    (:attr:`~peisplan.fabrics.base.FabricSpec.options`) by name, as ``(value, typed on the command line)``."""
    spec = fabrics.get(fabric)
    given = given or {}
    own = {option.name for option in spec.options}
    for flag, (option, declaring) in fabrics.options().items():
        if option.name not in own and given.get(option.name, (None, False))[1]:
            raise click.UsageError(f"{flag} needs --fabric {' or '.join(declaring)}")
    values = {name: given[name][0] for name in own if name in given}
    if not spec.separate_processes:
        if spawn or listen or (connect and not spec.connects):
            able = fabrics.names(separate_processes=True)
            if not spawn and not listen:
                able = sorted(set(able) | {n for n, s in fabrics.registry().items() if s.connects})
                raise click.UsageError(f"--connect needs --fabric {' or '.join(able)}")
            raise click.UsageError(f"--spawn, --connect and --listen need --fabric {' or '.join(able)}")
        if allow_external or zenoh_config:
            able = " or ".join(fabrics.names(separate_processes=True))
            raise click.UsageError(f"--allow-external and --zenoh-config need --fabric {able}")
        if spec.connects or values:
            spec.require(f"--fabric {spec.name}")
            try:
                endpoints = tuple(spec.check_endpoint(e) for e in connect)
            except ValueError as exc:
                raise click.UsageError(str(exc)) from None
            spec = spec.opened_with(**values, **({"connect": endpoints} if spec.connects and endpoints else {}))
        from .run import execute

        return lambda execution, **options: execute(execution, fabric=spec, **options)
    if spec.needs_peers and not spawn and not connect:
        raise click.UsageError(f"--fabric {spec.name} needs --spawn or --connect ENDPOINT (where the world server is)")
    spec.require(f"--fabric {spec.name}")
    from ..distributed.protocol import new_run_id
    from ..distributed.run import execute_distributed

    try:
        connect = tuple(spec.check_endpoint(e) for e in connect)
        listen = None if listen is None else spec.check_endpoint(listen)
        config = None if zenoh_config is None else spec.check_config(zenoh_config)
    except ValueError as exc:
        raise click.UsageError(str(exc)) from None

    def run(execution, **options):
        run_id = new_run_id()
        click.echo(
            f"peisplan: run {run_id} on --fabric {spec.name}{' (external changes allowed)' if allow_external else ''}",
            err=True,
        )
        return execute_distributed(
            execution,
            fabric=spec,
            spawn=spawn,
            connect=connect,
            listen=listen,
            run_id=run_id,
            allow_external=allow_external,
            fabric_config=config,
            **options,
        )

    return run


class FabricOptionsCommand(click.Command):
    """A command that also takes the options the registered fabrics declare for themselves
    (``--ros-domain-id`` of ``ros2``), read from the registry when it parses or shows its help, not
    when it is built: building the command line imports no fabric."""

    def get_params(self, ctx):
        params = super().get_params(ctx)
        taken = {opt for p in params for opt in getattr(p, "opts", ())}
        extra = []
        for flag, (option, declaring) in fabrics.options().items():
            if flag in taken:
                continue
            kwargs = (
                {"is_flag": True, "default": bool(option.default)}
                if option.is_flag
                else {"type": option.type, "default": option.default, "metavar": option.metavar}
            )
            extra.append(
                click.Option(
                    [flag, option.name],
                    help=f"With --fabric {' or '.join(declaring)}: {option.help}",
                    envvar=option.envvar,
                    show_envvar=option.envvar is not None,
                    **kwargs,
                )
            )
        help_option = [p for p in params if p.name == "help"]
        return [p for p in params if p.name != "help"] + extra + help_option


def fabric_options_given(ctx) -> dict:
    """The fabrics' own options of a command run: name -> (value, typed on the command line)."""
    out = {}
    for _flag, (option, _declaring) in fabrics.options().items():
        if option.name in ctx.params:
            source = ctx.get_parameter_source(option.name)
            out[option.name] = (ctx.params[option.name], source == click.core.ParameterSource.COMMANDLINE)
    return out


@click.command("execute", cls=FabricOptionsCommand)
@click.argument("scenario", type=click.Path())
@click.option(
    "--trace",
    "trace_path",
    type=click.Path(),
    metavar="FILE",
    help="Trace file to write (default traces/<scenario>-<time>.mcap).",
)
@force_option
@input_options
@click.option("--sequential", is_flag=True, help="One action at a time (Figure 5.8), no merged configurations.")
@click.option("--seed", type=click.IntRange(min=0), help="Seed of the sensor noise (overrides [simulation] seed).")
@click.option("--json", "as_json", is_flag=True, help="Print the outcome as JSON on stdout.")
@click.option(
    "--fabric",
    type=FabricChoice(),
    default=fabrics.DEFAULT,
    show_default=True,
    help="Channel fabric: everything in this process, or device agents and a world server over Zenoh.",
)
@click.option(
    "--spawn",
    is_flag=True,
    help="With --fabric zenoh: start the world server and one agent per device "
    "here, on loopback, and stop them afterwards.",
)
@click.option(
    "--connect",
    multiple=True,
    metavar="ENDPOINT",
    help="With --fabric zenoh: a peer to connect to, e.g. tcp/127.0.0.1:7447 (repeatable); with --fabric "
    "ros2: the Zenoh router (default tcp/127.0.0.1:7447).",
)
@click.option("--listen", metavar="ENDPOINT", help="With --fabric zenoh: where this process listens.")
@click.option(
    "--allow-external",
    is_flag=True,
    help="With --fabric zenoh: apply world changes from outside the run "
    "(refused otherwise); the trace records them either way.",
)
@click.option(
    "--zenoh-config",
    type=click.Path(dir_okay=False),
    metavar="FILE",
    help="With --fabric zenoh: a Zenoh configuration file (JSON5) for every process of the run: TLS, "
    "access control (docs/zenoh.md).",
)
@click.option(
    "--timeout",
    type=Seconds(),
    help="Seconds each planning call (plan, re-plan, re-configuration) may take (default 60).",
)
@click.option(
    "--max-nodes", type=click.IntRange(min=1), help="Search nodes each planning call may generate (default 1000000)."
)
@click.option(
    "--costs",
    "costs_file",
    type=click.Path(),
    metavar="FILE",
    help="Costs file (`peisplan costs learn`): its (cost DEVICE ID V) facts override the announced costs.",
)
@click.option(
    "--learn",
    "learn_file",
    type=click.Path(),
    metavar="FILE",
    help="After the run, add its statistics to the costs file FILE (created if missing).",
)
@click.pass_context
def execute_command(
    ctx,
    scenario,
    trace_path,
    force,
    sequential,
    seed,
    as_json,
    fabric,
    spawn,
    connect,
    listen,
    allow_external,
    zenoh_config,
    timeout,
    max_nodes,
    costs_file,
    learn_file,
    **_fabric_options,
):
    """Execute a scenario in its world (the simulated PEIS-Home, or a symbolic one): acquire, plan, deploy, monitor,
    re-configure, re-plan."""
    import dataclasses

    from ..cli.render import dumps
    from ..outputs import check_output, fresh_path
    from ..trace.errors import TraceError
    from .planning import PlanningLimits
    from .run import default_trace_path
    from .scenario import load_execution

    run = _runner(fabric, spawn, connect, listen, fabric_options_given(ctx), allow_external, zenoh_config)
    execution = load_execution(scenario)
    defaults = PlanningLimits()
    execution = dataclasses.replace(
        execution,
        planning=PlanningLimits(
            timeout=defaults.timeout if timeout is None else timeout,
            max_nodes=defaults.max_nodes if max_nodes is None else max_nodes,
        ),
    )
    if costs_file:
        execution = with_costs(execution, costs_file)
    if trace_path:
        check_output(trace_path, force=force)
    trace = trace_path or fresh_path(default_trace_path(execution.name))
    progress = Progress()
    try:
        result = run(execution, parallel=not sequential, seed=seed, trace=trace, progress=progress)
    except TraceError as exc:
        raise InputError(f"cannot write the trace: {exc}") from None
    except OSError as exc:
        raise InputError(f"cannot write the trace {trace}: {exc.strerror or exc}") from None
    finally:
        progress.finish()
    click.echo(
        f"peisplan: {result['outcome']} in {result['makespan']:.1f} s simulated "
        f"({result['sim_time'] / max(result['wall_time'], 1e-9):.0f}x real time); trace {trace}",
        err=True,
    )
    if as_json:
        keys = ("outcome", "reason", "makespan", "actions", "reconfigurations", "replans", "trace", "run_id")
        click.echo(dumps({k: result[k] for k in keys if k in result}), nl=False)
    if learn_file:
        from ..learn.cli import learn_file as learn_into

        learning = learn_into([trace], learn_file, update=True)
        click.echo(
            f"peisplan: learned costs of {len(learning.learned)} instance(s) from {learning.traces} "
            f"trace(s); updated {learn_file}",
            err=True,
        )
    if result["outcome"] != "success":
        raise UnsolvableError(f"execution failed: {result['reason']}")
