"""``peisplan export pddl SCENARIO.toml [--out DIR]``: the action layer and the task as PDDL files."""

from __future__ import annotations

import os

import click

from ..cli.lazy import force_option
from ..errors import InputError, Pos
from ..outputs import check_output, write_output


@click.group()
def export():
    """Export a scenario to other planners' formats (pddl)."""


@export.command("pddl")
@click.argument("scenario", type=click.Path())
@click.option(
    "--out",
    "out_dir",
    type=click.Path(),
    default=".",
    show_default=True,
    help="Directory for domain.pddl and problem.pddl.",
)
@click.option("--task", "tasks", multiple=True, help="Task formula instead of the scenario's (repeatable: and).")
@click.option("--untyped", is_flag=True, help="No :typing (every object of type object).")
@force_option
def pddl(scenario, out_dir, tasks, untyped, force):
    """Write domain.pddl and problem.pddl for the scenario's action layer and task (docs/interop.md)."""
    from ..lang.files import read_task
    from ..lang.formulas import conjunction
    from ..lang.scenario import load_scenario
    from .pddl_export import export_task

    sc = load_scenario(scenario)
    formulas = [read_task(t, "--task") for t in tasks] if tasks else list(sc.tasks)
    if not formulas:
        raise InputError(
            "the scenario has no task (a goal is a configuration goal, not a task): give --task FORMULA",
            Pos(scenario, 1, 1),
        )
    exported = export_task(sc.domain, sc.state, conjunction(formulas), name=sc.name, typing=not untyped)
    files = [
        (os.path.join(out_dir, name), text)
        for name, text in (("domain.pddl", exported.domain_text()), ("problem.pddl", exported.problem_text()))
    ]
    for path, _ in files:  # both checked before either is written (peisplan.outputs)
        check_output(path, force=force)
    try:
        os.makedirs(out_dir, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot write {out_dir}: {exc.strerror}") from None
    written = []
    for path, text in files:
        write_output(path, text, force=force)
        written.append(path)
    for path in written:
        click.echo(path)
