"""Long commands show progress on stderr — a bar on a terminal, plain lines elsewhere — and never on stdout."""

from __future__ import annotations

import io
import json
import os

from conftest import DATA, run_cli

from peisplan.cli.progress import Progress


class Clock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def test_plain_lines_at_most_every_interval_and_one_at_the_end():
    stream, clock = io.StringIO(), Clock()
    with Progress("peisplan bench x", stream=stream, interval=5.0, clock=clock, terminal=False) as p:
        for done in range(10):
            clock.now = done * 2.0
            p.update(done, 10, f"case {done}")
        clock.now = 20.0
        p.update(10, 10)
    lines = stream.getvalue().splitlines()
    assert lines == [
        "peisplan bench x: 0/10 (case 0), 0.0 s",
        "peisplan bench x: 3/10 (case 3), 6.0 s",
        "peisplan bench x: 6/10 (case 6), 12.0 s",
        "peisplan bench x: 9/10 (case 9), 18.0 s",
        "peisplan bench x: 10/10 done, 20.0 s",
    ]
    assert "\r" not in stream.getvalue()


def test_a_terminal_gets_a_bar_and_result_lines_do_not_tear_it(capsys):
    stream = io.StringIO()
    with Progress("peisplan verify: examples", stream=stream, terminal=True) as p:
        p.update(0, 40, "theorem_4_1_soundness")
        p.update(20, 40, "theorem_4_1_soundness")
        p.print("theorem_4_1_soundness   20 examples ok")
        p.update(40, 40)
    bar = stream.getvalue()
    assert "\r" in bar and "peisplan verify: examples" in bar and "40/40" in bar
    assert capsys.readouterr().out == "theorem_4_1_soundness   20 examples ok\n"


def test_bench_prints_json_on_stdout_and_progress_on_stderr(capsys):
    code, out, err = run_cli(capsys, "bench", "configurations", "--repeat", "1")
    assert code == 0
    assert json.loads(out)["benchmark"] == "configurations"  # stdout is the JSON, nothing else
    lines = err.splitlines()
    assert lines[0].startswith("peisplan bench configurations: 0/7 (sec4.7-cross-door)")
    assert lines[-1].startswith("peisplan bench configurations: 7/7 done")


def test_every_benchmark_reports_progress():
    import importlib
    import inspect

    from peisplan.cli.app import BENCHMARKS

    for name, b in BENCHMARKS.items():
        function = getattr(importlib.import_module(b.module), b.function)
        assert "progress" in inspect.signature(function).parameters, f"bench {name} shows no progress"


def test_verify_counts_examples_on_stderr_and_keeps_stdout_for_results(capsys, tmp_path):
    code, out, err = run_cli(
        capsys,
        "verify",
        "--property",
        "theorem_4_1_soundness",
        "--examples",
        "12",
        "--seed",
        "1",
        "--counterexamples",
        str(tmp_path),
    )
    assert code == 0
    assert err.splitlines()[-1].startswith("peisplan verify: examples: 12/12 done")
    assert "examples:" not in out and out.splitlines()[1].startswith("theorem_4_1_soundness")


def test_a_search_is_silent_for_two_seconds_then_says_what_it_has_done():
    from peisplan.cli.progress import Watch

    counts = iter(range(0, 10_000, 100))
    quick, slow = io.StringIO(), io.StringIO()
    with Watch(
        "peisplan plan: search nodes", lambda: (next(counts), "searching"), after=0.5, stream=quick, terminal=False
    ):
        pass
    with Watch(
        "peisplan plan: search nodes",
        lambda: (next(counts), "searching"),
        after=0.05,
        interval=0.05,
        stream=slow,
        terminal=False,
    ):
        import time

        time.sleep(0.3)
    assert quick.getvalue() == ""  # answered before `after`: nothing
    lines = slow.getvalue().splitlines()
    assert len(lines) >= 3 and lines[0].startswith("peisplan plan: search nodes: ")
    assert "(searching)" in lines[0] and " done, " in lines[-1]
    first, last = (int(line.split(": ")[2].split()[0]) for line in (lines[0], lines[-1]))
    assert last > first  # the final count, not the last shown


def test_a_long_plan_reports_its_search_on_stderr_only(capsys, monkeypatch):
    """``peisplan plan`` that runs past two seconds (here a search stopped by --timeout 2.5)."""
    monkeypatch.delenv("PEISPLAN_PROGRESS_AFTER")  # the default: two seconds
    code, out, err = run_cli(
        capsys,
        "plan",
        "--domain",
        os.path.join(DATA, "boom.dom"),
        "--state",
        os.path.join(DATA, "boom.state"),
        "--goal",
        "(boom r)",
        "--timeout",
        "2.5",
    )
    assert code == 1 and json.loads(out)["status"] == "timeout"
    lines = err.splitlines()
    assert lines[0].startswith("peisplan plan: search nodes: ") and "searching configurations for (boom r)" in lines[0]
    assert lines[-2].startswith("peisplan plan: search nodes: ") and " done, " in lines[-2]
    assert lines[-1].startswith("peisplan: timed out after 2.5 s")
