"""A click group whose commands are imported when they are used (click's "Lazily Loading Subcommands").

A command is named by ``"package.module:attribute"``; :meth:`LazyGroup.get_command` imports its
module the first time the command runs or its own ``--help`` is asked for, so ``peisplan plan``
never imports the simulator, the trace reader or Zenoh. The group's own ``--help`` lists each
command not yet imported with the summary declared next to its import path (the first paragraph
of the command's help), so listing the commands imports none of them: importing
``peisplan.trace.cli`` alone loads mcap. ``tests/test_cli_lazy.py`` checks every summary against
the command's own help.
"""
from __future__ import annotations

import importlib
from typing import NamedTuple

import click


class LazyCommand(NamedTuple):
    """Where a command lives and what the group's ``--help`` says about it until it is imported."""

    import_path: str        # "package.module:attribute", the attribute a click.Command
    summary: str            # the first paragraph of the command's help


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
        shown = {name: self.commands.get(name) or click.Command(name, help=self.lazy_commands[name].summary)
                 for name in self.list_commands(ctx)}
        click.Group(self.name, commands=shown).format_commands(ctx, formatter)
