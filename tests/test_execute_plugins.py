"""Functionality implementations as plug-ins: entry points of the group ``peisplan.functionalities``
(a module or a class) register their types, so a domain using them passes the check; a missing
type is refused with a message saying how to add one; a broken plug-in is one clear error."""

import os
import subprocess
import sys

import pytest
from plugins import make_distribution
from test_execute_cli import copy_scenario

import peisplan
from peisplan.errors import InputError, PeisplanError
from peisplan.execute import implementations
from peisplan.execute.implementations import GROUP, check_domain_implemented, load_plugins, missing_types, registry
from peisplan.execute.runtime import REGISTRY

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

DRIVES = '''
from peisplan.execute.runtime import Functionality, implements


@implements("warp-drive")
class WarpDrive(Functionality):
    """Publishes the warp factor of its first parameter."""

    def step(self):
        self.put_all("warp", float(self.params[0]))
'''

BEAM = '''
from peisplan.execute.runtime import Functionality, implements


@implements("transporter")
class Transporter(Functionality):
    """Done at once."""

    def step(self):
        self.done("energised")
'''

DOMAIN = """
(functionality
  :name     (warp-drive ?r ?id ?factor)
  :output   ((number warp ?r))
  :cost     1)

(functionality
  :name     (transporter ?r ?id)
  :cost     1
  :term     t)
"""


@pytest.fixture
def plugin_site(tmp_path, monkeypatch):
    """Put a distribution on sys.path; afterwards the registry and sys.modules are as they were."""
    registered = dict(REGISTRY)
    loaded = set(implementations._loaded)
    installed = []

    def install(name, modules, entry_points):
        site = make_distribution(tmp_path / name, name, modules=modules, entry_points=entry_points)
        monkeypatch.syspath_prepend(site)
        installed.extend(filename[:-3] for filename in modules)
        return site

    yield install
    REGISTRY.clear()
    REGISTRY.update(registered)
    implementations._loaded.clear()
    implementations._loaded.update(loaded)
    for name in installed:
        sys.modules.pop(name, None)


def domain_file(tmp_path):
    path = tmp_path / "starship.dom"
    path.write_text(DOMAIN)
    return peisplan.load_domain([str(path)])


def test_entry_points_naming_a_module_or_a_class_register_their_types(plugin_site, tmp_path):
    domain = domain_file(tmp_path)
    assert missing_types(domain) == ["transporter", "warp-drive"]
    plugin_site(
        "starship-parts",
        {"starship_drives.py": DRIVES, "starship_beam.py": BEAM},
        {GROUP: {"drives": "starship_drives", "beam": "starship_beam:Transporter"}},
    )
    assert load_plugins() == ["beam = starship_beam:Transporter", "drives = starship_drives"]
    check_domain_implemented(domain)  # no refusal: both types can run
    assert registry()["warp-drive"].__name__ == "WarpDrive"
    assert registry()["transporter"].__module__ == "starship_beam"
    assert load_plugins() == []  # each entry point is loaded once


def test_a_missing_type_is_refused_with_how_to_add_one(tmp_path):
    domain = domain_file(tmp_path)
    with pytest.raises(InputError) as exc:
        check_domain_implemented(domain)
    message = exc.value.message
    assert message.startswith("no implementation for functionality type(s) transporter, warp-drive: ")
    assert '@implements("transporter")' in message and GROUP in message and "docs/extending.md" in message
    assert exc.value.pos.file == str(tmp_path / "starship.dom") and exc.value.pos.line == 7  # at transporter


def test_a_broken_plug_in_is_one_error_naming_it(plugin_site):
    plugin_site(
        "broken",
        {
            "broken_parts.py": "raise RuntimeError('no dilithium')\n",
            "plain_parts.py": "class NotAFunctionality:\n    pass\n",
        },
        {GROUP: {"broken": "broken_parts"}},
    )
    with pytest.raises(PeisplanError, match=r"broken = broken_parts .* cannot be loaded: RuntimeError: no dilithium"):
        load_plugins()
    plugin_site("plain", {}, {GROUP: {"plain": "plain_parts:NotAFunctionality"}})
    with pytest.raises(PeisplanError, match=r"names .*NotAFunctionality.*which no @implements"):
        load_plugins()
    plugin_site("empty", {"empty_parts.py": "X = 1\n"}, {GROUP: {"empty": "empty_parts"}})
    with pytest.raises(PeisplanError, match=r"module empty_parts registers no implementation"):
        load_plugins()


def test_a_plug_in_type_is_not_refused_by_peisplan_execute(tmp_path):
    """The command line loads the plug-ins of the environment: the teleporter domain of
    test_execute_cli runs once a package implements the type."""
    site = make_distribution(
        tmp_path / "site",
        "teleporting",
        entry_points={GROUP: {"tele": "teleporting"}},
        modules={"teleporting.py": BEAM.replace('"transporter"', '"teleporter"')},
    )
    domain = tmp_path / "peis-home-plus.dom"
    domain.write_text(
        open(os.path.join(ROOT, "domains", "peis-home.dom")).read()
        + """
(functionality
  :name     (teleporter ?r ?id)
  :cost     1
  :term     t)
"""
    )
    path = copy_scenario("exp3-smell-fridge", tmp_path, replace=[(f'"{ROOT}/domains/peis-home.dom"', f'"{domain}"')])
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([site, ROOT, os.environ.get("PYTHONPATH", "")]))
    proc = subprocess.run(
        [sys.executable, "-m", "peisplan.cli", "execute", path, "--json", "--trace", str(tmp_path / "t.mcap")],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    assert '"outcome": "success"' in proc.stdout
