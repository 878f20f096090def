"""Target telemetry: what the vehicle is trying to do, echoed the way ArduSub reports it.

POSITION_TARGET_GLOBAL_INT / POSITION_TARGET_LOCAL_NED / ATTITUDE_TARGET echo the *accepted
setpoints* (depth target, heading target, yaw-rate target, pitch setpoint), so a client can
confirm a setpoint by its echo; NAV_CONTROLLER_OUTPUT carries the controller's view (nav_pitch
= the smoothed pitch reference theta_d the inner loop tracks, alt_error, bearings). None of
these is sent in MANUAL. Inputs are SI and radians; the encodings are MAVLink's.
"""

from __future__ import annotations

import math

from autopilot.angles import ssa
from autopilot.state import I_PSI, I_U, I_X, I_Y, I_Z
from sitl.core import Targets
from sitl.mavlink.framing import Values
from sitl.mavlink.snapshot import Snapshot
from sitl.vehicle.modes import Mode

MODE_MANUAL = int(Mode.MANUAL)
#: ATTITUDE_TARGET type_mask bits: body roll / pitch / yaw rate ignored, attitude ignored.
ATT_ROLL_RATE_IGNORE, ATT_PITCH_RATE_IGNORE, ATT_YAW_RATE_IGNORE = 1, 2, 4
ATT_ATTITUDE_IGNORE = 128


def _target_mask(t: Targets) -> int:
    mask = 1 | 2 | 8 | 16 | 32 | 64 | 128 | 256
    mask |= 0 if t.depth is not None else 4
    mask |= 0 if t.heading is not None else 1024
    return mask | (0 if t.yaw_rate is not None else 2048)


def position_target_global_int(sn: Snapshot) -> Values | None:
    """POSITION_TARGET_GLOBAL_INT from a snapshot; in AUTO lat/lon are the current target's."""
    t = sn.targets
    if sn.mode == MODE_MANUAL:
        return None
    mask, lat, lon = _target_mask(t), sn.lat_e7, sn.lon_e7
    a = sn.auto
    if a is not None and a.lat_e7 is not None and a.lon_e7 is not None:
        mask, lat, lon = mask & ~3, a.lat_e7, a.lon_e7  # x/y valid: the waypoint
    return (
        sn.time_boot_ms, 6, mask, lat, lon,
        -(t.depth if t.depth is not None else 0.0), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        ssa(t.heading or 0.0), t.yaw_rate or 0.0,
    )  # fmt: skip


def position_target_local_ned(sn: Snapshot) -> Values | None:
    """POSITION_TARGET_LOCAL_NED from a snapshot."""
    t, s = sn.targets, sn.state
    if sn.mode == MODE_MANUAL:
        return None
    return (
        sn.time_boot_ms, 1, _target_mask(t), s[I_X], s[I_Y],
        t.depth if t.depth is not None else 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        ssa(t.heading or 0.0), t.yaw_rate or 0.0,
    )  # fmt: skip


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
    """NAV_CONTROLLER_OUTPUT from a snapshot (bearings in deg 0..359).

    nav_pitch = the smoothed pitch reference (deg); alt_error = depth - target depth (= target
    alt - alt, as ArduPilot); in AUTO also the bearing to and distance from the current target
    and the cross-track error (m).
    """
    t, s = sn.targets, sn.state
    if sn.mode == MODE_MANUAL:
        return None
    alt_error = float(s[I_Z]) - t.depth if t.depth is not None else 0.0
    aspd_error = (t.speed - float(s[I_U])) if t.speed is not None else 0.0
    nav = round(math.degrees(t.heading if t.heading is not None else float(s[I_PSI]))) % 360
    target, wp_dist, xtrack = nav, 0, 0.0
    a = sn.auto
    if a is not None:
        target = round(math.degrees(a.target_bearing)) % 360
        wp_dist, xtrack = min(round(a.wp_dist), 65535), a.cross_track
    return (0.0, math.degrees(t.pitch or 0.0), nav, target, wp_dist, alt_error, aspd_error, xtrack)
