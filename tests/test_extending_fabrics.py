"""The worked examples of docs/extending.md, sections "Fabrics" and "Functionality implementations",
run as written: their modules installed as a package with the entry points of their pyproject block,
their Python blocks executed in order, their commands run, and the outputs they quote compared."""

import contextlib
import io
import os
import re
import shlex
import sys
import tomllib
from dataclasses import dataclass, field

import pytest
from conftest import run_cli
from plugins import make_distribution

import peisplan
from peisplan import fabrics
from peisplan.errors import InputError
from peisplan.execute import implementations
from peisplan.execute.run import execute
from peisplan.execute.runtime import REGISTRY
from peisplan.execute.scenario import load_execution

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DOC = os.path.join(ROOT, "docs", "extending.md")
FILE_NAME = re.compile(r"^(?:#|;) (\S+\.(?:py|dom))\n")


def section(heading: str) -> str:
    text = open(DOC, encoding="utf-8").read()
    start = text.index(f"\n## {heading}\n")
    end = text.find("\n## ", start + 1)
    return text[start:] if end < 0 else text[start:end]


@dataclass
class Example:
    """The fenced blocks of one section: files (named on their first line), entry points, scripts,
    commands and quoted texts."""

    files: dict = field(default_factory=dict)
    entry_points: dict = field(default_factory=dict)
    scripts: list = field(default_factory=list)
    commands: list = field(default_factory=list)
    texts: list = field(default_factory=list)

    @classmethod
    def of(cls, heading: str):
        example = cls()
        for lang, body in re.findall(r"^```(\w+)\n(.*?)^```", section(heading), re.M | re.S):
            named = FILE_NAME.match(body)
            if named:
                example.files[named.group(1)] = body
            elif lang == "python":
                example.scripts.append(body)
            elif lang == "toml":
                for group, points in tomllib.loads(body)["project"]["entry-points"].items():
                    example.entry_points.setdefault(group, {}).update(points)
            elif lang == "sh":
                example.commands += [shlex.split(line) for line in body.splitlines() if line.startswith("peisplan ")]
            elif lang == "text":
                example.texts.append(body.strip())
        return example

    def run(self) -> tuple:
        """Execute the scripts in order in one namespace: (namespace, what they printed)."""
        namespace, out = {"__name__": "__main__"}, io.StringIO()
        with contextlib.redirect_stdout(out):
            for script in self.scripts:
                exec(compile(script, DOC, "exec"), namespace)
        return namespace, out.getvalue()

    def quoted_outputs(self) -> list:
        """The ``# …`` lines right after a ``print(…)`` line: what the doc says it prints."""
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
    """run_cli adds the commands it loads to the group (a lazy group keeps them): leave it as found."""
    from peisplan.cli import app

    monkeypatch.setattr(app.cli, "commands", dict(app.cli.commands))


@pytest.fixture
def workspace(tmp_path, monkeypatch):
    """A user's folder: the section's files written, its modules installed with its entry points,
    the checkout's scenarios and domains at hand; peisplan's registries as in a fresh process."""
    installed = []
    registered, loaded = dict(REGISTRY), set(implementations._loaded)
    for name in ("scenarios", "domains"):
        os.symlink(os.path.join(ROOT, name), tmp_path / name)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(fabrics, "_added", {})
    monkeypatch.setattr(implementations, "_scanned", False)

    def install(heading: str) -> Example:
        example = Example.of(heading)
        modules = {name: body for name, body in example.files.items() if name.endswith(".py")}
        for name, body in example.files.items():
            if not name.endswith(".py"):
                (tmp_path / name).write_text(body, encoding="utf-8")
        site = make_distribution(tmp_path / "site", "my-extension", modules=modules, entry_points=example.entry_points)
        monkeypatch.syspath_prepend(site)
        installed.extend(name[:-3] for name in modules)
        fabrics._discovered.cache_clear()
        return example

    yield install
    fabrics._discovered.cache_clear()
    REGISTRY.clear()
    REGISTRY.update(registered)
    implementations._loaded.clear()
    implementations._loaded.update(loaded)
    for name in installed:
        sys.modules.pop(name, None)


def test_the_example_fabric_is_registered_listed_and_runs_a_scenario(workspace, capsys):
    example = workspace("Fabrics")
    assert example.files and example.scripts and example.commands and "peisplan.fabrics" in example.entry_points
    assert list(fabrics.registry()) == ["inprocess", "counting", "ros2", "zenoh"]
    code, out, _err = run_cli(capsys, "execute", "--help")
    assert code == 0 and "--fabric [inprocess|counting|ros2|zenoh]" in out
    for command in example.commands:
        code, _out, err = run_cli(capsys, *command[1:])
        assert code == 0, err
        assert re.search(r"counting fabric: \d+ messages on \d+ keys\n", err)
    namespace, printed = example.run()
    result = namespace["result"]
    assert printed.split()[0] == "success"
    assert result["events"] == execute(load_execution("scenarios/exp1-cross-door.toml"))["events"]
    assert "counting fabric:" in capsys.readouterr().err


def test_the_example_functionality_is_implemented_planned_and_runs(workspace, tmp_path):
    example = workspace("Functionality implementations")
    assert "peisplan.functionalities" in example.entry_points and "trip-meter.dom" in example.files
    namespace, printed = example.run()
    for line in example.quoted_outputs():
        assert line in printed.splitlines(), (line, printed)
    signal, trips = namespace["signal"], namespace["trips"]
    assert (signal.name, signal.status) == ("(trip-meter pippi tm1 0.5)", "done")
    assert trips == sorted(trips) and trips[-1] >= 0.5 > trips[-2]


def test_the_quoted_refusal_is_the_real_one(tmp_path):
    """Without the plug-in, the example's domain is refused with the message the section quotes
    (its functionality put at line 12 of my.dom)."""
    example = Example.of("Functionality implementations")
    [quoted] = example.texts
    (tmp_path / "my.dom").write_text("\n" * 11 + example.files["trip-meter.dom"].split("\n", 1)[1])
    domain = peisplan.load_domain([str(tmp_path / "my.dom"), os.path.join(ROOT, "domains", "peis-home.dom")])
    with pytest.raises(InputError) as exc:
        implementations.check_domain_implemented(domain)
    real = f"peisplan: error: {exc.value}".replace(str(tmp_path) + os.sep, "")
    assert re.sub(r"\d+ implemented", "N implemented", real) == re.sub(r"\d+ implemented", "N implemented", quoted)
