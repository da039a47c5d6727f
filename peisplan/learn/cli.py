"""``peisplan costs learn TRACE… --out FILE`` and ``peisplan costs show FILE``.

A trace that is not a readable peisplan trace is an error (``peisplan: error: FILE: message``,
exit 2); a cut-off trace is learned from as far as it is readable, with a warning; a bad
``--prior-runs`` or ``--failure-weight`` (negative, not finite) is an error located at the option.
"""

from __future__ import annotations

import math

import click

from ..cli.lazy import force_option
from ..errors import InputError, Pos


def finite_option(value: float | None, option: str) -> float | None:
    """``value`` if it is a finite number >= 0 (or None), else an error located at ``option``."""
    if value is not None and not (math.isfinite(value) and value >= 0):
        raise InputError(f"must be a finite number >= 0, got {value:g}", Pos(option, 1, 1))
    return value


def _warn(message: str) -> None:
    click.echo(f"peisplan: warning: {message}", err=True)


def learn_file(
    traces,
    out: str,
    *,
    prior_runs: float | None = None,
    weight: float | None = None,
    update: bool = False,
    force: bool = False,
):
    """Learn from ``traces`` and write ``out`` (adding to the statistics ``out`` holds if ``update``
    and it exists); warnings go to stderr. Returns the :class:`~peisplan.learn.learner.Learning`.
    Without ``update``, ``out`` follows :mod:`peisplan.outputs` (an existing file needs ``force``)."""
    import os

    from ..trace.errors import TraceError
    from .costfile import read_cost_file
    from .learner import learn_costs, read_traces

    try:
        parts, warnings = read_traces(traces)
    except TraceError as exc:
        raise InputError(str(exc), None) from None
    previous = read_cost_file(out) if update and os.path.exists(out) else None
    learning = learn_costs(parts, prior_runs=prior_runs, weight=weight, previous=previous)
    for w in warnings + learning.warnings:
        _warn(w)
    if update:  # execute --learn FILE: the file is updated in place, by design
        try:
            with open(out, "w", encoding="utf-8") as handle:
                handle.write(learning.text())
        except OSError as exc:
            raise InputError(f"cannot write {out}: {exc.strerror}", None) from None
    else:
        from ..outputs import write_output

        write_output(out, learning.text(), force=force)
    return learning


@click.group("costs")
def costs() -> None:
    """Learn instance costs from execution traces, and show them (docs/learning.md)."""


@costs.command("learn")
@click.argument("traces", nargs=-1, required=True, type=click.Path())
@click.option(
    "--out",
    required=True,
    type=click.Path(),
    metavar="FILE",
    help="Costs file to write: (cost DEVICE ID V) facts, each with its statistics.",
)
@force_option
@click.option(
    "--prior-runs",
    type=float,
    default=None,
    metavar="N",
    help="Weight of the prior, in runs at the pooled rate of all instances (default 1).",
)
@click.option(
    "--failure-weight",
    type=float,
    default=None,
    metavar="W",
    help="Cost of one failure, instead of the (costs :failure W) the traces recorded (default 10).",
)
def learn_command(traces, out, force, prior_runs, failure_weight) -> None:
    """Learn (cost DEVICE ID V) facts from traces: each instance's base cost plus the failure weight times
    the chance that it fails while it runs (a Gamma-Poisson estimate of its failure rate)."""
    prior_runs = finite_option(prior_runs, "--prior-runs")
    failure_weight = finite_option(failure_weight, "--failure-weight")
    import os

    from ..outputs import check_output

    check_output(out, force=force)  # before reading the traces; and never over one of them
    for trace in traces:
        if os.path.exists(trace) and os.path.exists(out) and os.path.samefile(trace, out):
            raise InputError(f"{out}: is the trace {trace} this command reads; refusing to write over it")
    learning = learn_file(traces, out, prior_runs=prior_runs, weight=failure_weight, force=force)
    costs_written = sum(1 for item in learning.learned if item.cost is not None)
    click.echo(
        f"peisplan: {costs_written} learned cost(s) of {len(learning.learned)} instance(s) from "
        f"{learning.traces} trace(s); wrote {out}",
        err=True,
    )


@costs.command("show")
@click.argument("file", type=click.Path())
def show_command(file) -> None:
    """Print a costs file as a table: per instance its statistics, failure rate and learned cost."""
    from .costfile import fact_instance, read_cost_file
    from .table import cost_table

    data = read_cost_file(file)
    facts = {fact_instance(f): f for f in data.facts}
    click.echo(cost_table(data, facts), nl=False)
