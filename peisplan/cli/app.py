"""The ``peisplan`` command line: an adapter that reads files, calls the core and prints.

Start-up is part of the interface (``peisplan bench startup``): the group imports the adapter
commands (execute, agent, world-server, trace, verify, check) only when one runs, and each command
here imports the modules it uses when it runs, so ``peisplan plan`` loads neither the simulator,
the trace reader nor Zenoh, and ``peisplan --help`` none of the planners.
"""

from __future__ import annotations

import errno
import functools
import os
import signal
import sys
from typing import NamedTuple

import click

from ..errors import InputError, Interrupted, PeisplanError, Pos, UnsolvableError, one_line
from .lazy import LazyCommand, LazyGroup, Seconds, force_option, input_options

EXIT_UNSOLVABLE = 1
EXIT_BAD_INPUT = 2


class RegisteredChoice(click.Choice):
    """A choice among the names a registry has when the command runs (not when it was defined; the
    registry is imported only when a value or the help needs it)."""

    def __init__(self, names) -> None:
        self._names = names
        self.case_sensitive = True

    @property
    def choices(self):
        return self._names()


def _modes() -> tuple:
    from ..planning.config_plans import MODES

    return MODES


def _heuristics() -> tuple:
    from ..planning.heuristics import heuristic_names

    return heuristic_names()


def _emit(text: str, out: str | None, *, force: bool = False) -> None:
    """The command's output: to the file ``out`` (by :mod:`peisplan.outputs`' rules), else stdout."""
    if out:
        from ..outputs import write_output

        write_output(out, text, force=force)
    else:
        click.echo(text, nl=False)


def _output(out: str | None, force: bool):
    """The ``emit`` of a command with ``--out``: the file is checked now (exists without --force? an
    input?), before the work, and written by :func:`_emit` at the end."""
    if out:
        from ..outputs import check_output

        check_output(out, force=force)
    return functools.partial(_emit, force=force)


def _check_goal_at(goal, domain, pos):
    from ..planning.config_planner import check_goal

    try:
        check_goal(goal, domain)
    except InputError as exc:
        raise InputError(exc.message, exc.pos or pos) from None


def _problem(scenario, domain_files, state_files):
    """Domain, state and the scenario (if any) from a scenario file and/or --domain/--state."""
    from ..lang.files import load_domain, load_state
    from ..lang.scenario import load_scenario

    sc = load_scenario(scenario) if scenario else None
    if domain_files:
        domain = load_domain(domain_files)
    elif sc:
        domain = sc.domain
    else:
        raise InputError("give a scenario file or --domain FILE")
    if state_files:
        state = load_state(state_files)
    elif sc:
        state = sc.state
    else:
        raise InputError("give a scenario file or --state FILE")
    return sc, domain, state


def warn(message) -> None:
    """One warning line on stderr, as errors are written: ``peisplan: warning: FILE:LINE:COL: message``."""
    click.echo(f"peisplan: warning: {message}", err=True)


def with_costs(domain, state, costs_file):
    """``state`` with the costs of a costs file (``--costs FILE``) over its own; a fact naming an
    instance the state lacks is a warning."""
    from ..lang.costs import instance_costs, override_costs, unknown_instances
    from ..lang.files import load_costs

    facts, warnings = load_costs(costs_file)
    for w in warnings + unknown_instances(facts, instance_costs(domain, state)):
        warn(w)
    return override_costs(state, facts)


def _stated_tasks(state_files) -> tuple:
    """The tasks the state files state (a PDDL problem's goal), as texts."""
    from ..lang.files import load_state_and_tasks
    from ..lang.formulas import formula_term
    from ..lang.terms import term_str

    return tuple(term_str(formula_term(t)) for t in load_state_and_tasks(state_files)[1])


def wants_task(sc, goal, tasks) -> bool:
    """Is this ``plan`` call about a task? (--task given, or a scenario with a task and no goal.)"""
    if tasks:
        return True
    return goal is None and sc is not None and sc.goal is None and bool(sc.tasks)


#: The adapter commands, imported when used; the summary is what ``peisplan --help`` shows for each.
ADAPTER_COMMANDS = {
    "agent": LazyCommand(
        "peisplan.distributed.cli:agent_command",
        "Run one device's functionalities in this process (a PEIS-kernel on Zenoh).",
    ),
    "costs": LazyCommand(
        "peisplan.learn.cli:costs", "Learn instance costs from execution traces, and show them (docs/learning.md)."
    ),
    "check": LazyCommand(
        "peisplan.verify.cli:check",
        "Check a configuration (or each one of a plan output) for admissibility: exit 0 admissible, 1 not.",
    ),
    "execute": LazyCommand(
        "peisplan.execute.cli:execute_command",
        "Execute a scenario in its world (the simulated "
        "PEIS-Home, or a symbolic one): acquire, plan, deploy, monitor, re-configure, re-plan.",
    ),
    "ros2-sim": LazyCommand(
        "peisplan.worlds.ros2.cli:ros2_sim_command",
        "Serve a scenario's simulated world as ROS 2 topics (cmd_vel in; odom, scan, /tf, /clock out) over rmw_zenoh.",
    ),
    "export": LazyCommand("peisplan.interop.cli:export", "Export a scenario to other planners' formats (pddl)."),
    "trace": LazyCommand(
        "peisplan.trace.cli:trace", "Inspect execution traces (MCAP files written by `peisplan execute`)."
    ),
    "verify": LazyCommand(
        "peisplan.verify.cli:verify",
        "Property-based verification of the planner against the thesis's theorems (exit 1 on a failure).",
    ),
    "world-server": LazyCommand(
        "peisplan.distributed.cli:world_server_command",
        "Serve the scenario's simulated world (sensors, actuators, the clock) over Zenoh.",
    ),
}


@click.group(cls=LazyGroup, lazy_commands=ADAPTER_COMMANDS, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="peisplan")
@click.pass_context
def cli(ctx):
    """Plan, verify and execute configurations of robots that help each other."""
    from ..lang.reader import recording_inputs
    from .formats import register_formats

    ctx.with_resource(recording_inputs())  # no output of this run may overwrite one of its inputs
    register_formats()


@cli.command()
@click.argument("scenario", required=False, type=click.Path())
@click.option("--domain", "domain_files", multiple=True, type=click.Path(), help="Domain file (repeatable).")
@click.option("--state", "state_files", multiple=True, type=click.Path(), help="State file (repeatable).")
@click.option("--goal", help="Configuration goal, e.g. '(do-cross-door pippi door1)'.")
@click.option("--top", type=click.IntRange(min=1), help="The K cheapest configurations, in cost order.")
@click.option("--all", "all_", is_flag=True, help="Every admissible configuration, in cost order.")
@click.option(
    "--max-functionalities",
    type=click.IntRange(min=1),
    help="Bound on functionalities per configuration (default: none).",
)
@click.option("--format", "fmt", type=click.Choice(["json", "text", "dot"]), default="json", show_default=True)
@click.option("--out", type=click.Path(), help="Write the output to FILE instead of stdout.")
@force_option
@input_options
@click.option("--task", "tasks", multiple=True, help="Task formula (Chapter 5), e.g. '(object-smelled fridge)'.")
@click.option(
    "--mode",
    type=RegisteredChoice(_modes),
    help="Coupling of action and configuration planning (Section 5.3; default loose).",
)
@click.option(
    "--configs-per-action",
    metavar="R|all",
    help="Configurations generated per action (default: three at "
    "first, as in the thesis's experiments, more when the plan needs them).",
)
@click.option(
    "--max-length",
    type=click.IntRange(min=0),
    help="Bound on actions per plan (default: none; the search is bounded by --timeout and --max-nodes).",
)
@click.option(
    "--iterative-deepening",
    is_flag=True,
    help="When the loop gives up, deepen over plan length and configuration size (Theorem 5.8).",
)
@click.option("--timeout", type=Seconds(), help="Seconds planning may take, all its searches together (default 60).")
@click.option(
    "--max-nodes",
    type=click.IntRange(min=1),
    help="Search nodes planning may generate, all its searches together (default 1000000; bounds memory).",
)
@click.option("--parallel", is_flag=True, help="Also merge the plan into a parallel schedule (Chapter 6).")
@click.option(
    "--heuristic",
    type=RegisteredChoice(_heuristics),
    help="Heuristic of the action planner, by registered name (default hmax).",
)
@click.option(
    "--costs",
    "costs_file",
    type=click.Path(),
    metavar="FILE",
    help="Costs file (`peisplan costs learn`): its (cost DEVICE ID V) facts override the state's.",
)
@click.option(
    "--action-planner",
    metavar="NAME",
    help="builtin (default) or up:ENGINE, an installed "
    "unified-planning one-shot planner such as up:fast-downward-opt (docs/interop.md).",
)
def plan(
    scenario,
    domain_files,
    state_files,
    goal,
    top,
    all_,
    max_functionalities,
    fmt,
    out,
    force,
    tasks,
    mode,
    configs_per_action,
    max_length,
    iterative_deepening,
    timeout,
    max_nodes,
    parallel,
    heuristic,
    costs_file,
    action_planner,
):
    """Find the optimal admissible configuration for a goal (Chapter 4), or a configuration plan for a task
    (Chapter 5)."""
    from ..lang.files import read_goal
    from ..lang.lint import is_recursive
    from ..lang.terms import term_str
    from ..planning.budget import DEFAULT_MAX_NODES, DEFAULT_TIMEOUT, Budget, BudgetExceeded, PlanningTimeout
    from ..planning.config_planner import SearchStats, plan_configurations
    from .progress import Watch
    from .render import _num, configuration_dot, configuration_text, configuration_to_json, configurations_dot, dumps

    if top is not None and all_:
        raise InputError("--top and --all exclude each other")
    if goal is not None and tasks:
        raise InputError("--goal and --task exclude each other")
    emit = _output(out, force)
    sc, domain, state = _problem(scenario, domain_files, state_files)
    if state_files and not tasks and not goal and (sc is None or (sc.goal is None and not sc.tasks)):
        tasks = _stated_tasks(state_files)  # a PDDL problem given with --state: its goal
    if costs_file:
        state = with_costs(domain, state, costs_file)
    task_options = {
        "mode": mode,
        "configs_per_action": configs_per_action,
        "max_length": max_length,
        "iterative_deepening": iterative_deepening or None,
        "parallel": parallel or None,
        "heuristic": heuristic,
        "action_planner": action_planner,
    }
    if wants_task(sc, goal, tasks):
        from . import task as task_cli

        if top is not None or all_:
            raise InputError("--top and --all apply to --goal, not to a task")
        task_options["iterative_deepening"] = bool(iterative_deepening)
        task_options["parallel"] = parallel
        return task_cli.run_task(
            sc,
            domain,
            state,
            tasks,
            max_functionalities=max_functionalities,
            fmt=fmt,
            emit=emit,
            out=out,
            timeout=timeout,
            max_nodes=max_nodes,
            **task_options,
        )
    given = [k for k, v in task_options.items() if v is not None]
    if given:
        raise InputError(f"--{given[0].replace('_', '-')} applies to --task, not to a configuration goal")
    goal_term = read_goal(goal) if goal is not None else (sc.goal if sc else None)
    if goal_term is None:
        raise InputError("no goal: give --goal TERM or a scenario with a goal")
    _check_goal_at(goal_term, domain, Pos("--goal", 1, 1) if goal is not None else sc.goal_pos)
    limit = None if all_ else (top or 1)
    if limit is None and max_functionalities is None and is_recursive(domain):
        raise InputError("the domain's methods recurse: --all needs --max-functionalities N")
    stats = SearchStats()
    budget = Budget(timeout or DEFAULT_TIMEOUT, max_nodes or DEFAULT_MAX_NODES)
    budget.doing = f"searching configurations for {term_str(goal_term)}"
    stopped = None
    try:
        with Watch("peisplan plan: search nodes", lambda: (budget.nodes, budget.activity)):
            configs = plan_configurations(
                domain, state, goal_term, top=limit, max_functionalities=max_functionalities, stats=stats, budget=budget
            )
    except BudgetExceeded as exc:
        configs, stopped = list(exc.found), exc
    result = {
        "goal": term_str(goal_term),
        "configurations": [configuration_to_json(c) for c in configs],
        "stats": {k: v for k, v in stats.as_dict().items() if k != "reason"},
    }
    result["stats"]["nodes"] = budget.nodes
    cut = (
        [{"name": "max_functionalities", "value": max_functionalities}]
        if (stats.pruned_functionalities and max_functionalities is not None)
        else []
    )
    if stopped is not None:
        found = f"; the {len(configs)} cheapest found so far are listed" if configs else ""
        result["status"] = "timeout" if isinstance(stopped, PlanningTimeout) else "bound_exhausted"
        result["reason"] = f"{stopped} ({stats.expanded} partial configurations expanded){found}"
        result["limits"] = [{"name": stopped.limit, "value": stopped.value}] + cut
    elif not configs:
        result["status"] = "bound_exhausted" if cut else "no_configuration"
        result["reason"] = f"no admissible configuration for {term_str(goal_term)}: {stats.reason}"
        if cut:
            result["limits"] = cut
    if fmt == "json":
        emit(dumps(result), out)
    elif fmt == "text":
        lines = [f"goal {term_str(goal_term)}: {len(configs)} configuration(s)"]
        lines += [configuration_text(c, i + 1) for i, c in enumerate(configs)]
        if "reason" in result:
            lines.append(result["reason"])
        emit("\n".join(lines) + "\n", out)
    elif len(configs) == 1:
        emit(configuration_dot(configs[0], "configuration 1"), out)
    elif configs:
        emit(
            configurations_dot(
                [(f"configuration {i + 1}: cost {_num(c.cost)}", c) for i, c in enumerate(configs)],
                f"goal {term_str(goal_term)}",
            ),
            out,
        )
    if "reason" in result:
        raise UnsolvableError(result["reason"])


@cli.command()
@click.argument("scenario", required=False, type=click.Path())
@click.option("--domain", "domain_files", multiple=True, type=click.Path())
@click.option("--state", "state_files", multiple=True, type=click.Path())
@input_options
def lint(scenario, domain_files, state_files):
    """Static checks of a domain (and state): exit 0 clean, 1 warnings, 2 errors."""
    from ..lang.files import load_domain, load_state
    from ..lang.lint import check_domain, check_state
    from ..lang.scenario import _file_list, read_scenario_table

    if scenario:
        table, text = read_scenario_table(scenario)
        domain_files = domain_files or _file_list(table, "domain", scenario, text)
        state_files = state_files or (_file_list(table, "state", scenario, text) if "state" in table else ())
    if not domain_files:
        raise InputError("give a scenario file or --domain FILE")
    domain = load_domain(domain_files, check=False)
    findings = check_domain(domain)
    if state_files and not any(f.severity == "error" for f in findings):
        findings += check_state(domain, load_state(state_files))
    for f in findings:
        click.echo(str(f))
    errors = sum(f.severity == "error" for f in findings)
    click.echo(f"{errors} error(s), {len(findings) - errors} warning(s)", err=True)
    if errors:
        sys.exit(EXIT_BAD_INPUT)
    if findings:
        sys.exit(1)


class Benchmark(NamedTuple):
    """A benchmark of ``peisplan bench``: ``function(**options)`` returns its JSON-ready result; ``options``
    are the ``bench`` options it takes (most take ``repeat`` only). A function with a ``progress``
    parameter is given ``progress(done, total, item)`` to call as it goes (shown on stderr), unless its
    ``progress`` is ``"lines"``: it then writes its own progress lines on stderr."""

    module: str
    function: str
    summary: str
    options: tuple = ("repeat",)
    progress: str = "counts"


#: ``peisplan bench NAME``: each imported when it runs.
BENCHMARKS = {
    "configurations": Benchmark(
        "peisplan.cli.bench.configurations",
        "bench_configurations",
        "Section 4.7 and synthetic ecologies (the default).",
    ),
    "table-5.1": Benchmark(
        "peisplan.cli.bench.plans", "bench_table_5_1", "Loose vs integrated coupling on Table 5.1's experiments."
    ),
    "parallel": Benchmark(
        "peisplan.cli.bench.parallel", "bench_parallel", "Merged parallel schedules, the combination step (Ch. 6)."
    ),
    "execute": Benchmark(
        "peisplan.execute.bench", "bench_execute", "The experiments in the simulator: real-time factor."
    ),
    "fabric": Benchmark(
        "peisplan.fabrics.zenoh.bench", "bench_fabric", "Zenoh on loopback: failure detection, round trip, rate."
    ),
    "startup": Benchmark(
        "peisplan.cli.bench.startup", "bench_startup", "A whole `peisplan plan` process against `import click`."
    ),
    "scale": Benchmark(
        "peisplan.cli.bench.scale",
        "bench_scale",
        "Ecologies of 2-4096 robots; households vs Fast Downward.",
        progress="lines",
    ),
    "memory": Benchmark(
        "peisplan.cli.bench.memory", "bench_memory", "Bytes per fact of a 1e6-fact state, peak memory of a plan."
    ),
    "learning": Benchmark(
        "peisplan.learn.bench",
        "bench_learning",
        "Fixed vs learned costs when an instance is flaky.",
        ("episodes", "out_png"),
        progress="lines",
    ),
    "planners": Benchmark(
        "peisplan.cli.bench.planners", "bench_planners", "Every task with builtin and each unified-planning engine."
    ),
    "replan": Benchmark(
        "peisplan.cli.bench.replan", "bench_replan", "Incremental re-planning and re-configuration against fresh."
    ),
}


class _BenchCommand(click.Command):
    """``peisplan bench --help`` ends with the benchmarks, one line each."""

    def format_epilog(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        with formatter.section("Benchmarks"):
            formatter.write_dl([(name, b.summary) for name, b in BENCHMARKS.items()])
        super().format_epilog(ctx, formatter)


@cli.command(cls=_BenchCommand)
@click.argument("name", required=False, default="configurations")
@click.option(
    "--repeat", type=click.IntRange(min=1), default=21, show_default=True, help="Runs per case; the median is reported."
)
@click.option("--out", type=click.Path(), help="Write the JSON to FILE instead of stdout.")
@click.option(
    "--episodes",
    type=click.IntRange(min=1),
    metavar="K",
    help="bench learning: episodes per phase, before and after learning (default 20).",
)
@click.option(
    "--out-png",
    type=click.Path(),
    metavar="FILE",
    help="bench learning: the bar chart to write (default: next to --out, as .png).",
)
@force_option
@click.pass_context
def bench(ctx, name, repeat, out, force, episodes, out_png):
    """Benchmarks, as JSON: configurations (Section 4.7 and synthetic ecologies) and others."""
    import importlib
    import inspect

    from click.core import ParameterSource

    from .progress import Progress
    from .render import dumps

    if name not in BENCHMARKS:
        raise InputError(f"unknown benchmark {name!r} (known: {', '.join(sorted(BENCHMARKS))})")
    benchmark = BENCHMARKS[name]
    emit = _output(out, force)
    given = {
        "repeat": ctx.get_parameter_source("repeat") is not ParameterSource.DEFAULT,
        "episodes": episodes is not None,
        "out_png": out_png is not None,
    }
    for option, was_given in given.items():
        if was_given and option not in benchmark.options:
            raise InputError(f"--{option.replace('_', '-')} does not apply to bench {name}")
    if out_png is None and out:
        out_png = os.path.splitext(out)[0] + ".png"
    values = {"repeat": repeat, "episodes": episodes, "out_png": out_png}
    options = {k: values[k] for k in benchmark.options if values[k] is not None}
    if options.get("out_png"):
        from ..outputs import check_output

        check_output(options["out_png"], force=force)
    function = getattr(importlib.import_module(benchmark.module), benchmark.function)
    with Progress(f"peisplan bench {name}") as progress:
        if benchmark.progress == "counts" and "progress" in inspect.signature(function).parameters:
            options["progress"] = progress.update
        result = function(**options)
    emit(dumps(result), out)


def main(argv=None) -> None:
    """Entry point: every error is one line on stderr with the exit status of its kind (0 done,
    1 unsolvable or not admissible, 2 bad input, 128 + N after signal N); never a traceback.

    Standard output is flushed here, so that a full disk or a closed pipe is an error line too
    (the group records the files a run reads, so that no output of it overwrites one of them:
    :mod:`peisplan.outputs`)."""
    status = _run(argv)
    status = _flush_stdout() or status
    if status:
        sys.exit(status)


def _say(line: str) -> None:
    """One line on stderr, at most 500 characters (:func:`peisplan.errors.one_line`)."""
    try:
        click.echo(one_line(line), err=True)
    except OSError:
        pass


def _run(argv) -> int:
    try:
        code = cli.main(args=argv, prog_name="peisplan", standalone_mode=False)
        return code if isinstance(code, int) else 0
    except click.exceptions.Exit as exc:
        return exc.exit_code
    except click.Abort:
        _say("peisplan: aborted")
        return 130
    except click.UsageError as exc:
        _say(f"peisplan: error: {exc.format_message()}")
        return EXIT_BAD_INPUT
    except InputError as exc:
        _say(f"peisplan: error: {exc}")
        return EXIT_BAD_INPUT
    except UnsolvableError as exc:
        _say(f"peisplan: {exc}")
        return EXIT_UNSOLVABLE
    except PeisplanError as exc:
        _say(f"peisplan: error: {exc}")
        return EXIT_BAD_INPUT
    except Interrupted as exc:
        name = signal.Signals(exc.signum).name
        _say(f"peisplan: interrupted by {name}" + (f"; {exc.detail}" if exc.detail else ""))
        return exc.exit_status
    except KeyboardInterrupt:
        _say("peisplan: interrupted")
        return 130
    except SystemExit as exc:  # a command's own sys.exit(N) (lint): flush first, like the rest
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else EXIT_BAD_INPUT)
    except OSError as exc:  # the environment, not the input: a full disk, a closed pipe
        if exc.filename is None and exc.errno in (errno.ENOSPC, errno.EPIPE, errno.EIO):
            _say(f"peisplan: error: cannot write standard output: {exc.strerror or exc}")
            _drop_stdout()
        else:
            where = f"{exc.filename}: " if exc.filename else ""
            _say(f"peisplan: error: {where}{exc.strerror or exc}")
        return EXIT_BAD_INPUT
    except Exception as exc:  # a bug: say so in one line, traceback only on request
        if os.environ.get("PEISPLAN_DEBUG"):
            raise
        _say(f"peisplan: internal error: {type(exc).__name__}: {exc} (set PEISPLAN_DEBUG=1 for a traceback)")
        return 3


def _flush_stdout() -> int:
    """Flush standard output; if it cannot be written (``/dev/full``, a closed pipe), say so once
    and point it at /dev/null so that the interpreter's own flush at exit does not fail again."""
    try:
        sys.stdout.flush()
        return 0
    except (OSError, ValueError) as exc:
        _say(f"peisplan: error: cannot write standard output: {getattr(exc, 'strerror', None) or exc}")
        _drop_stdout()
        return EXIT_BAD_INPUT


def _drop_stdout() -> None:
    """Point standard output at /dev/null (what is still buffered goes nowhere, without an error)."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError):
        pass
