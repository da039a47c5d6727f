"""``peisplan verify`` and ``peisplan check``: adapters around the runner and the checker.

Only click is imported at module level; hypothesis is loaded when ``verify`` runs. The main
group loads this module only when one of the two commands runs (``peisplan.cli.app``).
"""
from __future__ import annotations

import json
import sys

import click

from ..errors import InputError, Pos
from ..lang.reader import read_bytes

DEFAULT_PLANNER = "peisplan:plan_configurations"


@click.command()
@click.option("--profile", type=click.Choice(["ci", "thorough"]), default="ci", show_default=True,
              help="Hypothesis profile: ci (fast, small ecologies) or thorough (many, larger ones).")
@click.option("--seed", type=int, help="Seed of the run (printed when not given), for reproduction.")
@click.option("--examples", type=click.IntRange(min=1), help="Examples per property (default: the profile's).")
@click.option("--jobs", type=click.IntRange(min=1), default=1, show_default=True,
              help="Worker processes to spread the examples over.")
@click.option("--planner", default=DEFAULT_PLANNER, show_default=True,
              help="The planner under test, MODULE:CALLABLE with the signature of "
                   "peisplan.plan_configurations(domain, state, goal, *, top=None, max_functionalities=None).")
@click.option("--task-planner", default="peisplan.verify.planners:configuration_plan", show_default=True,
              help="The configuration-plan planner under test (Chapter 5 properties), MODULE:CALLABLE "
                   "(domain, state, task, *, max_length, max_functionalities) -> [(action, configuration)] or None.")
@click.option("--merger", default="peisplan.planning.merge:merge", show_default=True,
              help="The merge under test (Chapter 6 properties), MODULE:CALLABLE with the signature of "
                   "peisplan.planning.merge.merge(c1, c2, state, *, share_producers=True).")
@click.option("--report", "report_file", type=click.Path(dir_okay=False), help="Write the JSON report to FILE.")
@click.option("--counterexamples", type=click.Path(file_okay=False), default="verify-counterexamples",
              show_default=True, help="Folder for shrunk counterexamples (DIR/<property>/…).")
@click.option("--property", "properties", multiple=True, metavar="NAME",
              help="Check only this property (repeatable; see --list).")
@click.option("--known-issues", is_flag=True,
              help="Also generate, and fail on, the known divergences (see verify/README.md).")
@click.option("--no-shrink", is_flag=True, help="Report the first failing example as found (faster, larger).")
@click.option("--replay", type=click.Path(), help="Re-check a stored counterexample folder instead of generating.")
@click.option("--list", "list_", is_flag=True, help="List the properties and exit.")
@click.option("--time-limit", type=click.FloatRange(min=0, min_open=True), metavar="SECONDS",
              help="Seconds per example before it is discarded (default: the profile's; more for an implementation "
              "that starts a process per call, such as a unified-planning engine).")
def verify(profile, seed, examples, jobs, planner, task_planner, merger, report_file, counterexamples, properties,
           known_issues, no_shrink, replay, list_, time_limit):
    """Property-based verification of the planner against the thesis's theorems (exit 1 on a failure)."""
    from . import runner
    from .properties import PROPERTIES

    if list_:
        for p in PROPERTIES.values():
            click.echo(f"{p.name:<42} {p.theorem}: {p.summary}")
        return
    if replay:
        report = runner.replay(replay, planner=planner, task_planner=task_planner, merger=merger,
                               properties=properties or None, progress=click.echo)
    else:
        under_test = [f"planner {planner}"] + [f"{what} {spec}" for what, spec, default in (
            ("task planner", task_planner, runner.DEFAULT_TASK_PLANNER), ("merger", merger, runner.DEFAULT_MERGER))
            if spec != default]
        click.echo(f"peisplan verify: profile {profile}, {', '.join(under_test)}, {jobs} job(s)"
                   + (f", seed {seed}" if seed is not None else ""))
        report = runner.run(profile=profile, seed=seed, examples=examples, jobs=jobs, planner=planner,
                            task_planner=task_planner, merger=merger,
                            properties=properties or None, counterexamples=counterexamples,
                            known_issues=known_issues, shrink=not no_shrink, progress=click.echo,
                            time_limit=time_limit)
    click.echo(runner.report_text(report))
    if report_file:
        try:
            with open(report_file, "w", encoding="utf-8") as handle:
                json.dump(report, handle, indent=2, default=str)
                handle.write("\n")
        except OSError as exc:
            raise InputError(f"cannot write the report: {exc.strerror}", Pos(report_file, 1, 1)) from None
    if not report["ok"]:
        sys.exit(1)


def _read_json(path: str):
    data = read_bytes(path)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError("file is not UTF-8 text", Pos(path, 1, exc.start + 1)) from None
    if not text.strip():
        raise InputError("empty file: expected a configuration JSON object or a plan output", Pos(path, 1, 1))
    try:
        return json.loads(text), text
    except json.JSONDecodeError as exc:
        raise InputError(f"invalid JSON: {exc.msg}", Pos(path, exc.lineno, exc.colno)) from None


def _locate(text: str, needle) -> tuple:
    """(line, column) of the first occurrence of a JSON string value in the file, else (1, 1)."""
    if isinstance(needle, str):
        at = text.find(json.dumps(needle, ensure_ascii=False))
        if at < 0:
            at = text.find(json.dumps(needle))
        if at >= 0:
            line = text.count("\n", 0, at) + 1
            col = at - (text.rfind("\n", 0, at) + 1) + 1
            return line, col
    return 1, 1


@click.command()
@click.argument("config", type=click.Path())
@click.option("--domain", "domain_files", multiple=True, type=click.Path(), required=True,
              help="Domain file (repeatable).")
@click.option("--state", "state_files", multiple=True, type=click.Path(), required=True,
              help="State file (repeatable).")
@click.option("--require-terminating", is_flag=True,
              help="Also require a terminating functionality (as for an action's configuration).")
@click.option("--format", "fmt", type=click.Choice(["text", "json"]), default="text", show_default=True)
def check(config, domain_files, state_files, require_terminating, fmt):
    """Check a configuration (or each one of a plan output) for admissibility: exit 0 admissible, 1 not."""
    from ..lang.files import load_domain, load_state
    from .checker import check_plan_output

    domain = load_domain(domain_files)
    state = load_state(state_files)
    obj, text = _read_json(config)
    if not isinstance(obj, (dict, list)):
        raise InputError("expected a configuration object or a plan output", Pos(config, 1, 1))
    try:
        results = check_plan_output(domain, state, obj, require_terminating=require_terminating)
    except InputError as exc:
        if exc.pos is not None:
            raise
        raise InputError(exc.message, Pos(config, *_locate(text, getattr(exc, "text", None)))) from None
    single = isinstance(obj, dict) and "functionalities" in obj
    bad = sum(1 for _, v in results if v)
    if fmt == "json":
        click.echo(json.dumps({"admissible": not bad, "configurations": [
            {"index": i, "admissible": not v, "violations": [x.as_dict() for x in v]} for i, v in results]},
            indent=2))
    elif not results:
        click.echo("no configuration to check")
    else:
        for i, violations in results:
            if single:
                click.echo("admissible" if not violations else "\n".join(str(v) for v in violations))
            else:
                click.echo(f"configuration {i}: " + ("admissible" if not violations else
                                                     f"not admissible ({len(violations)} violation(s))"))
                for v in violations:
                    click.echo(f"  {v}")
    if bad:
        sys.exit(1)
