"""The worked example of docs/extending.md, section "World kinds", run as written: its module installed
as a package with the entry points of its pyproject block, its scenario written, its Python block
executed and its command run, and the outputs it quotes compared."""

import contextlib
import io
import os
import re
import shlex
import sys
import tomllib

import pytest
from conftest import run_cli
from plugins import make_distribution

from peisplan import worlds
from peisplan.errors import InputError
from peisplan.execute import implementations
from peisplan.execute.runtime import REGISTRY
from peisplan.execute.scenario import load_execution

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DOC = os.path.join(ROOT, "docs", "extending.md")
FILE_NAME = re.compile(r"^# (\S+\.(?:py|toml))\n")


def blocks() -> list:
    text = open(DOC, encoding="utf-8").read()
    start = text.index("\n## World kinds\n")
    end = text.find("\n## ", start + 1)
    return re.findall(r"^```(\w+)\n(.*?)^```", text[start:] if end < 0 else text[start:end], re.M | re.S)


class Example:
    """The section's files (named on their first line), entry points, scripts and commands."""

    def __init__(self) -> None:
        self.files, self.entry_points, self.scripts, self.commands = {}, {}, [], []
        for lang, body in blocks():
            named = FILE_NAME.match(body)
            if named:
                self.files[named.group(1)] = body
            elif lang == "toml":
                for group, points in tomllib.loads(body)["project"]["entry-points"].items():
                    self.entry_points.setdefault(group, {}).update(points)
            elif lang == "python":
                self.scripts.append(body)
            elif lang == "sh":
                self.commands += [shlex.split(line) for line in body.splitlines() if line.startswith("peisplan ")]

    def run(self) -> tuple:
        namespace, out = {"__name__": "__main__"}, io.StringIO()
        with contextlib.redirect_stdout(out):
            for script in self.scripts:
                exec(compile(script, DOC, "exec"), namespace)
        return namespace, out.getvalue()

    def quoted_outputs(self) -> list:
        quoted = []
        for script in self.scripts:
            lines = script.splitlines()
            quoted += [
                line[2:]
                for before, line in zip(lines, lines[1:])
                if line.startswith("# ") and before.lstrip().startswith("print(")
            ]
        return quoted


@pytest.fixture(autouse=True)
def command_group_as_found(monkeypatch):
    from peisplan.cli import app

    monkeypatch.setattr(app.cli, "commands", dict(app.cli.commands))


@pytest.fixture
def installed(tmp_path, monkeypatch):
    """A user's folder with the section's files, its module installed with its entry points, the
    checkout's examples at hand; the registries as in a fresh process (and restored afterwards)."""
    example = Example()
    registered, loaded = dict(REGISTRY), set(implementations._loaded)
    os.symlink(os.path.join(ROOT, "examples"), tmp_path / "examples")
    monkeypatch.chdir(tmp_path)
    modules = {name: body for name, body in example.files.items() if name.endswith(".py")}
    for name, body in example.files.items():
        if not name.endswith(".py"):
            (tmp_path / name).write_text(body, encoding="utf-8")
    site = make_distribution(tmp_path / "site", "my-world", modules=modules, entry_points=example.entry_points)
    monkeypatch.syspath_prepend(site)
    monkeypatch.setenv("PYTHONPATH", site + os.pathsep + os.environ.get("PYTHONPATH", ""))
    monkeypatch.setattr(worlds, "_added", {})
    monkeypatch.setattr(implementations, "_scanned", False)
    worlds._discovered.cache_clear()
    yield example
    worlds._discovered.cache_clear()
    REGISTRY.clear()
    REGISTRY.update(registered)
    implementations._loaded.clear()
    implementations._loaded.update(loaded)
    for name in modules:
        sys.modules.pop(name[:-3], None)


def test_the_example_world_is_found_by_its_entry_point_and_runs_the_warehouse(installed, capsys):
    assert "peisplan.worlds" in installed.entry_points and "battery.toml" in installed.files
    assert list(worlds.registry()) == ["pybullet", "battery", "ros2", "symbolic"]
    assert type(worlds.get("battery")).__module__ == "battery_world"
    namespace, printed = installed.run()
    for line in installed.quoted_outputs():
        assert line in printed.splitlines(), (line, printed)
    assert namespace["outcome"].outcome == "success"
    for command in installed.commands:
        code, _out, err = run_cli(capsys, *command[1:])
        assert code == 0, err
        assert "success in 16.0 s simulated" in err


def test_the_example_implementation_runs_only_in_its_world(installed):
    execution = load_execution("battery.toml")
    drive = execution.kind.implementation(execution.world, "drive")
    assert drive.__module__ == "battery_world" and drive.worlds == ("battery",)
    symbolic = worlds.get("symbolic")
    generic = symbolic.implementation(symbolic.load({}, execution.scenario), "drive")
    assert generic is not drive and generic.__name__ == "Generic[drive]"


def test_the_example_world_refuses_its_bad_keys_at_their_line(installed, tmp_path):
    text = installed.files["battery.toml"].replace("drain = 1.5", "drain = -1.5")
    (tmp_path / "bad.toml").write_text(text, encoding="utf-8")
    line = text.splitlines().index("drain = -1.5") + 1
    with pytest.raises(InputError, match=rf"bad.toml:{line}:1: world.drain: must be a finite number >= 0, got -1.5"):
        load_execution("bad.toml")


@pytest.mark.slow
def test_the_example_world_runs_over_zenoh_in_spawned_processes(installed, capsys):
    pytest.importorskip("zenoh")
    code, _out, err = run_cli(
        capsys, "execute", "battery.toml", "--fabric", "zenoh", "--spawn", "--trace", "battery-zenoh.mcap"
    )
    assert code == 0, err
    assert "success in 16.0 s simulated" in err
