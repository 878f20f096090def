"""Where column batches go: the recording file's stream and, with a live view, the viewer's.

The file and the viewer want different batches: the file large chunks (few chunks keep the
file small and cheap to write, whatever the speed-up), the viewer small ones every wall second
(latency). The recorder therefore sends the same rows to each sink on its own cadence; a sink
is anything with ``send`` (one column batch) and ``send_row`` (one archetype instance).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any, Protocol

import rerun as rr
from rerun.chunk import Chunk

from sitl.recording.live import LiveStream


class Sink(Protocol):
    """Takes column batches (``send_columns`` arguments) and single rows."""

    def send(self, entity: str, indexes: Iterable[Any], columns: Iterable[Any]) -> None:
        """Send one column batch: entity path, ``rr.TimeColumn`` list, component columns."""

    def send_row(self, entity: str, indexes: Iterable[Any], archetype: Any) -> None:
        """Send one archetype instance as one row (static when ``indexes`` is empty)."""


def row_columns(archetype: Any) -> list[rr.ComponentColumn]:
    """An archetype instance (``rr.Points3D(...)``) as one-row columns for ``send``."""
    return [
        rr.ComponentColumn(b.component_descriptor(), b, lengths=[len(b.as_arrow_array())])
        for b in archetype.as_component_batches()
    ]


class FileSink:
    """The recording file's stream."""

    __slots__ = ("rec",)

    def __init__(self, rec: rr.RecordingStream) -> None:
        self.rec = rec

    def send(self, entity: str, indexes: Iterable[Any], columns: Iterable[Any]) -> None:
        """Send one column batch to the file."""
        self.rec.send_columns(entity, indexes=indexes, columns=columns)

    def send_row(self, entity: str, indexes: Iterable[Any], archetype: Any) -> None:
        """Send one row to the file."""
        self.send(entity, indexes, row_columns(archetype))


class LiveSink:
    """Collects chunks for the live stream; ``commit`` hands them over as one queue entry."""

    __slots__ = ("_pending", "live")

    def __init__(self, live: LiveStream) -> None:
        self.live = live
        self._pending: list[Any] = []

    def send(self, entity: str, indexes: Iterable[Any], columns: Iterable[Any]) -> None:
        """Convert one column batch to a chunk for the next commit."""
        if self.live.is_live:
            self._pending.append(Chunk.from_columns(entity, indexes, columns))

    def send_row(self, entity: str, indexes: Iterable[Any], archetype: Any) -> None:
        """Convert one row to a chunk for the next commit."""
        self.send(entity, indexes, row_columns(archetype))

    def commit(self) -> None:
        """Queue what was sent since the last commit for the viewer (never blocks)."""
        if self._pending:
            self.live.put(self._pending)
        self._pending = []


class Both:
    """Single rows (events, mission, environment) to the file now and to the viewer's batch."""

    __slots__ = ("file", "live")

    def __init__(self, file: FileSink, live: LiveSink | None) -> None:
        self.file, self.live = file, live

    def send(self, entity: str, indexes: Iterable[Any], columns: Iterable[Any]) -> None:
        """Send one column batch to both sinks."""
        idx, cols = list(indexes), list(columns)
        self.file.send(entity, idx, cols)
        if self.live is not None:
            self.live.send(entity, idx, cols)

    def send_row(self, entity: str, indexes: Iterable[Any], archetype: Any) -> None:
        """Send one row to both sinks (converted once)."""
        self.send(entity, indexes, row_columns(archetype))
