"""Access to pybullet with its C-level chatter kept off standard output.

pybullet prints build banners and warnings with C ``printf`` on file descriptor 1, which would
corrupt JSON written to stdout; everything that may print goes through :func:`quiet`.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import sys
from collections.abc import Iterator

_libc = ctypes.CDLL(None)


@contextlib.contextmanager
def quiet() -> Iterator[None]:
    """Send fd 1 to fd 2 for the duration, flushing C stdio before restoring it."""
    sys.stdout.flush()
    saved = os.dup(1)
    os.dup2(2, 1)
    try:
        yield
    finally:
        _libc.fflush(None)
        os.dup2(saved, 1)
        os.close(saved)


def pybullet():
    """Import pybullet (needs numpy) without letting its banner reach stdout."""
    if "pybullet" not in sys.modules:
        with quiet():
            import pybullet  # noqa: F401  (registered in sys.modules)
    return sys.modules["pybullet"]
