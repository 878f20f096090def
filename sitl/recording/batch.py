"""Buffered rows to column batches for one sink (the file or the live viewer).

Each sink has a ``Cursor``: how far into the row buffer it has sent, and what it sent last
(scene slot, follow cell, mode text), so that the file and the viewer, sent on different
cadences, get the same rows and the same scene selection.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import numpy.typing as npt
import rerun as rr

from sitl.recording.columns import ns, scalar_series
from sitl.recording.outlet import Sink, row_columns
from sitl.recording.scene import SceneMemo, send_scene

Vec = npt.NDArray[np.float64]


@dataclass(slots=True)
class Cursor:
    """One sink's progress through the row buffer.

    Attributes:
        mark: Buffer rows before this index were sent.
        pose_k: Scene slot of the last scene row sent (``floor(t * pose_hz)``).
        scene: Slowly changing scene entities as last sent.
        mode_text: (mode, armed) of the last mode text sent.
    """

    mark: int = 0
    pose_k: int = -(2**62)
    scene: SceneMemo = field(default_factory=SceneMemo)
    mode_text: tuple[str, bool] | None = None


@dataclass(frozen=True, slots=True, kw_only=True)
class Buffered:
    """The row buffer as arrays.

    Attributes:
        rows: n x ``columns.ROW`` scalars (t s, wall offset ns, commands, references).
        state: n x 15 plant states (SI, NED, rad).
        sp: n x 10 setpoint table (``columns.setpoint_columns``).
        changes: (row, setpoint, mode, armed) at each buffered change.
        w0_ns: Wall clock (ns) the wall offsets count from.
    """

    rows: Vec
    state: Vec
    sp: Vec
    changes: list[tuple[int, Any, Any, bool]]
    w0_ns: int


def send_rows(sink: Sink, cur: Cursor, buf: Buffered, *, pose_hz: float) -> None:
    """Send the rows the sink has not had yet: plot series, mode texts, 3D scene rows.

    Args:
        sink: Where to send.
        cur: The sink's cursor; advanced to the end of the buffer.
        buf: The buffered rows.
        pose_hz: 3D scene rate (Hz): the first row of each 1/pose_hz slot is a scene row.
    """
    lo, hi = cur.mark, len(buf.rows)
    if hi <= lo:
        return
    rows, state, sp = buf.rows[lo:hi], buf.state[lo:hi], buf.sp[lo:hi]
    wall = (rows[:, 1].astype(np.int64) + buf.w0_ns).astype("datetime64[ns]")
    times = [
        rr.TimeColumn("sim_time", duration=ns(rows[:, 0])),
        rr.TimeColumn("wall_time", timestamp=wall),
    ]
    for path, values in scalar_series(state, rows, sp).items():
        sink.send(path, times, rr.Scalars.columns(scalars=values))
    _send_modes(sink, cur, buf, lo=lo, hi=hi)
    k = np.floor(rows[:, 0] * pose_hz + 1e-6).astype(np.int64)
    sel = k != np.concatenate(([cur.pose_k], k[:-1]))
    cur.pose_k = int(k[-1])
    if sel.any():
        send_scene(sink, state[sel], t=rows[sel, 0], depth_sp=sp[sel, 0], memo=cur.scene)
    cur.mark = hi


def _send_modes(sink: Sink, cur: Cursor, buf: Buffered, *, lo: int, hi: int) -> None:
    """Log each change of the mode name or arming in rows lo..hi as text on ``/status/mode``."""
    t_s, texts = [], []
    for row, _sp, mode, armed in buf.changes:
        if lo <= row < hi and (mode, armed) != cur.mode_text:
            cur.mode_text = (mode, armed)
            t_s.append(buf.rows[row, 0])
            texts.append(f"mode {mode}" if armed else f"mode {mode} (disarmed)")
    if texts:
        sink.send(
            "/status/mode",
            [rr.TimeColumn("sim_time", duration=ns(np.array(t_s)))],
            rr.TextLog.columns(text=texts, level=["INFO"] * len(texts)),
        )


class Plan:
    """A sink that only collects: the sends of one flush, prepared before any is made.

    A flush is prepared on copies of the cursors (``planned``), then sent item by item
    (``Outbox``), then committed. A close run by a signal handler in the middle of a flush
    (``signal.signal(SIGTERM, lambda *_: rec.close())``) then finds the flush either not
    started (nothing changed), or half sent (it sends the rest), or sent (it commits): every
    step already recorded reaches the file, at worst one column batch twice.
    """

    __slots__ = ("items", "sink")

    def __init__(self, sink: Sink, items: list[tuple[Sink, str, list[Any], list[Any]]]) -> None:
        self.sink, self.items = sink, items

    def send(self, entity: str, indexes: Iterable[Any], columns: Iterable[Any]) -> None:
        """Keep one column batch for ``sink``."""
        self.items.append((self.sink, entity, list(indexes), list(columns)))

    def send_row(self, entity: str, indexes: Iterable[Any], archetype: Any) -> None:
        """Keep one row for ``sink``."""
        self.send(entity, indexes, row_columns(archetype))


def planned(cur: Cursor) -> Cursor:
    """A copy of a cursor for preparing a flush (the original moves only at the commit)."""
    return replace(cur, scene=replace(cur.scene))


@dataclass(slots=True)
class Outbox:
    """One prepared flush: its sends in order, how many went out, and its commit.

    Attributes:
        items: (sink, entity, indexes, columns) per column batch.
        commit: Moves the cursors and empties the buffer; idempotent.
        sent: Items sent so far.
        done: The commit ran.
    """

    items: list[tuple[Sink, str, list[Any], list[Any]]]
    commit: Callable[[], None]
    sent: int = 0
    done: bool = False

    def drain(self) -> None:
        """Send what is left, then commit (safe to re-enter from a signal handler)."""
        while self.sent < len(self.items):
            sink, entity, indexes, columns = self.items[self.sent]
            sink.send(entity, indexes, columns)
            self.sent += 1
        if not self.done:
            self.commit()
            self.done = True
