"""Output files: the one way every command opens a file it writes (``--out``, ``-o``, ``--trace``,
``--report``).

Two rules, checked here for all of them. An existing file is refused unless the command was given
``--force``. A file that the same run read as input (the scenario, its domain and state files, a
configuration being checked …) is refused always, ``--force`` or not: it is recognised by device
and inode, so another name or a link to it is refused too. The inputs are those
:func:`peisplan.lang.reader.read_bytes` read under :func:`peisplan.lang.reader.recording_inputs`
(the command line records every run). A write that fails (a full disk, ``/dev/full``) is an
:class:`~peisplan.errors.InputError` naming the file.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from typing import IO, Any

from .errors import InputError
from .lang.reader import input_files


def check_output(path: str, *, force: bool = False) -> None:
    """Refuse ``path`` as an output if it is an input of this run, or exists and ``force`` is not given."""
    try:
        st = os.stat(path)
    except OSError:
        return  # nothing there (or nothing we can see): opening it says what is wrong
    read_as = input_files().get((st.st_dev, st.st_ino))
    if read_as is not None:
        same = "" if os.path.normpath(read_as) == os.path.normpath(path) else f" (read as {read_as})"
        raise InputError(f"{path}: is an input of this run{same}; refusing to write over it")
    if not force:
        raise InputError(f"{path}: exists; give --force to overwrite it")


@contextmanager
def open_output(path: str, mode: str = "w", *, force: bool = False) -> Iterator[IO[Any]]:
    """Open an output file by the rules above (``mode`` ``"w"`` or ``"wb"``); errors while opening,
    writing or closing it are input errors naming it."""
    check_output(path, force=force)
    exclusive = mode.replace("w", "x") if not force else mode
    try:
        handle = open(path, exclusive, encoding=None if "b" in mode else "utf-8")
    except FileExistsError:
        raise InputError(f"{path}: exists; give --force to overwrite it") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot write: {exc.strerror or exc}") from None
    try:
        try:
            yield handle
        finally:
            handle.close()
    except OSError as exc:
        raise InputError(f"{path}: cannot write: {exc.strerror or exc}") from None


def write_output(path: str, data: str | bytes, *, force: bool = False) -> None:
    """Write ``data`` (text or bytes) to the output file ``path`` (see :func:`open_output`)."""
    with open_output(path, "wb" if isinstance(data, bytes) else "w", force=force) as handle:
        handle.write(data)


def fresh_path(path: str) -> str:
    """``path``, or — when something is there already — the first free ``NAME-2.EXT``, ``NAME-3.EXT`` …
    (for default output names, which the user did not choose)."""
    if not os.path.lexists(path):
        return path
    stem, ext = os.path.splitext(path)
    n = 2
    while os.path.lexists(f"{stem}-{n}{ext}"):
        n += 1
    return f"{stem}-{n}{ext}"
