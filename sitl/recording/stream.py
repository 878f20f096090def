"""The rerun side of a recording: the file's stream, the live view, and what is sent to them.

``Recorder`` (``recorder``, which imports no rerun) buffers the steps and opens this side on a
thread after the first steps, so that importing rerun (~0.3 s) is off the path to the first
HEARTBEAT; everything it hands over is sent as it would have been at once.
"""

from __future__ import annotations

import gc
import logging
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr

from sitl.recording import world
from sitl.recording.batch import Buffered, Cursor, Outbox, Plan, planned, send_rows
from sitl.recording.blueprint import blueprint, log_static
from sitl.recording.columns import ns
from sitl.recording.files import RecordingError
from sitl.recording.live import LiveStream
from sitl.recording.navigation import NavigationRows
from sitl.recording.options import APPLICATION_ID, RecorderConfig
from sitl.recording.outlet import Both, FileSink, LiveSink

logger = logging.getLogger("sitl.recording")

_LEVELS = {"WARNING": "WARN", "FATAL": "CRITICAL"}


class Stream:
    """The open file stream (and live view) with each sink's progress through the buffer."""

    __slots__ = ("both", "file", "file_cur", "live", "live_cur", "nav", "outbox")

    def __init__(self, file: FileSink, live: LiveSink | None) -> None:
        self.file, self.live = file, live
        self.both = Both(file, live)
        self.file_cur, self.live_cur = Cursor(), Cursor()
        self.outbox: Outbox | None = None  # the flush being sent
        self.nav = NavigationRows()  # the navigation's rows until the file's next chunk

    @property
    def is_live(self) -> bool:
        """A live view is on and still accepting."""
        return self.live is not None and self.live.live.is_live

    def send_buffer(
        self, *, to_file: bool, pose_hz: float, emptied: Callable[[], None], **buffer: Any
    ) -> None:
        """Send the buffer's new rows to the live view (if on) and, if ``to_file``, the file.

        Prepared on cursor copies, sent, then committed (``batch.Plan``); ``emptied`` is
        called when the file has had the whole buffer (the recorder starts a new one).

        Args:
            to_file: Also to the file (else the live view only).
            pose_hz: 3D scene rate (Hz).
            emptied: Called once the file has the whole buffer.
            **buffer: ``batch.Buffered`` fields (rows, state, changes, sp, w0_ns).
        """
        buf = Buffered(**buffer)
        items: list[Any] = []
        live_cur = file_cur = None
        if self.is_live and self.live is not None:
            live_cur = planned(self.live_cur)
            send_rows(Plan(self.live, items), live_cur, buf, pose_hz=pose_hz)
        if to_file:
            file_cur = planned(self.file_cur)
            send_rows(Plan(self.file, items), file_cur, buf, pose_hz=pose_hz)
            self.nav.send(Plan(self.file, items))

        def commit() -> None:  # idempotent: a close may run it again (see batch.Plan)
            if live_cur is not None and self.live is not None:
                self.live_cur = live_cur
                self.live.commit()
            if file_cur is not None:
                self.file_cur = file_cur
                self.file_cur.mark = self.live_cur.mark = 0
                emptied()

        self.outbox = Outbox(items, commit)
        self.outbox.drain()
        self.outbox = None

    def finish_interrupted(self) -> None:
        """Finish a flush a signal handler's close interrupted (nothing when there is none)."""
        if self.outbox is not None:
            self.outbox.drain()
            self.outbox = None

    def event(self, t: float, text: str, *, level: str, wall_ns: int) -> None:
        """One text event at sim time t (s) and wall time ``wall_ns``."""
        level = _LEVELS.get(level.upper(), level.upper())
        times = [
            rr.TimeColumn("sim_time", duration=ns(np.array([t]))),
            rr.TimeColumn("wall_time", timestamp=np.array([wall_ns], "datetime64[ns]")),
        ]
        self.both.send_row("/events", times, rr.TextLog(text, level=level))

    def mission(self, t: float, points_ned: Any, labels: Sequence[str]) -> None:
        """The planned mission (``world.send_mission``)."""
        world.send_mission(self.both, t, points_ned, labels)

    def fence(self, t: float, strips: Sequence[Any], inclusion: Sequence[bool]) -> None:
        """The uploaded geofence (``world.send_fence``)."""
        world.send_fence(self.both, t, strips, inclusion)

    def environment(self, t: float | None, *, seafloor: Any, current: Any) -> None:
        """The seafloor and/or the current (``world``)."""
        if seafloor is not None:
            world.send_seafloor(self.both, t, seafloor)
        if current is not None:
            world.send_current(self.both, t, current)

    def navigation(
        self, t: float, *, truth: tuple[float, float], estimate: tuple[float, float],
        pos_sd_m: float,
    ) -> None:  # fmt: skip
        """The navigation beside the truth (the file only, sent with its next chunk)."""
        self.nav.add(t, truth=truth, estimate=estimate, pos_sd_m=pos_sd_m)

    def close(self) -> None:
        """Write every chunk and the footer (the file is complete), then end the live view."""
        try:
            self.nav.send(self.file)  # what came after the last chunk
            self.file.rec.flush()  # every chunk written before the footer
            self.file.rec.disconnect()
        finally:
            if self.live is not None:
                self.live.live.close()


def open_stream(
    path: Path, *, rec_id: str, metadata: Mapping[str, str], config: RecorderConfig
) -> Stream:
    """Open the file (and the live view) and send the blueprint and the static content.

    Raises:
        RecordingError: rerun could not open the file.
    """

    def setup(rec: Any) -> None:
        rec.send_blueprint(blueprint())
        log_static(rec, metadata, length_m=config.hull_length_m,
                   diameter_m=config.hull_diameter_m)  # fmt: skip

    t0 = time.monotonic()
    try:
        rec = rr.RecordingStream(
            APPLICATION_ID,
            recording_id=rec_id,
            batcher_config=rr.ChunkBatcherConfig(flush_tick=1.0),
        )
        rec.set_log_time_enabled(False)
        rec.save(path)
        setup(rec)
    except Exception as e:  # rerun raises plain exceptions for sink failures
        raise RecordingError(f"cannot record to {path}: {e}") from None
    live = None
    if config.live is not None:
        live = LiveSink(LiveStream(config.live, ids=(APPLICATION_ID, rec_id), setup=setup))
    if config.freeze_gc:
        gc.freeze()  # rerun's objects join those the loop froze before its first HEARTBEAT
    logger.debug("recording stream open in %.2f s", time.monotonic() - t0)
    return Stream(FileSink(rec), live)
