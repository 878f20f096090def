"""Target telemetry: what the vehicle is trying to do, echoed the way ArduSub reports it.

POSITION_TARGET_GLOBAL_INT / POSITION_TARGET_LOCAL_NED / ATTITUDE_TARGET echo the *accepted
setpoints* (depth target, heading target, yaw-rate target, pitch setpoint), so a client can
confirm a setpoint by its echo; NAV_CONTROLLER_OUTPUT carries the controller's view (nav_pitch
= the smoothed pitch reference theta_d the inner loop tracks, alt_error, bearings). None of
these is sent in MANUAL. Inputs are SI and radians; the encodings are MAVLink's.
"""

from __future__ import annotations

import math

from autopilot.state import I_PSI, I_U, I_X, I_Y, I_Z
from sitl.mavlink.framing import Values
from sitl.mavlink.snapshot import Snapshot
from sitl.mavlink.status_values import (
    MODE_MANUAL,
    attitude_target_values,
    nav_controller_output_values,
    position_target_global_int_values,
    position_target_local_ned_values,
)
from sitl.mavlink.status_values import nan_if_none as opt


def position_target_global_int(sn: Snapshot) -> Values | None:
    """POSITION_TARGET_GLOBAL_INT from a snapshot; in AUTO lat/lon are the current target's."""
    if sn.mode == MODE_MANUAL:
        return None
    t, a = sn.targets, sn.auto
    lat = lon = math.nan
    if a is not None and a.lat_e7 is not None and a.lon_e7 is not None:
        lat, lon = a.lat_e7, a.lon_e7
    return position_target_global_int_values(sn.time_boot_ms, sn.lat_e7, sn.lon_e7, lat, lon,
                                             opt(t.depth), opt(t.heading),
                                             opt(t.yaw_rate))  # fmt: skip


def position_target_local_ned(sn: Snapshot) -> Values | None:
    """POSITION_TARGET_LOCAL_NED from a snapshot."""
    if sn.mode == MODE_MANUAL:
        return None
    t, s = sn.targets, sn.state
    return position_target_local_ned_values(sn.time_boot_ms, s[I_X], s[I_Y], opt(t.depth),
                                            opt(t.heading), opt(t.yaw_rate))  # fmt: skip


def attitude_target(sn: Snapshot) -> Values | None:
    """ATTITUDE_TARGET from a snapshot: the accepted pitch setpoint and heading target.

    The pitch is the accepted pitch setpoint while the vertical channel holds a pitch
    (GUIDED SET_ATTITUDE_TARGET, STABILIZE), otherwise the pitch reference (in depth modes the
    depth loop's demand). The quaternion is zyx Euler (roll 0, pitch, heading target);
    ``body_yaw_rate`` is the yaw-rate target; ``thrust`` is the propeller command as a fraction
    of max rpm.
    """
    if sn.mode == MODE_MANUAL:
        return None
    t = sn.targets
    return attitude_target_values(sn.time_boot_ms, opt(t.pitch_setpoint), opt(t.pitch),
                                  opt(t.heading), opt(t.yaw_rate), t.rpm,
                                  sn.rpm_max)  # fmt: skip


def nav_controller_output(sn: Snapshot) -> Values | None:
    """NAV_CONTROLLER_OUTPUT from a snapshot (bearings in deg 0..359).

    nav_pitch = the smoothed pitch reference (deg); alt_error = depth - target depth (= target
    alt - alt, as ArduPilot); in AUTO also the bearing to and distance from the current target
    and the cross-track error (m).
    """
    if sn.mode == MODE_MANUAL:
        return None
    t, s, a = sn.targets, sn.state, sn.auto
    auto = (True, a.target_bearing, a.wp_dist, a.cross_track) if a is not None else (
        False, 0.0, 0.0, 0.0)  # fmt: skip
    return nav_controller_output_values(float(s[I_Z]), float(s[I_U]), float(s[I_PSI]),
                                        opt(t.depth), opt(t.speed), opt(t.heading),
                                        opt(t.pitch), *auto)  # fmt: skip
