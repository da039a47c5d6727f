"""Without the Zenoh extra, every command that needs it says so in one line (exit 2), no traceback.

The extra is hidden, not uninstalled: a fresh interpreter whose ``import zenoh`` fails
(``sys.modules["zenoh"] = None``) runs the command.
"""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EXP3 = os.path.join(ROOT, "scenarios", "exp3-smell-fridge.toml")
HIDE_ZENOH = "import sys; sys.modules['zenoh'] = None; from peisplan.cli import main; main(sys.argv[1:])"


def without_zenoh(*args, cwd):
    return subprocess.run(
        [sys.executable, "-c", HIDE_ZENOH, *args], capture_output=True, text=True, cwd=cwd, timeout=120
    )


@pytest.mark.parametrize(
    "args, what",
    [
        (["bench", "fabric", "--repeat", "1"], "peisplan bench fabric"),
        (["execute", EXP3, "--fabric", "zenoh", "--spawn"], "--fabric zenoh"),
    ],
)
def test_one_line_naming_the_extra(args, what, tmp_path):
    proc = without_zenoh(*args, cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr == f"peisplan: error: {what} needs the optional extra: pip install 'peisplan[zenoh]'\n"
    assert proc.stdout == ""
    assert not list(tmp_path.iterdir()), "nothing started, nothing written"
