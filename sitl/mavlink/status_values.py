"""The vehicle-status telemetry: one definition, plain Python and compiled.

HEARTBEAT, SYS_STATUS, MISSION_CURRENT, EKF_STATUS_REPORT, RC_CHANNELS and the target echoes
NAV_CONTROLLER_OUTPUT, POSITION_TARGET_LOCAL_NED and POSITION_TARGET_GLOBAL_INT are functions of
a few numbers of the vehicle's state (its mode, arming, failsafes, battery, mission, targets,
guidance and RC channels) and of the state it knows. Like ``sitl.mavlink.state_values`` each
is a ``jitable`` (``autopilot.jit``): the Python encoders call it with a snapshot's values, the
compiled framer (``sitl.mavlink.state_frames``) with the numbers
``sitl.mavlink.state_telemetry.status_inputs`` packs, so both send the same bytes. A target
that is not set (None in ``sitl.core.Targets``) is NaN here. The conventions are ArduSub's
(module docs of ``encoders``, ``targets`` and ``power``).
"""

from __future__ import annotations

import math
from typing import Any

from autopilot.angles import ssa
from autopilot.jit import jitable
from autopilot.state import I_PSI, I_U, I_X, I_Y, I_Z
from sitl.mavlink.state_values import wire_int
from sitl.vehicle.modes import Mode

#: HEARTBEAT: a SUBMARINE with an ArduPilot autopilot, MAVLink version 3 (MAVLink's enums).
MAV_TYPE_SUBMARINE, MAV_AUTOPILOT_ARDUPILOTMEGA, MAVLINK_VERSION = 12, 3, 3
#: base_mode flags: CUSTOM_MODE_ENABLED | STABILIZE_ENABLED | MANUAL_INPUT_ENABLED always,
#: GUIDED_ENABLED in GUIDED and AUTO, SAFETY_ARMED when armed (ArduSub's).
BASE_MODE_FLAGS = 1 | 16 | 64
MAV_MODE_FLAG_GUIDED_ENABLED, MAV_MODE_FLAG_SAFETY_ARMED = 8, 128
MODE_GUIDED, MODE_AUTO, MODE_MANUAL = int(Mode.GUIDED), int(Mode.AUTO), int(Mode.MANUAL)
#: system_status (MAV_STATE): STANDBY disarmed, ACTIVE armed, CRITICAL in a failsafe.
MAV_STATE_STANDBY, MAV_STATE_ACTIVE, MAV_STATE_CRITICAL = 3, 4, 5
#: SYS_STATUS without a battery model (ArduPilot's BATT_MONITOR = 0): voltage, current, %.
UINT16_MAX = 65535
#: MISSION_CURRENT mission_state (MISSION_STATE) and mission_mode (1 in AUTO, 2 otherwise).
MISSION_STATE_NO_MISSION, MISSION_STATE_NOT_STARTED, MISSION_STATE_ACTIVE = 1, 2, 3
MISSION_STATE_COMPLETE = 5
#: EKF_STATUS_REPORT flags of a healthy estimate: attitude, velocities, positions, const pos.
EKF_FLAGS_OK = 1 | 2 | 4 | 8 | 16 | 32 | 256 | 512
#: POSITION_TARGET type_mask: velocities, accelerations, force ignored (+ the unset targets').
TARGET_MASK_BASE = 1 | 2 | 8 | 16 | 32 | 64 | 128 | 256
TARGET_IGNORE_Z, TARGET_IGNORE_YAW, TARGET_IGNORE_YAW_RATE = 4, 1024, 2048
TARGET_IGNORE_XY = 1 | 2
#: POSITION_TARGET coordinate frames (MAV_FRAME): LOCAL_NED 1; GLOBAL_RELATIVE_ALT_INT 6 (the
#: altitude above home, at the surface: -depth).
MAV_FRAME_LOCAL_NED, MAV_FRAME_GLOBAL_RELATIVE_ALT_INT = 1, 6
#: RC_CHANNELS: no receiver, signal strength unknown.
RSSI_UNKNOWN = 255


@jitable
def heartbeat_values(mode: int, armed: bool, failsafe: bool) -> tuple[int, ...]:
    """HEARTBEAT (base_mode 81 disarmed MANUAL, 217 armed GUIDED, as ArduSub)."""
    flags = BASE_MODE_FLAGS
    if mode in (MODE_GUIDED, MODE_AUTO):
        flags |= MAV_MODE_FLAG_GUIDED_ENABLED
    if armed:
        flags |= MAV_MODE_FLAG_SAFETY_ARMED
    status = MAV_STATE_ACTIVE if armed else MAV_STATE_STANDBY
    if failsafe:
        status = MAV_STATE_CRITICAL
    return (MAV_TYPE_SUBMARINE, MAV_AUTOPILOT_ARDUPILOTMEGA, flags, mode, status, MAVLINK_VERSION)


@jitable
def remaining_pct(remaining: float) -> int:
    """Remaining charge (%, 0..100) of a state of charge 0..1."""
    return max(0, min(100, wire_int(remaining * 100.0)))


@jitable
def battery_millivolts(voltage_v: float) -> int:
    """A pack voltage as MAVLink's uint16 mV (UINT16_MAX is "unknown", so at most one less)."""
    return min(wire_int(voltage_v * 1000.0), UINT16_MAX - 1)


@jitable
def sys_status_values(
    present: int, health: int, has_battery: bool, voltage_v: float, current_a: float,
    remaining: float,
) -> tuple[int, ...]:  # fmt: skip
    """SYS_STATUS: sensors present (= enabled) and healthy, and the battery (mV, cA, %)."""
    if has_battery:
        volts, current, pct = (battery_millivolts(voltage_v), wire_int(current_a * 100.0),
                               remaining_pct(remaining))  # fmt: skip
    else:
        volts, current, pct = UINT16_MAX, -1, -1
    return (present, present, health, 0, volts, current, pct, 0, 0, 0, 0, 0, 0)


@jitable
def mission_current_values(
    seq: int, total: int, is_active: bool, is_complete: bool
) -> tuple[int, int, int, int]:
    """MISSION_CURRENT (``total`` excludes home, as MAVLink asks)."""
    if total == 0:
        state = MISSION_STATE_NO_MISSION
    elif is_complete:
        state = MISSION_STATE_COMPLETE
    elif is_active:
        state = MISSION_STATE_ACTIVE
    else:
        state = MISSION_STATE_NOT_STARTED
    return (seq, total, state, 1 if is_active else 2)


@jitable
def ekf_ok_values() -> tuple[Any, ...]:
    """EKF_STATUS_REPORT of a perfect estimate (the default ocean): every flag, no variance."""
    return (EKF_FLAGS_OK, 0.0, 0.0, 0.0, 0.0, 0.0)


@jitable
def target_mask(depth: float, heading: float, yaw_rate: float) -> int:
    """POSITION_TARGET type_mask: what is ignored, the unset (NaN) targets among it."""
    mask = TARGET_MASK_BASE
    if math.isnan(depth):
        mask |= TARGET_IGNORE_Z
    if math.isnan(heading):
        mask |= TARGET_IGNORE_YAW
    if math.isnan(yaw_rate):
        mask |= TARGET_IGNORE_YAW_RATE
    return mask


@jitable
def _or0(v: float) -> float:
    """An unset (NaN) target as 0."""
    return 0.0 if math.isnan(v) else v


@jitable
def position_target_local_ned_values(
    time_boot_ms: int, s: Any, depth: float, heading: float, yaw_rate: float
) -> tuple[Any, ...]:
    """POSITION_TARGET_LOCAL_NED: the depth, heading and yaw-rate targets at the position now."""
    return (
        time_boot_ms, MAV_FRAME_LOCAL_NED, target_mask(depth, heading, yaw_rate), s[I_X], s[I_Y],
        _or0(depth), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, ssa(_or0(heading)), _or0(yaw_rate),
    )  # fmt: skip


@jitable
def position_target_global_int_values(
    time_boot_ms: int, lat_e7: int, lon_e7: int, depth: float, heading: float,
    yaw_rate: float, has_waypoint: bool, wp_lat_e7: int, wp_lon_e7: int,
) -> tuple[Any, ...]:  # fmt: skip
    """POSITION_TARGET_GLOBAL_INT: as LOCAL_NED; in AUTO (a waypoint) lat/lon are the target's."""
    mask, lat, lon = target_mask(depth, heading, yaw_rate), lat_e7, lon_e7
    if has_waypoint:
        mask, lat, lon = mask & ~TARGET_IGNORE_XY, wp_lat_e7, wp_lon_e7
    return (
        time_boot_ms, MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, mask, lat, lon, -_or0(depth), 0.0, 0.0,
        0.0, 0.0, 0.0, 0.0, ssa(_or0(heading)), _or0(yaw_rate),
    )  # fmt: skip


@jitable
def nav_controller_output_values(
    s: Any, depth: float, pitch: float, heading: float, speed: float, has_guidance: bool,
    target_bearing: float, wp_dist: float, cross_track: float,
) -> tuple[Any, ...]:  # fmt: skip
    """NAV_CONTROLLER_OUTPUT: the controller's view (bearings deg 0..359, errors m and m/s).

    nav_pitch is the pitch reference (deg), alt_error = depth - target depth (= target alt -
    alt, as ArduPilot); with AUTO's or a goto's guidance also the bearing to and distance from
    its target and the cross-track error.
    """
    alt_error = 0.0 if math.isnan(depth) else s[I_Z] - depth
    aspd_error = 0.0 if math.isnan(speed) else speed - s[I_U]
    nav = wire_int(math.degrees(s[I_PSI] if math.isnan(heading) else heading)) % 360
    target, dist, xtrack = nav, 0, 0.0
    if has_guidance:
        target = wire_int(math.degrees(target_bearing)) % 360
        dist, xtrack = min(wire_int(wp_dist), UINT16_MAX), cross_track
    return (0.0, math.degrees(_or0(pitch)), nav, target, dist, alt_error, aspd_error, xtrack)


@jitable
def rc_channels_values(time_boot_ms: int, count: int, channels: Any) -> tuple[int, ...]:
    """RC_CHANNELS: ``count`` channels the vehicle reads (us), 18 given (the rest 0)."""
    c = channels
    return (
        time_boot_ms, count, c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8], c[9], c[10],
        c[11], c[12], c[13], c[14], c[15], c[16], c[17], RSSI_UNKNOWN,
    )  # fmt: skip
