"""Issue 13: every bad input is one clean error line, every output file is written by one rule, and a
signal during ``execute`` leaves a complete trace.

The adversarial inputs are the table in ``tests/attacks.py`` (input -> exit status and message
fragment); each runs in-process here. The rest needs processes of its own: standard output on
``/dev/full``, signals, a busy Zenoh port.
"""

from __future__ import annotations

import importlib.util
import json
import os
import signal
import socket
import subprocess
import sys
import time

import pytest
from attacks import BIG, ROOT, SCENARIOS, attacks, materialize, run_in_process
from mcap.reader import make_reader

from peisplan.cli.lazy import DEFAULT_MAX_INPUT_BYTES
from peisplan.cli.render import dumps
from peisplan.errors import InputError, one_line, quote
from peisplan.lang import reader
from peisplan.lang.reader import data_problem, input_limit, read_bytes, recording_inputs
from peisplan.outputs import check_output, fresh_path, write_output
from peisplan.trace.mcapio import measure

HAS_ZENOH = importlib.util.find_spec("zenoh") is not None


@pytest.fixture(scope="module")
def arena(tmp_path_factory):
    path = str(tmp_path_factory.mktemp("arena"))
    materialize(path)
    return path


def _strict(text: str):
    """JSON text parsed strictly: NaN and Infinity are errors."""

    def refuse(token):
        raise ValueError(f"not strict JSON: {token}")

    return json.loads(text, parse_constant=refuse)


@pytest.mark.parametrize("attack", attacks(), ids=lambda a: a.name)
def test_attack(attack, arena):
    if "zenoh" in attack.argv and not HAS_ZENOH:
        pytest.skip("needs the zenoh extra")
    status, out, err = run_in_process(attack.args(arena))
    assert status == attack.status, err
    if status == 0:
        return
    lines = err.splitlines()
    assert lines and lines[-1].startswith("peisplan: error: "), err
    line = lines[-1] if status == 2 else err
    assert len(line) <= 500 and "Traceback" not in err
    assert attack.fragment.replace("{A}", arena) in err + out
    # never more than 40 characters of a token of the input, nor a line of a file that is not peisplan's
    assert "x" * 41 not in err and BIG[:41] not in err and "root:" not in err and "daemon" not in err
    if not attack.name.startswith(("lint-", "action-loose-execute")):
        assert len(lines) == 1, err


def test_the_attacks_wrote_over_no_file(arena):
    for name in ("door.dom", "door.state", "news.dom"):
        with open(os.path.join(arena, name), encoding="utf-8") as handle:
            assert (
                handle.read()
                == open(os.path.join(ROOT, "tests", "data", {"news.dom": "task-news.dom"}.get(name, name))).read()
            )
    with open(os.path.join(arena, "exists.json")) as handle:
        assert handle.read() == "{}\n"
    with open(os.path.join(SCENARIOS, "..", "domains", "cross-door.dom")) as handle:
        assert handle.read().lstrip().startswith(";")


# --------------------------------------------------------------------------- the shared mechanisms


def test_one_line_and_quote_bound_what_a_message_shows():
    assert quote("x" * 100) == "x" * 40 + "…" and quote("short") == "short"
    assert one_line("a\nb") == "a b" and len(one_line("y" * 10_000)) == 500
    assert str(InputError("m")) == "m"


def test_read_bytes_refuses_special_and_large_files_before_reading_them(tmp_path):
    small = tmp_path / "small.state"
    small.write_text("(state)")
    assert read_bytes(str(small)) == b"(state)"
    with input_limit(3), pytest.raises(InputError, match="7 bytes is over the input limit of 3 bytes"):
        read_bytes(str(small))
    with pytest.raises(InputError, match="a character device"):
        read_bytes("/dev/zero")
    os.mkfifo(tmp_path / "fifo")
    with pytest.raises(InputError, match="a FIFO"):  # and does not hang: the FIFO is never opened
        read_bytes(str(tmp_path / "fifo"))
    assert reader.max_input_bytes() == DEFAULT_MAX_INPUT_BYTES == 64 * 1024 * 1024


def test_outputs_refuse_existing_files_and_inputs_of_the_run(tmp_path):
    out = str(tmp_path / "out.txt")
    write_output(out, "one")
    with pytest.raises(InputError, match="exists; give --force"):
        write_output(out, "two")
    write_output(out, "two", force=True)
    assert open(out).read() == "two"
    with recording_inputs():
        read_bytes(out)
        with pytest.raises(InputError, match="is an input of this run"):
            check_output(out, force=True)
    check_output(out, force=True)  # outside the run that read it
    assert fresh_path(out) == str(tmp_path / "out-2.txt")
    assert fresh_path(str(tmp_path / "new.txt")) == str(tmp_path / "new.txt")


def test_dumps_is_strict_json():
    assert dumps({"cost": 1.5}) == '{\n  "cost": 1.5\n}\n'
    with pytest.raises(ValueError):
        dumps({"cost": float("inf")})


def test_data_problem_finds_depth_and_non_finite_numbers():
    assert data_problem({"a": [1, 2.5, "x"]}) is None
    assert data_problem({"a": [1, float("nan")]}) == ("a[1]", "numbers must be finite, got nan")
    deep: list = []
    for _ in range(150):
        deep = [deep]
    where, why = data_problem({"k": deep})
    assert where.startswith("k[0][0]") and "nested too deeply" in why
    assert data_problem({"k": 10**400})[1].startswith("numbers must be finite floats")


def test_nesting_at_the_bound_is_read_and_planned(tmp_path):
    """100 levels are allowed, and nothing after the reader recurses out of the stack on them."""
    from peisplan import load_domain, load_state, plan_configurations, read_goal

    domain = tmp_path / "deep.dom"
    domain.write_text(
        "(functionality :name (cam ?r ?id) :precond ("
        + "(not " * 49
        + "(blind ?r)"
        + ")" * 49
        + ") :postcond ((seen ?r = "
        + "(" * 97
        + ")" * 97
        + ")))"
    )
    state = tmp_path / "deep.state"
    state.write_text("(state (robot r) (funct r cam c) (p " + "(" * 98 + ")" * 98 + "))")
    [config] = plan_configurations(load_domain(str(domain)), load_state(str(state)), read_goal("(cam r c)"), top=1)
    assert "((((" in dumps({"postconditions": [str(p) for p in config.postconditions]})
    with pytest.raises(InputError, match="nested too deeply"):
        load_state_text = tmp_path / "deeper.state"
        load_state_text.write_text("(state (p " + "(" * 99 + ")" * 99 + "))")
        load_state(str(load_state_text))


def test_every_json_output_is_strict(arena):
    door = ("--domain", f"{arena}/door.dom", "--state", f"{arena}/door.state")
    status, out, _ = run_in_process(["plan", *door, "--goal", "(do-cross-door pippi door1)"])
    plan = _strict(out)
    assert status == 0 and plan["configurations"]
    status, out, _ = run_in_process(
        ["plan", "--domain", f"{arena}/news.dom", "--state", f"{arena}/news.state", "--task", "(holding johanna paper)"]
    )
    assert _strict(out)["actions"]
    config = os.path.join(arena, "plan-output.json")
    with open(config, "w") as handle:
        handle.write(json.dumps(plan))
    status, out, _ = run_in_process(["check", *door, "--format", "json", config])
    assert status == 0 and _strict(out)["admissible"]


# --------------------------------------------------------------------------- standard output, Zenoh


def _peisplan(*args, stdout=subprocess.PIPE, timeout=120):
    env = dict(os.environ, PYTHONPATH=ROOT + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return subprocess.run(
        [sys.executable, "-m", "peisplan.cli", *args],
        stdout=stdout,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        timeout=timeout,
    )


@pytest.mark.parametrize(
    "args",
    [
        (
            "plan",
            "--domain",
            "tests/data/door.dom",
            "--state",
            "tests/data/door.state",
            "--goal",
            "(do-cross-door pippi door1)",
        ),
        ("verify", "--list"),
        ("--help",),
    ],
    ids=lambda a: a[0],
)
def test_standard_output_on_a_full_disk_is_one_error_line(args):
    with open("/dev/full", "w") as full:
        proc = _peisplan(*[os.path.join(ROOT, a) if a.startswith("tests/") else a for a in args], stdout=full)
    assert proc.returncode == 2
    assert proc.stderr == "peisplan: error: cannot write standard output: No space left on device\n"


@pytest.mark.skipif(not HAS_ZENOH, reason="needs the zenoh extra")
def test_a_busy_zenoh_port_is_one_line_naming_it():
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        proc = _peisplan(
            "world-server",
            "--scenario",
            os.path.join(SCENARIOS, "exp1-cross-door.toml"),
            "--listen",
            f"tcp/127.0.0.1:{port}",
        )
    assert proc.returncode == 2
    assert proc.stderr == (
        f"peisplan: error: cannot listen on tcp/127.0.0.1:{port}: port {port} is already in use "
        "(another process listens there)\n"
    )


# --------------------------------------------------------------------------- signals during execute


def _long_scenario(tmp_path) -> str:
    """Experiment 1, kept running by an event near the end of a simulated day."""
    from attacks import _scenario

    text = _scenario(
        replace=[
            ("max_time = 200", "max_time = 86400"),
            ('when = { started = "(do-cross-door emil door1)" }\ndelay = 3.0', "at = 80000.0"),
        ]
    )
    path = tmp_path / "long.toml"
    path.write_text(text)
    return str(path)


def _interrupt(tmp_path, signum, *fabric):
    trace = tmp_path / "run.mcap"
    env = dict(os.environ, PYTHONPATH=ROOT + os.pathsep + os.environ.get("PYTHONPATH", ""))
    child = subprocess.Popen(
        [sys.executable, "-m", "peisplan.cli", "execute", _long_scenario(tmp_path), "--trace", str(trace), *fabric],
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    try:
        seen = ""
        while "start " not in seen:
            line = child.stderr.readline()
            assert line, "execute ended before its first action started"
            seen += line
        time.sleep(0.5)
        child.send_signal(signum)
        err = child.stderr.read()
        status = child.wait(timeout=60)
    finally:
        if child.poll() is None:
            child.kill()
    return status, err, trace


def _assert_complete(trace) -> None:
    with open(trace, "rb") as handle:
        summary = make_reader(handle, validate_crcs=True).get_summary()
    assert summary is not None and summary.statistics.message_count > 0 and measure(trace).complete


@pytest.mark.parametrize("signum,status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)], ids=["SIGINT", "SIGTERM"])
def test_a_signal_during_execute_closes_the_trace_once_and_exits_128_plus_n(tmp_path, signum, status):
    code, err, trace = _interrupt(tmp_path, signum)
    name = signal.Signals(signum).name
    assert code == status, err
    assert f"peisplan: interrupted by {name}; stopped at " in err and f"the trace {trace} is complete" in err
    assert "writer is closed" not in err and "Traceback" not in err
    _assert_complete(trace)
    from peisplan.trace import read_trace

    recorded = read_trace(str(trace))
    assert recorded.complete and any(f"interrupted by {name}" in log.message for log in recorded.logs)


@pytest.mark.skipif(not HAS_ZENOH, reason="needs the zenoh extra")
@pytest.mark.parametrize("signum,status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)], ids=["SIGINT", "SIGTERM"])
def test_a_signal_during_a_zenoh_execute_closes_the_trace_and_stops_the_processes(tmp_path, signum, status):
    code, err, trace = _interrupt(tmp_path, signum, "--fabric", "zenoh", "--spawn")
    assert code == status, err
    assert f"interrupted by {signal.Signals(signum).name}" in err and "writer is closed" not in err
    _assert_complete(trace)
