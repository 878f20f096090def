"""The status telemetry: one definition, plain Python and compiled.

HEARTBEAT, SYS_STATUS, MISSION_CURRENT, EKF_STATUS_REPORT (perfect navigation), the target
echoes (NAV_CONTROLLER_OUTPUT, POSITION_TARGET_LOCAL_NED, POSITION_TARGET_GLOBAL_INT,
ATTITUDE_TARGET: ``sitl.mavlink.targets``), RC_CHANNELS, BATTERY_STATUS and ArduSub's
NAMED_VALUE_FLOATs are functions of a few numbers: the mode and arming, the targets, AUTO's
guidance, the mission's progress, the battery, the fence, the RC channels, the pilot's
values and the state the vehicle knows. Each is a ``jitable`` (``autopilot.jit``) of those
numbers, as the state-derived messages are (``sitl.mavlink.state_values``): the Python encoders
call them with a snapshot's fields, and the compiled framer (``sitl.mavlink.state_frames``)
with the same numbers packed into one vector (``U_*``; ``sitl.mavlink.state_telemetry``
packs it), so both give the same wire values. A value that can be absent (a target not
controlled, no battery model) is NaN. They return each message's wire values
(``sitl.mavlink.framing``; arrays as tuples).
"""

from __future__ import annotations

import math
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from autopilot.angles import ssa
from autopilot.jit import jitable
from sitl.vehicle.modes import Mode

_M = mavlink
#: SYS_STATUS sensor bits (present = enabled = healthy): gyro, accel, mag, abs pressure, GPS
#: (position source: simulated navigation), rate/attitude/yaw/depth/xy control, motors,
#: geofence, AHRS, battery, pre-arm check.
SENSOR_BITS = (
    1 | 2 | 4 | 8 | 32 | 0x400 | 0x800 | 0x1000 | 0x2000 | 0x4000 | 0x8000 | 0x100000 | 0x200000
    | 0x2000000 | 0x10000000
)  # fmt: skip
SENSOR_BATTERY: int = _M.MAV_SYS_STATUS_SENSOR_BATTERY
#: The geofence's bit: present always, enabled while a fence is on, unhealthy while breached.
SENSOR_GEOFENCE: int = _M.MAV_SYS_STATUS_GEOFENCE
EKF_FLAGS_OK = 1 | 2 | 4 | 8 | 16 | 32 | 256 | 512
MAV_STATE_STANDBY: int = _M.MAV_STATE_STANDBY
MAV_STATE_ACTIVE: int = _M.MAV_STATE_ACTIVE
MAV_STATE_CRITICAL: int = _M.MAV_STATE_CRITICAL
MAV_TYPE_SUBMARINE: int = _M.MAV_TYPE_SUBMARINE
MAV_AUTOPILOT_ARDUPILOTMEGA: int = _M.MAV_AUTOPILOT_ARDUPILOTMEGA
MAVLINK_VERSION = 3
SAFETY_ARMED: int = _M.MAV_MODE_FLAG_SAFETY_ARMED
GUIDED_ENABLED: int = _M.MAV_MODE_FLAG_GUIDED_ENABLED
#: HEARTBEAT base_mode flags, the ArduSub way: CUSTOM_MODE_ENABLED | STABILIZE_ENABLED |
#: MANUAL_INPUT_ENABLED always, GUIDED_ENABLED in AUTO, GUIDED, CIRCLE and POSHOLD (ArduSub's
#: ``GCS_MAVLINK_Sub::base_mode``), SAFETY_ARMED when armed.
BASE_MODE_FLAGS: int = (_M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | _M.MAV_MODE_FLAG_STABILIZE_ENABLED
                        | _M.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED)  # fmt: skip
MODE_AUTO, MODE_GUIDED = int(Mode.AUTO), int(Mode.GUIDED)
MODE_CIRCLE, MODE_POSHOLD = int(Mode.CIRCLE), int(Mode.POSHOLD)
MODE_MANUAL = int(Mode.MANUAL)
MISSION_STATE_NO_MISSION: int = _M.MISSION_STATE_NO_MISSION
MISSION_STATE_NOT_STARTED: int = _M.MISSION_STATE_NOT_STARTED
MISSION_STATE_ACTIVE: int = _M.MISSION_STATE_ACTIVE
MISSION_STATE_COMPLETE: int = _M.MISSION_STATE_COMPLETE
#: POSITION_TARGET_* type_mask: position x, y, velocities and accelerations ignored always;
#: z, yaw, yaw rate ignored when not controlled.
TARGET_IGNORE = 1 | 2 | 8 | 16 | 32 | 64 | 128 | 256
TARGET_Z_IGNORE, TARGET_YAW_IGNORE, TARGET_YAW_RATE_IGNORE = 4, 1024, 2048
MAV_FRAME_LOCAL_NED, MAV_FRAME_GLOBAL_RELATIVE_ALT_INT = 1, 6
#: ATTITUDE_TARGET type_mask bits: body roll / pitch / yaw rate ignored, attitude ignored.
ATT_ROLL_RATE_IGNORE, ATT_PITCH_RATE_IGNORE, ATT_YAW_RATE_IGNORE = 1, 2, 4
ATT_ATTITUDE_IGNORE = 128
UINT16_MAX, INT16_MAX = 65535, 32767
#: hJ (the unit of BATTERY_STATUS.energy_consumed) per W*h.
HJ_PER_WH = 36.0
MAV_BATTERY_FUNCTION_ALL: int = _M.MAV_BATTERY_FUNCTION_ALL
MAV_BATTERY_TYPE_LION: int = _M.MAV_BATTERY_TYPE_LION
#: BATTERY_STATUS charge_state by failsafe level (0 none, 1 low, 2 critical), and empty.
CHARGE_OK: int = _M.MAV_BATTERY_CHARGE_STATE_OK
CHARGE_LOW: int = _M.MAV_BATTERY_CHARGE_STATE_LOW
CHARGE_CRITICAL: int = _M.MAV_BATTERY_CHARGE_STATE_CRITICAL
CHARGE_EMERGENCY: int = _M.MAV_BATTERY_CHARGE_STATE_EMERGENCY
RSSI_UNKNOWN = 255
#: RC_CHANNELS carries 18 channels.
RC_CHANNELS = 18
#: ArduSub's NAMED_VALUE_FLOATs that exist here (with a pilot: all four; without: RTF).
NAMED_VALUES = (b"RTF", b"PilotGain", b"InputHold", b"RollPitch")

#: The status vector (float64; NaN: absent): mode, arming, failsafe; the targets
#: (``sitl.core.Targets``); AUTO's guidance (present, the target's lat/lon degE7 or NaN,
#: bearing rad, distance m, cross-track m); the mission (seq, total, running, complete); the
#: battery (present, V, A, mAh, Wh, charge 0..1, s to empty or NaN, level, empty); the fence
#: (on, breached bits); the navigation's SYS_STATUS bits (the DVL present, the sensors not
#: valid); the pilot (present, gain, input hold, roll/pitch), the RTF; the RC channels (count,
#: then 18).
U_MODE, U_ARMED, U_FAILSAFE = 0, 1, 2
U_T_DEPTH, U_T_PITCH, U_T_PITCH_SP, U_T_HEADING, U_T_YAW_RATE, U_T_SPEED, U_T_RPM = range(3, 10)
U_AUTO, U_AUTO_LAT, U_AUTO_LON, U_AUTO_BEARING, U_AUTO_WP_DIST, U_AUTO_XTRACK = range(10, 16)
U_M_SEQ, U_M_TOTAL, U_M_ACTIVE, U_M_COMPLETE = range(16, 20)
U_B, U_B_V, U_B_A, U_B_MAH, U_B_WH, U_B_CHARGE, U_B_LEFT_S, U_B_LEVEL, U_B_EMPTY = range(20, 29)
U_F_ON, U_F_BREACHED, U_NAV_DVL, U_NAV_BAD = range(29, 33)
U_P, U_P_GAIN, U_P_HOLD, U_P_ROLL_PITCH, U_RTF = range(33, 38)
U_RC_N = 38
U_RC = 39
N_STATUS = U_RC + RC_CHANNELS


def nan_if_none(v: float | None) -> float:
    """An optional value as the value functions take it: NaN when absent."""
    return math.nan if v is None else v


@jitable
def _is_set(v: float) -> bool:
    """A value that is there (not NaN: absent)."""
    return not math.isnan(v)


@jitable
def _or0(v: float) -> float:
    """``v or 0.0`` of an optional float: 0.0 when absent (NaN) or zero (-0.0 too)."""
    return v if _is_set(v) and v != 0.0 else 0.0


@jitable
def base_mode(mode: int, armed: bool) -> int:
    """HEARTBEAT base_mode (81 disarmed MANUAL, 217 armed GUIDED or POSHOLD, as ArduSub)."""
    flags = BASE_MODE_FLAGS
    if mode in (MODE_AUTO, MODE_GUIDED, MODE_CIRCLE, MODE_POSHOLD):
        flags |= GUIDED_ENABLED
    return flags | (SAFETY_ARMED if armed else 0)


@jitable
def heartbeat_values(mode: int, armed: bool, failsafe: bool) -> tuple[int, ...]:
    """HEARTBEAT: a SUBMARINE with an ArduPilot autopilot; CRITICAL in a failsafe, ACTIVE armed."""
    status = MAV_STATE_CRITICAL if failsafe else (MAV_STATE_ACTIVE if armed else MAV_STATE_STANDBY)
    return (MAV_TYPE_SUBMARINE, MAV_AUTOPILOT_ARDUPILOTMEGA, base_mode(mode, armed), mode, status,
            MAVLINK_VERSION)  # fmt: skip


@jitable
def remaining_pct(charge: float) -> int:
    """Remaining charge (%, 0..100) of a state of charge 0..1."""
    return max(0, min(100, round(charge * 100.0)))


@jitable
def sys_status_battery_values(
    present: bool, voltage_v: float, current_a: float, charge: float
) -> tuple[int, int, int]:
    """SYS_STATUS voltage_battery (mV), current_battery (cA), battery_remaining (%)."""
    if not present:
        return (UINT16_MAX, -1, -1)
    return (min(round(voltage_v * 1000.0), UINT16_MAX - 1), round(current_a * 100.0),
            remaining_pct(charge))  # fmt: skip


@jitable
def sys_status_values(
    battery: tuple[int, int, int], battery_present: bool, battery_level: int,
    battery_empty: bool, fence_on: int, fence_breached: int, nav_dvl: int, nav_bad: int,
) -> tuple[int, ...]:  # fmt: skip
    """SYS_STATUS: the sensors (the navigation's DVL and health), the battery, the fence.

    ``battery`` is ``sys_status_battery_values``; its bit is unhealthy at a failsafe level
    (low, critical) or empty; the geofence's is enabled while a fence is on, unhealthy while
    one is breached.
    """
    present = health = SENSOR_BITS | nav_dvl
    health &= ~nav_bad
    if not battery_present:
        present &= ~SENSOR_BATTERY
        health &= ~SENSOR_BATTERY
    elif battery_level != 0 or battery_empty:
        health &= ~SENSOR_BATTERY
    enabled = present if fence_on else present & ~SENSOR_GEOFENCE
    if fence_breached:
        health &= ~SENSOR_GEOFENCE
    volts, current, remaining = battery
    return (present, enabled, health, 0, volts, current, remaining, 0, 0, 0, 0, 0, 0)


@jitable
def mission_current_values(seq: int, total: int, active: bool, complete: bool) -> tuple[int, ...]:
    """MISSION_CURRENT (``total`` excludes home, as MAVLink asks)."""
    if total == 0:
        state = MISSION_STATE_NO_MISSION
    elif complete:
        state = MISSION_STATE_COMPLETE
    elif active:
        state = MISSION_STATE_ACTIVE
    else:
        state = MISSION_STATE_NOT_STARTED
    return (seq, total, state, 1 if active else 2)


@jitable
def ekf_status_report_values() -> tuple[Any, ...]:
    """EKF_STATUS_REPORT of a perfect navigation: every solution good, every ratio 0."""
    return (EKF_FLAGS_OK, 0.0, 0.0, 0.0, 0.0, 0.0)


@jitable
def target_mask(depth: float, heading: float, yaw_rate: float) -> int:
    """POSITION_TARGET_* type_mask: what is not controlled is ignored."""
    mask = TARGET_IGNORE
    mask |= 0 if _is_set(depth) else TARGET_Z_IGNORE
    mask |= 0 if _is_set(heading) else TARGET_YAW_IGNORE
    return mask | (0 if _is_set(yaw_rate) else TARGET_YAW_RATE_IGNORE)


@jitable
def position_target_local_ned_values(
    time_boot_ms: int, x: float, y: float, depth: float, heading: float, yaw_rate: float
) -> tuple[Any, ...]:
    """POSITION_TARGET_LOCAL_NED: the vehicle's x, y, the depth and heading targets."""
    return (
        time_boot_ms, MAV_FRAME_LOCAL_NED, target_mask(depth, heading, yaw_rate), x, y,
        depth if _is_set(depth) else 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, ssa(_or0(heading)),
        _or0(yaw_rate),
    )  # fmt: skip


@jitable
def position_target_global_int_values(
    time_boot_ms: int, lat_e7: int, lon_e7: int, auto_lat_e7: float, auto_lon_e7: float,
    depth: float, heading: float, yaw_rate: float,
) -> tuple[Any, ...]:  # fmt: skip
    """POSITION_TARGET_GLOBAL_INT: in AUTO (a target's lat/lon given) the waypoint's position."""
    mask = target_mask(depth, heading, yaw_rate)
    lat, lon = lat_e7, lon_e7
    if _is_set(auto_lat_e7) and _is_set(auto_lon_e7):
        mask, lat, lon = mask & ~3, int(auto_lat_e7), int(auto_lon_e7)  # x/y valid
    return (
        time_boot_ms, MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, mask, lat, lon,
        -(depth if _is_set(depth) else 0.0), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, ssa(_or0(heading)),
        _or0(yaw_rate),
    )  # fmt: skip


@jitable
def attitude_target_values(
    time_boot_ms: int, pitch_setpoint: float, pitch: float, heading: float, yaw_rate: float,
    rpm: float, rpm_max: float,
) -> tuple[Any, ...]:  # fmt: skip
    """ATTITUDE_TARGET: the accepted pitch setpoint (else the pitch reference) and heading."""
    p = pitch_setpoint if _is_set(pitch_setpoint) else pitch
    th, psi = _or0(p) * 0.5, _or0(heading) * 0.5
    q = (math.cos(th) * math.cos(psi), -math.sin(th) * math.sin(psi),
         math.sin(th) * math.cos(psi), math.cos(th) * math.sin(psi))  # fmt: skip
    mask = ATT_ROLL_RATE_IGNORE | ATT_PITCH_RATE_IGNORE
    mask |= 0 if _is_set(p) else ATT_ATTITUDE_IGNORE
    mask |= 0 if _is_set(yaw_rate) else ATT_YAW_RATE_IGNORE
    return (time_boot_ms, mask, q, 0.0, 0.0, _or0(yaw_rate), abs(rpm) / rpm_max)


@jitable
def nav_controller_output_values(
    depth_now: float, surge: float, psi: float, depth: float, speed: float, heading: float,
    pitch: float, has_auto: bool, target_bearing: float, wp_dist: float, cross_track: float,
) -> tuple[Any, ...]:  # fmt: skip
    """NAV_CONTROLLER_OUTPUT: the pitch reference (deg), bearings (deg 0..359), the errors.

    alt_error = depth - target depth (= target alt - alt, as ArduPilot); in AUTO also the
    bearing to and distance from the current target and the cross-track error (m).
    """
    alt_error = depth_now - depth if _is_set(depth) else 0.0
    aspd_error = speed - surge if _is_set(speed) else 0.0
    nav = round(math.degrees(heading if _is_set(heading) else psi)) % 360
    target, dist, xtrack = nav, 0, 0.0
    if has_auto:
        target = round(math.degrees(target_bearing)) % 360
        dist, xtrack = min(round(wp_dist), UINT16_MAX), cross_track
    return (0.0, math.degrees(_or0(pitch)), nav, target, dist, alt_error, aspd_error, xtrack)


@jitable
def rc_channels_values(time_boot_ms: int, count: int, ch: Any) -> tuple[int, ...]:
    """RC_CHANNELS: the 18 channels (us; ``ch``, zero-padded), how many there are, rssi unknown."""
    return (time_boot_ms, count, ch[0], ch[1], ch[2], ch[3], ch[4], ch[5], ch[6], ch[7], ch[8],
            ch[9], ch[10], ch[11], ch[12], ch[13], ch[14], ch[15], ch[16], ch[17],
            RSSI_UNKNOWN)  # fmt: skip


@jitable
def battery_status_values(
    voltage_v: float, current_a: float, used_mah: float, used_wh: float, charge: float,
    left_s: float, level: int, empty: bool,
) -> tuple[Any, ...]:  # fmt: skip
    """BATTERY_STATUS of the pack: id 0, LION, temperature unknown, cells unknown.

    ``voltages[0]`` is the pack (mV), the other cells UINT16_MAX; time remaining 0 (unknown)
    when ``left_s`` is NaN; the charge state by failsafe level, EMERGENCY when empty.
    """
    mv = min(round(voltage_v * 1000.0), UINT16_MAX - 1)
    volts = (mv, UINT16_MAX, UINT16_MAX, UINT16_MAX, UINT16_MAX, UINT16_MAX, UINT16_MAX,
             UINT16_MAX, UINT16_MAX, UINT16_MAX)  # fmt: skip
    if empty:
        state = CHARGE_EMERGENCY
    elif level == 2:
        state = CHARGE_CRITICAL
    elif level == 1:
        state = CHARGE_LOW
    else:
        state = CHARGE_OK
    left = max(1, round(left_s)) if _is_set(left_s) else 0
    return (0, MAV_BATTERY_FUNCTION_ALL, MAV_BATTERY_TYPE_LION, INT16_MAX, volts,
            round(current_a * 100.0), round(used_mah), round(used_wh * HJ_PER_WH),
            remaining_pct(charge), left, state)  # fmt: skip


@jitable
def named_value_count(has_pilot: bool) -> int:
    """How many of ``NAMED_VALUES`` there are: all with a pilot, else RTF alone."""
    return len(NAMED_VALUES) if has_pilot else 1


@jitable
def named_value(i: int, rtf: float, gain: float, input_hold: bool, roll_pitch: bool) -> float:
    """The value of ``NAMED_VALUES[i]``."""
    if i == 0:
        return rtf
    if i == 1:
        return gain
    flag = input_hold if i == 2 else roll_pitch
    return 1.0 if flag else 0.0
