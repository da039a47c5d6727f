"""``peisplan verify`` and ``peisplan check``: adapters around the runner and the checker.

Only click is imported at module level; hypothesis is loaded when ``verify`` runs. The main
group loads this module only when one of the two commands runs (``peisplan.cli.app``).
"""

from __future__ import annotations

import json
import sys

import click

from ..cli.lazy import Seconds, force_option, input_options
from ..errors import InputError, Pos

DEFAULT_PLANNER = "peisplan:plan_configurations"


@click.command()
@click.option(
    "--profile",
    type=click.Choice(["ci", "thorough"]),
    default="ci",
    show_default=True,
    help="Hypothesis profile: ci (fast, small ecologies) or thorough (many, larger ones).",
)
@click.option("--seed", type=int, help="Seed of the run (printed when not given), for reproduction.")
@click.option("--examples", type=click.IntRange(min=1), help="Examples per property (default: the profile's).")
@click.option(
    "--jobs",
    type=click.IntRange(min=1),
    default=1,
    show_default=True,
    help="Worker processes to spread the examples over.",
)
@click.option(
    "--planner",
    default=DEFAULT_PLANNER,
    show_default=True,
    help="The planner under test, MODULE:CALLABLE with the signature of "
    "peisplan.plan_configurations(domain, state, goal, *, top=None, max_functionalities=None).",
)
@click.option(
    "--task-planner",
    default="peisplan.verify.planners:configuration_plan",
    show_default=True,
    help="The configuration-plan planner under test (Chapter 5 properties), MODULE:CALLABLE "
    "(domain, state, task, *, max_length, max_functionalities) -> [(action, configuration)] or None.",
)
@click.option(
    "--merger",
    default="peisplan.planning.merge:merge",
    show_default=True,
    help="The merge under test (Chapter 6 properties), MODULE:CALLABLE with the signature of "
    "peisplan.planning.merge.merge(c1, c2, state, *, share_producers=True).",
)
@click.option("--report", "report_file", type=click.Path(dir_okay=False), help="Write the JSON report to FILE.")
@force_option
@click.option(
    "--counterexamples",
    type=click.Path(file_okay=False),
    default="verify-counterexamples",
    show_default=True,
    help="Folder for shrunk counterexamples (DIR/<property>/…).",
)
@click.option(
    "--property", "properties", multiple=True, metavar="NAME", help="Check only this property (repeatable; see --list)."
)
@click.option(
    "--known-issues", is_flag=True, help="Also generate, and fail on, the known divergences (see verify/README.md)."
)
@click.option("--no-shrink", is_flag=True, help="Report the first failing example as found (faster, larger).")
@click.option("--replay", type=click.Path(), help="Re-check a stored counterexample folder instead of generating.")
@click.option(
    "--answer",
    is_flag=True,
    help="With --replay: first print the answer of the implementation under "
    "test on each stored problem (what its replay.sh shows).",
)
@click.option("--list", "list_", is_flag=True, help="List the properties and exit.")
@click.option(
    "--time-limit",
    type=Seconds(),
    metavar="SECONDS",
    help="Seconds per example before it is discarded (default: the profile's; more for an implementation "
    "that starts a process per call, such as a unified-planning engine).",
)
@input_options
def verify(
    profile,
    seed,
    examples,
    jobs,
    planner,
    task_planner,
    merger,
    report_file,
    force,
    counterexamples,
    properties,
    known_issues,
    no_shrink,
    replay,
    answer,
    list_,
    time_limit,
):
    """Property-based verification of the planner against the thesis's theorems (exit 1 on a failure)."""
    from ..cli.progress import Progress
    from . import runner
    from .properties import PROPERTIES

    if list_:
        for p in PROPERTIES.values():
            click.echo(f"{p.name:<42} {p.theorem}: {p.summary}")
        return
    if report_file:
        from ..outputs import check_output

        check_output(report_file, force=force)  # before the run, not after it
    if replay:
        report = runner.replay(
            replay,
            planner=planner,
            task_planner=task_planner,
            merger=merger,
            properties=properties or None,
            progress=click.echo,
            answer=answer,
        )
    else:
        under_test = [f"planner {planner}"] + [
            f"{what} {spec}"
            for what, spec, default in (
                ("task planner", task_planner, runner.DEFAULT_TASK_PLANNER),
                ("merger", merger, runner.DEFAULT_MERGER),
            )
            if spec != default
        ]
        click.echo(
            f"peisplan verify: profile {profile}, {', '.join(under_test)}, {jobs} job(s)"
            + (f", seed {seed}" if seed is not None else "")
        )
        with Progress("peisplan verify: examples") as bar:  # on stderr; the result lines on stdout
            report = runner.run(
                profile=profile,
                seed=seed,
                examples=examples,
                jobs=jobs,
                planner=planner,
                task_planner=task_planner,
                merger=merger,
                properties=properties or None,
                counterexamples=counterexamples,
                known_issues=known_issues,
                shrink=not no_shrink,
                progress=bar.print,
                tick=bar.update,
                time_limit=time_limit,
            )
    click.echo(runner.report_text(report))
    if report_file:
        from ..cli.render import dumps
        from ..outputs import write_output

        write_output(report_file, dumps(report, default=str), force=force)
    if not report["ok"]:
        sys.exit(1)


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
@click.option(
    "--domain", "domain_files", multiple=True, type=click.Path(), required=True, help="Domain file (repeatable)."
)
@click.option(
    "--state", "state_files", multiple=True, type=click.Path(), required=True, help="State file (repeatable)."
)
@click.option(
    "--require-terminating",
    is_flag=True,
    help="Also require a terminating functionality (as for an action's configuration).",
)
@click.option("--format", "fmt", type=click.Choice(["text", "json"]), default="text", show_default=True)
@input_options
def check(config, domain_files, state_files, require_terminating, fmt):
    """Check a configuration (or each one of a plan output) for admissibility: exit 0 admissible, 1 not."""
    from ..cli.render import dumps
    from ..lang.files import load_domain, load_state
    from .checker import check_plan_output
    from .inputs import ShapeError, check_configurations, key_pos, read_json

    domain = load_domain(domain_files)
    state = load_state(state_files)
    obj, text = read_json(config, "a configuration JSON object or a plan output")
    try:
        check_configurations(obj)
    except ShapeError as exc:
        raise InputError(str(exc), key_pos(config, text, exc.where)) from None
    try:
        results = check_plan_output(domain, state, obj, require_terminating=require_terminating)
    except InputError as exc:
        if exc.pos is not None:
            raise
        raise InputError(exc.message, Pos(config, *_locate(text, getattr(exc, "text", None)))) from None
    single = isinstance(obj, dict) and "functionalities" in obj
    bad = sum(1 for _, v in results if v)
    if fmt == "json":
        click.echo(
            dumps(
                {
                    "admissible": not bad,
                    "configurations": [
                        {"index": i, "admissible": not v, "violations": [x.as_dict() for x in v]} for i, v in results
                    ],
                }
            ),
            nl=False,
        )
    else:
        for i, violations in results:
            if single:
                click.echo("admissible" if not violations else "\n".join(str(v) for v in violations))
            else:
                click.echo(
                    f"configuration {i}: "
                    + ("admissible" if not violations else f"not admissible ({len(violations)} violation(s))")
                )
                for v in violations:
                    click.echo(f"  {v}")
    if bad:
        sys.exit(1)
