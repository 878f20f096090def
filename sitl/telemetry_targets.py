"""Target telemetry: what the vehicle is trying to do, echoed the way ArduSub reports it.

POSITION_TARGET_GLOBAL_INT / POSITION_TARGET_LOCAL_NED / ATTITUDE_TARGET echo the *accepted
setpoints* (depth target, heading target, yaw-rate target, pitch setpoint), so a client can
confirm a setpoint by its echo; NAV_CONTROLLER_OUTPUT carries the controller's view (nav_pitch
= the smoothed pitch reference theta_d the inner loop tracks, alt_error, bearings). None of
these is sent in MANUAL. Inputs are SI and radians; the encodings are MAVLink's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

if TYPE_CHECKING:
    from sitl.telemetry import Snapshot

MODE_MANUAL = 19
#: ATTITUDE_TARGET type_mask bits: body roll / pitch / yaw rate ignored, attitude ignored.
ATT_ROLL_RATE_IGNORE, ATT_PITCH_RATE_IGNORE, ATT_YAW_RATE_IGNORE = 1, 2, 4
ATT_ATTITUDE_IGNORE = 128


@dataclass(frozen=True, slots=True, kw_only=True)
class Targets:
    """What the vehicle is trying to do (for POSITION_TARGET_* / NAV_CONTROLLER_OUTPUT)."""

    depth: float | None  # m, None when depth is not controlled
    pitch: float | None  # rad (the smoothed pitch reference theta_d, also in depth mode)
    heading: float | None  # rad (the heading setpoint)
    yaw_rate: float | None  # rad/s
    speed: float | None  # m/s
    rpm: float  # rpm command


@dataclass(frozen=True, slots=True, kw_only=True)
class AutoTarget:
    """AUTO guidance for NAV_CONTROLLER_OUTPUT / POSITION_TARGET_GLOBAL_INT (SI, radians).

    ``lat_e7``/``lon_e7`` are the current target's position (None when the item has none, e.g.
    surfacing); ``cross_track`` is + to starboard of the leg.
    """

    lat_e7: int | None
    lon_e7: int | None
    depth: float
    nav_bearing: float
    target_bearing: float
    wp_dist: float
    cross_track: float


def wrap_pi(a: float) -> float:
    """An angle wrapped to [-pi, pi) (rad)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _target_mask(t: Targets) -> int:
    mask = 1 | 2 | 8 | 16 | 32 | 64 | 128 | 256
    mask |= 0 if t.depth is not None else 4
    mask |= 0 if t.heading is not None else 1024
    return mask | (0 if t.yaw_rate is not None else 2048)


def position_target_global_int(sn: Snapshot) -> Any:
    """POSITION_TARGET_GLOBAL_INT from a snapshot; in AUTO lat/lon are the current target's."""
    t = sn.targets
    if sn.mode == MODE_MANUAL:
        return None
    mask, lat, lon = _target_mask(t), sn.lat_e7, sn.lon_e7
    a = sn.auto
    if a is not None and a.lat_e7 is not None and a.lon_e7 is not None:
        mask, lat, lon = mask & ~3, a.lat_e7, a.lon_e7  # x/y valid: the waypoint
    return mavlink.MAVLink_position_target_global_int_message(
        sn.time_boot_ms, 6, mask, lat, lon,
        -(t.depth if t.depth is not None else 0.0), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        wrap_pi(t.heading or 0.0), t.yaw_rate or 0.0,
    )  # fmt: skip


def position_target_local_ned(sn: Snapshot) -> Any:
    """POSITION_TARGET_LOCAL_NED from a snapshot."""
    t, s = sn.targets, sn.state
    if sn.mode == MODE_MANUAL:
        return None
    return mavlink.MAVLink_position_target_local_ned_message(
        sn.time_boot_ms, 1, _target_mask(t), s[6], s[7],
        t.depth if t.depth is not None else 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        wrap_pi(t.heading or 0.0), t.yaw_rate or 0.0,
    )  # fmt: skip


def attitude_target(sn: Snapshot, *, pitch_setpoint: float | None = None) -> Any:
    """ATTITUDE_TARGET from a snapshot: the accepted pitch setpoint and heading target.

    Args:
        sn: the snapshot.
        pitch_setpoint: the accepted pitch setpoint (rad) while the vertical channel holds a
            pitch (GUIDED SET_ATTITUDE_TARGET, STABILIZE); None otherwise, and then the
            quaternion carries the pitch reference (in depth modes the depth loop's demand).

    The quaternion is zyx Euler (roll 0, pitch, heading target); ``body_yaw_rate`` is the
    yaw-rate target; ``thrust`` is the propeller command as a fraction of max rpm.
    """
    t = sn.targets
    if sn.mode == MODE_MANUAL:
        return None
    pitch = pitch_setpoint if pitch_setpoint is not None else t.pitch
    th, psi = (pitch or 0.0) * 0.5, (t.heading or 0.0) * 0.5
    q = [math.cos(th) * math.cos(psi), -math.sin(th) * math.sin(psi),
         math.sin(th) * math.cos(psi), math.cos(th) * math.sin(psi)]  # fmt: skip
    mask = ATT_ROLL_RATE_IGNORE | ATT_PITCH_RATE_IGNORE
    mask |= 0 if pitch is not None else ATT_ATTITUDE_IGNORE
    mask |= 0 if t.yaw_rate is not None else ATT_YAW_RATE_IGNORE
    return mavlink.MAVLink_attitude_target_message(
        sn.time_boot_ms, mask, q, 0.0, 0.0, t.yaw_rate or 0.0, abs(t.rpm) / sn.rpm_max
    )


def nav_controller_output(sn: Snapshot) -> Any:
    """NAV_CONTROLLER_OUTPUT from a snapshot (bearings in deg 0..359).

    nav_pitch = the smoothed pitch reference (deg); alt_error = depth - target depth (= target
    alt - alt, as ArduPilot); in AUTO also the bearing to and distance from the current target
    and the cross-track error (m).
    """
    t, s = sn.targets, sn.state
    if sn.mode == MODE_MANUAL:
        return None
    alt_error = float(s[8]) - t.depth if t.depth is not None else 0.0
    aspd_error = (t.speed - float(s[0])) if t.speed is not None else 0.0
    nav = round(math.degrees(t.heading if t.heading is not None else float(s[11]))) % 360
    target, wp_dist, xtrack = nav, 0, 0.0
    a = sn.auto
    if a is not None:
        target = round(math.degrees(a.target_bearing)) % 360
        wp_dist, xtrack = min(round(a.wp_dist), 65535), a.cross_track
    return mavlink.MAVLink_nav_controller_output_message(
        0.0, math.degrees(t.pitch or 0.0), nav, target, wp_dist, alt_error, aspd_error, xtrack
    )
