"""Buffered rows to plot columns: setpoint table, scalar series and exact-ns time columns.

Pure numpy (no rerun). A buffered row holds ``ROW`` scalars besides the 15-entry state: t (s),
wall offset (ns), delta_s, delta_r (rad), n (rpm), z_d (m), theta_d, psi_d (rad), r_d (rad/s),
decoded at a send from the packed controller states the recorder kept (``buffered_rows``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

from autopilot.layout import (
    A_DELTA_R_CMD,
    A_DELTA_S_CMD,
    A_N_CMD,
    A_PSI_D,
    A_R_D,
    A_THETA_D,
    A_Z_D,
    N_AP,
)
from autopilot.state import N_STATE

#: Per-row scalars besides the state: t, wall offset ns, delta_s, delta_r, n, z_d, theta_d,
#: psi_d, r_d.
ROW = 9
_NAN = math.nan
#: Where a row's command (delta_s, delta_r, n; as ``layout.command_of`` reads them) and
#: references (z_d, theta_d, psi_d, r_d) are in the packed controller state.
_CMD = (A_DELTA_S_CMD, A_DELTA_R_CMD, A_N_CMD)
_REFS = (A_Z_D, A_THETA_D, A_PSI_D, A_R_D)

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


def ns(t_s: npt.NDArray[np.float64]) -> npt.NDArray[np.timedelta64]:
    """Seconds to exact integer-ns durations (a float TimeColumn converts 50x slower)."""
    return np.round(t_s * 1e9).astype(np.int64).astype("timedelta64[ns]")


def packed_row(command: Any, refs: Any) -> npt.NDArray[np.float64]:
    """A packed controller state holding what a row records: the command and the references.

    Args:
        command: ``ActuatorCommand`` (delta_s, delta_r rad, n rpm).
        refs: Anything with ``z_d`` (m), ``theta_d``, ``psi_d`` (rad), ``r_d`` (rad/s), e.g.
            an ``AutopilotState``.

    Returns:
        ``N_AP`` floats, NaN in the fields a row does not record.
    """
    v = [_NAN] * N_AP
    for i, x in zip(_CMD, (command.delta_s, command.delta_r, command.n), strict=True):
        v[i] = x
    for i, x in zip(_REFS, (refs.z_d, refs.theta_d, refs.psi_d, refs.r_d), strict=True):
        v[i] = x
    return np.array(v, dtype=np.float64)


def buffered_rows(
    t: list[float],
    wall_ns: list[int],
    states: bytearray,
    ctls: bytearray,
    first_cmd: Any,
    cmds: list[tuple[int, Any]],
    *,
    w0_ns: int,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """The row table (n x ``ROW``) and the states (n x 15) of n buffered steps.

    Args:
        t: Simulated time of each row (s).
        wall_ns: Wall clock of each row (ns).
        states: The rows' 15-entry float64 plant states, one after the other (bytes; more
            may follow, a row being added).
        ctls: The rows' packed controller states (``N_AP`` float64) likewise.
        first_cmd: Command in force at row 0: an ``ActuatorCommand``, or None for the one
            its controller state holds.
        cmds: (row, command or None) where that changed.
        w0_ns: Wall clock (ns) the wall offsets count from.

    Returns:
        (rows, states): the rows as ``ROW`` scalars, the states as n x 15; both copies (the
        buffers can grow again at once).
    """
    n = len(t)
    state = np.frombuffer(states, dtype=np.float64, count=n * N_STATE).reshape(n, N_STATE).copy()
    ctl = np.frombuffer(ctls, dtype=np.float64, count=n * N_AP).reshape(n, N_AP)
    rows = np.empty((n, ROW))
    rows[:, 0] = t
    rows[:, 1] = np.array(wall_ns, dtype=np.int64) - w0_ns
    rows[:, 2:5] = ctl[:, _CMD]
    rows[:, 5:9] = ctl[:, _REFS]
    starts, given = [0, *(row for row, _ in cmds)], [first_cmd, *(c for _, c in cmds)]
    for lo, hi, cmd in zip(starts, [*starts[1:], n], given, strict=True):
        if cmd is not None and hi > lo:
            rows[lo:hi, 2:5] = (cmd.delta_s, cmd.delta_r, cmd.n)
    return rows, state


def setpoint_row(sp: Any) -> npt.NDArray[np.float64]:
    """Setpoint values for plotting (NaN where the channel is inactive) and desired masks.

    Args:
        sp: ``Setpoint`` (SI, rad) or None (nothing in force yet: all NaN).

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


def setpoint_columns(first: Any, changes: list[Any], n: int) -> npt.NDArray[np.float64]:
    """Per-row setpoint table (n x 10) from the setpoint in force at row 0 and the changes.

    Args:
        first: Setpoint in force at row 0 (or None).
        changes: ``(row, setpoint, mode, armed)`` for each row where one of them changed.
        n: Number of rows.

    Returns:
        One ``setpoint_row`` per row.
    """
    starts, table = [0], [setpoint_row(first)]
    prev = first
    for row, sp, *_ in changes:
        if sp is prev or sp == prev:
            continue
        starts.append(row)
        table.append(setpoint_row(sp))
        prev = sp
    lengths = np.diff([*starts, n])
    return np.repeat(np.array(table), lengths, axis=0)


def near_setpoint(
    angle_deg: npt.NDArray[np.float64], sp_deg: npt.NDArray[np.float64]
) -> npt.NDArray[np.float64]:
    """Headings within +-180 deg of the setpoint where one is active, else in [0, 360).

    A heading held at 0 deg then plots as small errors around 0 instead of jumping 0/360.
    """
    wrapped = angle_deg % 360.0
    near = sp_deg + (wrapped - sp_deg + 180.0) % 360.0 - 180.0
    return np.where(np.isfinite(sp_deg), near, wrapped)


def scalar_series(
    state: npt.NDArray[np.float64], rows: npt.NDArray[np.float64], sp: npt.NDArray[np.float64]
) -> dict[str, npt.NDArray[np.float64]]:
    """Plot columns (entity path -> n x len(SERIES[path])) in m, deg, deg/s, m/s, rpm.

    Args:
        state: n x 15 plant states (SI, NED, rad).
        rows: n x ``ROW`` buffered scalars.
        sp: n x 10 setpoint table from ``setpoint_columns``.

    Returns:
        The columns of each entity of ``SERIES``, in its series order.
    """
    deg, col = np.degrees, np.column_stack
    return {
        "/control/depth_m": col((sp[:, 0], rows[:, 5] * sp[:, 6], state[:, 8])),
        "/control/pitch_deg": col((sp[:, 1], deg(rows[:, 6]) * sp[:, 7], deg(state[:, 10]))),
        "/control/heading_deg": col(
            (
                sp[:, 2],
                near_setpoint(deg(rows[:, 7]), sp[:, 2]) * sp[:, 8],
                near_setpoint(deg(state[:, 11]), sp[:, 2]),
            )
        ),
        "/control/yaw_rate_deg_s": col((sp[:, 3], deg(rows[:, 8]) * sp[:, 9], deg(state[:, 5]))),
        "/control/speed_m_s": col((sp[:, 5], state[:, 0])),
        "/control/rpm": col((sp[:, 4], rows[:, 4], state[:, 14])),
        "/control/stern_plane_deg": col((deg(rows[:, 2]), deg(state[:, 12]))),
        "/control/rudder_deg": col((deg(rows[:, 3]), deg(state[:, 13]))),
        "/control/roll_deg": deg(state[:, 9:10]),
    }
