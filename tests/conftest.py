import os

import pytest
from hypothesis import settings

settings.register_profile("ci", max_examples=60, deadline=None, derandomize=True)
settings.register_profile("dev", max_examples=30, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

# A search that runs past this many seconds shows progress on stderr (peisplan.cli.progress.Watch); the
# tests compare stderr, so a loaded machine must not add lines (tests/test_progress.py sets it back).
os.environ["PEISPLAN_PROGRESS_AFTER"] = "3600"

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DATA = os.path.join(ROOT, "tests", "data")


@pytest.fixture(autouse=True)
def _commands_stay_lazy():
    """A command run in-process (check, execute, trace, verify …) is loaded into the command group; put
    the group back as it was, for the tests that check what a fresh group has imported (test_startup.py)."""
    from peisplan.cli.app import cli

    loaded = dict(cli.commands)
    yield
    cli.commands.clear()
    cli.commands.update(loaded)


def run_cli(capsys, *args):
    """Run ``peisplan ARGS`` in-process: (exit status, stdout, stderr)."""
    import pytest

    from peisplan.cli import app, main

    loaded = dict(app.cli.commands)  # the group imports a lazy command on first use: forget it after
    try:
        with pytest.raises(SystemExit) as exc:
            main(list(args))
            raise SystemExit(0)
    finally:
        app.cli.commands.clear()
        app.cli.commands.update(loaded)
    out, err = capsys.readouterr()
    return exc.value.code or 0, out, err
