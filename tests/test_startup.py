"""Start-up: the command group imports a command when it is used, the package its names on first
access, and ``peisplan bench startup`` measures whole processes."""

import json
import os
import subprocess
import sys

import click
import pytest
from conftest import ROOT, run_cli
from schemas import assert_matches

import peisplan
from peisplan.cli import app
from peisplan.cli.lazy import LazyCommand, LazyGroup

WIDTHS = (50, 78, 120)


@pytest.mark.parametrize("name", sorted(app.ADAPTER_COMMANDS))
def test_each_lazy_command_loads_and_its_summary_is_its_help(name):
    lazy = app.ADAPTER_COMMANDS[name]
    command = LazyGroup(lazy_commands={name: lazy}).load(name)
    stand_in = click.Command(name, help=lazy.summary)
    assert command.name == name and not command.hidden and not command.deprecated
    for limit in range(20, 200, 7):
        assert stand_in.get_short_help_str(limit) == command.get_short_help_str(limit)


@pytest.mark.parametrize("width", WIDTHS)
def test_group_help_lists_the_commands_as_click_would_without_importing_them(width):
    # the group as a fresh process has it: an earlier test of this process may have imported adapter commands
    eager_only = {n: c for n, c in app.cli.commands.items() if n not in app.ADAPTER_COMMANDS}
    lazy = LazyGroup("peisplan", commands=eager_only, lazy_commands=app.ADAPTER_COMMANDS)
    ctx = click.Context(lazy, info_name="peisplan", terminal_width=width)
    listing = click.HelpFormatter(width=width)
    lazy.format_commands(ctx, listing)
    assert not set(lazy.commands) & set(app.ADAPTER_COMMANDS)  # nothing was imported
    loaded = {n: lazy.load(n) for n in app.ADAPTER_COMMANDS} | eager_only
    eager = click.HelpFormatter(width=width)
    click.Group("peisplan", commands=loaded).format_commands(ctx, eager)
    assert listing.getvalue() == eager.getvalue()
    assert all(f"\n  {n} " in listing.getvalue() for n in loaded)


def test_a_lazy_command_runs_and_shows_its_own_help(capsys):
    code, out, _ = run_cli(capsys, "trace", "--help")
    assert code == 0 and "summary" in out and "recover" in out
    code, out, _ = run_cli(capsys, "verify", "--list")
    assert code == 0 and out.strip()


def test_a_lazy_group_rejects_what_is_not_a_command():
    group = LazyGroup(lazy_commands={"x": LazyCommand("os.path:join", "Not a command.")})
    with pytest.raises(TypeError, match="os.path:join is not a click command"):
        group.get_command(click.Context(group), "x")


def _modules_after(*code: str) -> set:
    env = dict(os.environ, PYTHONPATH=ROOT + os.pathsep + os.environ.get("PYTHONPATH", ""))
    script = "\n".join([*code, "import json, sys", "print(json.dumps(sorted(sys.modules)))"])
    proc = subprocess.run([sys.executable, "-c", script], cwd=ROOT, env=env, capture_output=True, text=True, check=True)
    return set(json.loads(proc.stdout.strip().splitlines()[-1]))


def test_group_help_imports_no_planner_and_no_adapter():
    modules = _modules_after(
        "import contextlib, io",
        "from peisplan.cli import main",
        "with contextlib.redirect_stdout(io.StringIO()), contextlib.suppress(SystemExit):",
        "    main(['--help'])",
    )
    ours = {m for m in modules if m.startswith("peisplan")}
    assert ours - {"peisplan", "peisplan.cli", "peisplan.cli.app", "peisplan.cli.lazy", "peisplan.errors"} == set()


def test_package_names_load_on_first_use_and_are_the_modules_objects():
    assert sorted(peisplan.__all__) == sorted(peisplan._EXPORTS)
    for name in peisplan.__all__:
        module = sys.modules.get("peisplan" + peisplan._EXPORTS[name]) or __import__(
            "peisplan" + peisplan._EXPORTS[name], fromlist=[name]
        )
        assert getattr(peisplan, name) is getattr(module, name)
    assert set(peisplan.__all__) <= set(dir(peisplan))
    with pytest.raises(AttributeError):
        peisplan.no_such_name  # noqa: B018
    assert _modules_after("import peisplan") & {"peisplan.lang.parser", "peisplan.planning.config_planner"} == set()
    star = {}
    exec("from peisplan import *", star)
    assert {k for k in star if not k.startswith("__")} == set(peisplan.__all__)


def test_bench_help_lists_every_benchmark_on_one_line(capsys):
    code, out, _ = run_cli(capsys, "bench", "--help")
    assert code == 0
    listed = out.split("Benchmarks:\n")[1].splitlines()
    assert [line.split()[0] for line in listed] == list(app.BENCHMARKS)
    for line, bench in zip(listed, app.BENCHMARKS.values()):
        assert line.split(None, 1)[1] == bench.summary


def test_unknown_benchmark_is_bad_input(capsys):
    code, _, err = run_cli(capsys, "bench", "nope")
    assert code == 2 and "startup" in err and err.count("\n") == 1


def test_bench_startup_times_whole_processes():
    from peisplan.cli.bench.startup import bench_startup

    result = bench_startup(repeat=1, bytecode=("cached",))
    assert result["benchmark"] == "startup" and result["optimal_cost"] == 52
    cases = {c["case"]: c for c in result["cases"]}
    assert {"python", "click", "peisplan", "python -m peisplan.cli"} <= set(cases)
    assert cases["peisplan"]["argv"][-2:] == ["plan", os.path.join("scenarios", "sec4.7-cross-door.toml")]
    assert cases["click"]["ratio_to_click"] == 1.0
    assert all(c["seconds_median"] > 0 for c in cases.values())
    ratio = cases["peisplan"]["seconds_median"] / cases["click"]["seconds_median"]
    assert result["ratio"] == pytest.approx(ratio, rel=0.01) and result["target_ratio"] == 2.5
    assert result["meets_target"] == (result["ratio"] <= 2.5)
    assert_matches(result, "bench-startup.json")
