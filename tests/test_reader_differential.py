"""The regular-expression reader (issue 15) against the character-at-a-time one it replaced
(tests/reference_reader.py): on generated texts, valid and not, both read the same data at the
same places or refuse with the same message at the same line and column."""

from __future__ import annotations

import reference_reader as reference
from hypothesis import example, given, settings
from hypothesis import strategies as st

from peisplan.errors import InputError
from peisplan.lang import reader
from peisplan.lang.model import State
from peisplan.lang.parser import Interner, add_state_text, fact_parts
from peisplan.lang.reader import pos_of
from peisplan.lang.terms import Str, Term, Var, plain

# Pieces of text where the lexical rules have their edges: delimiters, blanks (Unicode ones that
# are skipped but end no token, and \x1c that str.split would split at), escapes, signs, exponents,
# package prefixes, case folding beyond ASCII, bounds (1e999, an integer of 4301 digits).
PIECES = [
    "(", ")", "(", ")", " ", " ", "\n", "\t", "\r\n", "\f", "\v", "\u00a0", "\u2028", "\x1c", "\x85",
    ";", "; c\n", '"', '\\', "|", "||", "|A b|", "?", "?x", "?X", "cl-user::", "CL-USER::x", "cl-user::?v",
    "state", "STATE", "(state", "=", "t", "nil", "-", "+", "-", ".", "5.", ".5", "1e3", "1E+3", "1e", "e5",
    "1e999", "-1e999", "9" * 4301, "9" * 4300, "0", "42", "-7", "+4", "٣", "1.5e-3", "inf", "nan", "0x10",
    "a", "B", "pippi", "Room3", "ſ", "İ", "K", "é", "#b", ":name", "'", "[", "{", "~", "\\x", '"a b"',
    '"q\\"t"', "cost", "re", "robot", "funct", "failed", "peis", "and", "not", "exists",
]  # fmt: skip

texts = st.lists(st.sampled_from(PIECES) | st.text(max_size=2), max_size=40).map("".join)

ATOMS = ["a", "Pippi", "room3", "door-1", "42", "-7", "0.5", "1e3", "=", "t", "nil", "on", "-", "x?y", "C1", "2.e3"]
atoms_text = st.lists(st.sampled_from(ATOMS), min_size=0, max_size=5).map(" ".join)
BLANKS = [" ", "\n", "  ", "\n  ", "\t", " ; note\n", "\r\n"]
facts_text = st.lists(
    st.tuples(st.sampled_from(BLANKS), atoms_text, st.sampled_from(["", " ", "\n"]), st.sampled_from(PIECES[:40])),
    max_size=12,
)


@st.composite
def state_texts(draw) -> str:
    """Mostly well-formed state files (so the fast path for flat facts is exercised), now and then
    with a piece of hostile text spliced in."""
    facts = draw(facts_text)
    spoil = draw(st.booleans())
    body = "".join(
        blank + "(" + atoms + end + ")" + (piece if spoil and i % 3 == 2 else "")
        for i, (blank, atoms, end, piece) in enumerate(facts)
    )
    if draw(st.booleans()):
        return (
            draw(st.sampled_from(["(state", "(STATE", "( state", "(state\n"]))
            + body
            + draw(st.sampled_from([")", ")\n", ") ", "", "))", ") (a)"]))
        )
    return body


def shape(term: object) -> object:
    """A term with every position it keeps and the type of every atom, for comparing two readers."""
    if isinstance(term, tuple):
        return ("list", _where(term), [shape(t) for t in term])
    if isinstance(term, Var):
        return ("var", term.name, _where(term))
    if isinstance(term, Str):
        return ("str", term.text)
    if isinstance(term, str):
        return ("sym", str(term), _where(term))
    return (type(term).__name__, term)


def _where(term: object) -> tuple[str, int, int] | None:
    pos = pos_of(term)
    return None if pos is None else (pos.file, pos.line, pos.col)


def outcome(read) -> tuple:
    """What ``read()`` gives: ``("ok", value)`` or ``("error", message, file, line, column)``."""
    try:
        return ("ok", read())
    except InputError as exc:
        pos = exc.pos
        return ("error", exc.message) + ((pos.file, pos.line, pos.col) if pos else ())


def items(stream) -> tuple:
    """The items a stream yields and how it ends (an error may come after some items)."""
    out: list = []
    result = outcome(lambda: out.extend(stream))
    return result[0], result[1:], out


@settings(max_examples=500)
@given(texts, st.tuples(st.integers(1, 3), st.integers(1, 30)))
@example("(a b", (1, 1))
@example("(a |b", (1, 1))
@example("(" * 101 + ")" * 101, (1, 1))
@example('(x "a\\', (1, 1))
@example("\u00a0a\u00a0b ; c", (2, 5))
def test_read_text_agrees(text, start):
    new = outcome(lambda: [shape(t) for t in reader.read_text(text, "f.dom", start)])
    old = outcome(lambda: [shape(t) for t in reference.read_text(text, "f.dom", start)])
    assert new == old


@settings(max_examples=500)
@given(texts | state_texts())
@example("(state (a) (b)")
@example("(state (a)) (b)")
@example("(state (a)) )")
@example('(state) "open')
@example("(a) ) (b)")
def test_state_items_agree(text):
    assert reader.starts_with_list(text) == reference.starts_with_list(text)
    new_end, new_error, new_items = items(reader.read_state_items(text, "f.state"))
    old_end, old_error, old_items = items(reference.read_state_items(text, "f.state"))
    assert (new_end, new_error) == (old_end, old_error)
    assert [shape(t) for t in new_items] == [shape(t) for t in old_items]


@settings(max_examples=500)
@given(texts | state_texts())
@example("(state (at o1 = room3)\n (w O2 = 42)\n (x ?v) (y cl-user::z) (z 1e999))")
@example("(state (a \x1cb) (c\u00a0d) (e 9" + "9" * 4300 + "))")
def test_state_entries_agree_with_the_items_read_in_full(text):
    """The fast path: a flat item comes back plain with its line and column, equal to the full read."""
    new_end, new_error, new_items = items(reader.read_state_entries(text, "f.state"))
    old_end, old_error, old_items = items(reference.read_state_items(text, "f.state"))
    assert (new_end, new_error) == (old_end, old_error)
    assert len(new_items) == len(old_items)
    for (item, line, col), old in zip(new_items, old_items):
        if type(item) is tuple:
            assert isinstance(old, tuple) and all(not isinstance(t, tuple) for t in old)
            assert item == plain(old) and [type(t) for t in item] == [type(t) for t in plain(old)]
            assert ("f.state", line, col) == _where(old)
        else:
            assert shape(item) == shape(old)


def _reference_state(text: str) -> State:
    """A state read as before issue 15: every item read in full, then :func:`fact_parts`."""
    if not reference.starts_with_list(text):
        raise InputError("not a peisplan state file: f.state")
    builder = State.build()
    intern = Interner()
    for item in reference.read_state_items(text, "f.state"):
        if isinstance(item, tuple) and item and item[0] == "state":
            raise InputError("(state …) must be the only form of a state file", pos_of(item))
        builder.add(*fact_parts(item, "f.state", intern))
    return builder.finish()


def _state_outcome(read) -> tuple:
    def facts() -> list[tuple[Term, Term, object]]:
        state = read()
        return [(f.key, f.value, f.pos) for f in state.facts]

    return outcome(facts)


RESERVED = st.sampled_from(
    ["(robot r)", "(robot r s)", "(cost r c 3)", "(cost r c 4)", "(cost r c -1)", "(cost r c 2 on)",
     "(cost r c 2 up)", "(re seat r 1 2)", "(re seat r 2 1)", "(re seat r 1 3)", "(funct r cam c1)",
     "(funct r cam)", "(failed r c1)", "(state)", "(and a)", "(= a b)", "(p a = b)", "(p a = c)", "(p = a)",
     "(p a = b = c)", "(p ?x)", "(3 a)", "()", "(p \"s\")", "(p (q a))", "(p a =)", "(P A)"]
)  # fmt: skip


@settings(max_examples=500)
@given(texts | state_texts() | st.lists(RESERVED, max_size=8).map(lambda fs: "(state " + " ".join(fs) + ")"))
@example("(state (p a = b) (p a = c))")
@example("(state (cost r c 3) (cost r c 4))")
def test_states_agree(text):
    """Facts, values, positions and every refusal of a state file, fast path or not."""

    def new() -> State:
        builder = State.build()
        add_state_text(builder, text, "f.state")
        return builder.finish()

    assert _state_outcome(new) == _state_outcome(lambda: _reference_state(text))
