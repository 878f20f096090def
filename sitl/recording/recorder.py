"""The recorder: buffers one row per physics step and sends them to the ``.rrd`` file in columns.

``record`` only appends to buffers (about 1 us); the rows go to the file with ``send_columns``
when a wall-clock second has passed or the buffer is full (issue 5: logging must not slow the loop).
"""

from __future__ import annotations

import atexit
import logging
import threading
import time
import uuid
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import rerun as rr

from sitl.recording.blueprint import blueprint, log_static
from sitl.recording.columns import ROW, ns, scalar_series, setpoint_columns
from sitl.recording.files import MIN_FREE_BYTES, RecordingError, check_writable
from sitl.recording.navigation import log_navigation
from sitl.recording.scene import send_scene

logger = logging.getLogger("sitl.recording")  # the package's name, as before the split

APPLICATION_ID = "remus_sitl"
#: Send buffered rows at least this often in wall time (s); real time: once per simulated second.
FLUSH_WALL_S = 1.0
#: Rows buffered before a send regardless of wall time (300 s of simulation at 100 Hz).
CAPACITY_ROWS = 30000
#: 3D scene rate (Hz): pose, fins, trail, surface patch, depth plane.
POSE_RATE_HZ = 10.0
_LEVELS = {"WARNING": "WARN", "FATAL": "CRITICAL"}


class Recorder:
    """Buffers one row per physics step and writes it to a rerun file in columns.

    Thread use: ``record`` from the loop thread; ``event`` and ``close`` from any thread or a
    signal handler. ``close`` is idempotent; a signal arriving in the middle of a send loses at
    most that batch (<= 1 s of wall time); the file is still complete after ``close``.
    """

    __slots__ = (
        "_armed",
        "_changes",
        "_closed",
        "_lock",
        "_mode",
        "_mode_text",
        "_n",
        "_next_flush_ns",
        "_path",
        "_pose_k",
        "_rec",
        "_row_sp",
        "_rows",
        "_sp",
        "_state",
        "_w0",
    )

    def __init__(self, rec: rr.RecordingStream, path: Path) -> None:
        """Use ``Recorder.open``; this wraps an already saved stream."""
        self._rec, self._path = rec, path
        self._state = np.empty((CAPACITY_ROWS, 15))
        self._rows: list[float] = []
        self._n = 0
        self._sp: Any = None  # setpoint of the latest row
        self._row_sp: Any = None  # setpoint in force at row 0 of the buffer
        self._mode: Any = None
        self._armed = True
        #: (row, setpoint in force or None when disarmed, mode, armed) at each change
        self._changes: list[tuple[int, Any, Any, bool]] = []
        self._closed = False
        self._lock = threading.RLock()
        self._w0 = time.time_ns()
        self._next_flush_ns = self._w0 + int(FLUSH_WALL_S * 1e9)
        self._pose_k = -(2**62)  # last 10 Hz pose slot sent
        self._mode_text: tuple[str, bool] | None = None

    @classmethod
    def open(
        cls, path: Path, *, metadata: Mapping[str, str], min_free_bytes: int = MIN_FREE_BYTES
    ) -> Recorder:
        """Start a recording file (checked writable first), with blueprint and metadata.

        Args:
            path: ``.rrd`` file to write (overwritten if it exists).
            metadata: Run facts for the static metadata document (vehicle file, gains,
                version, command line, ...).
            min_free_bytes: Free space required on the file system (B).

        Returns:
            The open recorder; call ``close`` on every exit path.

        Raises:
            RecordingError: the directory is missing, the file cannot be written, or the
                disk has less than ``min_free_bytes`` free.
        """
        path = Path(path)
        check_writable(path, min_free_bytes)
        rec_id = f"{path.stem}-{uuid.uuid4().hex[:8]}"
        try:
            rec = rr.RecordingStream(
                APPLICATION_ID,
                recording_id=rec_id,
                batcher_config=rr.ChunkBatcherConfig(flush_tick=1.0),
            )
            rec.set_log_time_enabled(False)
            rec.save(path)
            rec.send_blueprint(blueprint())
            log_static(rec, metadata)
        except Exception as e:  # rerun raises plain exceptions for sink failures
            raise RecordingError(f"cannot record to {path}: {e}") from None
        self = cls(rec, path)
        atexit.register(self.close)
        logger.info("recording to %s (recording id %s)", path, rec_id)
        return self

    @property
    def path(self) -> Path:
        """The recording file."""
        return self._path

    def record(
        self,
        t: float,
        *,
        state: npt.NDArray[np.float64],
        command: Any,
        setpoint: Any,
        ap_state: Any,
        mode: str,
        armed: bool = True,
    ) -> None:
        """Buffer one physics step (about 1 us; a send happens about once per wall second).

        Args:
            t: Simulated time k*dt (s).
            state: Full 15-entry plant state (SI, NED, rad); copied.
            command: ``ActuatorCommand`` (delta_s, delta_r rad, n rpm) sent to the plant.
            setpoint: ``Setpoint`` in force; channels not active in its modes are NaN.
            ap_state: ``AutopilotState`` (z_d m, theta_d rad, psi_d rad, r_d rad/s used).
            mode: Name of the active vehicle mode (a change is logged as text).
            armed: Whether the vehicle is armed. Disarmed, the autopilot does not run and the
                engine stops, so no channel is in force: the setpoint and desired series are
                NaN (a review segment ends there) and the mode text says "(disarmed)".
        """
        if self._closed:
            return
        n = self._n
        self._state[n] = state
        w = time.time_ns()
        self._rows.extend(
            (
                t,
                w - self._w0,
                command.delta_s,
                command.delta_r,
                command.n,
                ap_state.z_d,
                ap_state.theta_d,
                ap_state.psi_d,
                ap_state.r_d,
            )
        )
        if not armed:
            setpoint = None
        if setpoint is not self._sp or mode is not self._mode or armed != self._armed:
            self._changes.append((n, setpoint, mode, armed))
            self._sp, self._mode, self._armed = setpoint, mode, armed
        self._n = n + 1
        if n + 1 >= CAPACITY_ROWS or w >= self._next_flush_ns:
            self._flush()

    def event(self, t: float, text: str, *, level: str = "INFO") -> None:
        """Log a text event (mode change, command and ACK, STATUSTEXT, failsafe) at sim time t.

        Args:
            t: Simulated time (s).
            text: Human-readable message.
            level: ``TRACE``, ``DEBUG``, ``INFO``, ``WARN``/``WARNING``, ``ERROR``, ``CRITICAL``.
        """
        if self._closed:
            logger.debug("event after close dropped: %s", text)
            return
        level = _LEVELS.get(level.upper(), level.upper())
        self._rec.set_time("sim_time", duration=np.timedelta64(round(t * 1e9), "ns"))
        self._rec.set_time("wall_time", timestamp=np.datetime64(time.time_ns(), "ns"))
        self._rec.log("/events", rr.TextLog(text, level=level))

    # issue 15 (ocean) hook: the navigation beside the truth, ``sitl.recording.navigation``.
    def navigation(
        self, t: float, *, truth: tuple[float, float], estimate: tuple[float, float],
        pos_sd_m: float,
    ) -> None:  # fmt: skip
        """Record the navigation estimate beside the truth at simulated time t (s, m)."""
        if not self._closed:
            log_navigation(self._rec, t, truth=truth, estimate=estimate, pos_sd_m=pos_sd_m)

    def close(self) -> None:
        """Send the buffered rows, write the footer and close the file; safe to call again."""
        with self._lock:
            if self._closed:
                return
            try:
                self._flush()
            except Exception:
                logger.exception("recording: final send failed; closing %s anyway", self._path)
            self._closed = True
            self._rec.disconnect()
        atexit.unregister(self.close)
        logger.info("recording closed: %s", self._path)

    def _flush(self) -> None:
        """Send the buffered rows as columns and empty the buffer."""
        with self._lock:
            n = self._n
            self._next_flush_ns = time.time_ns() + int(FLUSH_WALL_S * 1e9)
            if self._closed or n == 0:
                return
            rows = np.array(self._rows[: n * ROW]).reshape(n, ROW)
            state = self._state[:n].copy()
            changes, row_sp = self._changes, self._row_sp
            self._n, self._rows, self._changes, self._row_sp = 0, [], [], self._sp
            wall = (rows[:, 1].astype(np.int64) + self._w0).astype("datetime64[ns]")
            times = [
                rr.TimeColumn("sim_time", duration=ns(rows[:, 0])),
                rr.TimeColumn("wall_time", timestamp=wall),
            ]
            sp = setpoint_columns(row_sp, changes, n)
            for path, values in scalar_series(state, rows, sp).items():
                self._rec.send_columns(
                    path, indexes=times, columns=rr.Scalars.columns(scalars=values)
                )
            self._send_modes(rows, changes)
            k = np.floor(rows[:, 0] * POSE_RATE_HZ + 1e-6).astype(np.int64)
            sel = k != np.concatenate(([self._pose_k], k[:-1]))
            self._pose_k = int(k[-1])
            if sel.any():
                send_scene(
                    self._rec, state[sel], t=rows[sel, 0], wall=wall[sel], depth_sp=sp[sel, 0]
                )

    def _send_modes(self, rows: npt.NDArray[np.float64], changes: list[Any]) -> None:
        """Log each change of the mode name or arming as text on ``/status/mode``."""
        t_s, texts = [], []
        for row, _sp, mode, armed in changes:
            if (mode, armed) != self._mode_text:
                self._mode_text = (mode, armed)
                t_s.append(rows[row, 0])
                texts.append(f"mode {mode}" if armed else f"mode {mode} (disarmed)")
        if texts:
            self._rec.send_columns(
                "/status/mode",
                indexes=[rr.TimeColumn("sim_time", duration=ns(np.array(t_s)))],
                columns=rr.TextLog.columns(text=texts, level=["INFO"] * len(texts)),
            )
