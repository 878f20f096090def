"""The recorder: buffers the kept physics steps and sends them to the ``.rrd`` file in columns.

At the full rate the engine writes each step's row into a block of the recorder's itself
(``step_rows``, ``sitl.recording.rows``: the compiled step writes it), and the recorder takes
the block into its buffer every few hundred steps (issues 5 and 17: logging must not slow the
loop); ``record_packed`` takes one step at a time (a decimated recording, other callers) and
copies it into the same block. The columns are decoded from the buffer, vectorised, when
they are sent (``columns.buffered_rows``). The
file gets the rows in chunks of ``FILE_CHUNK_SIM_S`` of simulation, or after ``FILE_WALL_S`` of
wall time if that comes first: every chunk costs about 2.4 kB per entity in the file (its Arrow
schema), so few large chunks keep the file small and its size per simulated hour nearly
independent of the speed-up. A live viewer gets the rows every ``LIVE_WALL_S``. At
``record_hz`` below the physics rate only the grid steps and the jumps are buffered
(``decimate``), so a decimated step costs less than a full-rate one.

This module imports no rerun (issue 17: start-up). ``open`` checks the file and returns at
once; the rerun side (``stream``) opens on a thread started by the second recorded step (the
first after the state at t = 0, i.e. after the SITL's first HEARTBEAT), and everything recorded
or logged before it is ready stays in the buffer or a queue and is sent as it would have been:
the file holds the same data as if rerun had been open from the start.
"""

from __future__ import annotations

import atexit
import logging
import threading
import time
import uuid
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from autopilot.state import N_STATE
from sitl.recording.buffer import RowBuffer
from sitl.recording.columns import packed_row
from sitl.recording.decimate import Sampler, stride
from sitl.recording.files import MIN_FREE_BYTES, RecordingError, check_writable
from sitl.recording.options import RecorderConfig
from sitl.recording.plan import check_environment
from sitl.recording.rows import BLOCK_ROWS, StepRows

logger = logging.getLogger("sitl.recording")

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
#: While the rerun side opens, the buffer is looked at this often (wall s).
OPEN_POLL_S = 0.05


class Recorder:
    """Buffers the kept physics steps and writes them to a rerun file (and a live viewer).

    Thread use: ``record`` from the loop thread; ``event``, ``mission``, ``environment`` and
    ``close`` from any thread or a signal handler. ``close`` is idempotent; called by a signal
    handler in the middle of a send it finishes that send first (``batch.Plan``), so the file
    holds every step recorded before the signal (at worst one column batch twice).
    """

    __slots__ = (
        "_buf",
        "_capacity",
        "_closed",
        "_config",
        "_every_step",
        "_file_due_ns",
        "_full_n",
        "_hz",
        "_lock",
        "_meta",
        "_next_flush_ns",
        "_opener",
        "_path",
        "_pose_hz",
        "_queued",
        "_rec_id",
        "_rows",
        "_sampler",
        "_stream",
        "_stride",
        "_w0",
    )

    def __init__(
        self, path: Path, *, config: RecorderConfig, rec_id: str, metadata: Mapping[str, str]
    ) -> None:
        """Use ``Recorder.open``; this only sets up the buffers (the file was checked)."""
        self._path, self._config, self._rec_id, self._meta = path, config, rec_id, metadata
        self._stream: Any = None  # ``stream.Stream`` once open
        self._opener: threading.Thread | None = None
        #: Sends asked for before the stream was open, in order (events, mission, ...).
        self._queued: list[Callable[[Any], None]] = []
        self._stride = stride(config.record_hz, config.dt)
        self._hz = 1.0 / (self._stride * config.dt)
        # + 2: the pair of rows kept at a jump may overrun a full grid chunk
        self._capacity = round(FILE_CHUNK_SIM_S * self._hz) + 2
        self._full_n = self._capacity - 2  # rows that make the buffer full (a file chunk)
        self._pose_hz = (
            POSE_RATE_HZ if self._stride == 1 else min(POSE_RATE_HZ, self._hz * SCENE_FRACTION)
        )
        #: Every step goes to the buffer (full rate, not closed): ``record_packed``'s fast path.
        self._every_step = self._stride == 1
        self._buf = RowBuffer()
        self._sampler = Sampler(self._hz)  # the steps a decimated recording keeps
        #: The rows being written, by the engine itself or by ``_put``, before the buffer.
        self._rows = StepRows(self._drain_rows)
        self._closed = False
        self._lock = threading.RLock()
        self._w0 = time.time_ns()
        self._file_due_ns = self._w0 + int(FILE_WALL_S * 1e9)
        self._next_flush_ns = 0  # the first steps look at once: the second one opens rerun
        self._rows.cap = min(BLOCK_ROWS, self._full_n)

    @classmethod
    def open(
        cls,
        path: Path,
        *,
        metadata: Mapping[str, str],
        min_free_bytes: int = MIN_FREE_BYTES,
        config: RecorderConfig | None = None,
    ) -> Recorder:
        """Start a recording file (checked writable first); rerun opens it after the first steps.

        With a live view (``config.live``) rerun opens here, so that the viewer is started or
        connected while the SITL starts (before its first HEARTBEAT, as before issue 17).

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
        self = cls(path, config=config, rec_id=rec_id, metadata=meta)
        if config.live is not None:  # the viewer is spawned / connected from the start
            self._stream = self._new_stream()
        atexit.register(self.close)
        logger.info("recording to %s (recording id %s, %s)", path, rec_id, meta["recording rate"])
        return self

    @property
    def path(self) -> Path:
        """The recording file."""
        return self._path

    def step_rows(self) -> StepRows | None:
        """The block the engine writes each step into itself (``rows``), None when decimated.

        At the full rate every step is a row, so the engine fills the block and the recorder
        takes it every few hundred steps or when a send is due; a decimated recording picks
        its steps one by one (``record_packed``). ``record_packed`` and ``record`` write their
        row into the same block, so a caller may mix them.
        """
        return self._rows if self._every_step else None

    def record(
        self,
        t: float,
        *,
        state: npt.ArrayLike,
        command: Any,
        setpoint: Any,
        ap_state: Any,
        mode: str,
        armed: bool = True,
    ) -> None:
        """Record one physics step from its values (``record_packed`` from the engine's vectors).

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
        s = np.array(state, dtype=np.float64).reshape(N_STATE)
        self.record_packed(t, s, packed_row(command, ap_state), None, setpoint, mode, bool(armed))

    def record_packed(
        self,
        t: float,
        state: npt.NDArray[np.float64],
        ctl: npt.NDArray[np.float64],
        command: Any,
        setpoint: Any,
        mode: Any,
        armed: bool,
    ) -> None:
        """Record one physics step from the engine's own vectors.

        A decimated recording keeps the arrays until the next step says whether it needs
        them, so the caller hands over arrays it never writes again (the engine makes a new
        state and controller state every step); a kept step is copied into the block of rows
        (``step_rows``).

        Args:
            t: Simulated time k*dt (s).
            state: Full 15-entry float64 plant state (SI, NED, rad).
            ctl: Packed controller state (``autopilot.layout``, ``N_AP`` float64): the
                desired series, and the command unless one is given.
            command: The ``ActuatorCommand`` sent to the plant when it is not the one ``ctl``
                holds (disarmed, a motor test), else None.
            setpoint: ``Setpoint`` in force (see ``record``).
            mode: The active vehicle mode: its name (``str``), or an enum member (its
                ``name`` is logged).
            armed: Whether the vehicle is armed (see ``record``).
        """
        if self._every_step:
            self._put(t, _now_ns(), state, ctl, command, setpoint if armed else None, mode,
                      armed)  # fmt: skip
        elif not self._closed:
            self._sample(t, state, ctl, command, setpoint if armed else None, mode, armed)

    def _sample(
        self, t: float, state: Any, ctl: Any, command: Any, setpoint: Any, mode: Any,
        armed: bool,
    ) -> None:  # fmt: skip
        """A decimated step: buffered on the grid and at a jump (with the step before it)."""
        for step in self._sampler.keep((t, _now_ns(), state, ctl, command, setpoint, mode,
                                        armed)):  # fmt: skip
            self._put(*step)

    def _put(
        self, t: float, wall_ns: int, state: Any, ctl: Any, command: Any, setpoint: Any,
        mode: Any, armed: bool,
    ) -> None:  # fmt: skip
        """One step into the block, as the engine writes its own (setpoint None when disarmed)."""
        rows = self._rows
        row = rows.data[rows.n]
        row[:N_STATE] = state
        row[N_STATE:] = ctl
        rows.put(t, command, setpoint, mode, armed, wall_ns=wall_ns)

    def _drain_rows(self) -> None:
        """The rows written so far (``step_rows``, ``_put``) into the buffer; send when due."""
        rows = self._rows
        with self._lock:
            n, t, wall, values, cmds, changes = rows.take()
            if self._closed:  # nothing more goes to the file, or is due
                rows.cap, rows.due_ns = BLOCK_ROWS, 2**62
                return
            if n == 0:
                return
            self._buf.add_block(n, t, wall, values, cmds, changes)
            total = self._buf.n
            if total >= self._full_n or wall[-1] >= self._next_flush_ns:
                self._flush(to_file=total >= self._full_n or wall[-1] >= self._file_due_ns)
            rows.cap = max(1, min(BLOCK_ROWS, self._full_n - self._buf.n))
            rows.due_ns = self._next_flush_ns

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
        wall_ns = time.time_ns()
        self._send(lambda st: st.event(t, text, level=level, wall_ns=wall_ns))

    def mission(self, t: float, points_ned: npt.ArrayLike, labels: Sequence[str] = ()) -> None:
        """Draw the planned mission from sim time t on (call when an upload completes).

        Args:
            t: Simulated time (s).
            points_ned: n x 3 NED points (north, east, depth; m), in flying order.
            labels: n labels (default "1", "2", ...).
        """
        pts = np.asarray(points_ned, dtype=np.float64).reshape(-1, 3)
        names = list(labels) or [str(i + 1) for i in range(len(pts))]
        self._send(lambda st: st.mission(t, pts, names))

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
        if seafloor is None and current is None:
            return
        check_environment(seafloor=seafloor, current=current)
        self._send(lambda st: st.environment(t, seafloor=seafloor, current=current))

    # issue 15 (ocean) hook: the navigation beside the truth, ``sitl.recording.navigation``.
    def navigation(
        self, t: float, *, truth: tuple[float, float], estimate: tuple[float, float],
        pos_sd_m: float,
    ) -> None:  # fmt: skip
        """Record the navigation estimate beside the truth at simulated time t (s, m)."""
        if not self._closed:
            self._send(lambda st: st.navigation(t, truth=truth, estimate=estimate,
                                                pos_sd_m=pos_sd_m))  # fmt: skip

    def _send(self, send: Callable[[Any], None]) -> None:
        """Send now, or once the stream is open (in the order asked)."""
        with self._lock:
            if self._closed:
                return
            st = self._ready(wait=False)  # the queued sends first, so the order is kept
            if st is None:
                self._queued.append(send)
            else:
                send(st)

    def close(self) -> None:
        """Send the buffered rows, write the footer and close the file; safe to call again.

        Safe from a signal handler that interrupts a flush: the interrupted flush is finished
        first (``batch.Outbox``), then the rest is sent. Opens the stream first if the run
        ended before it was (a run of a few steps).
        """
        self._drain_rows()  # what the engine wrote since the last send
        with self._lock:
            if self._closed:
                return
            st = self._ready(wait=True)
            try:
                if st is not None:
                    st.finish_interrupted()  # a flush this close interrupted: finish it first
                held, self._sampler.held = self._sampler.held, None
                if held is not None:
                    self._put(*held)  # the last step, so the series end where the run did
                    self._drain_rows()
                self._flush(to_file=True)
            except Exception:
                logger.exception("recording: final send failed; closing %s anyway", self._path)
            self._closed, self._every_step = True, False
            if st is not None:
                st.close()
        atexit.unregister(self.close)
        logger.info("recording closed: %s", self._path)

    def _open_stream(self) -> None:
        """Open the rerun side (on the opener thread), or log once why it could not."""
        try:
            self._stream = self._new_stream()
        except Exception as e:
            logger.error("recording off: %s", e)  # one line: the run goes on
            self._closed, self._every_step = True, False

    def _new_stream(self) -> Any:
        """The open rerun side (``stream.Stream``); raises ``RecordingError``."""
        from sitl.recording import stream  # rerun: off the path to the first HEARTBEAT

        return stream.open_stream(self._path, rec_id=self._rec_id, metadata=self._meta,
                                  config=self._config)  # fmt: skip

    def _ready(self, *, wait: bool) -> Any:
        """The open stream with the queued sends made, or None (not yet, or it failed).

        The opener thread starts here (on the second step); ``wait`` joins it.
        """
        if self._stream is None and self._opener is None and (wait or self._buf.n > 1):
            self._opener = threading.Thread(target=self._open_stream, name="rerun-open",
                                            daemon=True)  # fmt: skip
            self._opener.start()
        if self._stream is None and self._opener is not None and wait:
            self._opener.join()
        st = self._stream
        if st is not None and self._queued:
            queued, self._queued = self._queued, []
            for send in queued:
                send(st)
        return st

    def _flush(self, *, to_file: bool) -> None:
        """Send the buffered rows to the live viewer and, if ``to_file``, to the file."""
        with self._lock:
            n = self._buf.n
            full = n + 1 >= self._capacity - 2
            st = self._ready(wait=full or self._closed)
            now = time.time_ns()
            if st is None:  # not open yet: look again soon, keep buffering
                self._next_flush_ns = now + int(OPEN_POLL_S * 1e9)
                return
            live = st.is_live
            # A live view that was turned off no longer wakes the recorder every second.
            live_due = now + int(LIVE_WALL_S * 1e9) if live else 2**62
            if to_file:
                self._file_due_ns = now + int(FILE_WALL_S * 1e9)
            self._next_flush_ns = min(self._file_due_ns, live_due)
            if self._closed or n == 0 or not (live or to_file):
                return
            buf = self._buf
            st.send_buffer(**buf.columns(self._w0), to_file=to_file, pose_hz=self._pose_hz,
                           emptied=self._emptied(buf.sp, buf.cmd))  # fmt: skip

    def _emptied(self, sp_end: Any, cmd_end: Any) -> Callable[[], None]:
        """What starts an empty buffer once the file has had this one (idempotent)."""

        def empty() -> None:
            self._buf.restart(sp=sp_end, cmd=cmd_end)

        return empty


_now_ns = time.time_ns


def _rate_text(config: RecorderConfig) -> str:
    """The recording rate as the metadata states it."""
    physics_hz = 1.0 / config.dt
    if config.record_hz is None or stride(config.record_hz, config.dt) == 1:
        return f"{physics_hz:g} Hz (every physics step)"
    return f"{config.record_hz:g} Hz of {physics_hz:g} Hz (events and setpoint steps exact)"
