"""A click group whose commands are imported when they are used (click's "Lazily Loading Subcommands").

A command is named by ``"package.module:attribute"``; :meth:`LazyGroup.get_command` imports its
module the first time the command runs or its own ``--help`` is asked for, so ``peisplan plan``
never imports the simulator, the trace reader or Zenoh. The group's own ``--help`` lists each
command not yet imported with the summary declared next to its import path (the first paragraph
of the command's help), so listing the commands imports none of them: importing
``peisplan.trace.cli`` alone loads mcap. ``tests/test_cli_lazy.py`` checks every summary against
the command's own help.

The options every file-reading or file-writing command shares are defined here too, since this
module is the one every command (built in or lazy) can import without loading anything else:

* ``--max-input-bytes N``: the largest input file read (default 64 MiB; also the environment
  variable ``PEISPLAN_MAX_INPUT_BYTES``), see :func:`peisplan.lang.reader.read_bytes`;
* ``--force``: let an output option write over an existing file (never over an input of the
  run), see :mod:`peisplan.outputs`.
"""

from __future__ import annotations

import importlib
import math
from collections.abc import Callable
from typing import Any, NamedTuple, TypeVar

import click

F = TypeVar("F", bound=Callable[..., Any])

DEFAULT_MAX_INPUT_BYTES = 64 * 1024 * 1024  # peisplan.lang.reader's (not imported: start-up)


class LazyCommand(NamedTuple):
    """Where a command lives and what the group's ``--help`` says about it until it is imported."""

    import_path: str  # "package.module:attribute", the attribute a click.Command
    summary: str  # the first paragraph of the command's help


class LazyGroup(click.Group):
    """A click group that also holds commands by import path and imports each on first use."""

    def __init__(self, *args, lazy_commands: dict[str, LazyCommand] | None = None, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.lazy_commands = dict(lazy_commands or {})

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted({*super().list_commands(ctx), *self.lazy_commands})

    def get_command(self, ctx: click.Context, name: str) -> click.Command | None:
        if name not in self.commands and name in self.lazy_commands:
            self.add_command(self.load(name), name)
        return super().get_command(ctx, name)

    def load(self, name: str) -> click.Command:
        """Import the command ``name`` (not yet added to the group)."""
        module_name, _, attribute = self.lazy_commands[name].import_path.partition(":")
        command = getattr(importlib.import_module(module_name), attribute)
        if not isinstance(command, click.Command):
            raise TypeError(f"{self.lazy_commands[name].import_path} is not a click command")
        return command

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        """Click's listing, with a stand-in carrying the declared summary for each command not imported."""
        shown = {
            name: self.commands.get(name) or click.Command(name, help=self.lazy_commands[name].summary)
            for name in self.list_commands(ctx)
        }
        click.Group(self.name, commands=shown).format_commands(ctx, formatter)


# --------------------------------------------------------------------------- shared options


class Seconds(click.FloatRange):
    """A positive, finite number of seconds (``--timeout``): click's FloatRange lets ``nan`` and
    ``inf`` through, which no bound can use."""

    name = "float"  # as click.FloatRange: the help keeps its metavar FLOAT

    def __init__(self) -> None:
        super().__init__(min=0, min_open=True)

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> Any:
        seconds = super().convert(value, param, ctx)
        if not math.isfinite(seconds):
            self.fail(f"{value!r} is not a finite number of seconds", param, ctx)
        return seconds


def _set_input_limit(ctx: click.Context, _param: click.Parameter, value: int) -> None:
    from ..lang.reader import input_limit

    ctx.with_resource(input_limit(value))


def input_options(f: F) -> F:
    """``--max-input-bytes N`` on a command that reads files."""
    return click.option(
        "--max-input-bytes",
        type=click.IntRange(min=1),
        default=DEFAULT_MAX_INPUT_BYTES,
        envvar="PEISPLAN_MAX_INPUT_BYTES",
        show_default=True,
        metavar="N",
        expose_value=False,
        is_eager=True,
        callback=_set_input_limit,
        help="Refuse an input file larger than N bytes (checked before it is read).",
    )(f)


def force_option(f: F) -> F:
    """``--force`` on a command that writes a file."""
    return click.option(
        "--force", is_flag=True, help="Overwrite an existing output file (never a file this run reads)."
    )(f)
