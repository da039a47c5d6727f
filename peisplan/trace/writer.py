"""``TraceWriter``: records one execution as an MCAP file that survives interruption.

Timestamps are simulated time, encodings are canonical JSON and the header strings are fixed, so
the same run gives the same bytes. Chunks are small and reach the OS as soon as they close, and
SIGINT/SIGTERM close the file properly before the process stops, so a trace is always readable.
"""

from __future__ import annotations

import json
import os
import signal
import threading
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from types import FrameType
from typing import Any

from . import foxglove_schemas as fox
from . import schemas, values
from .errors import TraceError
from .events import validate_event
from .mcapio import COMPRESSIONS, DEFAULT_CHUNK_SIZE, FORMAT, METADATA_NAME, DurableStream, make_writer
from .scene import IDENTITY, quaternion, vector
from .simtime import stamp, to_ns

_HANDLED_SIGNALS = (signal.SIGINT, signal.SIGTERM)


def encode(message: Mapping[str, Any]) -> bytes:
    """Canonical JSON: sorted keys, no spaces, no NaN, so equal messages give equal bytes."""
    try:
        return json.dumps(message, sort_keys=True, separators=(",", ":"), ensure_ascii=False, allow_nan=False).encode(
            "utf-8"
        )
    except (TypeError, ValueError) as exc:
        raise ValueError(f"trace message is not plain JSON: {exc}") from None


class TraceWriter:
    """Write a peisplan execution trace (see docs/traces.md for topics and fields).

    Use as a context manager; an exception inside the ``with`` still leaves a valid file. While
    open (and when created in the main thread), SIGINT and SIGTERM close the file and then behave
    as before: SIGINT's previous handler runs (normally raising ``KeyboardInterrupt``), a default
    handler becomes ``SystemExit(128 + signum)`` so that ``finally`` blocks still run.

    ``chunk_size`` bounds, in bytes of messages, what a SIGKILL can lose; ``compression`` (``none``,
    ``zstd`` or ``lz4``) compresses each chunk, which suits long runs; ``flush_every`` (simulated seconds)
    also closes the chunk in progress once that much simulated time has passed since the last
    flush, which bounds the loss in time for slow message rates without making output depend on
    the wall clock.

    A writer is used from one thread (the executor's loop); it is not locked.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        *,
        scenario: str,
        metadata: Mapping[str, Any] | None = None,
        chunk_size: int = DEFAULT_CHUNK_SIZE,
        flush_every: float = 1.0,
        handle_signals: bool = True,
        compression: str = "none",
    ) -> None:
        if compression not in COMPRESSIONS:
            raise ValueError(f"compression must be one of {', '.join(COMPRESSIONS)}, got {compression!r}")
        self.path = os.fspath(path)
        self.scenario = scenario
        self._flush_every_ns = to_ns(flush_every)
        self._last_flush_ns = 0
        self._sequence: dict[str, int] = {}
        self._snapshot_ids: list[str] = []
        self._closed = False
        self._busy = False
        self._pending: Callable[[], None] | None = None
        self._previous_handlers: dict[int, Any] = {}
        try:
            self._stream = DurableStream(self.path)
        except OSError as exc:
            raise TraceError(self.path, exc.strerror or str(exc)) from None
        try:
            self._mcap = make_writer(self._stream, chunk_size, compression=compression)
            self._mcap.add_metadata(
                METADATA_NAME,
                {
                    "format": FORMAT,
                    "scenario": scenario,
                    "metadata": encode(dict(metadata or {})).decode("utf-8"),
                },
            )
            self._channels = self._register_channels()
        except BaseException:
            self._stream.close()
            raise
        if handle_signals:
            self._install_signal_handlers()

    def _register_channels(self) -> dict[str, int]:
        specs = [
            (schemas.EVENTS_TOPIC, schemas.EVENTS_SCHEMA_NAME, schemas.EVENT_SCHEMA),
            (schemas.FUNCTIONALITIES_TOPIC, schemas.FUNCTIONALITY_SCHEMA_NAME, schemas.FUNCTIONALITY_SCHEMA),
            (schemas.CHANNELS_TOPIC, schemas.CHANNEL_SCHEMA_NAME, schemas.CHANNEL_SCHEMA),
            (schemas.TF_TOPIC, fox.FRAME_TRANSFORM, fox.frame_transform_schema()),
            (schemas.SCENE_TOPIC, fox.SCENE_UPDATE, fox.scene_update_schema()),
            (schemas.LOG_TOPIC, fox.LOG, fox.log_schema()),
        ]
        channels = {}
        for topic, name, schema in specs:
            schema_id = self._mcap.register_schema(name, "jsonschema", encode(schema))
            channels[topic] = self._mcap.register_channel(topic, "json", schema_id)
        return channels

    # -- context manager -------------------------------------------------------------------

    def __enter__(self) -> TraceWriter:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    # -- messages ---------------------------------------------------------------------------

    def event(self, t: float, type: str, /, **fields: Any) -> None:
        """One ``/peisplan/events`` message; ``type`` must be a documented event type."""
        validate_event(type, fields)
        self._write(schemas.EVENTS_TOPIC, t, {"t": t, "type": type, **fields})

    def functionality(
        self,
        t: float,
        *,
        device: str,
        type: str,
        id: str,
        status: str,
        label: str | None = None,
        actions: Iterable[str] = (),
    ) -> None:
        """A change in a functionality instance's activity (``/peisplan/functionalities``)."""
        if status not in schemas.FUNCTIONALITY_STATUSES:
            raise ValueError(
                f"functionality status must be one of {', '.join(schemas.FUNCTIONALITY_STATUSES)}, got {status!r}"
            )
        self._write(
            schemas.FUNCTIONALITIES_TOPIC,
            t,
            {
                "t": t,
                "device": device,
                "type": type,
                "id": id,
                "label": label if label is not None else type,
                "status": status,
                "actions": list(actions),
            },
        )

    def channel_sample(self, t: float, *, source: str, target: str, desc: str, dom: str, value: Any) -> None:
        """A sample of the data on a channel (``/peisplan/channels``, fields ``from``/``to``).

        ``value`` is any JSON value; it is written in its typed form (``peisplan.trace.values``).
        """
        self._write(
            schemas.CHANNELS_TOPIC,
            t,
            {
                "t": t,
                "from": source,
                "to": target,
                "desc": desc,
                "dom": dom,
                "value": values.encode(value),
            },
        )

    def pose(
        self,
        t: float,
        robot: str,
        position: Sequence[float],
        orientation: Sequence[float] = IDENTITY,
        *,
        parent: str = "world",
    ) -> None:
        """A robot's pose as ``foxglove.FrameTransform`` on ``/tf`` (child frame = robot name).

        ``orientation`` is an ``(x, y, z, w)`` quaternion, as pybullet returns it.
        """
        self._write(
            schemas.TF_TOPIC,
            t,
            {
                "timestamp": stamp(to_ns(t)),
                "parent_frame_id": parent,
                "child_frame_id": robot,
                "translation": vector(position),
                "rotation": quaternion(orientation),
            },
        )

    def scene(
        self, t: float, entities: Iterable[Mapping[str, Any]], deletions: Iterable[Mapping[str, Any]] = ()
    ) -> None:
        """A ``foxglove.SceneUpdate`` on ``/scene``; build entities with ``peisplan.trace.scene``."""
        ts = stamp(to_ns(t))
        self._write(
            schemas.SCENE_TOPIC,
            t,
            {
                "deletions": [{"timestamp": ts, **d} for d in deletions],
                "entities": [{"timestamp": ts, **e} for e in entities],
            },
        )

    def scene_snapshot(self, t: float, entities: Iterable[Mapping[str, Any]]) -> None:
        """The complete scene on ``/scene``: every entity that exists at ``t``.

        A viewer that seeks clears its scene and loads only the latest ``/scene`` message, so each
        snapshot holds every entity; entities of the previous snapshot that are gone are deleted
        (``MATCHING_ID``) for a viewer that plays through.
        """
        entities = list(entities)
        ids = [e["id"] for e in entities]
        if len(set(ids)) != len(ids):
            raise ValueError("scene entity ids must be unique within a snapshot")
        present = set(ids)
        gone = [{"type": 0, "id": i} for i in self._snapshot_ids if i not in present]
        self.scene(t, entities, gone)
        self._snapshot_ids = ids

    def log(
        self, t: float, message: str, *, level: str = "info", name: str = "peisplan", file: str = "", line: int = 0
    ) -> None:
        """A ``foxglove.Log`` line on ``/log``; ``level`` is debug, info, warning, error or fatal."""
        if level not in fox.LOG_LEVELS:
            raise ValueError(f"log level must be one of {', '.join(fox.LOG_LEVELS)}, got {level!r}")
        self._write(
            schemas.LOG_TOPIC,
            t,
            {
                "timestamp": stamp(to_ns(t)),
                "level": fox.LOG_LEVELS[level],
                "message": message,
                "name": name,
                "file": file,
                "line": line,
            },
        )

    def flush(self) -> None:
        """Close the chunk in progress and hand it to the OS."""
        with self._guard():
            self._require_open()
            self._mcap.flush()

    def _write(self, topic: str, t: float, message: Mapping[str, Any]) -> None:
        log_time = to_ns(t)
        data = encode(message)
        with self._guard():
            self._require_open()
            sequence = self._sequence.get(topic, 0)
            self._sequence[topic] = sequence + 1
            self._mcap.add_message(
                self._channels[topic], log_time=log_time, data=data, publish_time=log_time, sequence=sequence
            )
            if log_time - self._last_flush_ns >= self._flush_every_ns:
                self._mcap.flush()
                self._last_flush_ns = log_time

    def _require_open(self) -> None:
        if self._closed:
            raise TraceError(self.path, "trace writer is closed")

    # -- closing and signals ------------------------------------------------------------------

    @property
    def closed(self) -> bool:
        return self._closed

    def close(self) -> None:
        """Write the summary and footer and close the file; calling it again does nothing."""
        if self._closed:
            return
        with self._guard():
            self._closed = True
            try:
                self._mcap.finish()
            finally:
                self._stream.close()
                self._restore_signal_handlers()

    def _install_signal_handlers(self) -> None:
        if threading.current_thread() is not threading.main_thread():
            return
        for signum in _HANDLED_SIGNALS:
            previous = signal.getsignal(signum)
            if previous is signal.SIG_IGN or previous is None:
                continue
            self._previous_handlers[signum] = previous
            signal.signal(signum, self._on_signal)

    def _restore_signal_handlers(self) -> None:
        for signum, previous in self._previous_handlers.items():
            if signal.getsignal(signum) == self._on_signal:
                signal.signal(signum, previous)
        self._previous_handlers.clear()

    def _on_signal(self, signum: int, frame: FrameType | None) -> None:
        self.when_idle(lambda: self._close_for_signal(signum, frame))

    def when_idle(self, action: Callable[[], None]) -> None:
        """Run ``action`` now or, when the writer is inside a record (a signal handler calling this
        interrupted it there), as soon as that record is complete: a handler that stops the run
        (``peisplan execute``'s, or this writer's own) never cuts a record in half."""
        if self._busy:
            self._pending = action
        else:
            action()

    def _close_for_signal(self, signum: int, frame: FrameType | None) -> None:
        previous = self._previous_handlers.get(signum, signal.SIG_DFL)
        self.close()
        if callable(previous):
            previous(signum, frame)
        else:
            raise SystemExit(128 + signum)

    @contextmanager
    def _guard(self) -> Iterator[None]:
        """Defer a signal that arrives while the mcap writer is inside a record."""
        if self._busy:
            yield
            return
        self._busy = True
        try:
            yield
        finally:
            self._busy = False
            pending, self._pending = self._pending, None
            if pending is not None:
                pending()
