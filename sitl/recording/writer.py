"""The recorder's back end: the buffered rows, when they are sent, and the rerun side.

``Writer`` takes the blocks of rows the recorder hands it (``add_block``, from
``rows.StepRows.take``) and the other sends (events, mission, environment, navigation), and
writes them to the ``.rrd`` file in chunks of ``FILE_CHUNK_SIM_S`` of simulation (or after
``FILE_WALL_S`` of wall time) and to a live viewer every ``LIVE_WALL_S``. It runs in the
SITL's own process (``Recorder``'s inline back end) or in a recording process of its own
(``sitl.recording.process``); either way the file holds the same data.

This module imports no rerun: the rerun side (``stream``) opens on a thread started by the
second row (``ready``), or at once where start-up does not matter (``open_now``); what is sent
before it is ready waits in the buffer or a queue and is sent as it would have been.

Not thread-safe: the recorder calls it under its lock.
"""

from __future__ import annotations

import contextlib
import logging
import threading
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from sitl.recording.buffer import RowBuffer
from sitl.recording.decimate import stride
from sitl.recording.options import RecorderConfig

logger = logging.getLogger("sitl.recording")

#: Simulated seconds per file chunk (10 000 rows at 100 Hz, 1000 at 10 Hz).
FILE_CHUNK_SIM_S = 100.0
#: Wall seconds between file chunks at most: what a hard kill (SIGKILL) of an inline
#: recording can lose; a normal end, --duration, Ctrl-C and SIGTERM lose nothing.
FILE_WALL_S = 60.0
#: Wall seconds between batches to a live viewer (its latency).
LIVE_WALL_S = 1.0
#: 3D scene rate (Hz) at the full recording rate: pose, fins, trail, camera frame.
POSE_RATE_HZ = 10.0
#: Decimated, the scene keeps this fraction of the series rate (10 Hz series: 5 Hz scene),
#: so that the file shrinks by about the decimation ratio.
SCENE_FRACTION = 0.5
#: While the rerun side opens, the buffer is looked at this often (wall s).
OPEN_POLL_S = 0.05
#: The name of each send ``Writer.send`` accepts (a ``stream.Stream`` method).
SENDS = frozenset({"event", "mission", "fence", "environment", "navigation"})


class Writer:
    """Buffers the rows handed to it and sends them, and the other sends, to rerun.

    Attributes:
        closed: Nothing more is sent (closed, or the rerun side could not open).
        due_ns: The wall clock (ns) at which the next send is due: the recorder hands its
            block over by then.
    """

    __slots__ = ("_buf", "_config", "_file_due_ns", "_full_n", "_meta", "_on_fail", "_opener",
                 "_path", "_pose_hz", "_queued", "_rec_id", "_stream", "_w0", "closed",
                 "due_ns")  # fmt: skip

    def __init__(
        self, path: Path, *, config: RecorderConfig, rec_id: str, metadata: Mapping[str, str],
        w0_ns: int,
    ) -> None:  # fmt: skip
        """A writer for ``path`` (checked writable), wall clocks recorded from ``w0_ns``."""
        self._path, self._config, self._rec_id, self._meta = path, config, rec_id, metadata
        self._stream: Any = None  # ``stream.Stream`` once open
        self._opener: threading.Thread | None = None
        self._on_fail: Callable[[], None] | None = None  # ``open_soon``
        #: Sends asked for before the stream was open, in order: (name, args, kwargs).
        self._queued: list[tuple[str, tuple[Any, ...], dict[str, Any]]] = []
        every = stride(config.record_hz, config.dt)
        hz = 1.0 / (every * config.dt)
        self._full_n = round(FILE_CHUNK_SIM_S * hz)  # rows that make a file chunk
        self._pose_hz = POSE_RATE_HZ if every == 1 else min(POSE_RATE_HZ, hz * SCENE_FRACTION)
        self._buf = RowBuffer()
        self._w0 = w0_ns
        self._file_due_ns = w0_ns + int(FILE_WALL_S * 1e9)
        self.due_ns = 0  # the first rows look at once: the second one opens rerun
        self.closed = False

    def open_now(self) -> None:
        """Open the rerun side now (a live view starts with the SITL); raises ``RecordingError``."""
        self._stream = self._new_stream()

    def open_soon(self, on_fail: Callable[[], None] | None = None) -> None:
        """Start opening the rerun side on a thread (a recording process, as it starts).

        ``on_fail`` is called on that thread, after the one logged line, if it cannot open.
        """
        self._on_fail = on_fail
        self._start_opener()

    def handing_over(self) -> contextlib.AbstractContextManager[None]:
        """Where the recorder takes a block and hands it over: nothing held.

        The hand-over may send a file chunk to rerun, which a closing signal may interrupt:
        its close finishes that send first (``batch.Outbox``).
        """
        return contextlib.nullcontext()

    def add_block(
        self, n: int, t: list[float], wall: list[int], values: Any, cmds: list[Any],
        changes: list[Any],
    ) -> None:  # fmt: skip
        """A block of ``n`` rows (``StepRows.take``) into the buffer; sends what is due.

        A block that completes a file chunk is split there, so the chunks are the same
        whatever the block sizes (the recording process's case). The SITL's own process cuts
        its blocks at ``room`` instead: a close in a signal handler that interrupts the
        chunk's send would leave the rest of a split block out of the file. A buffer already
        full (its send interrupted so) takes the whole block.
        """
        if self.closed or n == 0:
            return
        room = self._full_n - self._buf.n
        if 0 < room < n:
            head = ([c for c in cmds if c[0] < room], [c for c in changes if c[0] < room])
            tail = ([(i - room, c) for i, c in cmds if i >= room],
                    [(i - room, *rest) for i, *rest in changes if i >= room])  # fmt: skip
            self.add_block(room, t[:room], wall[:room], values[:room], *head)
            self.add_block(n - room, t[room:], wall[room:], values[room:], *tail)
            return
        self._buf.add_block(n, t, wall, values, cmds, changes)
        total = self._buf.n
        if total >= self._full_n or wall[-1] >= self.due_ns:
            self._flush(to_file=total >= self._full_n or wall[-1] >= self._file_due_ns)

    @property
    def room(self) -> int:
        """Rows until the buffer makes a file chunk (at least 1)."""
        return max(1, self._full_n - self._buf.n)

    def send(self, name: str, *args: Any, **kwargs: Any) -> None:
        """``stream.Stream.<name>(*args, **kwargs)`` now, or once the stream is open (in order)."""
        if self.closed:
            return
        st = self._ready(wait=False)  # the queued sends first, so the order is kept
        if st is None:
            self._queued.append((name, args, kwargs))
        else:
            getattr(st, name)(*args, **kwargs)

    def close(self) -> None:
        """Send the buffered rows, write the footer and close the file; safe to call again.

        Safe from a signal handler that interrupts a flush: the interrupted flush is finished
        first (``batch.Outbox``), then the rest is sent. Opens the stream first if the run
        ended before it was (a run of a few steps).
        """
        if self.closed:
            return
        st = self._ready(wait=True)
        try:
            if st is not None:
                st.finish_interrupted()  # a flush this close interrupted: finish it first
            self._flush(to_file=True, closing=True)
        except Exception:
            logger.exception("recording: final send failed; closing %s anyway", self._path)
        self.closed = True
        if st is not None:
            st.close()

    # ----------------------------------------------------------------- rerun side
    def _open_stream(self) -> None:
        """Open the rerun side (on the opener thread), or log once why it could not."""
        try:
            self._stream = self._new_stream()
        except Exception as e:
            logger.error("recording off: %s", e)  # one line: the run goes on
            self.closed = True
            if self._on_fail is not None:
                self._on_fail()

    def _new_stream(self) -> Any:
        """The open rerun side (``stream.Stream``); raises ``RecordingError``."""
        from sitl.recording import stream  # rerun: off the path to the first HEARTBEAT

        return stream.open_stream(self._path, rec_id=self._rec_id, metadata=self._meta,
                                  config=self._config)  # fmt: skip

    def _start_opener(self) -> None:
        if self._opener is None and self._stream is None and not self.closed:
            self._opener = threading.Thread(target=self._open_stream, name="rerun-open",
                                            daemon=True)  # fmt: skip
            self._opener.start()

    def _ready(self, *, wait: bool) -> Any:
        """The open stream with the queued sends made, or None (not yet, or it failed).

        The opener thread starts here (on the second row); ``wait`` joins it.
        """
        if self._stream is None and self._opener is None and (wait or self._buf.n > 1):
            self._start_opener()
        if self._stream is None and self._opener is not None and wait:
            self._opener.join()
        st = self._stream
        if st is not None and self._queued:
            queued, self._queued = self._queued, []
            for name, args, kwargs in queued:
                getattr(st, name)(*args, **kwargs)
        return st

    def _flush(self, *, to_file: bool, closing: bool = False) -> None:
        """Send the buffered rows to the live viewer and, if ``to_file``, to the file."""
        n = self._buf.n
        st = self._ready(wait=n >= self._full_n or closing)
        now = time.time_ns()
        if st is None:  # not open yet: look again soon, keep buffering
            self.due_ns = now + int(OPEN_POLL_S * 1e9)
            return
        live = st.is_live
        # A live view that was turned off no longer wakes the recorder every second.
        live_due = now + int(LIVE_WALL_S * 1e9) if live else 2**62
        if to_file:
            self._file_due_ns = now + int(FILE_WALL_S * 1e9)
        self.due_ns = min(self._file_due_ns, live_due)
        if self.closed or n == 0 or not (live or to_file):
            return
        buf = self._buf
        st.send_buffer(**buf.columns(self._w0), to_file=to_file, pose_hz=self._pose_hz,
                       emptied=self._emptied(buf.sp, buf.cmd))  # fmt: skip

    def _emptied(self, sp_end: Any, cmd_end: Any) -> Any:
        """What starts an empty buffer once the file has had this one (idempotent)."""

        def empty() -> None:
            self._buf.restart(sp=sp_end, cmd=cmd_end)

        return empty
