"""S-expression reader that remembers where every list and symbol came from.

The reader implements Section 1 of LANGUAGE.md: comments, case folding,
``|quoted|`` symbols, strings, numbers, ``?variables`` and ``cl-user::`` names.
Lists come back as :class:`SList` (a tuple with a ``pos``) and symbols as
:class:`Sym` (a ``str`` with a ``pos``) so that later stages can report
``file:line:column`` without a parallel structure.
"""
from __future__ import annotations

import re
from collections.abc import Iterable, Iterator
from typing import Self

from ..errors import InputError, Pos
from .terms import Str, Term, Var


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
_DELIMS = set("()\";|") | set(" \t\r\n\f\v")
_PACKAGE_PREFIX = "cl-user::"


def pos_of(item: object, default: Pos | None = None) -> Pos | None:
    """The position an item was read at, if it remembers one."""
    pos: Pos | None = getattr(item, "pos", default)
    return pos


def read_bytes(path: str) -> bytes:
    """A file's bytes; a missing, unreadable or directory path is an input error located at the file."""
    try:
        with open(path, "rb") as handle:
            return handle.read()
    except FileNotFoundError:
        raise InputError("no such file", Pos(path, 1, 1)) from None
    except IsADirectoryError:
        raise InputError("is a directory, not a file", Pos(path, 1, 1)) from None
    except OSError as exc:
        raise InputError(f"cannot read file: {exc.strerror}", Pos(path, 1, 1)) from None


def read_file(path: str) -> list[Term]:
    """Read every s-expression of a file; missing, binary or undecodable files are input errors."""
    return read_text(read_file_text(path), path)


def read_file_text(path: str) -> str:
    """A file's text; missing, binary or undecodable files are input errors."""
    data = read_bytes(path)
    if b"\x00" in data:
        raise InputError("binary file (contains NUL bytes), expected s-expression text",
                         _byte_pos(path, data, data.index(b"\x00")))
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError("file is not UTF-8 text", _byte_pos(path, data, exc.start)) from None


def _byte_pos(path: str, data: bytes, offset: int) -> Pos:
    before = data[:offset]
    line = before.count(b"\n") + 1
    col = offset - (before.rfind(b"\n") + 1) + 1
    return Pos(path, line, col)


def read_text(text: str, source: str = "<string>", start: tuple[int, int] = (1, 1)) -> list[Term]:
    """Read every s-expression of ``text``; ``source`` and ``start`` (line, column) place it in messages."""
    reader = _Reader(text, source, start)
    try:
        return reader.read_all()
    except RecursionError:
        raise InputError("lists nested too deeply", reader.pos()) from None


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
            reader.read()                               # the head: state
            while True:
                reader.skip_space()
                if reader.i >= len(reader.text):
                    raise InputError("unclosed '(' (missing ')')", start)
                if reader.text[reader.i] == ")":
                    reader.advance()
                    break
                yield reader.read()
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


def read_one(text: str, source: str = "<string>", start: tuple[int, int] = (1, 1)) -> Term:
    """Read exactly one s-expression (a goal or a task given on the command line or in a scenario)."""
    items = read_text(text, source, start)
    if len(items) != 1:
        what = "nothing" if not items else f"{len(items)} expressions"
        raise InputError(f"expected one s-expression, found {what}", Pos(source, *start))
    return items[0]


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

    def read(self) -> Term:
        self.skip_space()
        start = self.pos()
        ch = self.text[self.i]
        if ch == "(":
            self.advance()
            items: list[Term] = []
            while True:
                self.skip_space()
                if self.i >= len(self.text):
                    raise InputError("unclosed '(' (missing ')')", start)
                if self.text[self.i] == ")":
                    self.advance()
                    return SList(items, start)
                items.append(self.read())
        if ch == '"':
            return self.read_string(start)
        if ch == "|":
            return self.read_quoted(start)
        return self.read_atom(start)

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
        name = self.text[self.i:end]
        self.advance(end - self.i + 1)
        if not name:
            raise InputError("empty |quoted symbol|", start)
        return Sym(name, start)

    def read_atom(self, start: Pos) -> Term:
        j = self.i
        text = self.text
        while j < len(text) and text[j] not in _DELIMS:
            j += 1
        raw = text[self.i:j]
        if not raw:
            raise InputError(f"unexpected character {text[self.i]!r}", start)
        self.advance(j - self.i)
        if _NUMBER.match(raw):
            value = float(raw) if any(c in raw for c in ".eE") else int(raw)
            return value
        name = raw.lower()
        if name.startswith(_PACKAGE_PREFIX):
            name = name[len(_PACKAGE_PREFIX):]
            if not name:
                raise InputError(f"empty name after {_PACKAGE_PREFIX!r}", start)
        if name.startswith("?"):
            if len(name) == 1:
                raise InputError("a variable needs a name after '?'", start)
            return Var(name, start)
        return Sym(name, start)
