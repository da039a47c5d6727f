"""Every example of docs/language.md is accepted, refused or planned exactly as the page says.

The page marks each fenced block with an info string; the section "About the examples" of
docs/language.md is the reference. In short:

``lisp domain [FILE]``   a complete domain file: ``parse_domain``, then ``load_domain`` (whole-domain
                         checks); its lint findings must be exactly those of ``Result: warnings CODE …``
``lisp domain+ [FILE]``  continues domain FILE (else the previous domain block); checked as one file
``lisp state [FILE]``    a complete state file: ``parse_state``, then ``load_state``
``lisp formula [FILES]`` evaluated in the latest (or the named ``*.state``) state: ``Result: true|false``
``lisp goal [FILES]``    ``read_goal`` and ``plan_configurations`` in the latest (or named) domain and state
``lisp task [FILES]``    ``read_task`` and ``plan_task``
``lisp error KIND [FILES]`` KIND in domain/state/goal/task; must raise ``InputError`` whose text contains
                         the MESSAGE of the line ``Refused: `MESSAGE``` after it; snippets are read
                         as the files ``example.dom`` / ``example.state`` (so messages name them)
``toml scenario FILE``   ``load_scenario`` in a directory holding every named block above it
``toml error scenario``  a scenario (``example.toml``) that must be refused
``sh``                   ``peisplan`` command lines run in that directory; a following ``text output``
                         block is their exact stdout + stderr, ``Result: exit N`` the status
``python``               executed in that directory
``ebnf``                 not run, but checked: each rule defined once in §12 and identically elsewhere,
                         every referenced rule defined
``text``                 plain text

A result (``Result: CLAUSE; CLAUSE``, a paragraph right after the block): goals and scenarios with a
goal take ``cost N``, ``costs N …``, ``members TERM …``, ``members#K TERM …`` and ``none``; tasks
``actions TERM …``, ``configuration-cost N`` and ``none``. Any other info string, a missing result
or an unknown clause fails the test: no block is skipped silently.
"""

from __future__ import annotations

import re
import shlex
from dataclasses import dataclass, field
from pathlib import Path

import pytest
from conftest import run_cli

import peisplan
from peisplan.cli.formats import register_formats
from peisplan.errors import InputError
from peisplan.lang.formulas import holds
from peisplan.lang.lint import check_domain
from peisplan.lang.reader import read_text
from peisplan.lang.terms import plain, term_str
from peisplan.planning.config_plans import plan_task

register_formats()  # PDDL files (§16) are read as the command line reads them

DOC_PATH = Path(__file__).resolve().parents[1] / "docs" / "language.md"
DOC = DOC_PATH.read_text(encoding="utf-8")

CHECKED_KINDS = {"domain", "domain+", "state", "formula", "goal", "task", "error", "scenario", "sh", "python", "file"}
ERROR_KINDS = {"domain", "state", "goal", "task", "scenario"}


@dataclass
class Block:
    line: int  # 1-based line of the opening fence
    lang: str  # lisp, toml, sh, python, ebnf, text
    words: list  # the info string after the language
    text: str
    heading: str  # the "## " heading the block is under
    note: str | None = None  # the HTML comment that follows it
    output: str | None = None  # for sh: the text output block that follows it
    # the context the block is checked in (filled by _contexts)
    domain: str | None = None
    state: str | None = None
    files: dict = field(default_factory=dict)

    @property
    def kind(self) -> str:
        if self.words[:1] == ["file"]:
            return "file"
        if self.lang == "lisp":
            return self.words[0] if self.words else ""
        if self.lang == "toml":
            return "error" if self.words[:1] == ["error"] else (self.words[0] if self.words else "")
        return self.lang

    def __str__(self) -> str:
        return f"docs/language.md:{self.line}: {self.lang} {' '.join(self.words)}".rstrip()


def _blocks(doc: str) -> list:
    lines = doc.split("\n")
    blocks, heading, i = [], "", 0
    while i < len(lines):
        line = lines[i]
        if line.startswith("## "):
            heading = line[3:].strip()
        m = re.match(r"^```(\S+)?(.*)$", line)
        if not m:
            i += 1
            continue
        start, body = i + 1, []
        i += 1
        while i < len(lines) and lines[i] != "```":
            body.append(lines[i])
            i += 1
        assert i < len(lines), f"docs/language.md:{start}: unclosed code block"
        i += 1
        block = Block(
            line=start, lang=m.group(1) or "", words=m.group(2).split(), text="\n".join(body) + "\n", heading=heading
        )
        if block.lang == "text" and block.words == ["output"]:
            assert blocks and blocks[-1].lang == "sh" and blocks[-1].output is None, (
                f"docs/language.md:{start}: a text output block must follow an sh block"
            )
            blocks[-1].output = block.text
            target = blocks[-1]
        else:
            blocks.append(block)
            target = block
        j = i
        while j < len(lines) and not lines[j].strip():
            j += 1
        if j < len(lines) and lines[j].startswith(("Result:", "Refused:")):
            paragraph = []
            while j < len(lines) and lines[j].strip():
                paragraph.append(lines[j].strip())
                j += 1
            text = " ".join(paragraph)
            assert target.note is None, f"{target}: two result lines"
            if text.startswith("Refused:"):
                m = re.fullmatch(r"Refused: `(.+)`", text)
                assert m, f"docs/language.md:{j}: write Refused: `MESSAGE`"
                target.note = "error: " + m.group(1)
            else:
                target.note = "expect: " + text[len("Result:") :].strip()
            i = j
    return blocks


def _contexts(blocks: list) -> list:
    """Give every block the domain and state it is checked against, and the named files so far."""
    domains, states, files = {}, {}, {}
    current_domain = current_state = None  # (name, text)
    for b in blocks:
        names = [w for w in b.words[1:] if "." in w]
        if b.lang == "lisp" and b.kind in ("domain", "domain+"):
            name = names[0] if names else None
            if b.kind == "domain+":
                base_name = name if name else (current_domain[0] if current_domain else None)
                base = domains.get(base_name) if base_name else (current_domain[1] if current_domain else None)
                # a continuation of nothing is checked as a domain of its own text (and then fails lint)
                name, text = base_name, (base + "\n" if base is not None else "") + b.text
            else:
                text = b.text
            if name:
                domains[name] = files[name] = text
            current_domain = (name, text)
            b.domain = text
        elif b.lang == "lisp" and b.kind == "state":
            name = names[0] if names else None
            if name:
                states[name] = files[name] = b.text
            current_state = (name, b.text)
            b.state = b.text
        else:
            dom = [n for n in names if n.endswith(".dom")]
            sta = [n for n in names if n.endswith(".state")]
            b.domain = domains.get(dom[0]) if dom else (current_domain[1] if current_domain else None)
            b.state = states.get(sta[0]) if sta else (current_state[1] if current_state else None)
        b.files = dict(files)
        if b.lang == "toml" and b.kind == "scenario":
            files[b.words[1]] = b.text
        if b.kind == "file":
            files[b.words[1]] = b.text
    return blocks


BLOCKS = _contexts(_blocks(DOC))
CHECKED = [b for b in BLOCKS if b.lang not in ("ebnf", "text")]


# --------------------------------------------------------------------------- expectations


def _clauses(block: Block, prefix: str) -> list:
    line = "Refused: `…`" if prefix == "error:" else "Result: …"
    assert block.note is not None and block.note.startswith(prefix), f"{block}: needs a line {line} after it"
    body = block.note[len(prefix) :].strip()
    if prefix == "error:":
        return [body]
    return [c.strip() for c in body.split(";") if c.strip()]


def _terms(text: str) -> list:
    return [term_str(plain(t)) for t in read_text(text, "<expect>")]


def _check_goal_expectations(block, domain, state, goal, clauses):
    full = peisplan.plan_configurations(domain, state, goal)
    for clause in clauses:
        word, _, rest = clause.partition(" ")
        if word == "none":
            assert full == [], f"{block}: expected no configuration, got {len(full)}"
            continue
        assert full, f"{block}: no configuration for {term_str(goal)}"
        if word == "cost":
            [best] = peisplan.plan_configurations(domain, state, goal, top=1)
            assert best.cost == float(rest), f"{block}: cost {best.cost}, page says {rest}"
            assert full[0].cost == best.cost
        elif word == "costs":
            assert [c.cost for c in full] == [float(x) for x in rest.split()], (
                f"{block}: costs {[c.cost for c in full]}, page says {rest}"
            )
        elif word.startswith("members"):
            k = int(word[len("members#") :]) if word != "members" else 1
            names = [term_str(f.name) for f in full[k - 1].functionalities]
            assert names == _terms(rest), f"{block}: configuration {k} has {names}"
        else:
            pytest.fail(f"{block}: unknown goal expectation {clause!r}")


def _check_task_expectations(block, domain, state, task, clauses):
    result = plan_task(domain, state, task)
    for clause in clauses:
        word, _, rest = clause.partition(" ")
        if word == "none":
            assert not result.ok, f"{block}: expected no plan, got {[str(a) for a in result.actions]}"
            continue
        assert result.ok, f"{block}: no plan: {result.reason}"
        if word == "actions":
            assert [term_str(a.head) for a in result.actions] == _terms(rest), (
                f"{block}: plan {[str(a) for a in result.actions]}"
            )
        elif word == "configuration-cost":
            assert result.configuration_cost == float(rest), f"{block}: configuration cost {result.configuration_cost}"
        else:
            pytest.fail(f"{block}: unknown task expectation {clause!r}")


def _warnings_expected(block) -> list:
    if block.note is None:
        return []
    [clause] = _clauses(block, "expect:")
    word, _, rest = clause.partition(" ")
    assert word == "warnings", f"{block}: a domain block takes only Result: warnings CODE …"
    return sorted(rest.split())


def _write(tmp_path: Path, files: dict) -> None:
    for name, text in files.items():
        (tmp_path / name).write_text(text, encoding="utf-8")


def _domain(block):
    assert block.domain is not None, f"{block}: no (such) domain block before it"
    return peisplan.parse_domain(block.domain, "example.dom")


def _state(block):
    assert block.state is not None, f"{block}: no (such) state block before it"
    return peisplan.parse_state(block.state, "example.state")


# --------------------------------------------------------------------------- the checks, one per kind


def _check_domain(block, tmp_path):
    if block.kind == "domain+":
        names = [w for w in block.words[1:] if "." in w]
        earlier = [
            b for b in BLOCKS if b.line < block.line and b.kind == "domain" and (not names or b.words[1:2] == names[:1])
        ]
        assert earlier, f"{block}: continues no domain block"
    peisplan.parse_domain(block.domain, "example.dom")
    (tmp_path / "example.dom").write_text(block.domain, encoding="utf-8")
    domain = peisplan.load_domain("example.dom")
    findings = check_domain(domain)
    assert not [f for f in findings if f.severity == "error"]
    assert sorted(f.code for f in findings) == _warnings_expected(block), (
        f"{block}: lint findings {[str(f) for f in findings]}"
    )


def _check_state(block, tmp_path):
    assert block.note is None, f"{block}: a state block takes no result line"
    peisplan.parse_state(block.state, "example.state")
    (tmp_path / "example.state").write_text(block.state, encoding="utf-8")
    assert peisplan.load_state("example.state") == peisplan.parse_state(block.state)


def _check_formula(block, tmp_path):
    [clause] = _clauses(block, "expect:")
    assert clause in ("true", "false"), f"{block}: a formula expects true or false"
    formula = peisplan.read_task(block.text, "--task")
    assert holds(formula, {}, _state(block)) == (clause == "true"), f"{block}: the formula is not {clause}"


def _check_goal(block, tmp_path):
    goal = peisplan.read_goal(block.text)
    _check_goal_expectations(block, _domain(block), _state(block), goal, _clauses(block, "expect:"))


def _check_task(block, tmp_path):
    task = peisplan.read_task(block.text)
    _check_task_expectations(block, _domain(block), _state(block), task, _clauses(block, "expect:"))


def _check_error(block, tmp_path):
    what = block.words[1] if block.lang == "lisp" else "scenario"
    assert what in ERROR_KINDS, f"{block}: error blocks are lisp error domain|state|goal|task or toml error scenario"
    [fragment] = _clauses(block, "error:")
    _write(tmp_path, block.files)
    with pytest.raises(InputError) as refused:
        if what == "domain":
            peisplan.parse_domain(block.text, "example.dom")
            (tmp_path / "example.dom").write_text(block.text, encoding="utf-8")
            peisplan.load_domain("example.dom")
        elif what == "state":
            peisplan.parse_state(block.text, "example.state")
            (tmp_path / "example.state").write_text(block.text, encoding="utf-8")
            peisplan.load_state("example.state")
        elif what == "goal":
            goal = peisplan.read_goal(block.text.strip())
            peisplan.plan_configurations(_domain(block), _state(block), goal, top=1)
        elif what == "task":
            peisplan.read_task(block.text.strip())
        else:
            (tmp_path / "example.toml").write_text(block.text, encoding="utf-8")
            peisplan.load_scenario("example.toml")
    assert fragment in str(refused.value), f"{block}: refused with {str(refused.value)!r}, page says {fragment!r}"


def _check_file(block, tmp_path):
    """A file (``LANG file NAME``, e.g. a PDDL domain) is checked by the scenario or command that reads it."""
    assert block.note is None, f"{block}: a file block takes no result line"
    name = block.words[1]
    readers = [
        b
        for b in CHECKED
        if b.line > block.line
        and b.kind in ("scenario", "sh", "error")
        and b.files.get(name) == block.text
        and name in (b.text + "".join(t for n, t in b.files.items() if n.endswith(".toml")))
    ]
    assert readers, f"{block}: no scenario or command below reads {name}"


def _check_scenario(block, tmp_path):
    _write(tmp_path, block.files)
    name = block.words[1]
    (tmp_path / name).write_text(block.text, encoding="utf-8")
    sc = peisplan.load_scenario(name)
    clauses = _clauses(block, "expect:")
    if sc.goal is not None:
        _check_goal_expectations(block, sc.domain, sc.state, sc.goal, clauses)
    else:
        [task] = sc.tasks
        _check_task_expectations(block, sc.domain, sc.state, task, clauses)


def _check_sh(block, tmp_path, capsys):
    _write(tmp_path, block.files)
    expected_exit = 0
    if block.note is not None:
        [clause] = _clauses(block, "expect:")
        word, _, rest = clause.partition(" ")
        assert word == "exit", f"{block}: an sh block takes only Result: exit N"
        expected_exit = int(rest)
    commands = [line for line in block.text.splitlines() if line.strip() and not line.startswith("#")]
    assert commands, f"{block}: no command"
    outputs = []
    for command in commands:
        argv = shlex.split(command)
        assert argv[0] == "peisplan", f"{block}: only peisplan commands are run"
        code, out, err = run_cli(capsys, *argv[1:])
        assert code == expected_exit, f"{block}: exit {code}: {err}"
        outputs.append(out + err)
    if block.output is not None:
        assert "".join(outputs) == block.output, f"{block}: the output differs:\n{''.join(outputs)}"


def _check_python(block, tmp_path):
    _write(tmp_path, block.files)
    exec(compile(block.text, str(block), "exec"), {"__name__": "docs_example"})


CHECKS = {
    "domain": _check_domain,
    "domain+": _check_domain,
    "state": _check_state,
    "formula": _check_formula,
    "goal": _check_goal,
    "task": _check_task,
    "error": _check_error,
    "scenario": _check_scenario,
    "python": _check_python,
    "file": _check_file,
}


@pytest.mark.parametrize("block", CHECKED, ids=str)
def test_example(block, tmp_path, monkeypatch, capsys):
    assert block.kind in CHECKED_KINDS, f"{block}: unknown block type (see the table 'Example blocks')"
    monkeypatch.chdir(tmp_path)
    if block.kind == "sh":
        _check_sh(block, tmp_path, capsys)
    else:
        CHECKS[block.kind](block, tmp_path)


def test_every_kind_of_block_is_used_and_every_refusal_documented():
    kinds = {b.kind for b in CHECKED}
    assert kinds == CHECKED_KINDS, f"unused or unknown kinds: {kinds ^ CHECKED_KINDS}"
    for b in BLOCKS:
        if b.kind == "error":
            assert b.note and b.note.startswith("error:"), f"{b}: a refused example needs Refused: `…`"
        elif b.note is not None:
            assert b.note.startswith("expect:"), f"{b}: Refused: `…` belongs to error blocks"
    # enough examples that the page stays a reference by example, not a grammar only
    assert len([b for b in CHECKED if b.kind == "error"]) >= 40
    assert len(CHECKED) >= 100


def test_the_test_would_fail_if_an_example_stopped_parsing(tmp_path, monkeypatch):
    """The harness itself: a broken domain example or a wrong expectation fails its check."""
    monkeypatch.chdir(tmp_path)
    [lend] = [b for b in BLOCKS if b.words[1:2] == ["lend.dom"] and b.kind == "domain"]
    broken = Block(
        line=lend.line,
        lang="lisp",
        words=["domain"],
        text="",
        heading="",
        domain=lend.domain.replace(":cost 3)", ":cost 3"),
    )
    with pytest.raises(InputError):
        _check_domain(broken, tmp_path)
    goal = next(b for b in BLOCKS if b.kind == "goal" and b.note.startswith("expect: cost "))
    cost = float(goal.note.split(";")[0].split()[2])
    wrong = Block(
        line=goal.line,
        lang="lisp",
        words=["goal"],
        text=goal.text,
        heading="",
        note=f"expect: cost {cost + 1}",
        domain=goal.domain,
        state=goal.state,
    )
    with pytest.raises(AssertionError):
        _check_goal(wrong, tmp_path)


# --------------------------------------------------------------------------- the grammar

_RULE = re.compile(r"^([a-z][a-z0-9-]*)[ \t]*=(?!=)", re.M)
_LITERAL = re.compile(r"\"[^\"]*\"|'[^']*'|\?[^?]*\?")
_NAME = re.compile(r"[a-z][a-z0-9]*(?:-[a-z0-9]+)*")


def _rules(text: str) -> list:
    text = re.sub(r"\(\*.*?\*\)", " ", text, flags=re.S)
    starts = list(_RULE.finditer(text))
    out = []
    for k, m in enumerate(starts):
        end = starts[k + 1].start() if k + 1 < len(starts) else len(text)
        body = text[m.end() : end].strip()
        out.append((m.group(1), body))
    return out


def _grammar():
    complete, fragments = {}, []
    for b in BLOCKS:
        if b.lang != "ebnf":
            continue
        for name, body in _rules(b.text):
            if b.heading.startswith("12."):
                assert name not in complete, f"{b}: rule {name} defined twice in §12"
                complete[name] = body
            else:
                fragments.append((b, name, body))
    return complete, fragments


def test_grammar_fragments_agree_with_the_complete_grammar():
    complete, fragments = _grammar()
    assert complete, "§12 holds no grammar"
    for b, name, body in fragments:
        assert name in complete, f"{b}: rule {name} is missing from §12"
        assert " ".join(body.split()) == " ".join(complete[name].split()), f"{b}: rule {name} differs from §12"


def test_grammar_is_closed_and_well_formed():
    complete, _ = _grammar()
    for name, body in complete.items():
        bare = _LITERAL.sub(" ", body)
        assert bare.rstrip().endswith(";") and bare.count(";") == 1, f"rule {name} must end with one ';'"
        for ref in _NAME.findall(bare):
            assert ref in complete, f"rule {name} uses {ref}, which no rule defines"
    for start in ("file", "domain-file", "state-file", "goal-text", "task-text"):
        assert start in complete


def test_the_page_stands_alone():
    """The reference may not send its reader to a file outside the repository."""
    assert "../shared" not in DOC
    for target in re.findall(r"\]\(([^)#]+)\)", DOC):
        if "://" not in target:
            assert (DOC_PATH.parent / target).exists(), f"broken link {target}"


def test_readme_points_at_the_reference():
    readme = (DOC_PATH.parents[1] / "README.md").read_text(encoding="utf-8")
    section = readme.split("## The language", 1)[1].split("\n## ", 1)[0]
    assert "docs/language.md" in section and "normative" in section
