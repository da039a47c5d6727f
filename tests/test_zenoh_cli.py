"""`peisplan execute --fabric zenoh`, `peisplan agent` and `peisplan world-server` on the command line:
the missing extra, option checks, the in-process refusal of kill-agent, a spawned run end to end."""

import json
import os
import subprocess
import sys

import pytest
from conftest import run_cli
from schemas import assert_matches

from peisplan.trace import read_trace

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENARIOS = os.path.join(ROOT, "scenarios")
EXP3 = os.path.join(SCENARIOS, "exp3-smell-fridge.toml")
KILL = os.path.join(SCENARIOS, "exp5-kill-tracker.toml")
EXTRA = "needs the optional extra: pip install 'peisplan[zenoh]'"


@pytest.fixture
def no_zenoh(monkeypatch):
    monkeypatch.setitem(sys.modules, "zenoh", None)  # `import zenoh` now raises ImportError


def test_without_the_extra_each_command_says_which_extra_to_install(no_zenoh, capsys, tmp_path):
    code, out, err = run_cli(capsys, "execute", EXP3, "--fabric", "zenoh", "--spawn", "--trace", str(tmp_path / "t"))
    assert code == 2 and out == ""
    assert err == f"peisplan: error: --fabric zenoh {EXTRA}\n"
    for command in (["agent", "--device", "pippi"], ["world-server"]):
        code, _out, err = run_cli(capsys, *command, "--scenario", EXP3)
        assert code == 2 and err == f"peisplan: error: peisplan {command[0]} {EXTRA}\n"


def test_importing_peisplan_does_not_import_zenoh():
    code = "import sys, peisplan.cli, peisplan.distributed.cli; print('zenoh' in sys.modules)"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert proc.stdout.strip() == "False", proc.stderr


def test_options_that_need_zenoh_and_kill_agent_in_process_are_refused(capsys, tmp_path):
    code, _out, err = run_cli(capsys, "execute", EXP3, "--spawn")
    assert code == 2 and "--spawn, --connect and --listen need --fabric zenoh" in err
    code, _out, err = run_cli(capsys, "execute", KILL, "--trace", str(tmp_path / "k.mcap"))
    assert code == 2
    assert err.startswith(f"peisplan: error: {KILL}:") and "a 'kill-agent' event needs device agents" in err
    assert not (tmp_path / "k.mcap").exists()


def test_bad_endpoints_and_a_missing_peer_are_usage_errors(capsys):
    pytest.importorskip("zenoh")
    code, _out, err = run_cli(capsys, "execute", EXP3, "--fabric", "zenoh")
    assert code == 2 and "needs --spawn or --connect ENDPOINT" in err
    code, _out, err = run_cli(capsys, "execute", EXP3, "--fabric", "zenoh", "--connect", "localhost:7447")
    assert code == 2 and "not a Zenoh endpoint" in err
    code, _out, err = run_cli(capsys, "agent", "--device", "pippi", "--scenario", EXP3, "--listen", "nowhere")
    assert code == 2 and "not a Zenoh endpoint" in err


def test_a_spawned_kill_run_on_the_command_line(tmp_path):
    pytest.importorskip("zenoh")
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "peisplan.cli",
            "execute",
            KILL,
            "--fabric",
            "zenoh",
            "--spawn",
            "--json",
            "--trace",
            str(tmp_path / "kill.mcap"),
        ],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["outcome"] == "success" and out["reconfigurations"][0]["by"] == ["astrid/id41", "astrid/id45"]
    assert "event   Tracker's agent killed" in proc.stderr
    assert "failure tracker/id32 (tracking-system): tracker left the ecology" in proc.stderr
    assert proc.stderr.startswith(f"peisplan: run {out['run_id']} on --fabric zenoh\n")
    assert read_trace(str(tmp_path / "kill.mcap")).metadata["run_id"] == out["run_id"]
    assert_matches(out, "execute.json")


def test_run_options_are_checked_before_anything_starts(capsys, tmp_path):
    code, _out, err = run_cli(capsys, "execute", EXP3, "--allow-external")
    assert code == 2 and "--allow-external and --zenoh-config need --fabric zenoh" in err
    pytest.importorskip("zenoh")
    missing = tmp_path / "missing.json5"
    code, _out, err = run_cli(capsys, "execute", EXP3, "--fabric", "zenoh", "--spawn", "--zenoh-config", str(missing))
    assert code == 2 and err.count("\n") == 1 and f"{missing}: no such Zenoh configuration file" in err
    bad = tmp_path / "bad.json5"
    bad.write_text("{ transport: { link: { tls: { root_ca_certificate: 7 } } }")
    for command in (
        ["execute", EXP3, "--fabric", "zenoh", "--spawn"],
        ["world-server", "--scenario", EXP3],
        ["agent", "--device", "pippi", "--scenario", EXP3],
    ):
        code, _out, err = run_cli(capsys, *command, "--zenoh-config", str(bad))
        assert code == 2 and err.count("\n") == 1 and f"{bad}: not a Zenoh configuration" in err, command
