"""The fabric registry: the modules of peisplan.fabrics and the entry points of the group
``peisplan.fabrics``, found by name; ``execute --fabric`` lists them, and what the command accepts
follows each fabric's declared capabilities, not its name."""

import os
import subprocess
import sys

import pytest
from conftest import run_cli
from plugins import make_distribution

from peisplan import fabrics
from peisplan.errors import PeisplanError
from peisplan.fabrics.base import FabricSpec, NetworkFabric
from peisplan.fabrics.inprocess import InProcessFabric

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EXP1 = os.path.join(ROOT, "scenarios", "exp1-cross-door.toml")
KILL = os.path.join(ROOT, "scenarios", "exp5-kill-tracker.toml")

QUIET = '''
from peisplan.fabrics.base import FabricSpec
from peisplan.fabrics.inprocess import InProcessFabric


class QuietFabric(InProcessFabric):
    """The in-process fabric, under another name."""


FABRIC = FabricSpec(name="quiet", summary="everything in this process, quietly", open=QuietFabric)
'''

FAR = """
from peisplan.fabrics.base import FabricSpec
from peisplan.fabrics.inprocess import InProcessFabric

FAR = FabricSpec(name="far", summary="agents far away", open=InProcessFabric, separate_processes=True,
                 free_endpoint=lambda: "tcp/127.0.0.1:1")
"""


@pytest.fixture(autouse=True)
def command_group_as_found(monkeypatch):
    """run_cli adds the commands it loads to the group (a lazy group keeps them): leave it as found."""
    from peisplan.cli import app

    monkeypatch.setattr(app.cli, "commands", dict(app.cli.commands))


@pytest.fixture
def fresh(monkeypatch):
    """A registry that rediscovers (for distributions put on sys.path here), and forgets them after."""
    monkeypatch.setattr(fabrics, "_added", {})
    fabrics._discovered.cache_clear()
    installed = []

    def install(tmp, name, modules, entry_points):
        monkeypatch.syspath_prepend(make_distribution(tmp / name, name, modules=modules, entry_points=entry_points))
        installed.extend(filename[:-3] for filename in modules)
        fabrics._discovered.cache_clear()

    yield install
    fabrics._discovered.cache_clear()
    for name in installed:
        sys.modules.pop(name, None)


def test_the_built_in_fabrics_and_their_capabilities(fresh):
    known = fabrics.registry()
    assert list(known) == ["inprocess", "ros2", "zenoh"] and fabrics.DEFAULT == "inprocess"
    inprocess, zenoh, ros2 = known["inprocess"], known["zenoh"], known["ros2"]
    assert not inprocess.separate_processes and not inprocess.kill_agent and not inprocess.needs_peers
    assert zenoh.separate_processes and zenoh.kill_agent and zenoh.needs_peers and zenoh.requires == ("zenoh",)
    assert not ros2.separate_processes and ros2.connects and not ros2.kill_agent and "zenoh" in ros2.requires
    assert [o.flag for o in ros2.options] == ["--spawn-router", "--ros-domain-id", "--ros-types"]
    assert fabrics.names(separate_processes=True) == ["zenoh"]
    assert fabrics.names(separate_processes=False) == ["inprocess", "ros2"]
    assert isinstance(inprocess.open(), InProcessFabric)
    with pytest.raises(PeisplanError, match=r"unknown fabric 'carrier-pigeon' \(known: inprocess, ros2, zenoh\)"):
        fabrics.get("carrier-pigeon")


def test_discovery_and_the_command_line_import_no_transport():
    code = (
        "import sys, peisplan.cli.app; built = 'peisplan.fabrics.inprocess' in sys.modules; "
        "import peisplan.fabrics as f; f.registry(); from peisplan.fabrics.zenoh import ZenohFabric; "
        "print(built, 'zenoh' in sys.modules, issubclass(ZenohFabric, f.NetworkFabric))"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert proc.stdout.split() == ["False", "False", "True"], proc.stderr
    assert issubclass(fabrics.get("zenoh").open, NetworkFabric)


def test_an_entry_point_adds_a_fabric_that_execute_lists_and_runs_on(fresh, tmp_path, capsys):
    fresh(tmp_path, "quiet-fabric", {"quiet_fabric.py": QUIET}, {fabrics.GROUP: {"quiet": "quiet_fabric"}})
    assert list(fabrics.registry()) == ["inprocess", "quiet", "ros2", "zenoh"]
    code, out, _err = run_cli(capsys, "execute", "--help")
    assert code == 0 and "[inprocess|quiet|ros2|zenoh]" in out
    trace = str(tmp_path / "q.mcap")
    code, out, err = run_cli(capsys, "execute", EXP1, "--fabric", "quiet", "--json", "--trace", trace)
    assert code == 0 and '"outcome": "success"' in out, err
    from peisplan.trace import read_trace

    assert read_trace(trace).metadata["fabric"] == "quiet"


def test_what_execute_accepts_follows_the_capabilities(fresh, tmp_path, capsys):
    fresh(tmp_path, "quiet-fabric", {"quiet_fabric.py": QUIET}, {fabrics.GROUP: {"quiet": "quiet_fabric"}})
    code, _out, err = run_cli(capsys, "execute", EXP1, "--fabric", "quiet", "--spawn")
    assert code == 2 and "--spawn, --connect and --listen need --fabric zenoh" in err
    code, _out, err = run_cli(capsys, "execute", KILL, "--fabric", "quiet", "--trace", str(tmp_path / "k.mcap"))
    assert (
        code == 2
        and "a 'kill-agent' event needs device agents in processes of their own: run it with --fabric zenoh" in err
    )
    fresh(tmp_path, "far-fabric", {"far_fabric.py": FAR}, {fabrics.GROUP: {"far": "far_fabric:FAR"}})
    code, _out, err = run_cli(capsys, "execute", EXP1, "--fabric", "far")
    assert code == 2 and "--fabric far needs --spawn or --connect ENDPOINT" in err
    code, _out, err = run_cli(capsys, "execute", EXP1, "--spawn")
    assert code == 2 and "--spawn, --connect and --listen need --fabric far or zenoh" in err


def test_bad_plug_ins_are_one_error_naming_them(fresh, tmp_path):
    fresh(tmp_path, "misnamed", {"misnamed_fabric.py": QUIET}, {fabrics.GROUP: {"loud": "misnamed_fabric"}})
    with pytest.raises(PeisplanError, match=r"entry point loud = misnamed_fabric .* names the fabric 'quiet'"):
        fabrics.registry()
    fresh(
        tmp_path,
        "shadow",
        {"shadow_fabric.py": QUIET.replace('"quiet"', '"zenoh"')},
        {fabrics.GROUP: {"zenoh": "shadow_fabric"}},
    )
    sys.path.remove(str(tmp_path / "misnamed"))
    fabrics._discovered.cache_clear()
    with pytest.raises(PeisplanError, match=r"fabric 'zenoh' is registered twice: by peisplan.fabrics.zenoh and by"):
        fabrics.registry()
    sys.path.remove(str(tmp_path / "shadow"))
    fresh(
        tmp_path,
        "broken",
        {"broken_fabric.py": "import no_such_transport\n"},
        {fabrics.GROUP: {"broken": "broken_fabric"}},
    )
    with pytest.raises(PeisplanError, match=r"broken = broken_fabric .* cannot be loaded: ModuleNotFoundError"):
        fabrics.registry()


def test_register_adds_one_from_code(fresh):
    spec = fabrics.register(FabricSpec(name="scripted", summary="in this process", open=InProcessFabric))
    assert fabrics.get("scripted") is spec and "scripted" in fabrics.names(separate_processes=False)
    with pytest.raises(PeisplanError, match="registered already"):
        fabrics.register(FabricSpec(name="inprocess", summary="again", open=InProcessFabric))
    with pytest.raises(ValueError, match="not a fabric name"):
        FabricSpec(name="two words", summary="", open=InProcessFabric)
    with pytest.raises(ValueError, match="needs free_endpoint"):
        FabricSpec(name="far", summary="", open=InProcessFabric, separate_processes=True)
