"""docs/tutorial.md as a user follows it: its files written block by block into an empty folder, its
commands run where they stand (each sees the files written above it), and every quoted output
compared with the real one. The files it builds are those of examples/warehouse/.

Blocks: ``lisp FILE`` and ``toml FILE`` add to FILE (blocks of one file are joined by a blank
line); ``sh`` holds commands — ``peisplan …`` lines are run, ``mkdir``/``cd`` lines only shown —
and a ``text output`` block right after is their exact output (up to trailing blank lines): what
the terminal shows, stderr then stdout (``2>/dev/null`` at the end of a command: stdout only). Two
numbers that depend on the machine are not compared: the planning time of ``plan --format text``
and the real-time factor of ``execute``; nor is the random id of a run over Zenoh. Any other block
is an error, so nothing is skipped silently.
"""

from __future__ import annotations

import importlib.util
import os
import re
import shlex
from dataclasses import dataclass

import pytest
from conftest import ROOT, run_cli

DOC = os.path.join(ROOT, "docs", "tutorial.md")
EXAMPLE = os.path.join(ROOT, "examples", "warehouse")
SHOWN_ONLY = ("mkdir", "cd")
MACHINE = [
    (re.compile(r"\(\d+x real time\)"), "(Nx real time)"),
    (re.compile(r"configuration\(s\) generated, \d+\.\d+ s"), "configuration(s) generated, T s"),
    (re.compile(r"^peisplan: run [0-9a-f]+ on", re.M), "peisplan: run ID on"),
]


@dataclass
class Block:
    line: int
    lang: str
    words: list
    text: str
    output: str | None = None

    def __str__(self) -> str:
        return f"docs/tutorial.md:{self.line}: {self.lang} {' '.join(self.words)}".rstrip()


def tutorial_blocks() -> list:
    lines = open(DOC, encoding="utf-8").read().split("\n")
    blocks, i = [], 0
    while i < len(lines):
        m = re.match(r"^```(\S*)(.*)$", lines[i])
        if not m:
            i += 1
            continue
        start, body = i + 1, []
        i += 1
        while i < len(lines) and lines[i] != "```":
            body.append(lines[i])
            i += 1
        assert i < len(lines), f"docs/tutorial.md:{start}: unclosed block"
        i += 1
        block = Block(start, m.group(1), m.group(2).split(), "\n".join(body) + "\n")
        if block.lang == "text" and block.words == ["output"]:
            assert blocks and blocks[-1].lang == "sh" and blocks[-1].output is None, (
                f"{block}: a text output block must follow an sh block"
            )
            blocks[-1].output = block.text
        else:
            assert block.lang in ("lisp", "toml", "sh") and (block.lang == "sh") == (not block.words), (
                f"{block}: write lisp FILE, toml FILE or sh"
            )
            blocks.append(block)
    return blocks


BLOCKS = tutorial_blocks()


def files_of(blocks) -> dict:
    out: dict = {}
    for b in blocks:
        if b.lang != "sh":
            out.setdefault(b.words[0], []).append(b.text)
    return {name: "\n".join(texts) for name, texts in out.items()}


def machine_free(text: str) -> str:
    """The text without the numbers that depend on the machine (and without trailing blank lines,
    which a fenced block cannot show)."""
    for pattern, replacement in MACHINE:
        text = pattern.sub(replacement, text)
    return text.rstrip("\n")


@pytest.fixture(autouse=True)
def command_group_as_found(monkeypatch):
    from peisplan.cli import app

    monkeypatch.setattr(app.cli, "commands", dict(app.cli.commands))


def test_the_tutorial_builds_the_bundled_example():
    built = files_of(BLOCKS)
    assert sorted(built) == sorted(os.listdir(EXAMPLE))
    for name, text in built.items():
        with open(os.path.join(EXAMPLE, name), encoding="utf-8") as handle:
            assert handle.read() == text, f"examples/warehouse/{name} is not what docs/tutorial.md writes"


def test_every_command_of_the_tutorial_prints_what_the_tutorial_quotes(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    written: list = []
    ran = 0
    for block in BLOCKS:
        if block.lang != "sh":
            written.append(block)
            for name, text in files_of(written).items():
                (tmp_path / name).write_text(text, encoding="utf-8")
            continue
        printed = []
        for line in block.text.splitlines():
            if not line.strip() or line.split()[0] in SHOWN_ONLY:
                continue
            argv = shlex.split(line)
            assert argv[0] == "peisplan", f"{block}: only peisplan commands are run, not {line!r}"
            quiet = argv[-1] == "2>/dev/null"
            argv = argv[:-1] if quiet else argv
            if "zenoh" in argv and importlib.util.find_spec("zenoh") is None:
                pytest.skip("the zenoh extra is not installed")
            code, out, err = run_cli(capsys, *argv[1:])
            assert code == 0, f"{block}: {line} exited with {code}: {err}"
            printed.append(out if quiet else err + out)
            ran += 1
        if block.output is not None:
            assert machine_free("".join(printed)) == machine_free(block.output), (
                f"{block}: the output differs:\n{''.join(printed)}"
            )
    assert ran >= 8 and all(b.output is not None for b in BLOCKS if b.lang == "sh" and "peisplan" in b.text)
