"""The s-expression reader and the term printer (LANGUAGE.md Section 1)."""

import pytest

from peisplan.errors import InputError, Pos
from peisplan.lang.reader import read_state_entries, read_text
from peisplan.lang.terms import Str, Var, plain, term_str


def test_case_folding_quoting_and_atoms():
    items = plain(read_text('(Pippi |Keep Me| "a b" ?X 3 -2 0.5 cl-user::exists) ; comment'))
    assert items == [("pippi", "Keep Me", Str("a b"), Var("?x"), 3, -2, 0.5, "exists")]


def test_canonical_text_is_lower_case_single_spaced():
    [t] = plain(read_text("(CROSS-DOOR   Pippi\n cd1    Door1)"))
    assert term_str(t) == "(cross-door pippi cd1 door1)"
    assert term_str(("a", "Keep Me")) == "(a |Keep Me|)"


@pytest.mark.parametrize(
    "text, line, col, words",
    [
        ("(a b", 1, 1, "unclosed"),
        ("(a)\n  )", 2, 3, "unexpected ')'"),
        ('(a "b', 1, 4, "unterminated string"),
        ("(a |b", 1, 4, "unterminated |quoted"),
        ("(a ? b)", 1, 4, "variable needs a name"),
    ],
)
def test_syntax_errors_name_line_and_column(text, line, col, words):
    with pytest.raises(InputError) as err:
        read_text(text, "f.dom")
    assert err.value.pos.file == "f.dom"
    assert (err.value.pos.line, err.value.pos.col) == (line, col)
    assert words in err.value.message


def test_deep_nesting_is_an_input_error_not_a_crash():
    with pytest.raises(InputError, match="nested too deeply"):
        read_text("(" * 100000 + ")" * 100000, "deep.dom")


def test_state_entries_read_flat_facts_plain_with_their_line_and_column():
    text = '(state\n  (At O1 = Room3) ; here\n\t(weight o1 = 4.5)\n  (note o1 = "x")\n  (p ?v))'
    entries = list(read_state_entries(text, "s.state"))
    assert entries[:2] == [(("at", "o1", "=", "room3"), 2, 3), (("weight", "o1", "=", 4.5), 3, 2)]
    assert all(type(item) is tuple for item, _, _ in entries[:2])
    # a string or a variable takes the full reader: a term with positions of its own
    (note, *note_at), (with_var, *var_at) = entries[2:]
    assert note_at == var_at == [0, 0]
    assert note.pos == Pos("s.state", 4, 3) and with_var[1].pos == Pos("s.state", 5, 6)
