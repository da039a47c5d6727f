import os

from hypothesis import settings

settings.register_profile("ci", max_examples=60, deadline=None, derandomize=True)
settings.register_profile("dev", max_examples=30, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DATA = os.path.join(ROOT, "tests", "data")


def run_cli(capsys, *args):
    """Run ``peisplan ARGS`` in-process: (exit status, stdout, stderr)."""
    import pytest

    from peisplan.cli import app, main

    loaded = dict(app.cli.commands)     # the group imports a lazy command on first use: forget it after
    try:
        with pytest.raises(SystemExit) as exc:
            main(list(args))
            raise SystemExit(0)
    finally:
        app.cli.commands.clear()
        app.cli.commands.update(loaded)
    out, err = capsys.readouterr()
    return exc.value.code or 0, out, err
