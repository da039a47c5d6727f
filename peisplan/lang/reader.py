"""S-expression reader that remembers where every list and symbol came from.

The reader implements Section 1 of LANGUAGE.md: comments, case folding,
``|quoted|`` symbols, strings, numbers, ``?variables`` and ``cl-user::`` names.
Lists come back as :class:`SList` (a tuple with a ``pos``) and symbols as
:class:`Sym` (a ``str`` with a ``pos``) so that later stages can report
``file:line:column`` without a parallel structure.

It is also where every input file is read (:func:`read_bytes`), so the bounds on input hold for
every file of every command: only regular files, at most :func:`max_input_bytes` bytes (checked
before reading), lists nested at most :data:`MAX_DEPTH` deep (the same bound for TOML and JSON
data, :func:`data_problem`), only finite numbers.
"""

from __future__ import annotations

import math
import os
import re
import stat
import sys
from collections.abc import Iterable, Iterator, Mapping
from contextlib import contextmanager
from contextvars import ContextVar
from typing import Self

from ..errors import InputError, Pos, quote
from .terms import Str, Term, Var

MAX_DEPTH = 100
"""Deepest nesting of lists read (s-expressions, and TOML and JSON data): deep enough for any
domain, shallow enough that no later stage recurses out of Python's stack."""

MAX_INT_DIGITS = 4300
"""Longest integer literal: Python's limit for converting between integers and text."""

DEFAULT_MAX_INPUT_BYTES = 64 * 1024 * 1024
"""Largest input file read unless told otherwise (``--max-input-bytes``)."""

_max_input_bytes: ContextVar[int] = ContextVar("peisplan_max_input_bytes", default=DEFAULT_MAX_INPUT_BYTES)
_inputs: ContextVar[dict[tuple[int, int], str] | None] = ContextVar("peisplan_inputs", default=None)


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


def pos_of(item: object, default: Pos | None = None) -> Pos | None:
    """The position an item was read at, if it remembers one."""
    pos: Pos | None = getattr(item, "pos", default)
    return pos


def max_input_bytes() -> int:
    """The largest input file :func:`read_bytes` reads now."""
    return _max_input_bytes.get()


@contextmanager
def input_limit(limit: int) -> Iterator[None]:
    """Read input files of at most ``limit`` bytes inside the ``with`` (``--max-input-bytes``)."""
    if limit < 1:
        raise ValueError(f"the input limit must be at least 1 byte, got {limit}")
    token = _max_input_bytes.set(limit)
    try:
        yield
    finally:
        _max_input_bytes.reset(token)


@contextmanager
def recording_inputs() -> Iterator[Mapping[tuple[int, int], str]]:
    """Remember every file :func:`read_bytes` reads inside the ``with`` (by device and inode), so
    that a command never writes its output over one of its inputs (:func:`input_files`)."""
    token = _inputs.set({})
    try:
        yield input_files()
    finally:
        _inputs.reset(token)


def input_files() -> Mapping[tuple[int, int], str]:
    """The files read so far under :func:`recording_inputs`: ``(st_dev, st_ino)`` to the name used."""
    return _inputs.get() or {}


_KINDS = (
    (stat.S_ISFIFO, "a FIFO"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def _size(n: int) -> str:
    mib = 1024 * 1024
    return f"{n // mib} MiB" if n >= mib and n % mib == 0 else f"{n} bytes"


def not_regular(mode: int) -> str | None:
    """Why a file of this ``st_mode`` is not read (a directory, a FIFO, a device …), None for a regular file."""
    if stat.S_ISREG(mode):
        return None
    if stat.S_ISDIR(mode):
        return "is a directory, not a file"
    kind = next((name for test, name in _KINDS if test(mode)), "not a regular file")
    return f"{kind}, not a regular file: only regular files are read"


def _check_file(mode: int, size: int, limit: int, pos: Pos) -> None:
    why = not_regular(mode)
    if why is not None:
        raise InputError(why, pos)
    if size > limit:
        raise InputError(f"file of {size} bytes is over the input limit of {_size(limit)} (--max-input-bytes)", pos)


def read_bytes(path: str, *, limit: int | None = None) -> bytes:
    """A regular file's bytes; a missing, unreadable, special (FIFO, device) or too large file is an
    input error located at the file. The size is checked before reading, and no more than the limit
    is ever read (a file that grows meanwhile is refused too)."""
    pos = Pos(path, 1, 1)
    limit = max_input_bytes() if limit is None else limit
    try:
        before = os.stat(path)
        _check_file(before.st_mode, before.st_size, limit, pos)
        # O_NONBLOCK: should a FIFO be put there after the check, opening it does not hang.
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
        with os.fdopen(fd, "rb") as handle:
            now = os.fstat(handle.fileno())
            _check_file(now.st_mode, now.st_size, limit, pos)
            data = handle.read(limit + 1)
    except FileNotFoundError:
        raise InputError("no such file", pos) from None
    except IsADirectoryError:
        raise InputError("is a directory, not a file", pos) from None
    except OSError as exc:
        raise InputError(f"cannot read file: {exc.strerror or exc}", pos) from None
    if len(data) > limit:
        raise InputError(f"file is over the input limit of {_size(limit)} (--max-input-bytes)", pos)
    recorded = _inputs.get()
    if recorded is not None:
        recorded.setdefault((now.st_dev, now.st_ino), path)
    return data


def nesting_offset(text: str, limit: int = MAX_DEPTH, *, comments: str = "") -> int | None:
    """Where the text of TOML or JSON data first opens a list or table more than ``limit`` deep
    (strings skipped; ``comments``: the character that starts a comment, ``#`` in TOML), or None."""
    depth, i, n = 0, 0, len(text)
    while i < n:
        ch = text[i]
        if ch in "\"'":
            i += 1
            while i < n and text[i] != ch:
                i += 2 if text[i] == "\\" and ch == '"' else 1
        elif comments and ch == comments:
            while i < n and text[i] != "\n":
                i += 1
        elif ch in "[{":
            depth += 1
            if depth > limit:
                return i
        elif ch in "]}":
            depth -= 1
        i += 1
    return None


def data_problem(value: object, limit: int = MAX_DEPTH, *, finite: bool = True) -> tuple[str, str] | None:
    """The first place where TOML or JSON data breaks a bound of the reader — nested deeper than
    ``limit``, an integer beyond the float range, or (``finite``) a float that is not finite — as
    ``(key path, problem)``; None if there is none."""
    stack: list[tuple[object, str, int]] = [(value, "", 0)]
    while stack:
        item, where, depth = stack.pop()
        if finite and isinstance(item, float) and not math.isfinite(item):
            return where, f"numbers must be finite, got {item!r}"
        if isinstance(item, int) and abs(item) > sys.float_info.max:
            return where, f"numbers must be finite floats, got an integer of {len(str(abs(item)))} digits"
        children: list[tuple[object, str]] = []
        if isinstance(item, dict):
            children = [(v, f"{where}.{k}" if where else str(k)) for k, v in item.items()]
        elif isinstance(item, (list, tuple)):
            children = [(v, f"{where}[{i}]") for i, v in enumerate(item)]
        else:
            continue
        if depth >= limit:
            return quote(where), f"nested too deeply (more than {limit} levels)"
        stack.extend((v, w, depth + 1) for v, w in reversed(children))
    return None


def read_file(path: str) -> list[Term]:
    """Read every s-expression of a file; missing, binary or undecodable files are input errors."""
    return read_text(read_file_text(path), path)


def read_file_text(path: str) -> str:
    """A file's text; missing, binary or undecodable files are input errors."""
    data = read_bytes(path)
    if b"\x00" in data:
        raise InputError(
            "binary file (contains NUL bytes), expected s-expression text", _byte_pos(path, data, data.index(b"\x00"))
        )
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
