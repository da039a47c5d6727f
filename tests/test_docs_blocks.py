"""Every fenced code block of README.md and docs/**/*.md runs, or is checked, as a reader would use it.

The info string after the opening fence says what a block is (GitHub shows only its first word):

``sh``                 ``peisplan`` commands, run in a scratch copy of the repository's data (comments and
                       ``\\`` continuations as in a shell); each must exit 0, or N with ``sh exit=N``.
                       A block with other commands (openssl, a loop) runs as a whole in bash
``sh excerpt``         the commands of a block above with other options, not complete on their own:
                       each ``--flag`` must be one of its command's options
``sh elsewhere``       commands for another machine (a ROS 2 installation): not run here; its ``peisplan``
                       lines are checked as an excerpt
``json5``              a Zenoh configuration: eclipse-zenoh must accept it
``text output``,       what a command prints, or a sample of an output: not run. Right after an ``sh``
``json output`` …      block it is compared with what the commands printed: each of its lines, ``…``
                       matching anything, is a line of the real output, in order
``python``             executed; the blocks of one file run in order in one namespace
``toml``               a complete scenario, loaded; ``toml in=SCENARIO`` a fragment: its tables replace
                       SCENARIO's and ``peisplan execute``'s loader must accept the result
``toml ros-types``     a ``--ros-types FILE`` table: the ros2 fabric's reader must accept it
``lisp``               parsed as a domain (``(state …)``: as a state)
``text usage``         a command synopsis: each ``--flag`` is one of that command's options
``sh ci``              the README's two commands: ``.ci/run`` runs them (tests/test_readme_commands.py)

Pages (or sections) with a test of their own are left to it (OWNED); any other info string fails,
so no block is skipped silently. Blocks that start the simulator or processes are ``slow``.
"""

from __future__ import annotations

import dataclasses
import glob
import os
import re
import shlex
import shutil
import subprocess
import sys
import time
import tomllib
from dataclasses import dataclass

import pytest
from conftest import ROOT, run_cli

PAGES = [
    "README.md",
    *sorted(os.path.relpath(p, ROOT) for p in glob.glob(os.path.join(ROOT, "docs", "**", "*.md"), recursive=True)),
]
#: pages and (page, section) with a test of their own, which runs or checks every block there
OWNED = {
    "docs/language.md": "test_language_docs.py",
    "docs/tutorial.md": "test_tutorial_docs.py",
    ("docs/extending.md", "Heuristics"): "test_extending_docs.py",
    ("docs/extending.md", "Action planners"): "test_extending_docs.py",
    ("docs/extending.md", "Fabrics"): "test_extending_fabrics.py",
    ("docs/extending.md", "Functionality implementations"): "test_extending_fabrics.py",
    ("docs/extending.md", "World kinds"): "test_extending_worlds.py",
    ("README.md", "ci"): "test_readme_commands.py",
}
#: the data a block may read, mirrored (directories copied, files linked) into the scratch folder
DATA_DIRS = ("scenarios", "domains", "examples", "docs", "verify", os.path.join("tests", "data"))
SLOW_COMMANDS = ("execute", "agent", "world-server", "verify", "bench")
FENCE = re.compile(r"^```([^\n`]*)\n(.*?)^```[ \t]*$", re.M | re.S)


@dataclass
class Block:
    page: str
    line: int
    section: str | None
    info: list
    text: str
    output: Block | None = None

    @property
    def lang(self) -> str:
        return self.info[0] if self.info else ""

    @property
    def words(self) -> dict:
        return dict(w.split("=", 1) if "=" in w else (w, True) for w in self.info[1:])

    @property
    def is_output(self) -> bool:
        return "output" in self.words

    def __str__(self) -> str:
        return f"{self.page}:{self.line}"


def commands(text: str) -> list:
    """The shell words of each command line (continuations joined, comments dropped)."""
    out = []
    for line in text.replace("\\\n", " ").splitlines():
        words = shlex.split(line, comments=True)
        if words:
            out.append(words)
    return out


def matches_loosely(expected: str, actual: str) -> bool:
    lines = iter(actual.splitlines())
    for want in (line.strip() for line in expected.splitlines()):
        if not want:
            continue
        pattern = re.compile(".*".join(re.escape(part) for part in want.split("…")))
        if not any(pattern.fullmatch(line.strip()) for line in lines):
            return False
    return True


def page_blocks(page: str) -> list:
    with open(os.path.join(ROOT, page), encoding="utf-8") as handle:
        text = handle.read()
    headings = [(m.start(), m.group(1)) for m in re.finditer(r"^## (.+?)\s*$", text, re.M)]
    blocks = []
    for m in FENCE.finditer(text):
        section = next((h for at, h in reversed(headings) if at < m.start()), None)
        block = Block(page, text.count("\n", 0, m.start()) + 1, section, m.group(1).split(), m.group(2))
        between = text[blocks[-1].end if blocks else 0 : m.start()] if blocks else ""
        if blocks and block.is_output and blocks[-1].lang == "sh" and not between.strip():
            blocks[-1].output = block
        block.end = m.end()
        blocks.append(block)
    return blocks


def owner(block: Block) -> str | None:
    if block.page in OWNED:
        return OWNED[block.page]
    if block.lang == "sh" and "ci" in block.words:
        return OWNED[(block.page, "ci")]
    return OWNED.get((block.page, block.section))


def is_slow(block: Block) -> bool:
    return block.lang == "sh" and any(cmd[1:2] and cmd[1] in SLOW_COMMANDS for cmd in commands(block.text))


def _cases():
    singles, python = [], {}
    for page in PAGES:
        for block in page_blocks(page):
            if owner(block) or block.is_output:
                continue
            if block.lang == "python":
                python.setdefault(page, []).append(block)
            else:
                marks = [pytest.mark.slow] if is_slow(block) else []
                singles.append(pytest.param(block, id=str(block), marks=marks))
    return singles, [pytest.param(blocks, id=page) for page, blocks in python.items()]


SINGLE, PYTHON = _cases()


@pytest.fixture
def scratch(tmp_path, monkeypatch):
    """A folder that looks like the repository's root to the blocks: its data mirrored (a new file stays
    here), ``traces/`` empty; the blocks run in it."""
    for d in DATA_DIRS:
        shutil.copytree(
            os.path.join(ROOT, d),
            tmp_path / d,
            copy_function=os.symlink,
            ignore=shutil.ignore_patterns("__pycache__", "*.mcap"),
        )
    (tmp_path / "traces").mkdir()
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    return tmp_path


# --------------------------------------------------------------------------- the page structure


def test_every_block_is_run_owned_or_output():
    kinds = {"sh", "python", "toml", "lisp", "json5"}
    for page in PAGES:
        for block in page_blocks(page):
            if owner(block):
                continue
            assert block.is_output or block.lang in kinds or block.info == ["text", "usage"], (
                f"{block}: a ```{' '.join(block.info)} block is neither run nor marked as output (tests/"
                f"test_docs_blocks.py says which info strings exist)"
            )


def test_every_owner_names_its_page_and_section():
    for key, test in OWNED.items():
        with open(os.path.join(ROOT, "tests", test), encoding="utf-8") as handle:
            source = handle.read()
        page, section = (key, None) if isinstance(key, str) else key
        assert os.path.basename(page) in source or page == "README.md", (test, page)
        if section and section != "ci":
            assert section in source, (test, section)


def test_loose_output_matching():
    assert matches_loosely("a (… x)\nb", "first\na (12 x)\nsecond\nb\n")
    assert not matches_loosely("b\na (… x)", "a (12 x)\nb\n")
    assert not matches_loosely("a (3 x)", "a (12 x)\n")


# --------------------------------------------------------------------------- running a block


@pytest.mark.parametrize("block", SINGLE)
def test_block(block, scratch, capsys):
    {"sh": run_sh, "toml": check_toml, "lisp": check_lisp, "text": check_usage, "json5": check_json5}[block.lang](
        block, scratch, capsys
    )


@pytest.mark.parametrize("blocks", PYTHON)
def test_python_blocks_of_a_page(blocks, scratch, capsys):
    namespace = {"__name__": "__docs__"}
    for block in blocks:
        exec(compile(block.text, str(block), "exec"), namespace)
    capsys.readouterr()


def run_sh(block, scratch, capsys):
    if "excerpt" in block.words:
        return check_usage(block, scratch, capsys)
    if "elsewhere" in block.words:  # another machine's commands (ROS 2): peisplan's lines, as an excerpt
        lines = [line for line in block.text.splitlines() if line.lstrip().startswith("peisplan ")]
        return check_usage(dataclasses.replace(block, text="\n".join(lines)), scratch, capsys)
    cmds = commands(block.text)
    if not all(c[0] in ("peisplan", "python3") for c in cmds):
        return run_bash(block, scratch)
    for c in [c for c in cmds if c[:4] == ["python3", "-m", "pip", "install"]]:
        check_install(block, c)
        cmds.remove(c)
    assert all(c[0] == "peisplan" for c in cmds), f"{block}: only peisplan commands run here"
    if not cmds:
        return
    if any(c[1] in ("agent", "world-server") for c in cmds):
        return run_processes(block, cmds, scratch)
    want = int(block.words.get("exit", 0))
    printed = []
    for c in cmds:
        code, out, err = run_cli(capsys, *c[1:])
        printed.append(err + out)
        assert code == (want if c is cmds[-1] else 0), f"{block}: {shlex.join(c)} exited {code}: {err[-800:]}"
    if block.output is not None:
        assert matches_loosely(block.output.text, "".join(printed)), (
            f"{block.output}: the quoted output is not what\n{block.text}printed:\n{''.join(printed)[-2000:]}"
        )


def run_processes(block, cmds, scratch):
    """A distributed run written for two machines, here on loopback: the world server and the agents
    start in the background (each machine's address becomes a loopback address of its own), the
    configurator runs to the end, then the others are stopped."""
    pytest.importorskip("zenoh")
    hosts = sorted(set(re.findall(r"tcp/([0-9.]+):", block.text)))
    local = {h: f"127.0.0.{i}" for i, h in enumerate(hosts, 1)}
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([ROOT, os.environ.get("PYTHONPATH", "")]))

    def argv(c):
        words = [re.sub(r"tcp/([0-9.]+):", lambda m: f"tcp/{local[m.group(1)]}:", w) for w in c[1:]]
        return [sys.executable, "-m", "peisplan.cli", *words]

    background = []
    try:
        for c in cmds:
            if c[1] in ("agent", "world-server"):
                background.append(
                    subprocess.Popen(
                        argv(c), cwd=scratch, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True
                    )
                )
                time.sleep(0.5)
            else:
                done = subprocess.run(argv(c), cwd=scratch, env=env, capture_output=True, text=True, timeout=300)
                assert done.returncode == 0, f"{block}: {shlex.join(c)}: {done.stderr[-1500:]}"
    finally:
        for p in background:
            p.terminate()
        for p in background:
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


def run_bash(block, scratch):
    done = subprocess.run(
        ["bash", "-euo", "pipefail", "-c", block.text], cwd=scratch, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, f"{block}: {done.stderr[-1500:]}"


def check_json5(block, scratch, capsys):
    zenoh = pytest.importorskip("zenoh")
    zenoh.Config.from_json5(block.text)


def check_install(block, words):
    """``pip install -e '.[EXTRA,…]'`` is what the README's test command has done already: the extras
    must be the project's (their packages are then installed where the tests run)."""
    declared = tomllib.loads(open(os.path.join(ROOT, "pyproject.toml"), encoding="utf-8").read())["project"][
        "optional-dependencies"
    ]
    extras = [e for w in words for m in [re.fullmatch(r"\.\[([a-z0-9,_-]+)\]", w)] if m for e in m.group(1).split(",")]
    assert extras and set(extras) <= set(declared), f"{block}: {shlex.join(words)} names extras the project lacks"


def check_toml(block, scratch, capsys):
    from peisplan.execute.scenario import load_execution
    from peisplan.lang.scenario import load_scenario

    fragment = tomllib.loads(block.text)
    if "ros-types" in block.words:  # a table of `--ros-types FILE` (docs/ros2.md)
        from peisplan.fabrics.ros2.mapping import load_table

        path = scratch / "ros-types.toml"
        path.write_text(block.text, encoding="utf-8")
        load_table(str(path))
        return
    base = block.words.get("in")
    if base is None:
        assert "domain" in fragment, f"{block}: a toml block is a scenario, or a fragment `toml in=SCENARIO`"
        path = scratch / "scenarios" / "docs-example.toml"
        path.write_text(block.text, encoding="utf-8")
        load_scenario(str(path))
        return
    with open(os.path.join(ROOT, base), encoding="utf-8") as handle:
        text = handle.read()
    head, *tables = re.split(r"(?=^\[)", text, flags=re.M)
    kept = [t for t in tables if re.match(r"^\[\[?([A-Za-z0-9_-]+)", t).group(1) not in fragment]
    path = scratch / os.path.dirname(base) / "docs-example.toml"
    path.write_text(head + "".join(kept) + "\n" + block.text, encoding="utf-8")
    load_execution(str(path))


def check_lisp(block, scratch, capsys):
    import peisplan
    from peisplan.lang.parser import parse_domain

    if block.text.lstrip().startswith("(state"):
        peisplan.parse_state(block.text, str(block))
    else:
        parse_domain(block.text, str(block))


def check_usage(block, scratch, capsys):
    text = "\n".join(line for line in block.text.splitlines() if not line.lstrip().startswith("#"))
    entries = re.split(r"\n(?=peisplan )", text.strip())
    for entry in entries:
        words = entry.split()
        names = words[1].split("|")
        for name in names:
            code, out, err = run_cli(capsys, name, "--help")
            assert code == 0, f"{block}: peisplan {name} --help: {err}"
        if len(words) > 2 and "|" in words[2] and not words[2].startswith("["):  # trace summary|gantt|…
            code, out, _ = run_cli(capsys, words[1], "--help")
            for sub in words[2].split("|"):
                assert re.search(rf"^\s+{re.escape(sub)}\s", out, re.M), f"{block}: peisplan {words[1]} {sub}"
            continue
        command = words[1:3] if len(words) > 2 and words[2] in _subcommands(capsys, words[1]) else words[1:2]
        _, helptext, _ = run_cli(capsys, *command, "--help")
        for flag in sorted(set(re.findall(r"(?<![\w-])(--[a-z][a-z-]*)", entry))):
            assert re.search(rf"(?<![\w-]){re.escape(flag)}\b", helptext), f"{block}: peisplan {words[1]} has no {flag}"


def _subcommands(capsys, name: str) -> set:
    _, out, _ = run_cli(capsys, name, "--help")
    listing = out.split("\nCommands:\n", 1)
    return set(re.findall(r"^  (\S+)", listing[1], re.M)) if len(listing) == 2 else set()
