"""The JSON files ``peisplan check`` and ``peisplan verify --replay`` read: strict, bounded, of a known shape.

:func:`read_json` reads through :func:`peisplan.lang.reader.read_bytes` (regular files, the input
size limit) and accepts strict JSON only: ``NaN``, ``Infinity``, a number beyond the float range
or an integer of more than 4300 digits is refused, and so is data nested deeper than
:data:`peisplan.lang.reader.MAX_DEPTH`. The shape of what is read is then checked in full
(:func:`check_configurations`, :func:`check_params`) before anything uses it, so data of another
shape is one error naming the key (``functionalities[2].postconditions: expected a list …``),
located at that key in the file, never a crash inside the checker.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Callable

from ..errors import InputError, Pos, quote
from ..lang.reader import MAX_DEPTH, MAX_INT_DIGITS, data_problem, nesting_offset, read_bytes


class _Refused(ValueError):
    def __init__(self, token: str, why: str):
        super().__init__(why)
        self.token = token
        self.why = why


def _constant(token: str):
    raise _Refused(token, f"{token} is not JSON (numbers must be finite)")


def _float(token: str) -> float:
    value = float(token)
    if not math.isfinite(value):
        raise _Refused(token, f"number {quote(token)} is out of range (not a finite float)")
    return value


def _int(token: str) -> int:
    if len(token.lstrip("-")) > MAX_INT_DIGITS:
        raise _Refused(token, f"integer of {len(token.lstrip('-'))} digits: at most {MAX_INT_DIGITS} are read")
    return int(token)


def _offset_pos(path: str, text: str, offset: int) -> Pos:
    if offset < 0:
        return Pos(path, 1, 1)
    line = text.count("\n", 0, offset) + 1
    return Pos(path, line, offset - (text.rfind("\n", 0, offset) + 1) + 1)


def key_pos(path: str, text: str, where: str) -> Pos:
    """Roughly where a key path (``functionalities[2].cost``) is written: its last key's first
    occurrence (the message names the whole path), else the start of the file."""
    keys = [k for k in re.split(r"[.\[\]]", where) if k and not k.isdigit()]
    if not keys:
        return Pos(path, 1, 1)
    return _offset_pos(path, text, text.find(json.dumps(keys[-1])))


def read_json(path: str, what: str):
    """``(data, text)`` of a strict JSON file; ``what`` names what it should hold, for messages."""
    data = read_bytes(path)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError("file is not UTF-8 text", Pos(path, 1, exc.start + 1)) from None
    if not text.strip():
        raise InputError(f"empty file: expected {what}", Pos(path, 1, 1))
    try:
        obj = json.loads(text, parse_constant=_constant, parse_float=_float, parse_int=_int)
    except json.JSONDecodeError as exc:
        raise InputError(f"invalid JSON: {exc.msg}", Pos(path, exc.lineno, exc.colno)) from None
    except _Refused as exc:
        raise InputError(exc.why, _offset_pos(path, text, text.find(exc.token))) from None
    except RecursionError:
        raise InputError(
            f"nested too deeply (more than {MAX_DEPTH} levels)", _offset_pos(path, text, nesting_offset(text) or 0)
        ) from None
    problem = data_problem(obj)
    if problem is not None:
        where, why = problem
        at = nesting_offset(text) if why.startswith("nested") else None
        raise InputError(
            f"{where or 'the data'}: {why}", key_pos(path, text, where) if at is None else _offset_pos(path, text, at)
        )
    return obj, text


# --------------------------------------------------------------------------- shapes


class ShapeError(ValueError):
    """Data of the wrong shape: ``where`` is its key path, ``message`` what was expected."""

    def __init__(self, where: str, message: str):
        super().__init__(f"{where}: {message}" if where else message)
        self.where = where
        self.message = message


def _kind(value) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return quote(repr(value))
    if isinstance(value, str):
        return "a string"
    return "an object" if isinstance(value, dict) else "a list"


def _expect(ok: bool, where: str, expected: str, value) -> None:
    if not ok:
        raise ShapeError(where, f"expected {expected}, got {_kind(value)}")


def _string(value, where: str) -> None:
    _expect(isinstance(value, str), where, "a string", value)


def _number(value, where: str) -> None:
    _expect(isinstance(value, (int, float)) and not isinstance(value, bool), where, "a number", value)


def _boolean(value, where: str) -> None:
    _expect(isinstance(value, bool), where, "true or false", value)


def _list_of(item: Callable[[object, str], None]) -> Callable[[object, str], None]:
    def check(value, where: str) -> None:
        _expect(isinstance(value, list), where, "a list", value)
        for i, x in enumerate(value):
            item(x, f"{where}[{i}]")

    return check


def _object(required: dict, optional: dict, *, one_of: tuple = ()) -> Callable[[object, str], None]:
    """An object with the ``required`` keys and perhaps the ``optional`` ones (others are ignored:
    a plan output carries more); ``one_of``: groups of alternative names of one key."""

    def check(value, where: str) -> None:
        _expect(isinstance(value, dict), where, "an object", value)
        for key, item in required.items():
            names = next((g for g in one_of if key in g), (key,))
            present = [n for n in names if n in value]
            if not present:
                raise ShapeError(where, f"missing key {json.dumps(key)}")
            item(value[present[0]], f"{where}.{present[0]}" if where else present[0])
        for key, item in optional.items():
            if key in value:
                item(value[key], f"{where}.{key}" if where else key)

    return check


def _port(value, where: str) -> None:
    if isinstance(value, list):
        _expect(len(value) == 2 and all(isinstance(v, str) for v in value), where, "[DESC, DOM] (two strings)", value)
        return
    _object({"desc": _string, "dom": _string}, {})(value, where)


def _units(value, where: str) -> None:
    _expect(isinstance(value, int) and not isinstance(value, bool) and value >= 0, where, "a count >= 0", value)


_strings = _list_of(_string)

_FUNCTIONALITY = _object(
    {"label": _string, "name": _string},
    {
        "cost": _number,
        "terminating": _boolean,
        "type": _string,
        "robot": _string,
        "id": _string,
        "inputs": _list_of(_port),
        "outputs": _list_of(_port),
        "preconditions": _strings,
        "postconditions": _strings,
        "resources": _strings,
        "actions": _strings,
    },
)


def _channel(value, where: str) -> None:
    _object(
        {"from": _string, "to": _string},
        {"desc": _string, "dom": _string, "port": _port},
        one_of=(("from", "source"), ("to", "target")),
    )(value, where)
    if "port" not in value:
        _object({"desc": _string, "dom": _string}, {})(value, where)


_CONFIGURATION = _object(
    {"functionalities": _list_of(_FUNCTIONALITY)},
    {
        "channels": _list_of(_channel),
        "cost": _number,
        "robots": _strings,
        "preconditions": _strings,
        "postconditions": _strings,
        "terminating": _strings,
        "extra_postconditions": _strings,
        "resources": _list_of(_object({"resource": _string, "units": _units}, {"actions": _strings})),
    },
)


def check_configurations(obj) -> None:
    """``obj`` is a configuration object, a non-empty list of them, or a plan output (an object
    with a non-empty ``"configurations"`` list); raises :class:`ShapeError` otherwise."""
    if isinstance(obj, dict) and "configurations" in obj and "functionalities" not in obj:
        configs, where = obj["configurations"], "configurations"
        _expect(isinstance(configs, list), where, "a list of configurations", configs)
    elif isinstance(obj, list):
        configs, where = obj, ""
    elif isinstance(obj, dict):
        _CONFIGURATION(obj, "")
        return
    else:
        raise ShapeError("", f"expected a configuration object, a list of them or a plan output, got {_kind(obj)}")
    if not configs:
        raise ShapeError(where, "no configuration to check: the list is empty")
    for i, c in enumerate(configs):
        _CONFIGURATION(c, f"{where}[{i}]")


def _optional_count(minimum: int) -> Callable[[object, str], None]:
    def check(value, where: str) -> None:
        _expect(
            value is None or (isinstance(value, int) and not isinstance(value, bool) and value >= minimum),
            where,
            f"null or an integer >= {minimum}",
            value,
        )

    return check


def _count(minimum: int) -> Callable[[object, str], None]:
    def check(value, where: str) -> None:
        _expect(
            isinstance(value, int) and not isinstance(value, bool) and value >= minimum,
            where,
            f"an integer >= {minimum}",
            value,
        )

    return check


def check_params(obj, kinds, properties) -> None:
    """The ``params.json`` of a stored counterexample: its keys have their types, ``kind`` is one of
    ``kinds`` and ``property`` (if given) one of ``properties``."""
    _object(
        {},
        {
            "property": _string,
            "kind": _string,
            "max_functionalities": _optional_count(1),
            "top_k": _count(1),
            "features": _strings,
            "max_length": _optional_count(0),
        },
    )(obj, "")
    if "kind" in obj and obj["kind"] not in kinds:
        raise ShapeError("kind", f"unknown kind {json.dumps(quote(obj['kind']))} (known: {', '.join(kinds)})")
    if "property" in obj and obj["property"] not in properties:
        raise ShapeError(
            "property", f"unknown property {json.dumps(quote(obj['property']))} (see peisplan verify --list)"
        )
