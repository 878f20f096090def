"""The recorder: the API the engine and the SITL record through, and the rows of the steps.

At the full rate the engine writes each step's row into a block of the recorder's itself
(``step_rows``, ``sitl.recording.rows``: the compiled step writes it), and the recorder hands
the block to its back end every few hundred steps (issues 5 and 17: logging must not slow the
loop); ``record_packed`` takes one step at a time (a decimated recording, other callers) and
copies it into the same block. At ``record_hz`` below the physics rate only the grid steps
and the jumps are kept (``decimate``), so a decimated step costs less than a full-rate one.

The back end (``writer.Writer``) buffers the rows, decodes them into columns and sends them
to the ``.rrd`` file in chunks of ``FILE_CHUNK_SIM_S`` of simulation (or after
``FILE_WALL_S`` of wall time) and to a live viewer every ``LIVE_WALL_S``. It runs here
(inline, the default), or with ``RecorderConfig.process`` (``remus-sitl --record-process``)
in a recording process of its own (``process``): the loop then keeps only its rows, and the
file holds the same data.

This module imports no rerun (issue 17: start-up). ``open`` checks the file and returns at
once; an inline back end opens rerun on a thread started by the second row (after the
SITL's first HEARTBEAT), and everything recorded or logged before it is ready waits and is
sent as it would have been.
"""

from __future__ import annotations

import atexit
import logging
import threading
import time
import uuid
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from autopilot.state import N_STATE
from sitl.recording.columns import packed_row
from sitl.recording.decimate import Sampler, stride
from sitl.recording.files import MIN_FREE_BYTES, RecordingError, check_writable
from sitl.recording.options import RecorderConfig
from sitl.recording.plan import check_environment
from sitl.recording.process import ProcessWriter
from sitl.recording.rows import BLOCK_ROWS, StepRows
from sitl.recording.writer import (
    FILE_CHUNK_SIM_S,
    FILE_WALL_S,
    LIVE_WALL_S,
    POSE_RATE_HZ,
    Writer,
)

logger = logging.getLogger("sitl.recording")

FLUSH_WALL_S = LIVE_WALL_S  # the shortest send interval (the name the benchmarks print)
__all__ = ["FILE_CHUNK_SIM_S", "FILE_WALL_S", "FLUSH_WALL_S", "LIVE_WALL_S", "POSE_RATE_HZ",
           "Recorder"]  # fmt: skip


class Recorder:
    """Keeps the recorded physics steps and hands them to its back end (see the module).

    Thread use: ``record`` from the loop thread; ``event``, ``mission``, ``environment`` and
    ``close`` from any thread or a signal handler. ``close`` is idempotent; called by a signal
    handler in the middle of a send it finishes that send first (``batch.Plan``; a recording
    process gets whole frames), so the file holds every step recorded before the signal (at
    worst one column batch twice).
    """

    __slots__ = ("_back", "_closed", "_every_step", "_lock", "_path", "_rows", "_sampler")

    def __init__(
        self, path: Path, *, config: RecorderConfig, rec_id: str, metadata: Mapping[str, str]
    ) -> None:
        """Use ``Recorder.open``; this sets up the rows and the back end (the file was checked)."""
        self._path = path
        every = stride(config.record_hz, config.dt)
        #: Every step goes to the block (full rate, not closed): ``record_packed``'s fast path.
        self._every_step = every == 1
        self._sampler = Sampler(1.0 / (every * config.dt))  # the steps a decimated one keeps
        #: The rows being written, by the engine itself or by ``_put``, before the back end.
        self._rows = StepRows(self._drain_rows)
        self._closed = False
        self._lock = threading.RLock()
        back = ProcessWriter if config.process else Writer
        self._back: Writer | ProcessWriter = back(
            path, config=config, rec_id=rec_id, metadata=metadata, w0_ns=time.time_ns()
        )
        self._rows.due_ns = self._back.due_ns
        self._rows.cap = min(BLOCK_ROWS, self._back.room)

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
        connected while the SITL starts (before its first HEARTBEAT, as before issue 17); a
        recording process opens it as it starts.

        Args:
            path: ``.rrd`` file to write (overwritten if it exists).
            metadata: Run facts for the static metadata document (vehicle file, gains,
                version, command line, ...).
            min_free_bytes: Free space required on the file system (B).
            config: Rate, live view, hull size and back end (default: every step, file
                only, REMUS, inline).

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
            self._back.open_now()
        atexit.register(self.close)
        where = "a recording process" if config.process else "this process"
        logger.info("recording to %s (recording id %s, %s, written by %s)", path, rec_id,
                    meta["recording rate"], where)  # fmt: skip
        return self

    @property
    def path(self) -> Path:
        """The recording file."""
        return self._path

    def step_rows(self) -> StepRows | None:
        """The block the engine writes each step into itself (``rows``), None when decimated.

        At the full rate every step is a row, so the engine fills the block and the recorder
        hands it over every few hundred steps or when a send is due; a decimated recording
        picks its steps one by one (``record_packed``). ``record_packed`` and ``record`` write
        their row into the same block, so a caller may mix them.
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
        """The rows written so far (``step_rows``, ``_put``) to the back end."""
        rows, back = self._rows, self._back
        with self._lock, back.handing_over():
            block = rows.take()
            if not (self._closed or back.closed):
                back.add_block(*block)
            if back.closed:  # closed, or the rerun side / the recording process failed
                self._closed, self._every_step = True, False
            if self._closed:  # nothing more goes to the file, or is due
                rows.cap, rows.due_ns = BLOCK_ROWS, 2**62
            else:
                rows.cap, rows.due_ns = min(BLOCK_ROWS, back.room), back.due_ns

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
        self._send("event", t, text, level=level, wall_ns=time.time_ns())

    def mission(self, t: float, points_ned: npt.ArrayLike, labels: Sequence[str] = ()) -> None:
        """Draw the planned mission from sim time t on (call when an upload completes).

        Args:
            t: Simulated time (s).
            points_ned: n x 3 NED points (north, east, depth; m), in flying order.
            labels: n labels (default "1", "2", ...).
        """
        pts = np.asarray(points_ned, dtype=np.float64).reshape(-1, 3)
        names = list(labels) or [str(i + 1) for i in range(len(pts))]
        self._send("mission", t, pts, names)

    def fence(self, t: float, strips: Sequence[npt.ArrayLike], inclusion: Sequence[bool]) -> None:
        """Draw the geofence from sim time t on (call when its zones or the fences on change).

        Args:
            t: Simulated time (s).
            strips: One closed n x 3 NED outline (m) per zone (``fence_outlines``); none
                clears the drawing.
            inclusion: For each, an inclusion zone (else an exclusion zone).
        """
        if len(strips) != len(inclusion):
            raise ValueError(f"fence: {len(strips)} outlines but {len(inclusion)} zone kinds")
        lines = [np.asarray(s, dtype=np.float64).reshape(-1, 3) for s in strips]
        self._send("fence", t, lines, [bool(i) for i in inclusion])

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
        self._send("environment", t, seafloor=seafloor, current=current)

    # issue 15 (ocean) hook: the navigation beside the truth, ``sitl.recording.navigation``.
    def navigation(
        self, t: float, *, truth: tuple[float, float], estimate: tuple[float, float],
        pos_sd_m: float,
    ) -> None:  # fmt: skip
        """Record the navigation estimate beside the truth at simulated time t (s, m)."""
        if not self._closed:
            self._send("navigation", t, truth=truth, estimate=estimate, pos_sd_m=pos_sd_m)

    def _send(self, name: str, *args: Any, **kwargs: Any) -> None:
        """A send (``writer.SENDS``) to the back end, in order with the rows handed over."""
        with self._lock:
            if not self._closed:
                self._back.send(name, *args, **kwargs)

    def close(self) -> None:
        """Hand over the rest, then the back end writes the footer and closes the file.

        Safe to call again, and from a signal handler that interrupts a send (see the
        class). An inline back end opens the stream first if the run ended before it was.
        """
        self._drain_rows()  # what the engine wrote since the last hand-over
        with self._lock:
            if self._closed:
                return
            held, self._sampler.held = self._sampler.held, None
            if held is not None:
                self._put(*held)  # the last step, so the series end where the run did
                self._drain_rows()
            self._closed, self._every_step = True, False
            self._back.close()
        atexit.unregister(self.close)
        logger.info("recording closed: %s", self._path)


_now_ns = time.time_ns


def _rate_text(config: RecorderConfig) -> str:
    """The recording rate as the metadata states it."""
    physics_hz = 1.0 / config.dt
    if config.record_hz is None or stride(config.record_hz, config.dt) == 1:
        return f"{physics_hz:g} Hz (every physics step)"
    return f"{config.record_hz:g} Hz of {physics_hz:g} Hz (events and setpoint steps exact)"
