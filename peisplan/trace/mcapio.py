"""MCAP plumbing shared by the writer, the reader and recovery.

Writing: a file stream that hands every write to the OS immediately, and an ``mcap`` writer with
fixed settings (small chunks, uncompressed or zstd/lz4 at the library's default level, fixed
header strings) so traces are crash-tolerant and byte-identical for identical inputs.

Reading: the ``mcap`` reader needs a footer and trusts record lengths; a trace cut off by SIGKILL
has neither guarantee. ``scan_records`` first walks the record framing to find where the last
complete record ends, then parses only that prefix, so a truncated file yields every complete
record and stops cleanly.
"""

from __future__ import annotations

import os
import struct
from collections.abc import Iterator
from dataclasses import dataclass
from typing import IO

from mcap.exceptions import EndOfFile, McapError
from mcap.opcode import Opcode
from mcap.records import McapRecord
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, IndexType, Writer

from ..lang.reader import not_regular
from .errors import TraceError

MAGIC = b"\x89MCAP0\r\n"
PROFILE = ""
LIBRARY = "peisplan.trace/1"
FORMAT = "peisplan-trace/1"
METADATA_NAME = "peisplan"
DEFAULT_CHUNK_SIZE = 4096
COMPRESSIONS = {"none": CompressionType.NONE, "zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4}
"""Chunk compression by name; MCAP records ``""`` for ``none``."""

_FRAME = struct.Struct("<BQ")
_CHUNK_FIXED = struct.Struct("<QQQI")  # start, end, uncompressed size, uncompressed CRC


class DurableStream:
    """A binary file whose every ``write`` reaches the OS at once.

    The mcap writer writes whole records (a closed chunk, its message indexes); passing each one
    to the OS means a SIGKILL loses at most the chunk still being filled in memory.
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self._file = open(path, "wb")

    def write(self, data: bytes) -> int:
        written = self._file.write(data)
        self._file.flush()
        return written

    def tell(self) -> int:
        return self._file.tell()

    def flush(self) -> None:
        self._file.flush()

    def close(self) -> None:
        self._file.close()


def make_writer(
    stream: DurableStream,
    chunk_size: int = DEFAULT_CHUNK_SIZE,
    *,
    profile: str = PROFILE,
    library: str = LIBRARY,
    compression: str = "none",
) -> Writer:
    """An mcap ``Writer`` with peisplan's fixed settings, already started."""
    if compression not in COMPRESSIONS:
        raise ValueError(f"compression must be one of {', '.join(COMPRESSIONS)}, got {compression!r}")
    writer = Writer(
        stream,
        chunk_size=chunk_size,
        compression=COMPRESSIONS[compression],
        index_types=IndexType.ALL,
        use_chunking=True,
        use_statistics=True,
        use_summary_offsets=True,
        enable_crcs=True,
    )
    writer.start(profile=profile, library=library)
    return writer


@dataclass(frozen=True)
class Extent:
    """How much of a file is usable: the byte length of its complete records, and whether it
    ends with a footer (a properly closed file)."""

    usable_bytes: int
    file_bytes: int
    complete: bool


def measure(path: str | os.PathLike[str]) -> Extent:
    """Walk the record framing of ``path`` without parsing record bodies."""
    try:
        st = os.stat(path)
        why = not_regular(st.st_mode)
        if why is not None:  # a FIFO would block, /dev/zero never end
            raise TraceError(path, why)
        size = st.st_size
        if size == 0:
            raise TraceError(path, "empty file, not an MCAP trace")
        with open(path, "rb") as f:
            if f.read(len(MAGIC)) != MAGIC:
                raise TraceError(path, "not an MCAP file (bad magic)")
            pos = len(MAGIC)
            while True:
                frame = f.read(_FRAME.size)
                if len(frame) < _FRAME.size:
                    return Extent(pos, size, False)
                opcode, length = _FRAME.unpack(frame)
                end = pos + _FRAME.size + length
                if end > size:
                    return Extent(pos, size, False)
                if opcode == Opcode.FOOTER:
                    f.seek(end)
                    complete = f.read(len(MAGIC)) == MAGIC
                    return Extent(end + len(MAGIC) if complete else pos, size, complete)
                f.seek(end)
                pos = end
    except FileNotFoundError:
        raise TraceError(path, "no such file") from None
    except IsADirectoryError:
        raise TraceError(path, "is a directory, not a trace file") from None
    except PermissionError:
        raise TraceError(path, "permission denied") from None


def chunk_compression(path: str | os.PathLike[str], extent: Extent | None = None) -> str:
    """The compression of the first chunk of ``path`` by name (``none`` if it has no chunk)."""
    extent = extent or measure(path)
    names = {"": "none", "zstd": "zstd", "lz4": "lz4"}
    with open(path, "rb") as f:
        pos = len(MAGIC)
        f.seek(pos)
        while pos + _FRAME.size <= extent.usable_bytes:
            opcode, length = _FRAME.unpack(f.read(_FRAME.size))
            if opcode == Opcode.CHUNK and length >= _CHUNK_FIXED.size + 4:
                f.read(_CHUNK_FIXED.size)
                size = struct.unpack("<I", f.read(4))[0]
                return names.get(f.read(size).decode("utf-8", "replace"), "none")
            pos += _FRAME.size + length
            f.seek(pos)
    return "none"


class _Prefix:
    """Read-only view of the first ``limit`` bytes of a file."""

    def __init__(self, f: IO[bytes], limit: int) -> None:
        self._f = f
        self._left = limit

    def read(self, n: int = -1) -> bytes:
        if n < 0 or n > self._left:
            n = self._left
        data = self._f.read(n)
        self._left -= len(data)
        return data


def scan_records(path: str | os.PathLike[str], extent: Extent | None = None) -> Iterator[McapRecord]:
    """Every complete record of ``path`` in file order, chunks opened up (CRCs checked).

    Stops at the footer, or silently at the end of the last complete record of a truncated file;
    raises ``TraceError`` for a file that is corrupt rather than merely cut short.
    """
    extent = extent or measure(path)
    with open(path, "rb") as f:
        reader = StreamReader(_Prefix(f, extent.usable_bytes), validate_crcs=True)
        try:
            yield from reader.records
        except EndOfFile:
            if extent.complete:
                raise TraceError(path, "corrupt MCAP file (unexpected end of data)") from None
        except (McapError, ValueError, struct.error, UnicodeDecodeError) as exc:
            raise TraceError(path, f"corrupt MCAP file ({exc})") from None
