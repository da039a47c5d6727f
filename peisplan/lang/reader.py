"""S-expression reader that remembers where every list and symbol came from.

The reader implements Section 1 of LANGUAGE.md: comments, case folding,
``|quoted|`` symbols, strings, numbers, ``?variables`` and ``cl-user::`` names.
Lists come back as :class:`SList` (a tuple with a ``pos``) and symbols as
:class:`Sym` (a ``str`` with a ``pos``) so that later stages can report
``file:line:column`` without a parallel structure.

One compiled regular expression finds the tokens (:data:`_DATUM`), so Python runs once per
token rather than once per character, and a line and column are counted from the offset only
where a term keeps one or a message names one. A state file is read one item at a time
(:func:`read_state_entries`), and its flat facts — nearly all of them — without a position on
any atom: a 1e6-fact state is read in seconds, not minutes (issue 15).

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
from collections.abc import Callable, Iterable, Iterator, Mapping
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
        obj = tuple.__new__(cls, items)
        obj.pos = pos
        return obj


class Sym(str):
    """A symbol read from text; compares like its (folded) name."""

    pos: Pos

    def __new__(cls, name: str, pos: Pos) -> Self:
        obj = str.__new__(cls, name)
        obj.pos = pos
        return obj


# The lexical rules of LANGUAGE.md Section 1 as regular expressions: one match of _DATUM is the
# blanks before a token and the token, so the reader's Python code runs once per token, not once
# per character. \s is exactly str.isspace, the blanks the reader skips; a token ends only at one
# of the six ASCII white characters or a delimiter. Possessive quantifiers keep every match linear.
_BLANKS = r"(?:\s++|;[^\n]*+)*+"
_TOKEN_CHAR = r'[^()";| \t\n\r\f\v]'
_TOKEN_END = r'(?![^()";| \t\n\r\f\v])'
_INTEGER = r"[+-]?\d++"
_FLOAT = r"[+-]?(?:\d++(?:\.\d*+)?|\.\d++)(?:[eE][+-]?\d++)?"
_OPEN, _CLOSE, _INT, _REAL, _TOKEN, _STRING, _QUOTED, _UNTERMINATED, _END = range(1, 10)  # _DATUM's groups
_DATUM = re.compile(
    _BLANKS
    + "(?:"
    + r"(\()"
    + r"|(\))"
    + f"|({_INTEGER}){_TOKEN_END}"
    + f"|({_FLOAT}){_TOKEN_END}"
    + f"|({_TOKEN_CHAR}++)"
    + r'|"((?:[^"\\]++|\\.)*+)"'
    + r"|\|([^|]*+)\|"
    + r'|(["|])'
    + r"|()\Z"  # only blanks were left: the tokens are found one after the other, never searched for
    + ")",
    re.DOTALL,
)
_BLANKS_RE = re.compile(_BLANKS)
_ESCAPE = re.compile(r"\\(.)", re.DOTALL)
_DELIMS = set('()";|') | set(" \t\r\n\f\v")
_PACKAGE_PREFIX = "cl-user::"
_NOT_PLAIN = ("?", _PACKAGE_PREFIX)  # a (folded) token that starts so is no plain symbol

# A fact of a state file is almost always a flat list of plain ASCII tokens: _FLAT_LIST finds one
# (blanks before it included) with nothing in it that needs more than splitting at white space —
# no string, |symbol|, comment, list or non-ASCII character. Group 1: its text when every token is
# a symbol (no token starts like a number, no ?); group 2: when some token may be a number or a
# variable. A variable or a cl-user:: name is left to the full reader (_flat_atoms), and so is a
# number that might break a bound.
_FLAT_WHITE = r"[ \t\n\r\f\v]"
_FLAT_SYMBOL = r"[!#-'*,/:<->@-{}~][!#-'*-:<->@-{}~]*+"  # no + - . digit first, no ? anywhere
_FLAT_LIST = re.compile(
    _BLANKS
    + r"\((?:"
    + f"((?:{_FLAT_WHITE}*+{_FLAT_SYMBOL})*+{_FLAT_WHITE}*+)"
    + r"|([ \t\n\r\f\v!#-'*-:<-{}~]*+)"
    + r")\)"
)
_FLAT_INTEGER = re.compile(r"[+-]?[0-9]+")
_FLAT_FLOAT = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:e[+-]?[0-9]+)?")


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
    at = _skip_blanks(text, 0)
    return at >= len(text) or text[at] == "("


def read_state_items(text: str, source: str = "<state>") -> Iterator[Term]:
    """The items of a state text one at a time: the elements of ``(state ITEM …)``, or the forms
    themselves when the text is not one ``(state …)`` form.

    A state file can hold millions of facts; read whole, each would stay in memory as read
    (positions on every symbol) until the last is parsed. Read one at a time, each item can be
    turned into its fact and dropped. An empty text yields nothing; a ``(state …)`` form followed
    by another form is an input error located at the ``(state``.
    """
    for item, _, _ in _Reader(text, source).state_entries(None):
        yield item


def read_state_entries(
    text: str, source: str = "<state>", share: Callable[[int | float], Term] = lambda n: n
) -> Iterator[tuple[Term, int, int]]:
    """The items of a state text as :func:`read_state_items` reads them, each with the line and
    column where it starts, and faster: a flat list of plain tokens — nearly every fact — comes back
    as a plain ``tuple`` of plain atoms (``str`` interned with :func:`sys.intern`, numbers passed
    through ``share``) and no positions inside; every other item is read in full, with positions
    (line and column are then 0: its own :func:`pos_of` says where it is). What is accepted and
    every message are those of :func:`read_state_items`."""
    return _Reader(text, source).state_entries(share)


def read_one(text: str, source: str = "<string>", start: tuple[int, int] = (1, 1)) -> Term:
    """Read exactly one s-expression (a goal or a task given on the command line or in a scenario)."""
    items = read_text(text, source, start)
    if len(items) != 1:
        what = "nothing" if not items else f"{len(items)} expressions"
        raise InputError(f"expected one s-expression, found {what}", Pos(source, *start))
    return items[0]


def _skip_blanks(text: str, at: int) -> int:
    """The offset of the first character at or after ``at`` that is no blank (white space or comment)."""
    m = _BLANKS_RE.match(text, at)
    return m.end() if m else at


def _flat_atoms(inner: str, symbols: bool, share: Callable[[int | float], Term]) -> tuple[Term, ...] | None:
    """The atoms of a list matched by :data:`_FLAT_LIST` (``inner``: its text between the
    parentheses; ``symbols``: matched as group 1, symbols only), or None where it takes the full reader: a variable, a
    ``cl-user::`` name, an integer that might be too long or a float out of range."""
    folded = inner.lower()
    if _PACKAGE_PREFIX in folded:
        return None
    tokens = folded.split()  # splits at the six white characters only: inner holds no other
    if symbols:
        return tuple(map(sys.intern, tokens))
    atoms: list[Term] = []
    for token in tokens:
        if token[0] in "0123456789+-.":
            if _FLAT_INTEGER.fullmatch(token):
                if len(token) > MAX_INT_DIGITS:
                    return None
                atoms.append(share(int(token)))
                continue
            if _FLAT_FLOAT.fullmatch(token):
                value = float(token)
                if not math.isfinite(value):
                    return None
                atoms.append(share(value))
                continue
        elif token[0] == "?":
            return None
        atoms.append(sys.intern(token))
    return tuple(atoms)


class _Reader:
    """Reads the data of one text. Tokens come from :data:`_DATUM`; a line and column are counted
    (from the offset) only where a term keeps a position or a message names one."""

    def __init__(self, text: str, source: str, start: tuple[int, int] = (1, 1)):
        self.text = text
        self.source = source
        self.start = start
        self._counted = 0  # newlines are counted up to this offset …
        self._line = start[0]  # … which is on this line …
        self._line_start = 0  # … that starts at this offset

    def line_col(self, at: int) -> tuple[int, int]:
        """The line and column of offset ``at``. Offsets asked in increasing order are counted on from
        the last one (the reader asks in text order); an earlier one is counted from the start."""
        counted = self._counted
        if at < counted:
            return _Reader(self.text, self.source, self.start).line_col(at)
        newlines = self.text.count("\n", counted, at)
        if newlines:
            self._line += newlines
            self._line_start = self.text.rfind("\n", counted, at) + 1
        self._counted = at
        if self._line == self.start[0]:
            return self._line, self.start[1] + at
        return self._line, at - self._line_start + 1

    def pos(self, at: int) -> Pos:
        return Pos(self.source, *self.line_col(at))

    def at_head(self, at: int, name: str) -> bool:
        """Is offset ``at`` a ``(`` followed by the symbol ``name`` (any case, any blanks between)?"""
        text = self.text
        if at >= len(text) or text[at] != "(":
            return False
        j = _skip_blanks(text, at + 1)
        end = j + len(name)
        return text[j:end].lower() == name and (end == len(text) or text[end] in _DELIMS)

    def read_all(self) -> list[Term]:
        items: list[Term] = []
        matches = _DATUM.finditer(self.text)
        for m in matches:
            if m.lastindex == _END:
                break
            if m.lastindex == _CLOSE:
                raise InputError("unexpected ')'", self.pos(m.start(_CLOSE)))
            items.append(self.datum(m, matches, 0)[0])
        return items

    def datum(self, m: re.Match[str], matches: Iterator[re.Match[str]], depth: int) -> tuple[Term, int]:
        """The datum that starts with the token ``m`` (not a ``)``) and the offset after it; a list's
        further tokens are taken from ``matches``. Lists are read with an explicit stack, at most
        :data:`MAX_DEPTH` deep counting the ``depth`` lists around this one."""
        kind = m.lastindex
        if kind != _OPEN:
            return self.atom(m, kind), m.end()
        if depth >= MAX_DEPTH:
            raise InputError(f"lists nested too deeply (more than {MAX_DEPTH} levels)", self.pos(m.start(_OPEN)))
        pos = self.pos(m.start(_OPEN))
        items: list[Term] = []
        outer: list[tuple[Pos, list[Term]]] = []  # the lists around this one, still open
        source, line_col = self.source, self.line_col
        for m in matches:
            kind = m.lastindex
            if kind == _TOKEN:  # the most frequent token, a plain symbol, without a call of atom()
                name = m[_TOKEN].lower()
                if not name.startswith(_NOT_PLAIN):
                    items.append(Sym(name, Pos(source, *line_col(m.start(_TOKEN)))))
                    continue
                items.append(self.atom(m, kind))
            elif kind == _OPEN:
                if depth + len(outer) + 1 >= MAX_DEPTH:
                    raise InputError(
                        f"lists nested too deeply (more than {MAX_DEPTH} levels)", self.pos(m.start(_OPEN))
                    )
                outer.append((pos, items))
                pos, items = self.pos(m.start(_OPEN)), []
            elif kind == _END:
                break
            elif kind == _CLOSE:
                value = SList(items, pos)
                if not outer:
                    return value, m.end()
                pos, items = outer.pop()
                items.append(value)
            else:
                items.append(self.atom(m, kind))
        raise InputError("unclosed '(' (missing ')')", pos)

    def atom(self, m: re.Match[str], kind: int | None) -> Term:
        """The atom of the token ``m`` (group ``kind`` of :data:`_DATUM`)."""
        if kind == _TOKEN:
            name = m[_TOKEN].lower()
            if name.startswith(_PACKAGE_PREFIX):
                name = name[len(_PACKAGE_PREFIX) :]
                if not name:
                    raise InputError(f"empty name after {_PACKAGE_PREFIX!r}", self.pos(m.start(_TOKEN)))
            if name.startswith("?"):
                if len(name) == 1:
                    raise InputError("a variable needs a name after '?'", self.pos(m.start(_TOKEN)))
                return Var(name, self.pos(m.start(_TOKEN)))
            return Sym(name, self.pos(m.start(_TOKEN)))
        if kind == _INT:
            raw = m[_INT]
            digits = len(raw.lstrip("+-"))
            if digits > MAX_INT_DIGITS:
                raise InputError(
                    f"integer of {digits} digits: at most {MAX_INT_DIGITS} are read", self.pos(m.start(_INT))
                )
            return int(raw)
        if kind == _REAL:
            raw = m[_REAL]
            value = float(raw)
            if not math.isfinite(value):
                raise InputError(f"number {quote(raw)} is out of range (not a finite float)", self.pos(m.start(_REAL)))
            return value
        if kind == _STRING:
            text = m[_STRING]
            return Str(_ESCAPE.sub(r"\1", text) if "\\" in text else text)
        if kind == _QUOTED:
            if not m[_QUOTED]:
                raise InputError("empty |quoted symbol|", self.pos(m.start(_QUOTED) - 1))
            return Sym(m[_QUOTED], self.pos(m.start(_QUOTED) - 1))
        what = "unterminated string" if m[_UNTERMINATED] == '"' else "unterminated |quoted symbol|"
        raise InputError(what, self.pos(m.start(_UNTERMINATED)))

    def state_entries(self, share: Callable[[int | float], Term] | None) -> Iterator[tuple[Term, int, int]]:
        """:func:`read_state_entries`; with ``share`` None, every item is read in full."""
        text = self.text
        at = _skip_blanks(text, 0)
        in_state = self.at_head(at, "state")
        if in_state:
            start = self.pos(at)
            head = _DATUM.match(text, at + 1)  # the symbol state
            assert head is not None
            at = head.end()
        while True:
            if share is not None:
                flat = _FLAT_LIST.match(text, at)
                if flat is not None:
                    group = flat.lastindex or 0
                    atoms = _flat_atoms(flat[group], group == 1, share)
                    if atoms is not None:
                        yield (atoms, *self.line_col(flat.start(group) - 1))
                        at = flat.end()
                        continue
            m = _DATUM.match(text, at)
            assert m is not None  # _DATUM matches everywhere
            if m.lastindex == _END:
                if in_state:
                    raise InputError("unclosed '(' (missing ')')", start)
                return
            if m.lastindex == _CLOSE:
                if not in_state:
                    raise InputError("unexpected ')'", self.pos(m.start(_CLOSE)))
                at = _skip_blanks(text, m.end())
                if at < len(text):
                    if text[at] == ")":
                        raise InputError("unexpected ')'", self.pos(at))
                    raise InputError("(state …) must be the only form of a state file", start)
                return
            item, at = self.datum(m, _DATUM.finditer(text, m.end()), 1 if in_state else 0)
            yield item, 0, 0
