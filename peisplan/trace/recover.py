"""Rebuild a valid, indexed MCAP file from a trace whose writer was killed (SIGKILL, power loss).

Such a file has its header, metadata and every chunk that was closed before the kill, but no
summary or footer, so seeking readers (Foxglove, ``mcap info``) refuse it. Recovery copies every
complete record into a new file written with the same settings (and the same chunk compression)
and closes it properly.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

from mcap.records import Attachment, Channel, Header, Message, Metadata, Schema

from .errors import TraceError
from .mcapio import DurableStream, Extent, chunk_compression, make_writer, measure, scan_records
from .simtime import to_seconds


@dataclass(frozen=True)
class RecoveryReport:
    """What recovery kept: messages and channels copied, the last message time, and the number of
    bytes at the end of the source that were unusable (0 for a file that was already complete)."""

    source: str
    destination: str
    messages: int
    channels: int
    last_time: float | None
    was_complete: bool
    discarded_bytes: int


def recover(src: str | os.PathLike[str], dst: str | os.PathLike[str]) -> RecoveryReport:
    """Copy the complete records of ``src`` into a new, properly closed MCAP file ``dst``."""
    src, dst = os.fspath(src), os.fspath(dst)
    extent = measure(src)
    if os.path.exists(dst) and os.path.samefile(src, dst):
        raise TraceError(dst, "recovery must write a new file, not overwrite its source")
    try:
        stream = DurableStream(dst)
    except OSError as exc:
        raise TraceError(dst, exc.strerror or str(exc)) from None
    try:
        messages, channels, last = _copy(src, extent, stream)
    except BaseException:
        stream.close()
        os.unlink(dst)
        raise
    return RecoveryReport(
        src,
        dst,
        messages,
        channels,
        to_seconds(last) if last is not None else None,
        extent.complete,
        extent.file_bytes - extent.usable_bytes,
    )


def _copy(src: str, extent: Extent, stream: DurableStream) -> tuple[int, int, int | None]:
    records = scan_records(src, extent)
    header = next(records, None)
    if not isinstance(header, Header):
        raise TraceError(src, "no MCAP header record, nothing to recover")
    writer = make_writer(
        stream, profile=header.profile, library=header.library, compression=chunk_compression(src, extent)
    )
    schema_ids: dict[int, int] = {0: 0}
    channel_ids: dict[int, int] = {}
    messages, last = 0, None
    for record in records:
        if isinstance(record, Schema):
            schema_ids[record.id] = writer.register_schema(record.name, record.encoding, record.data)
        elif isinstance(record, Channel):
            if record.schema_id not in schema_ids:
                raise TraceError(src, f"channel {record.topic} refers to unknown schema {record.schema_id}")
            channel_ids[record.id] = writer.register_channel(
                record.topic, record.message_encoding, schema_ids[record.schema_id], dict(record.metadata)
            )
        elif isinstance(record, Message):
            if record.channel_id not in channel_ids:
                raise TraceError(src, f"message on unknown channel {record.channel_id}")
            writer.add_message(
                channel_ids[record.channel_id],
                log_time=record.log_time,
                data=record.data,
                publish_time=record.publish_time,
                sequence=record.sequence,
            )
            messages += 1
            last = record.log_time if last is None else max(last, record.log_time)
        elif isinstance(record, Metadata):
            writer.add_metadata(record.name, dict(record.metadata))
        elif isinstance(record, Attachment):
            writer.add_attachment(record.create_time, record.log_time, record.name, record.media_type, record.data)
        # Chunk and message indexes, statistics and any old summary are rebuilt by the writer.
    writer.finish()
    stream.close()
    return messages, len(channel_ids), last
