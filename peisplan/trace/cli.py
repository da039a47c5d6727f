"""``peisplan trace …``: summarise, chart, export and recover execution traces.

Errors about a file (missing, corrupt, unwritable) print one line
``peisplan: error: FILE: message`` on stderr and exit with status 2.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

import click

from ..cli.lazy import force_option
from ..errors import InputError, one_line
from .errors import TraceError


def _reporting_errors(command: Callable[..., Any]) -> Callable[..., Any]:
    """Turn trace and OS errors into the one-line message and exit status 2."""

    @functools.wraps(command)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return command(*args, **kwargs)
        except TraceError as exc:
            message = str(exc)
        except OSError as exc:
            where = exc.filename if exc.filename is not None else "?"
            message = f"{where}: {exc.strerror or exc}"
        click.echo(one_line(f"peisplan: error: {message}"), err=True)
        raise click.exceptions.Exit(2)

    return wrapper


def _check_output(check: Callable[..., None], source: str, output: str, force: bool) -> None:
    """The output rules of :mod:`peisplan.outputs`: no existing file without --force, never the trace read."""
    import os

    if os.path.exists(source) and os.path.exists(output) and os.path.samefile(source, output):
        raise InputError(f"{output}: is the trace this command reads; refusing to write over it")
    check(output, force=force)


@click.group("trace")
def trace() -> None:
    """Inspect execution traces (MCAP files written by `peisplan execute`)."""


@trace.command("summary")
@click.argument("file")
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON.")
@_reporting_errors
def summary_command(file: str, as_json: bool) -> None:
    """Scenario, duration, message counts, actions, failures, re-configurations, re-plans."""
    from ..cli.render import dumps
    from .reader import read_trace
    from .summary import format_summary, summarize

    result = summarize(read_trace(file))
    if as_json:
        click.echo(dumps(result), nl=False)
    else:
        click.echo(format_summary(result), nl=False)


@trace.command("gantt")
@click.argument("file")
@click.option(
    "-o",
    "--output",
    "output",
    required=True,
    metavar="OUT.png|OUT.svg",
    help="Image to write; the format follows the extension.",
)
@force_option
@_reporting_errors
def gantt_command(file: str, output: str, force: bool) -> None:
    """Draw the temporal diagram (as in thesis Figures 7.13, 7.19, 7.22, 7.27)."""
    from ..outputs import check_output
    from .gantt import gantt

    _check_output(check_output, file, output, force)
    model = gantt(file, output)
    click.echo(f"wrote {output} ({len(model.rows)} rows, {model.end - model.start:.2f} s)")


@trace.command("export")
@click.argument("file")
@click.option("--rosbag", "rosbag_dir", required=True, metavar="DIR", help="New directory for a ROS 2 (Humble) bag.")
@_reporting_errors
def export_command(file: str, rosbag_dir: str) -> None:
    """Export poses, transforms, logs and events as a ROS 2 bag."""
    from .rosbag import export_rosbag

    report = export_rosbag(file, rosbag_dir)
    click.echo(f"wrote {report.bag} ({report.messages} messages)")
    for topic, count in report.topics.items():
        click.echo(f"  {topic:<32} {count:>8}")


@trace.command("recover")
@click.argument("file")
@click.option("-o", "--output", "output", required=True, metavar="OUT", help="New MCAP file to write.")
@force_option
@_reporting_errors
def recover_command(file: str, output: str, force: bool) -> None:
    """Rebuild a valid MCAP file from a trace cut off mid-write (e.g. by SIGKILL)."""
    from ..outputs import check_output
    from .recover import recover

    _check_output(check_output, file, output, force)
    report = recover(file, output)
    state = (
        "was complete" if report.was_complete else f"was truncated; {report.discarded_bytes} trailing bytes discarded"
    )
    last = f", last at t={report.last_time:.3f} s" if report.last_time is not None else ""
    click.echo(
        f"wrote {report.destination}: kept {report.messages} messages on "
        f"{report.channels} channels{last} (source {state})"
    )
