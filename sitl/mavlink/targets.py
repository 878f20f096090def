"""Target telemetry: what the vehicle is trying to do, echoed the way ArduSub reports it.

POSITION_TARGET_GLOBAL_INT / POSITION_TARGET_LOCAL_NED / ATTITUDE_TARGET echo the *accepted
setpoints* (depth target, heading target, yaw-rate target, pitch setpoint), so a client can
confirm a setpoint by its echo; NAV_CONTROLLER_OUTPUT carries the controller's view (nav_pitch
= the smoothed pitch reference theta_d the inner loop tracks, alt_error, bearings). None of
these is sent in MANUAL. Inputs are SI and radians; the encodings are MAVLink's.
"""

from __future__ import annotations

import math

from sitl.mavlink.framing import Values
from sitl.mavlink.snapshot import Snapshot
from sitl.mavlink.status_values import (
    MODE_MANUAL,
    nav_controller_output_values,
    position_target_global_int_values,
    position_target_local_ned_values,
)

#: ATTITUDE_TARGET type_mask bits: body roll / pitch / yaw rate ignored, attitude ignored.
ATT_ROLL_RATE_IGNORE, ATT_PITCH_RATE_IGNORE, ATT_YAW_RATE_IGNORE = 1, 2, 4
ATT_ATTITUDE_IGNORE = 128


def nan_if_none(v: float | None) -> float:
    """An unset target (None) as ``status_values`` takes it: NaN."""
    return math.nan if v is None else v


def position_target_global_int(sn: Snapshot) -> Values | None:
    """POSITION_TARGET_GLOBAL_INT from a snapshot; in AUTO lat/lon are the current target's."""
    if sn.mode == MODE_MANUAL:
        return None
    t, a = sn.targets, sn.auto
    waypoint = a is not None and a.lat_e7 is not None and a.lon_e7 is not None
    return position_target_global_int_values(
        sn.time_boot_ms, sn.lat_e7, sn.lon_e7, nan_if_none(t.depth), nan_if_none(t.heading),
        nan_if_none(t.yaw_rate), waypoint, a.lat_e7 if waypoint else 0,
        a.lon_e7 if waypoint else 0,
    )  # fmt: skip


def position_target_local_ned(sn: Snapshot) -> Values | None:
    """POSITION_TARGET_LOCAL_NED from a snapshot."""
    if sn.mode == MODE_MANUAL:
        return None
    t = sn.targets
    depth, heading, yaw_rate = nan_if_none(t.depth), nan_if_none(t.heading), nan_if_none(t.yaw_rate)
    return position_target_local_ned_values(sn.time_boot_ms, sn.state, depth, heading, yaw_rate)


def attitude_target(sn: Snapshot) -> Values | None:
    """ATTITUDE_TARGET from a snapshot: the accepted pitch setpoint and heading target.

    The pitch is the accepted pitch setpoint while the vertical channel holds a pitch
    (GUIDED SET_ATTITUDE_TARGET, STABILIZE), otherwise the pitch reference (in depth modes the
    depth loop's demand). The quaternion is zyx Euler (roll 0, pitch, heading target);
    ``body_yaw_rate`` is the yaw-rate target; ``thrust`` is the propeller command as a fraction
    of max rpm.
    """
    t = sn.targets
    if sn.mode == MODE_MANUAL:
        return None
    pitch = t.pitch_setpoint if t.pitch_setpoint is not None else t.pitch
    th, psi = (pitch or 0.0) * 0.5, (t.heading or 0.0) * 0.5
    q = [math.cos(th) * math.cos(psi), -math.sin(th) * math.sin(psi),
         math.sin(th) * math.cos(psi), math.cos(th) * math.sin(psi)]  # fmt: skip
    mask = ATT_ROLL_RATE_IGNORE | ATT_PITCH_RATE_IGNORE
    mask |= 0 if pitch is not None else ATT_ATTITUDE_IGNORE
    mask |= 0 if t.yaw_rate is not None else ATT_YAW_RATE_IGNORE
    return (sn.time_boot_ms, mask, q, 0.0, 0.0, t.yaw_rate or 0.0, abs(t.rpm) / sn.rpm_max)


def nav_controller_output(sn: Snapshot) -> Values | None:
    """NAV_CONTROLLER_OUTPUT from a snapshot (``status_values.nav_controller_output_values``)."""
    if sn.mode == MODE_MANUAL:
        return None
    t, a = sn.targets, sn.auto
    return nav_controller_output_values(
        sn.state, nan_if_none(t.depth), nan_if_none(t.pitch), nan_if_none(t.heading),
        nan_if_none(t.speed), a is not None, 0.0 if a is None else a.target_bearing,
        0.0 if a is None else a.wp_dist, 0.0 if a is None else a.cross_track,
    )  # fmt: skip
