"""Rerun recording sink: every SITL run leaves an ``.rrd`` file laid out like the paper's figures.

This is the only module of ``sitl`` that imports rerun. ``record`` is called once per physics
step and only appends to buffers (about 1 us); the rows go to the file with ``send_columns``
when a wall-clock second has passed or the buffer is full, so a real-time run sends once per
simulated second and a fast run sends in larger batches (issue 5: logging must not slow the loop).

Entities (timelines ``sim_time`` = k*dt as a duration, ``wall_time`` = exact ns timestamps).
Each plot is one vector ``Scalars`` entity; its series, in order, are listed in ``SERIES``:

==========================  ==============================================================
``/control/depth_m``        setpoint (raw, NaN when the channel is inactive), desired (z_d,
                            the smoothed reference the loop tracks; NaN when inactive), actual
``/control/pitch_deg``      setpoint (PITCH mode), desired (theta_d), actual (theta)
``/control/heading_deg``    setpoint, desired (psi_d), actual (psi), all in [0, 360)
``/control/yaw_rate_deg_s`` setpoint (YAW_RATE mode), desired (r_d), actual (r)
``/control/speed_m_s``      setpoint (SPEED mode), actual (u)
``/control/rpm``            setpoint (RPM mode), command (n), actual (n state)
``/control/stern_plane_deg`` command, applied (fin state); likewise ``/control/rudder_deg``
``/control/roll_deg``       actual (phi)
``/status/mode``            TextLog: "mode <name>" at each change of the mode name
``/events``                 TextLog: events given to ``Recorder.event``
``/world/...``              NED 3D scene at 10 Hz: vehicle pose, hull, fins, trail, water
                            surface patch, depth-setpoint plane
``/run/metadata``           static markdown: vehicle file, gains, version, command line
==========================  ==============================================================
"""

from __future__ import annotations

import atexit
import logging
import math
import os
import threading
import time
import uuid
from collections.abc import Mapping
from datetime import datetime
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import rerun as rr
import rerun.blueprint as rrb

logger = logging.getLogger(__name__)

APPLICATION_ID = "remus_sitl"
#: Refuse to start a recording with less free space than this on the target file system (B).
MIN_FREE_BYTES = 64 * 2**20
#: Send buffered rows at least this often in wall time (s); real time: once per simulated second.
FLUSH_WALL_S = 1.0
#: Rows buffered before a send regardless of wall time (300 s of simulation at 100 Hz).
CAPACITY_ROWS = 30000
#: 3D scene rate (Hz): pose, fins, trail, surface patch, depth plane.
POSE_RATE_HZ = 10.0
#: Per-row scalars besides the state: t, wall offset ns, delta_s, delta_r, n, z_d, theta_d,
#: psi_d, r_d.
_ROW = 9
_LEVELS = {"WARNING": "WARN", "FATAL": "CRITICAL"}


class RecordingError(RuntimeError):
    """The recording cannot be written (missing directory, unwritable path, disk full)."""


def default_recording_path(now: datetime, *, directory: Path = Path(".")) -> Path:
    """Timestamped recording file name, e.g. ``remus-20250101T120000.rrd``.

    Args:
        now: Start time of the run (local or UTC, as the caller prefers).
        directory: Folder for the file (default: the working directory).

    Returns:
        ``directory / "remus-<YYYYmmddTHHMMSS>.rrd"``.
    """
    return directory / f"remus-{now:%Y%m%dT%H%M%S}.rrd"


def _check_writable(path: Path, min_free_bytes: int) -> None:
    """Create the file, write and sync a probe, and check the free space; raise on failure."""
    parent = path.parent
    if not parent.is_dir():
        raise RecordingError(f"cannot record to {path}: directory {parent} does not exist")
    if path.is_dir():
        raise RecordingError(f"cannot record to {path}: it is a directory")
    try:
        with path.open("wb") as f:
            f.write(b"\0" * 4096)
            f.flush()
            os.fsync(f.fileno())
        st = os.statvfs(parent)
    except OSError as e:
        raise RecordingError(f"cannot record to {path}: {e.strerror or e}") from None
    free = st.f_bavail * st.f_frsize
    if free < min_free_bytes:
        path.unlink(missing_ok=True)
        raise RecordingError(
            f"cannot record to {path}: only {free / 2**20:.0f} MiB free on {parent}, "
            f"need {min_free_bytes / 2**20:.0f} MiB"
        )


class NullRecorder:
    """A recorder that records nothing (recording turned off); same methods as ``Recorder``."""

    def record(
        self, t: float, *, state: Any, command: Any, setpoint: Any, ap_state: Any, mode: str
    ) -> None:
        """Do nothing."""

    def event(self, t: float, text: str, *, level: str = "INFO") -> None:
        """Do nothing."""

    def close(self) -> None:
        """Do nothing."""


class Recorder:
    """Buffers one row per physics step and writes it to a rerun file in columns.

    Thread use: ``record`` from the loop thread; ``event`` and ``close`` from any thread or a
    signal handler. ``close`` is idempotent; a signal arriving in the middle of a send loses at
    most that batch (<= 1 s of wall time); the file is still complete after ``close``.
    """

    __slots__ = (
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
        self._changes: list[tuple[int, Any, Any]] = []  # (row, setpoint, mode) changes
        self._closed = False
        self._lock = threading.RLock()
        self._w0 = time.time_ns()
        self._next_flush_ns = self._w0 + int(FLUSH_WALL_S * 1e9)
        self._pose_k = -(2**62)  # last 10 Hz pose slot sent
        self._mode_text: str | None = None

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
        _check_writable(path, min_free_bytes)
        rec_id = f"{path.stem}-{uuid.uuid4().hex[:8]}"
        try:
            rec = rr.RecordingStream(
                APPLICATION_ID,
                recording_id=rec_id,
                batcher_config=rr.ChunkBatcherConfig(flush_tick=1.0),
            )
            rec.set_log_time_enabled(False)
            rec.save(path)
            rec.send_blueprint(_blueprint())
            _log_static(rec, metadata)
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
    ) -> None:
        """Buffer one physics step (about 1 us; a send happens about once per wall second).

        Args:
            t: Simulated time k*dt (s).
            state: Full 15-entry plant state (SI, NED, rad); copied.
            command: ``ActuatorCommand`` (delta_s, delta_r rad, n rpm) sent to the plant.
            setpoint: ``Setpoint`` in force; channels not active in its modes are NaN.
            ap_state: ``AutopilotState`` (z_d m, theta_d rad, psi_d rad, r_d rad/s used).
            mode: Name of the active vehicle mode (a change is logged as text).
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
        if setpoint is not self._sp or mode is not self._mode:
            self._changes.append((n, setpoint, mode))
            self._sp, self._mode = setpoint, mode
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
            rows = np.array(self._rows[: n * _ROW]).reshape(n, _ROW)
            state = self._state[:n].copy()
            changes, row_sp = self._changes, self._row_sp
            self._n, self._rows, self._changes, self._row_sp = 0, [], [], self._sp
            wall = (rows[:, 1].astype(np.int64) + self._w0).astype("datetime64[ns]")
            times = [
                rr.TimeColumn("sim_time", duration=_ns(rows[:, 0])),
                rr.TimeColumn("wall_time", timestamp=wall),
            ]
            sp = _setpoint_columns(row_sp, changes, n)
            for path, values in _scalar_series(state, rows, sp).items():
                self._rec.send_columns(
                    path, indexes=times, columns=rr.Scalars.columns(scalars=values)
                )
            self._send_modes(rows, changes)
            k = np.floor(rows[:, 0] * POSE_RATE_HZ + 1e-6).astype(np.int64)
            sel = k != np.concatenate(([self._pose_k], k[:-1]))
            self._pose_k = int(k[-1])
            if sel.any():
                _send_scene(
                    self._rec, state[sel], t=rows[sel, 0], wall=wall[sel], depth_sp=sp[sel, 0]
                )

    def _send_modes(self, rows: npt.NDArray[np.float64], changes: list[Any]) -> None:
        """Log each change of the mode name as text on ``/status/mode``."""
        t_s, texts = [], []
        for row, _sp, mode in changes:
            if mode != self._mode_text:
                self._mode_text = mode
                t_s.append(rows[row, 0])
                texts.append(f"mode {mode}")
        if texts:
            self._rec.send_columns(
                "/status/mode",
                indexes=[rr.TimeColumn("sim_time", duration=_ns(np.array(t_s)))],
                columns=rr.TextLog.columns(text=texts, level=["INFO"] * len(texts)),
            )


# --- columns -----------------------------------------------------------------------------

_NAN = math.nan


def _ns(t_s: npt.NDArray[np.float64]) -> npt.NDArray[np.timedelta64]:
    """Seconds to exact integer-ns durations (a float TimeColumn converts 50x slower)."""
    return np.round(t_s * 1e9).astype(np.int64).astype("timedelta64[ns]")


def _setpoint_row(sp: Any) -> npt.NDArray[np.float64]:
    """Setpoint values for plotting (NaN where the channel is inactive) and desired masks.

    Returns:
        [depth m, pitch deg, heading deg, yaw rate deg/s, rpm, speed m/s] followed by the
        masks (1 or NaN) of the desired series [z_d, theta_d, psi_d, r_d].
    """
    if sp is None:
        return np.full(10, _NAN)
    pm, ym, vm = (getattr(m, "name", str(m)) for m in (sp.pitch_mode, sp.yaw_mode, sp.speed_mode))
    return np.array(
        [
            sp.depth if pm == "DEPTH" else _NAN,
            math.degrees(sp.pitch) if pm == "PITCH" else _NAN,
            math.degrees(sp.heading) % 360.0 if ym == "HEADING" else _NAN,
            math.degrees(sp.yaw_rate) if ym == "YAW_RATE" else _NAN,
            sp.rpm if vm == "RPM" else _NAN,
            sp.speed if vm == "SPEED" else _NAN,
            1.0 if pm == "DEPTH" else _NAN,
            1.0 if pm in ("PITCH", "DEPTH") else _NAN,
            1.0 if ym == "HEADING" else _NAN,
            1.0 if ym in ("HEADING", "YAW_RATE") else _NAN,
        ]
    )


def _setpoint_columns(first: Any, changes: list[Any], n: int) -> npt.NDArray[np.float64]:
    """Per-row setpoint table (n x 10) from the setpoint in force at row 0 and the changes."""
    starts, table = [0], [_setpoint_row(first)]
    prev = first
    for row, sp, _mode in changes:
        if sp is prev or sp == prev:
            continue
        starts.append(row)
        table.append(_setpoint_row(sp))
        prev = sp
    lengths = np.diff([*starts, n])
    return np.repeat(np.array(table), lengths, axis=0)


#: Plot entities and their series (one vector ``Scalars`` entity per plot: fewer sends).
SERIES: dict[str, tuple[str, ...]] = {
    "/control/depth_m": ("setpoint", "desired", "actual"),
    "/control/pitch_deg": ("setpoint", "desired", "actual"),
    "/control/heading_deg": ("setpoint", "desired", "actual"),
    "/control/yaw_rate_deg_s": ("setpoint", "desired", "actual"),
    "/control/speed_m_s": ("setpoint", "actual"),
    "/control/rpm": ("setpoint", "command", "actual"),
    "/control/stern_plane_deg": ("command", "applied"),
    "/control/rudder_deg": ("command", "applied"),
    "/control/roll_deg": ("actual",),
}


def _scalar_series(
    state: npt.NDArray[np.float64], rows: npt.NDArray[np.float64], sp: npt.NDArray[np.float64]
) -> dict[str, npt.NDArray[np.float64]]:
    """Plot columns (entity path -> n x len(SERIES[path])) in m, deg, deg/s, m/s, rpm."""
    deg, col = np.degrees, np.column_stack
    return {
        "/control/depth_m": col((sp[:, 0], rows[:, 5] * sp[:, 6], state[:, 8])),
        "/control/pitch_deg": col((sp[:, 1], deg(rows[:, 6]) * sp[:, 7], deg(state[:, 10]))),
        "/control/heading_deg": col(
            (sp[:, 2], deg(rows[:, 7]) % 360.0 * sp[:, 8], deg(state[:, 11]) % 360.0)
        ),
        "/control/yaw_rate_deg_s": col((sp[:, 3], deg(rows[:, 8]) * sp[:, 9], deg(state[:, 5]))),
        "/control/speed_m_s": col((sp[:, 5], state[:, 0])),
        "/control/rpm": col((sp[:, 4], rows[:, 4], state[:, 14])),
        "/control/stern_plane_deg": col((deg(rows[:, 2]), deg(state[:, 12]))),
        "/control/rudder_deg": col((deg(rows[:, 3]), deg(state[:, 13]))),
        "/control/roll_deg": deg(state[:, 9:10]),
    }


# --- 3D scene (NED, z down) ---------------------------------------------------------------

_HULL_HALF = (1.33 / 2, 0.191 / 2, 0.191 / 2)  # m: REMUS 100 length 1.33 m, diameter 0.191 m
_FIN_X = -0.58  # m, fin root position aft of the CB
_FIN_CENTERS = [
    [_FIN_X, 0.125, 0.0],
    [_FIN_X, -0.125, 0.0],
    [_FIN_X, 0.0, 0.125],
    [_FIN_X, 0.0, -0.125],
]  # stern planes, then rudders
_FIN_HALF = [[0.04, 0.03, 0.004], [0.04, 0.03, 0.004], [0.04, 0.004, 0.03], [0.04, 0.004, 0.03]]
_SURFACE_HALF = (25.0, 25.0, 0.005)  # m, water-surface patch that follows the vehicle
_PLANE_HALF = (4.0, 4.0, 0.005)  # m, depth-setpoint plane under/over the vehicle


def _quat_zyx(phi: Any, theta: Any, psi: Any) -> npt.NDArray[np.float64]:
    """Quaternions (x, y, z, w) of zyx Euler angles (rad), body to NED."""
    cr, sr = np.cos(phi / 2), np.sin(phi / 2)
    cp, sp = np.cos(theta / 2), np.sin(theta / 2)
    cy, sy = np.cos(psi / 2), np.sin(psi / 2)
    return np.stack(
        [
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy,
        ],
        axis=-1,
    )


def _fin_quats(delta_s: Any, delta_r: Any) -> npt.NDArray[np.float64]:
    """Fin rotations (m x 4 x 4, xyzw): stern planes about body y, rudders about body z."""
    m = len(delta_s)
    q = np.zeros((m, 4, 4))
    q[:, :2, 1] = np.sin(delta_s / 2)[:, None]
    q[:, :2, 3] = np.cos(delta_s / 2)[:, None]
    q[:, 2:, 2] = np.sin(delta_r / 2)[:, None]
    q[:, 2:, 3] = np.cos(delta_r / 2)[:, None]
    return q


def _send_scene(
    rec: rr.RecordingStream,
    state: npt.NDArray[np.float64],
    *,
    t: npt.NDArray[np.float64],
    wall: Any,
    depth_sp: npt.NDArray[np.float64],
) -> None:
    """Send the decimated 3D rows: pose, fins, trail, surface patch, depth-setpoint plane."""
    times = [rr.TimeColumn("sim_time", duration=_ns(t)), rr.TimeColumn("wall_time", timestamp=wall)]
    m, pos = len(t), state[:, 6:9]
    rec.send_columns(
        "/world/vehicle",
        indexes=times,
        columns=rr.Transform3D.columns(
            translation=pos, quaternion=_quat_zyx(state[:, 9], state[:, 10], state[:, 11])
        ),
    )
    fins = _fin_quats(state[:, 12], state[:, 13]).reshape(-1, 4)
    rec.send_columns(
        "/world/vehicle/fins",
        indexes=times,
        columns=rr.Boxes3D.columns(quaternions=fins).partition([4] * m),
    )
    rec.send_columns("/world/trajectory", indexes=times, columns=rr.Points3D.columns(positions=pos))
    surface = pos.copy()
    surface[:, 2] = 0.0
    rec.send_columns("/world/surface", indexes=times, columns=rr.Boxes3D.columns(centers=surface))
    active = np.isfinite(depth_sp)
    plane = pos.copy()
    plane[:, 2] = np.where(active, depth_sp, 0.0)
    half = np.where(active[:, None], np.array(_PLANE_HALF), 0.0)
    rec.send_columns(
        "/world/depth_setpoint",
        indexes=times,
        columns=rr.Boxes3D.columns(centers=plane, half_sizes=half),
    )


# --- static content and layout -----------------------------------------------------------

_SERIES_STYLE = {  # leaf name -> (colour, width)
    "setpoint": ([130, 130, 130], 1.5),
    "desired": ([255, 150, 0], 1.5),
    "command": ([130, 130, 130], 1.5),
    "actual": ([0, 120, 255], 2.0),
    "applied": ([0, 120, 255], 2.0),
}


def _log_static(rec: rr.RecordingStream, metadata: Mapping[str, str]) -> None:
    """Coordinates, geometry, series styles and the run metadata document (static)."""
    rec.log("/world", rr.ViewCoordinates.RIGHT_HAND_Z_DOWN, static=True)
    rec.log(
        "/world/vehicle/hull",
        rr.Ellipsoids3D(half_sizes=[_HULL_HALF], colors=[[255, 200, 0]], fill_mode="Solid"),
        static=True,
    )
    rec.log(
        "/world/vehicle/fins",
        rr.Boxes3D(
            centers=_FIN_CENTERS, half_sizes=_FIN_HALF, colors=[[60, 60, 60]] * 4, fill_mode="Solid"
        ),
        static=True,
    )
    rec.log(
        "/world/surface",
        rr.Boxes3D(half_sizes=[_SURFACE_HALF], colors=[[40, 110, 200, 60]], fill_mode="Solid"),
        static=True,
    )
    rec.log(
        "/world/depth_setpoint",
        rr.Boxes3D.from_fields(colors=[[255, 150, 0, 90]], fill_mode="Solid"),
        static=True,
    )
    rec.log(
        "/world/trajectory",
        rr.Points3D.from_fields(radii=[0.05], colors=[[0, 120, 255]]),
        static=True,
    )
    for path, leaves in SERIES.items():
        quantity = path.rsplit("/", 1)[1]
        rec.log(
            path,
            rr.SeriesLines(
                colors=[_SERIES_STYLE[x][0] for x in leaves],
                widths=[_SERIES_STYLE[x][1] for x in leaves],
                names=[f"{quantity} {x}" for x in leaves],
            ),
            static=True,
        )
    lines = ["# REMUS 100 SITL run", "", "| key | value |", "|---|---|"]
    lines += ["| " + " | ".join(_md_escape(x) for x in kv) + " |" for kv in metadata.items()]
    rec.log(
        "/run/metadata",
        rr.TextDocument("\n".join(lines), media_type=rr.MediaType.MARKDOWN),
        static=True,
    )


def _md_escape(x: object) -> str:
    return str(x).replace("|", "\\|").replace("\n", " ")


def _plot(name: str, origin: str) -> Any:
    return rrb.TimeSeriesView(name=name, origin=origin)


def _blueprint() -> Any:
    """Layout: 3D views and events | pitch plane | yaw plane | propulsion and roll."""
    trail = rrb.VisibleTimeRange(
        "sim_time",
        start=rrb.TimeRangeBoundary.infinite(),
        end=rrb.TimeRangeBoundary.cursor_relative(),
    )
    left = rrb.Vertical(
        rrb.Horizontal(
            rrb.Spatial3DView(
                name="Vehicle (NED)",
                origin="/world",
                contents=["+ /world/**", "- /world/trajectory"],
            ),
            rrb.Spatial3DView(
                name="Trajectory (NED)",
                origin="/world",
                time_ranges=trail,
                contents=["+ /world/trajectory", "+ /world/vehicle/hull"],
            ),
        ),
        rrb.TextLogView(name="Events", origin="/", contents=["+ /events/**", "+ /status/**"]),
        rrb.TextDocumentView(name="Run", origin="/run/metadata"),
        row_shares=[3, 2, 1],
    )
    pitch = rrb.Vertical(
        _plot("Depth [m]", "/control/depth_m"),
        _plot("Pitch [deg]", "/control/pitch_deg"),
        _plot("Stern plane [deg]", "/control/stern_plane_deg"),
        name="Pitch plane",
    )
    yaw = rrb.Vertical(
        _plot("Heading [deg]", "/control/heading_deg"),
        _plot("Yaw rate [deg/s]", "/control/yaw_rate_deg_s"),
        _plot("Rudder [deg]", "/control/rudder_deg"),
        name="Yaw plane",
    )
    prop = rrb.Vertical(
        _plot("Propeller [rpm]", "/control/rpm"),
        _plot("Speed u [m/s]", "/control/speed_m_s"),
        _plot("Roll [deg]", "/control/roll_deg"),
        name="Propulsion and roll",
    )
    return rrb.Blueprint(
        rrb.Horizontal(left, pitch, yaw, prop, column_shares=[3, 2, 2, 2]),
        rrb.TimePanel(timeline="sim_time"),
        collapse_panels=True,
    )
