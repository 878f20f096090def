"""Rerun recording sink: every SITL run leaves an ``.rrd`` file laid out like the paper's figures.

This package is the only part of ``sitl`` that imports rerun. ``record`` is called once per
physics step and only appends to buffers (about 1 us); the rows go to the file with ``send_columns``
when a wall-clock second has passed or the buffer is full, so a real-time run sends once per
simulated second and a fast run sends in larger batches (issue 5: logging must not slow the loop).

Entities (timelines ``sim_time`` = k*dt as a duration, ``wall_time`` = exact ns timestamps).
Each plot is one vector ``Scalars`` entity; its series, in order, are listed in ``SERIES``:

==========================  ==============================================================
``/control/depth_m``        setpoint (raw, NaN when the channel is inactive), desired (z_d,
                            the smoothed reference the loop tracks; NaN when inactive), actual
``/control/pitch_deg``      setpoint (PITCH mode), desired (theta_d), actual (theta)
``/control/heading_deg``    setpoint [0, 360); desired (psi_d), actual (psi) within 180 deg of it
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

Modules: ``files`` (file name, writability check, ``RecordingError``), ``columns`` (buffered
rows to plot columns, no rerun), ``scene`` (3D scene), ``blueprint`` (static content and
layout), ``recorder`` (``Recorder``, loaded lazily), ``null`` (``NullRecorder``, no rerun).
"""

from __future__ import annotations

from typing import Any

from sitl.recording.columns import SERIES
from sitl.recording.files import MIN_FREE_BYTES, RecordingError, default_recording_path
from sitl.recording.null import NullRecorder

#: Names whose module imports rerun (~0.3 s): loaded on first use, so that a run with
#: recording off (NullRecorder) never imports rerun at all.
_RERUN_NAMES = frozenset({"APPLICATION_ID", "CAPACITY_ROWS", "FLUSH_WALL_S", "POSE_RATE_HZ",
                          "Recorder"})  # fmt: skip


def __getattr__(name: str) -> Any:
    if name in _RERUN_NAMES:
        from sitl.recording import recorder

        return getattr(recorder, name)
    raise AttributeError(f"module 'sitl.recording' has no attribute {name!r}")


__all__ = [
    "APPLICATION_ID",
    "CAPACITY_ROWS",
    "FLUSH_WALL_S",
    "MIN_FREE_BYTES",
    "POSE_RATE_HZ",
    "SERIES",
    "NullRecorder",
    "Recorder",
    "RecordingError",
    "default_recording_path",
]
