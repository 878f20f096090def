"""The recorder: buffers the kept physics steps and sends them to the ``.rrd`` file in columns.

``record`` only appends to buffers (about 1 us; issue 5: logging must not slow the loop). The
file gets the rows in chunks of ``FILE_CHUNK_SIM_S`` of simulation, or after ``FILE_WALL_S`` of
wall time if that comes first: every chunk costs about 2.4 kB per entity in the file (its Arrow
schema), so few large chunks keep the file small and its size per simulated hour nearly
independent of the speed-up. A live viewer gets the rows every ``LIVE_WALL_S``. At
``record_hz`` below the physics rate only the grid steps and the jumps are buffered
(``decimate``), so a decimated step costs less than a full-rate one.
"""

from __future__ import annotations

import atexit
import logging
import threading
import time
import uuid
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt
import rerun as rr

from autopilot.state import N_STATE
from sitl.recording import world
from sitl.recording.batch import Buffered, Cursor, Outbox, Plan, planned, send_rows
from sitl.recording.blueprint import blueprint, log_static
from sitl.recording.columns import ROW, ns, setpoint_columns
from sitl.recording.decimate import is_step, stride
from sitl.recording.files import MIN_FREE_BYTES, RecordingError, check_writable
from sitl.recording.live import LiveStream
from sitl.recording.options import RecorderConfig
from sitl.recording.outlet import Both, FileSink, LiveSink

logger = logging.getLogger("sitl.recording")  # the package's name, as before the split

APPLICATION_ID = "remus_sitl"
#: Simulated seconds per file chunk (10 000 rows at 100 Hz, 1000 at 10 Hz).
FILE_CHUNK_SIM_S = 100.0
#: Wall seconds between file chunks at most: what a hard kill (SIGKILL) can lose; a normal
#: end, --duration, Ctrl-C and SIGTERM lose nothing.
FILE_WALL_S = 60.0
#: Wall seconds between batches to a live viewer (its latency).
LIVE_WALL_S = 1.0
FLUSH_WALL_S = LIVE_WALL_S  # the shortest send interval (the name the benchmarks print)
#: 3D scene rate (Hz) at the full recording rate: pose, fins, trail, camera frame.
POSE_RATE_HZ = 10.0
#: Decimated, the scene keeps this fraction of the series rate (10 Hz series: 5 Hz scene),
#: so that the file shrinks by about the decimation ratio.
SCENE_FRACTION = 0.5
_LEVELS = {"WARNING": "WARN", "FATAL": "CRITICAL"}


class Recorder:
    """Buffers the kept physics steps and writes them to a rerun file (and a live viewer).

    Thread use: ``record`` from the loop thread; ``event``, ``mission``, ``environment`` and
    ``close`` from any thread or a signal handler. ``close`` is idempotent; called by a signal
    handler in the middle of a send it finishes that send first (``batch.Plan``), so the file
    holds every step recorded before the signal (at worst one column batch twice).
    """

    __slots__ = (
        "_armed",
        "_both",
        "_capacity",
        "_changes",
        "_closed",
        "_file",
        "_file_cur",
        "_file_due_ns",
        "_hz",
        "_live",
        "_live_cur",
        "_live_due_ns",
        "_lock",
        "_mode",
        "_n",
        "_next_flush_ns",
        "_outbox",
        "_path",
        "_pose_hz",
        "_prev",
        "_row_sp",
        "_rows",
        "_slot",
        "_sp",
        "_state",
        "_step",
        "_stride",
        "_w0",
    )

    def __init__(
        self, file: FileSink, path: Path, *, config: RecorderConfig, live: LiveSink | None
    ) -> None:
        """Use ``Recorder.open``; this wraps already saved streams."""
        self._file, self._live, self._path = file, live, path
        self._both = Both(file, live)
        self._file_cur, self._live_cur = Cursor(), Cursor()
        self._stride = stride(config.record_hz, config.dt)
        self._hz = 1.0 / (self._stride * config.dt)
        # + 2: the pair of rows kept at a jump may overrun a full grid chunk
        self._capacity = round(FILE_CHUNK_SIM_S * self._hz) + 2
        self._pose_hz = (
            POSE_RATE_HZ if self._stride == 1 else min(POSE_RATE_HZ, self._hz * SCENE_FRACTION)
        )
        self._state = np.empty((self._capacity, N_STATE))
        self._rows: list[float] = []
        self._n = 0
        self._sp: Any = None  # setpoint of the latest buffered row
        self._row_sp: Any = None  # setpoint in force at row 0 of the buffer
        self._mode: Any = None
        self._armed = True
        #: (row, setpoint in force or None when disarmed, mode, armed) at each change
        self._changes: list[tuple[int, Any, Any, bool]] = []
        self._step: tuple[Any, Any, bool] = (None, None, True)  # setpoint, mode, armed last step
        self._prev: tuple[Any, ...] | None = None  # the last step, if it was not buffered
        self._slot = -1
        self._closed = False
        self._outbox: Outbox | None = None  # the flush being sent
        self._lock = threading.RLock()
        self._w0 = time.time_ns()
        self._file_due_ns = self._w0 + int(FILE_WALL_S * 1e9)
        self._live_due_ns = self._w0 + int(LIVE_WALL_S * 1e9) if live is not None else 2**62
        self._next_flush_ns = min(self._file_due_ns, self._live_due_ns)

    @classmethod
    def open(
        cls,
        path: Path,
        *,
        metadata: Mapping[str, str],
        min_free_bytes: int = MIN_FREE_BYTES,
        config: RecorderConfig | None = None,
    ) -> Recorder:
        """Start a recording file (checked writable first), with blueprint and metadata.

        Args:
            path: ``.rrd`` file to write (overwritten if it exists).
            metadata: Run facts for the static metadata document (vehicle file, gains,
                version, command line, ...).
            min_free_bytes: Free space required on the file system (B).
            config: Rate, live view and hull size (default: every step, file only, REMUS).

        Returns:
            The open recorder; call ``close`` on every exit path.

        Raises:
            RecordingError: the directory is missing, the file cannot be written, the disk
                has less than ``min_free_bytes`` free, or the rate does not divide the
                physics rate.
        """
        config = config or RecorderConfig()
        try:
            stride(config.record_hz, config.dt)
        except ValueError as e:
            raise RecordingError(str(e)) from None
        path = Path(path)
        check_writable(path, min_free_bytes)
        rec_id = f"{path.stem}-{uuid.uuid4().hex[:8]}"
        meta = {**metadata, "recording rate": _rate_text(config)}

        def setup(rec: Any) -> None:
            rec.send_blueprint(blueprint())
            log_static(rec, meta, length_m=config.hull_length_m, diameter_m=config.hull_diameter_m)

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
        self = cls(FileSink(rec), path, config=config, live=live)
        atexit.register(self.close)
        logger.info("recording to %s (recording id %s, %s)", path, rec_id, meta["recording rate"])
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
        """Record one physics step (about 1 us; a send happens about once per wall second).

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
        if not armed:
            setpoint = None
        if self._stride == 1:
            self._append(t, state, command, setpoint, ap_state, mode, armed)
            return
        sp0, mode0, armed0 = self._step
        jumped = (
            mode != mode0 or armed != armed0 or (setpoint is not sp0 and is_step(sp0, setpoint))
        )
        self._step = (setpoint, mode, armed)
        slot = int(t * self._hz + 1e-6)
        if jumped and self._prev is not None:
            self._append(*self._prev)  # the step before the jump: a vertical edge in the plots
        if jumped or slot != self._slot:
            self._slot, self._prev = slot, None
            self._append(t, state, command, setpoint, ap_state, mode, armed)
        else:  # kept aside, with its own wall time, in case the next step jumps
            refs = _Refs(ap_state.z_d, ap_state.theta_d, ap_state.psi_d, ap_state.r_d)  # a copy:
            # the controller state is a live view of the engine's packed vector
            self._prev = (t, state.copy(), command, setpoint, refs, mode, armed, time.time_ns())

    def _append(self, *row: Any) -> None:
        """Buffer one step: (t, state, command, setpoint, ap_state, mode, armed[, wall ns])."""
        t, state, command, setpoint, ap_state, mode, armed = row[:7]
        n = self._n
        self._state[n] = state
        w = row[7] if len(row) > 7 else time.time_ns()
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
        if setpoint is not self._sp or mode is not self._mode or armed != self._armed:
            self._changes.append((n, setpoint, mode, armed))
            self._sp, self._mode, self._armed = setpoint, mode, armed
        self._n = n + 1
        full = n + 1 >= self._capacity - 2
        if full or w >= self._next_flush_ns:
            self._flush(to_file=full or w >= self._file_due_ns)

    def event(self, t: float, text: str, *, level: str = "INFO") -> None:
        """Log a text event (mode change, command and ACK, STATUSTEXT, failsafe) at sim time t.

        Args:
            t: Simulated time (s), logged exactly whatever the recording rate.
            text: Human-readable message.
            level: ``TRACE``, ``DEBUG``, ``INFO``, ``WARN``/``WARNING``, ``ERROR``, ``CRITICAL``.
        """
        if self._closed:
            logger.debug("event after close dropped: %s", text)
            return
        level = _LEVELS.get(level.upper(), level.upper())
        times = [
            rr.TimeColumn("sim_time", duration=ns(np.array([t]))),
            rr.TimeColumn("wall_time", timestamp=np.array([time.time_ns()], "datetime64[ns]")),
        ]
        with self._lock:
            self._both.send_row("/events", times, rr.TextLog(text, level=level))

    def mission(self, t: float, points_ned: npt.ArrayLike, labels: Sequence[str] = ()) -> None:
        """Draw the planned mission from sim time t on (call when an upload completes).

        Args:
            t: Simulated time (s).
            points_ned: n x 3 NED points (north, east, depth; m), in flying order.
            labels: n labels (default "1", "2", ...).
        """
        pts = np.asarray(points_ned, dtype=np.float64).reshape(-1, 3)
        names = list(labels) or [str(i + 1) for i in range(len(pts))]
        with self._lock:
            if not self._closed:
                world.send_mission(self._both, t, pts, names)

    def environment(
        self, t: float | None = None, *, seafloor: Any = None, current: Any = None
    ) -> None:
        """Draw the seafloor and/or the current (static, or from sim time t on).

        Args:
            t: Simulated time (s) they hold from; None = for the whole run (static).
            seafloor: Flat depth (m, > 0), or a grid ``(north_m[n], east_m[m],
                depth_m[n x m])`` in NED metres; None leaves it as it is.
            current: Uniform NED water velocity (3,) m/s (arrows around the vehicle), or a
                field ``(points_ned[k x 3] m, velocity_ned[k x 3] m/s)``; None leaves it.

        Raises:
            ValueError: shapes that do not fit or non-finite values (the message says which).
        """
        with self._lock:
            if self._closed:
                return
            if seafloor is not None:
                world.send_seafloor(self._both, t, seafloor)
            if current is not None:
                world.send_current(self._both, t, current)

    def close(self) -> None:
        """Send the buffered rows, write the footer and close the file; safe to call again.

        Safe from a signal handler that interrupts a flush: the interrupted flush is finished
        first (``batch.Outbox``), then the rest is sent.
        """
        with self._lock:
            if self._closed:
                return
            try:
                if self._outbox is not None:
                    self._outbox.drain()  # a flush this close interrupted: finish it first
                if self._prev is not None:
                    self._append(*self._prev)  # the last step, so the series end where the run did
                    self._prev = None
                self._flush(to_file=True)
            except Exception:
                logger.exception("recording: final send failed; closing %s anyway", self._path)
            self._closed = True
            try:
                self._file.rec.flush()  # every chunk written before the footer
                self._file.rec.disconnect()  # footer written: the file is complete
            finally:
                if self._live is not None:
                    self._live.live.close()
        atexit.unregister(self.close)
        logger.info("recording closed: %s", self._path)

    def _flush(self, *, to_file: bool) -> None:
        """Send the buffered rows to the live viewer and, if ``to_file``, to the file."""
        with self._lock:
            n = self._n
            now = time.time_ns()
            live = self._live is not None and self._live.live.is_live
            # A live view that was turned off no longer wakes the recorder every second.
            self._live_due_ns = now + int(LIVE_WALL_S * 1e9) if live else 2**62
            if to_file:
                self._file_due_ns = now + int(FILE_WALL_S * 1e9)
            self._next_flush_ns = min(self._file_due_ns, self._live_due_ns)
            if self._closed or n == 0 or not (live or to_file):
                return
            rows = np.array(self._rows[: n * ROW]).reshape(n, ROW)
            sp = setpoint_columns(self._row_sp, self._changes, n)
            buf = Buffered(
                rows=rows, state=self._state[:n], changes=self._changes, sp=sp, w0_ns=self._w0
            )
            # Prepared on cursor copies, sent, then committed: see ``batch.Plan``.
            items: list[Any] = []
            live_cur = file_cur = None
            if live and self._live is not None:
                live_cur = planned(self._live_cur)
                send_rows(Plan(self._live, items), live_cur, buf, pose_hz=self._pose_hz)
            if to_file:
                file_cur = planned(self._file_cur)
                send_rows(Plan(self._file, items), file_cur, buf, pose_hz=self._pose_hz)
            self._outbox = Outbox(items, lambda: self._commit(live_cur, file_cur, self._sp))
            self._outbox.drain()
            self._outbox = None

    def _commit(self, live_cur: Cursor | None, file_cur: Cursor | None, sp_end: Any) -> None:
        """A flush went out: move the cursors; after a file send, start an empty buffer."""
        if live_cur is not None and self._live is not None:
            self._live_cur = live_cur
            self._live.commit()
        if file_cur is not None:
            self._file_cur = file_cur
            self._n, self._rows, self._changes, self._row_sp = 0, [], [], sp_end
            self._file_cur.mark = self._live_cur.mark = 0


class _Refs(NamedTuple):
    """The four controller references a row records, as they were at its step."""

    z_d: float
    theta_d: float
    psi_d: float
    r_d: float


def _rate_text(config: RecorderConfig) -> str:
    """The recording rate as the metadata states it."""
    physics_hz = 1.0 / config.dt
    if config.record_hz is None or stride(config.record_hz, config.dt) == 1:
        return f"{physics_hz:g} Hz (every physics step)"
    return f"{config.record_hz:g} Hz of {physics_hz:g} Hz (events and setpoint steps exact)"
