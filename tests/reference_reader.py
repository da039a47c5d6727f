"""The s-expression reader as it was before issue 15 (one character at a time), kept as the
reference the tests compare :mod:`peisplan.lang.reader` with: same data, same positions, same
messages (tests/test_reader_differential.py). Not used by peisplan itself."""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Iterator
from typing import Self

from peisplan.errors import InputError, Pos, quote
from peisplan.lang.reader import MAX_DEPTH, MAX_INT_DIGITS
from peisplan.lang.terms import Str, Term, Var


class SList(tuple[Term, ...]):
    """A list read from text; compares like the tuple of its items."""

    pos: Pos

    def __new__(cls, items: Iterable[Term], pos: Pos) -> Self:
        obj = super().__new__(cls, items)
        obj.pos = pos
        return obj


class Sym(str):
    """A symbol read from text; compares like its (folded) name."""

    pos: Pos

    def __new__(cls, name: str, pos: Pos) -> Self:
        obj = super().__new__(cls, name)
        obj.pos = pos
        return obj


_NUMBER = re.compile(r"[+-]?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?\Z")
_DELIMS = set('()";|') | set(" \t\r\n\f\v")
_PACKAGE_PREFIX = "cl-user::"


def read_text(text: str, source: str = "<string>", start: tuple[int, int] = (1, 1)) -> list[Term]:
    """Read every s-expression of ``text``; ``source`` and ``start`` (line, column) place it in messages."""
    return _Reader(text, source, start).read_all()


def starts_with_list(text: str) -> bool:
    """Is the first datum of ``text`` a list (or is there none)? Every form of a domain or a state
    file is one; a file whose first datum is not is no peisplan file at all."""
    reader = _Reader(text, "<text>")
    reader.skip_space()
    return reader.i >= len(reader.text) or reader.text[reader.i] == "("


def read_state_items(text: str, source: str = "<state>") -> Iterator[Term]:
    """The items of a state text one at a time: the elements of ``(state ITEM …)``, or the forms
    themselves when the text is not one ``(state …)`` form.

    A state file can hold millions of facts; read whole, each would stay in memory as read
    (positions on every symbol) until the last is parsed. Read one at a time, each item can be
    turned into its fact and dropped. An empty text yields nothing; a ``(state …)`` form followed
    by another form is an input error located at the ``(state``.
    """
    reader = _Reader(text, source)
    try:
        reader.skip_space()
        if reader.at_head("state"):
            start = reader.pos()
            reader.advance()
            reader.skip_space()
            reader.read()  # the head: state
            while True:
                reader.skip_space()
                if reader.i >= len(reader.text):
                    raise InputError("unclosed '(' (missing ')')", start)
                if reader.text[reader.i] == ")":
                    reader.advance()
                    break
                yield reader.read(depth=1)  # inside (state …)
            reader.skip_space()
            if reader.i < len(reader.text):
                if reader.text[reader.i] == ")":
                    raise InputError("unexpected ')'", reader.pos())
                raise InputError("(state …) must be the only form of a state file", start)
            return
        while True:
            reader.skip_space()
            if reader.i >= len(reader.text):
                return
            if reader.text[reader.i] == ")":
                raise InputError("unexpected ')'", reader.pos())
            yield reader.read()
    except RecursionError:
        raise InputError("lists nested too deeply", reader.pos()) from None


class _Reader:
    def __init__(self, text: str, source: str, start: tuple[int, int] = (1, 1)):
        self.text = text
        self.source = source
        self.i = 0
        self.line, self.col = start

    def pos(self) -> Pos:
        return Pos(self.source, self.line, self.col)

    def advance(self, n: int = 1) -> None:
        for _ in range(n):
            if self.text[self.i] == "\n":
                self.line += 1
                self.col = 1
            else:
                self.col += 1
            self.i += 1

    def at_head(self, name: str) -> bool:
        """Is the reader at ``(`` followed by the symbol ``name`` (any case, any space between)?"""
        text = self.text
        if self.i >= len(text) or text[self.i] != "(":
            return False
        saved = (self.i, self.line, self.col)
        self.advance()
        self.skip_space()
        j = self.i
        self.i, self.line, self.col = saved
        end = j + len(name)
        return text[j:end].lower() == name and (end == len(text) or text[end] in _DELIMS)

    def skip_space(self) -> None:
        text = self.text
        while self.i < len(text):
            ch = text[self.i]
            if ch == ";":
                while self.i < len(text) and text[self.i] != "\n":
                    self.advance()
            elif ch.isspace():
                self.advance()
            else:
                return

    def read_all(self) -> list[Term]:
        items: list[Term] = []
        while True:
            self.skip_space()
            if self.i >= len(self.text):
                return items
            if self.text[self.i] == ")":
                raise InputError("unexpected ')'", self.pos())
            items.append(self.read())

    def read(self, depth: int = 0) -> Term:
        """One datum; lists are read with an explicit stack, at most :data:`MAX_DEPTH` deep."""
        open_lists: list[tuple[Pos, list[Term]]] = []
        while True:
            self.skip_space()
            if self.i >= len(self.text):
                raise InputError("unclosed '(' (missing ')')", open_lists[-1][0])
            start = self.pos()
            ch = self.text[self.i]
            value: Term
            if ch == "(":
                if depth + len(open_lists) >= MAX_DEPTH:
                    raise InputError(f"lists nested too deeply (more than {MAX_DEPTH} levels)", start)
                self.advance()
                open_lists.append((start, []))
                continue
            if ch == ")":
                if not open_lists:
                    raise InputError("unexpected ')'", start)
                self.advance()
                list_start, items = open_lists.pop()
                value = SList(items, list_start)
            elif ch == '"':
                value = self.read_string(start)
            elif ch == "|":
                value = self.read_quoted(start)
            else:
                value = self.read_atom(start)
            if not open_lists:
                return value
            open_lists[-1][1].append(value)

    def read_string(self, start: Pos) -> Str:
        self.advance()
        chars: list[str] = []
        while True:
            if self.i >= len(self.text):
                raise InputError("unterminated string", start)
            ch = self.text[self.i]
            if ch == '"':
                self.advance()
                return Str("".join(chars))
            if ch == "\\" and self.i + 1 < len(self.text):
                self.advance()
                ch = self.text[self.i]
            chars.append(ch)
            self.advance()

    def read_quoted(self, start: Pos) -> Sym:
        self.advance()
        end = self.text.find("|", self.i)
        if end < 0:
            raise InputError("unterminated |quoted symbol|", start)
        name = self.text[self.i : end]
        self.advance(end - self.i + 1)
        if not name:
            raise InputError("empty |quoted symbol|", start)
        return Sym(name, start)

    def read_atom(self, start: Pos) -> Term:
        j = self.i
        text = self.text
        while j < len(text) and text[j] not in _DELIMS:
            j += 1
        raw = text[self.i : j]
        if not raw:
            raise InputError(f"unexpected character {text[self.i]!r}", start)
        self.advance(j - self.i)
        if _NUMBER.match(raw):
            return self.number(raw, start)
        name = raw.lower()
        if name.startswith(_PACKAGE_PREFIX):
            name = name[len(_PACKAGE_PREFIX) :]
            if not name:
                raise InputError(f"empty name after {_PACKAGE_PREFIX!r}", start)
        if name.startswith("?"):
            if len(name) == 1:
                raise InputError("a variable needs a name after '?'", start)
            return Var(name, start)
        return Sym(name, start)

    @staticmethod
    def number(raw: str, start: Pos) -> int | float:
        """A number token's value: finite floats, integers of at most :data:`MAX_INT_DIGITS` digits."""
        if any(c in raw for c in ".eE"):
            value = float(raw)
            if not math.isfinite(value):
                raise InputError(f"number {quote(raw)} is out of range (not a finite float)", start)
            return value
        digits = len(raw.lstrip("+-"))
        if digits > MAX_INT_DIGITS:
            raise InputError(f"integer of {digits} digits: at most {MAX_INT_DIGITS} are read", start)
        return int(raw)
