"""Rerun recording sink: every SITL run leaves an ``.rrd`` file laid out like the paper's figures.

This package is the only part of ``sitl`` that imports rerun. The engine writes each physics
step's row into a block of the recorder's (``rows``; ``record`` writes a step given as values
into the same block); the rows go to the file in large chunks
(``FILE_CHUNK_SIM_S`` of simulation or ``FILE_WALL_S`` of wall time) and, with a live view
(``--view``, ``--connect``), to the viewer every ``LIVE_WALL_S`` through a worker thread that
never blocks the loop; ``remus-sitl --record-process`` does that in a recording process of
its own (``process``). ``--record-hz N`` keeps the series at N Hz, with
events, mode/arming changes and setpoint steps at their exact steps (``decimate``).

Entities (timelines ``sim_time`` = k*dt as a duration, ``wall_time`` = exact ns timestamps;
the 3D scene is on ``sim_time`` only). Each plot is one vector ``Scalars`` entity; its series,
in order, are listed in ``SERIES``:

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
``/world/...``              NED 3D scene (``scene``, ``world``): vehicle position, attitude,
                            hull mesh, fins at the applied angles, chase-camera frame, trail,
                            water surface, depth-setpoint square, mission, seafloor, current
``/run/metadata``           static markdown: vehicle file, gains, version, command line, rate
==========================  ==============================================================

Modules (those marked * import no rerun): ``files``* (file name, writability check,
``RecordingError``), ``columns``* (buffered rows to plot columns), ``buffer``* (the rows not
yet in the file), ``rows``* (the block of rows the engine writes itself), ``decimate``*
(which steps a decimated recording keeps), ``hull``* (hull mesh and fins), ``plan``*
(mission items to a path), ``target``* (``--view``/``--connect`` targets), ``options``*
(``RecorderConfig``, the flags), ``null``* (``NullRecorder``), ``writer``* (the back end:
the buffer, its sends, the rerun side), ``process``* (the back end in a recording process of
its own, ``child``* its entry point), ``scene`` (3D rows), ``world``
(mission, seafloor, current), ``batch`` (rows to one sink), ``outlet`` (file and live sinks),
``live`` (viewer spawn, live stream), ``blueprint`` (static content and layout), ``recorder``
(``Recorder``, loaded lazily).
"""

from __future__ import annotations

from typing import Any

from sitl.recording.decimate import stride
from sitl.recording.files import MIN_FREE_BYTES, RecordingError, default_recording_path
from sitl.recording.null import NullRecorder
from sitl.recording.options import (
    APPLICATION_ID,
    RecorderConfig,
    add_arguments,
    check_arguments,
    config_from_args,
    quiet_rerun_connection_logs,
)
from sitl.recording.plan import (
    FenceOutlines,
    MissionPath,
    fence_outlines,
    mission_path,
    seafloor_arrays,
)
from sitl.recording.target import (
    DEFAULT_VIEW_PORT,
    RERUN_QUIET_LOG,
    LiveTarget,
    connect_target,
    view_target,
)

#: The recorder's names, loaded on first use. The recorder imports no rerun itself: rerun
#: (~0.3 s) loads on a thread once a recording has taken its first steps (``recorder``), and
#: never in a run with recording off (NullRecorder).
_RECORDER_NAMES = frozenset(
    {"FILE_CHUNK_SIM_S", "FILE_WALL_S", "FLUSH_WALL_S", "LIVE_WALL_S",
     "POSE_RATE_HZ", "Recorder"}
)  # fmt: skip
_LIVE_NAMES = frozenset({"find_viewer"})


def __getattr__(name: str) -> Any:
    if name == "SERIES":  # the plot layout: loads the autopilot's packing (numba)
        from sitl.recording.columns import SERIES

        return SERIES
    if name in _RECORDER_NAMES:
        from sitl.recording import recorder

        return getattr(recorder, name)
    if name in _LIVE_NAMES:
        from sitl.recording import live

        return getattr(live, name)
    raise AttributeError(f"module 'sitl.recording' has no attribute {name!r}")


__all__ = [
    "APPLICATION_ID",
    "DEFAULT_VIEW_PORT",
    "FILE_CHUNK_SIM_S",
    "FILE_WALL_S",
    "FLUSH_WALL_S",
    "LIVE_WALL_S",
    "MIN_FREE_BYTES",
    "POSE_RATE_HZ",
    "RERUN_QUIET_LOG",
    "SERIES",
    "FenceOutlines",
    "LiveTarget",
    "MissionPath",
    "NullRecorder",
    "Recorder",
    "RecorderConfig",
    "RecordingError",
    "add_arguments",
    "check_arguments",
    "config_from_args",
    "connect_target",
    "default_recording_path",
    "fence_outlines",
    "find_viewer",
    "mission_path",
    "quiet_rerun_connection_logs",
    "seafloor_arrays",
    "stride",
    "view_target",
]
