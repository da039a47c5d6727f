"""The worked examples of docs/extending.md run: every fenced ``python`` block of a section, in order,
in one namespace per section, from the repository root.

A section listed in SECTIONS must have at least one block; add a section's heading here when its
examples should run.
"""

import pathlib
import re

import pytest

from peisplan.planning import heuristics

ROOT = pathlib.Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "extending.md"
SECTIONS = ["Heuristics", "Action planners"]


def sections(markdown: str) -> dict:
    """``## heading`` -> the text up to the next heading of level 2 or higher."""
    out, current, lines = {}, None, []
    for line in markdown.splitlines():
        m = re.match(r"^(#{1,2}) (.+?)\s*$", line)
        if m:
            if current is not None:
                out[current] = "\n".join(lines)
            current, lines = (m.group(2) if len(m.group(1)) == 2 else None), []
        else:
            lines.append(line)
    if current is not None:
        out[current] = "\n".join(lines)
    return out


def python_blocks(text: str) -> list:
    """The contents of the fenced ```python blocks of ``text``, in order."""
    return [m.group(1) for m in re.finditer(r"^```python[ \t]*\n(.*?)^```[ \t]*$", text, re.S | re.M)]


def test_the_extraction_finds_blocks_under_their_headings():
    md = "# T\n## A\ntext\n```python\nx = 1\n```\n```console\n$ no\n```\n## B\n```python\ny = 2\n```\n"
    found = {name: python_blocks(body) for name, body in sections(md).items()}
    assert found == {"A": ["x = 1\n"], "B": ["y = 2\n"]}


@pytest.mark.parametrize("section", SECTIONS)
def test_the_examples_of_a_section_run(section, monkeypatch, capsys):
    blocks = python_blocks(sections(DOC.read_text(encoding="utf-8")).get(section, ""))
    assert blocks, f"docs/extending.md has no python example under '## {section}'"
    monkeypatch.chdir(ROOT)
    monkeypatch.setattr(heuristics, "HEURISTICS", dict(heuristics.HEURISTICS))  # examples register their own
    namespace = {"__name__": f"extending_{section.lower().replace(' ', '_')}"}
    for i, block in enumerate(blocks, 1):
        exec(compile(block, f"docs/extending.md ({section}, example {i})", "exec"), namespace)
    assert capsys.readouterr().out, "the examples print what they found"
