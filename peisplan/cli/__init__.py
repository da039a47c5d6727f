"""The ``peisplan`` command line: click commands, output rendering and benchmarks.

``main`` and ``cli`` load on first use, so importing :mod:`peisplan.cli.render` does not pull in
every command.
"""


def __getattr__(name):
    if name in ("main", "cli"):
        from . import app

        return getattr(app, name)
    raise AttributeError(name)
