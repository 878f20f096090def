"""The default streams framed in compiled code: values, payload, header and CRC.

At ``--speedup max`` most of the SITL's time outside its core went into Python encoding
telemetry. The fourteen messages computed from the state, the IMU's reading, the actuator
command and the clocks alone (``sitl.mavlink.state_values``; SIMSTATE from the true state)
and the eleven status messages (``sitl.mavlink.status_values``: HEARTBEAT, SYS_STATUS, the
mission, the target echoes, RC_CHANNELS, BATTERY_STATUS, the named values; from a status
vector) are the default streams. ``state_frames`` frames any of them in one compiled call,
byte for byte what ``sitl.mavlink.framing`` frames from the Python encoders' values
(unsigned MAVLink 2, trailing zeros of the payload trimmed, X.25 CRC with the message's CRC
extra; a value outside its integer field saturated, as there).

The wire formats still come from pymavlink only: ``plan`` rows (built by
``sitl.mavlink.state_telemetry`` from the dialect's message classes) give each message's id,
CRC extra and, in wire order, each field's type code and its index among the values. The
values come from the same ``jitable`` functions the Python encoders call. Nothing here knows
a message's layout.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from autopilot.jit import jitable, kernel
from autopilot.layout import A_DELTA_R_CMD, A_DELTA_S_CMD, A_N_CMD, A_THETA_D
from autopilot.state import I_P, I_PSI, I_Q, I_R, I_THETA, I_U, I_X, I_Y, I_Z, N_STATE
from sitl.core.compiled import FAULT_NONE, pitch_fault
from sitl.core.imu import earth_field, specific_force
from sitl.geo import deg_e7, lat_lon_deg
from sitl.mavlink import status_values as su
from sitl.mavlink.state_values import (
    ahrs2_values,
    attitude_values,
    global_position_int_values,
    gps_raw_int_values,
    imu_units,
    local_position_ned_values,
    ned_velocity,
    raw_imu_values,
    rpm_values,
    scaled_imu2_values,
    scaled_pressure2_values,
    scaled_pressure_values,
    servo_output_raw_values,
    simstate_values,
    system_time_values,
    vfr_hud_values,
    with_current,
)
from sitl.plant.kernel import full_derivatives
from sitl.vehicle.battery import soc_of, time_left_s
from sitl.vehicle.energy import (
    L_CURRENT,
    L_FILTERED,
    L_K,
    L_USED_AH,
    L_USED_WH,
    L_VOLTS,
    LOG_ROWS,
    LOG_WIDTH,
    Q_CAPACITY,
    Q_LOG,
)

#: Wire type codes of a plan row, and their sizes (bytes).
T_U8, T_I8, T_U16, T_I16, T_U32, T_I32, T_U64, T_I64, T_F32, T_F64 = range(10)
TYPE_SIZES = (1, 1, 2, 2, 4, 4, 8, 8, 4, 8)
#: Each integer type's range, as float64 (the 64-bit ones end at the largest float64 below
#: 2**63); a value outside is sent saturated, as ``sitl.mavlink.framing`` sends it.
TYPE_MIN = (0.0, -128.0, 0.0, -32768.0, 0.0, -2147483648.0, 0.0, -(2.0**63), 0.0, 0.0)
TYPE_MAX = (255.0, 127.0, 65535.0, 32767.0, 4294967295.0, 2147483647.0, 2.0**63 - 1024.0,
            2.0**63 - 1024.0, 0.0, 0.0)  # fmt: skip
#: Most fields a framed message may have, arrays flattened (BATTERY_STATUS's 26).
MAX_FIELDS = 26
#: Plan row columns: message id, CRC extra, field count, the type codes (wire order), then the
#: index of each wire field among the message's values.
P_MSGID, P_CRC_EXTRA, P_N, P_TYPE = 0, 1, 2, 3
P_INDEX = P_TYPE + MAX_FIELDS
PLAN_WIDTH = P_INDEX + MAX_FIELDS
#: Plan rows (``mask`` bits) of the messages ``state_frames`` computes.
S_ATTITUDE, S_AHRS2, S_VFR_HUD, S_GLOBAL_POSITION_INT, S_LOCAL_POSITION_NED = range(5)
S_SYSTEM_TIME, S_SCALED_PRESSURE, S_RPM, S_SCALED_PRESSURE2, S_RAW_IMU = 5, 6, 7, 8, 9
S_SCALED_IMU2, S_SERVO_OUTPUT_RAW, S_GPS_RAW_INT, S_SIMSTATE = 10, 11, 12, 13
#: ... and the status messages (``status_values``), from the status vector.
S_HEARTBEAT, S_SYS_STATUS, S_MISSION_CURRENT, S_EKF_STATUS_REPORT = 14, 15, 16, 17
S_NAV_CONTROLLER_OUTPUT, S_POSITION_TARGET_LOCAL_NED = 18, 19
S_POSITION_TARGET_GLOBAL_INT, S_ATTITUDE_TARGET, S_RC_CHANNELS = 20, 21, 22
S_BATTERY_STATUS, S_NAMED_VALUE_FLOAT = 23, 24
N_SLOTS = 25
#: NAMED_VALUE_FLOAT's names (``status_values.NAMED_VALUES``) as their 10 char codes.
NAME_CODES = np.array([list(n.ljust(10, b"\0")) for n in su.NAMED_VALUES], dtype=np.int64)
#: The slots that read the IMU (computed once for both).
IMU_SLOTS = (1 << S_RAW_IMU) | (1 << S_SCALED_IMU2)
#: The slots that read the true specific force (computed once for all).
ACCEL_SLOTS = IMU_SLOTS | (1 << S_SIMSTATE)
#: MAVLink 2: magic, len, incompat, compat, seq, sysid, compid, msgid (3 bytes); then the CRC.
HEADER_BYTES, CRC_BYTES = 10, 2
#: The frames one call gives at most: a frame per slot, a named value per name.
MAX_FRAMES = N_SLOTS - 1 + len(su.NAMED_VALUES)
#: Largest output of one call (bytes): every frame at the largest payload MAVLink 2 allows.
MAX_OUTPUT_BYTES = MAX_FRAMES * (HEADER_BYTES + 255 + CRC_BYTES)


@jitable
def x25_crc(buf: Any, start: int, end: int, extra: int) -> int:
    """MAVLink's CRC-16/MCRF4XX of buf[start:end] and the CRC extra byte."""
    crc = 0xFFFF
    for i in range(start, end + 1):
        b = int(buf[i]) if i < end else extra
        tmp = (b ^ (crc & 0xFF)) & 0xFF
        tmp = (tmp ^ (tmp << 4)) & 0xFF
        crc = ((crc >> 8) ^ (tmp << 8) ^ (tmp << 3) ^ (tmp >> 4)) & 0xFFFF
    return crc


@jitable
def _put2(row: Any, v: tuple[Any, ...]) -> None:
    """A message's first two values into row (float64 holds every int of them exactly)."""
    row[0], row[1] = v[0], v[1]


@jitable
def _put_ints(row: Any, v: tuple[int, ...]) -> None:
    """A message's values into row, all of them integers (a homogeneous tuple)."""
    for i in range(len(v)):
        row[i] = v[i]


@jitable
def _put4(row: Any, v: tuple[Any, ...]) -> None:
    """A message's first four values into row."""
    _put2(row, v)
    row[2], row[3] = v[2], v[3]


@jitable
def _put6(row: Any, v: tuple[Any, ...]) -> None:
    """A message's first six values into row."""
    _put4(row, v)
    row[4], row[5] = v[4], v[5]


@jitable
def _put7(row: Any, v: tuple[Any, ...]) -> None:
    """A message's first seven values into row."""
    _put6(row, v)
    row[6] = v[6]


@jitable
def _put8(row: Any, v: tuple[Any, ...]) -> None:
    """A message's first eight values into row."""
    _put7(row, v)
    row[7] = v[7]


@jitable
def _put14(row: Any, v: tuple[Any, ...]) -> None:
    """A message's first fourteen values into row."""
    _put8(row, v)
    row[8], row[9], row[10], row[11], row[12], row[13] = v[8], v[9], v[10], v[11], v[12], v[13]


@jitable
def _status_values(slot: int, row: Any, x: Any, u: Any, time_boot_ms: int, lat: int,
                   lon: int, rpm_max: float) -> bool:  # fmt: skip
    """A status message's values into row, from the status vector u; False: none now.

    The target echoes are not sent in MANUAL; BATTERY_STATUS without a battery model.
    """
    mode = int(u[su.U_MODE])
    if slot == S_HEARTBEAT:
        _put6(row, su.heartbeat_values(mode, u[su.U_ARMED] != 0.0, u[su.U_FAILSAFE] != 0.0))
    elif slot == S_SYS_STATUS:
        has = u[su.U_B] != 0.0
        battery = su.sys_status_battery_values(has, u[su.U_B_V], u[su.U_B_A], u[su.U_B_CHARGE])
        _put_ints(row, su.sys_status_values(battery, has, int(u[su.U_B_LEVEL]),
                                            u[su.U_B_EMPTY] != 0.0, int(u[su.U_F_ON]),
                                            int(u[su.U_F_BREACHED]), int(u[su.U_NAV_DVL]),
                                            int(u[su.U_NAV_BAD])))  # fmt: skip
    elif slot == S_MISSION_CURRENT:
        _put_ints(row, su.mission_current_values(int(u[su.U_M_SEQ]), int(u[su.U_M_TOTAL]),
                                                 u[su.U_M_ACTIVE] != 0.0,
                                                 u[su.U_M_COMPLETE] != 0.0))  # fmt: skip
    elif slot == S_EKF_STATUS_REPORT:
        _put6(row, su.ekf_status_report_values())
    elif slot == S_RC_CHANNELS:
        ch = np.empty(su.RC_CHANNELS, np.int64)
        for i in range(su.RC_CHANNELS):
            ch[i] = int(u[su.U_RC + i])
        _put_ints(row, su.rc_channels_values(time_boot_ms, int(u[su.U_RC_N]), ch))
    elif slot == S_BATTERY_STATUS:
        if u[su.U_B] == 0.0:
            return False
        v = su.battery_status_values(u[su.U_B_V], u[su.U_B_A], u[su.U_B_MAH], u[su.U_B_WH],
                                     u[su.U_B_CHARGE], u[su.U_B_LEFT_S], int(u[su.U_B_LEVEL]),
                                     u[su.U_B_EMPTY] != 0.0)  # fmt: skip
        _put4(row, v)
        volts = v[4]
        for i in range(10):
            row[4 + i] = volts[i]
        row[14], row[15], row[16], row[17], row[18], row[19] = v[5], v[6], v[7], v[8], v[9], v[10]
    elif mode == su.MODE_MANUAL:  # the target echoes: none in MANUAL
        return False
    elif slot == S_NAV_CONTROLLER_OUTPUT:
        _put8(row, su.nav_controller_output_values(
            x[I_Z], x[I_U], x[I_PSI], u[su.U_T_DEPTH], u[su.U_T_SPEED], u[su.U_T_HEADING],
            u[su.U_T_PITCH], u[su.U_AUTO] != 0.0, u[su.U_AUTO_BEARING], u[su.U_AUTO_WP_DIST],
            u[su.U_AUTO_XTRACK]))  # fmt: skip
    elif slot == S_POSITION_TARGET_LOCAL_NED:
        _put14(row, su.position_target_local_ned_values(
            time_boot_ms, x[I_X], x[I_Y], u[su.U_T_DEPTH], u[su.U_T_HEADING],
            u[su.U_T_YAW_RATE]))  # fmt: skip
    elif slot == S_POSITION_TARGET_GLOBAL_INT:
        _put14(row, su.position_target_global_int_values(
            time_boot_ms, lat, lon, u[su.U_AUTO_LAT], u[su.U_AUTO_LON], u[su.U_T_DEPTH],
            u[su.U_T_HEADING], u[su.U_T_YAW_RATE]))  # fmt: skip
    else:  # S_ATTITUDE_TARGET: q is an array of 4
        v = su.attitude_target_values(time_boot_ms, u[su.U_T_PITCH_SP], u[su.U_T_PITCH],
                                      u[su.U_T_HEADING], u[su.U_T_YAW_RATE], u[su.U_T_RPM],
                                      rpm_max)  # fmt: skip
        _put2(row, v)
        q = v[2]
        row[2], row[3], row[4], row[5] = q[0], q[1], q[2], q[3]
        row[6], row[7], row[8], row[9] = v[3], v[4], v[5], v[6]
    return True


@jitable
def _frame(
    out: Any, pos: int, plan: Any, slot: int, row: Any, seq: int, sysid: int, compid: int,
    f4: Any, b4: Any, f8: Any, b8: Any,
) -> int:  # fmt: skip
    """Frame plan row ``slot``'s message of values ``row`` at out[pos:]; returns the end."""
    p = pos + HEADER_BYTES
    for j in range(plan[slot, P_N]):
        t = plan[slot, P_TYPE + j]
        v = row[plan[slot, P_INDEX + j]]
        if t == T_F32:
            f4[0] = v
            for b in range(4):
                out[p + b] = b4[b]
        elif t == T_F64:
            f8[0] = v
            for b in range(8):
                out[p + b] = b8[b]
        else:
            iv = np.int64(min(max(v, TYPE_MIN[t]), TYPE_MAX[t]))
            for b in range(TYPE_SIZES[t]):
                out[p + b] = (iv >> (8 * b)) & 0xFF
        p += TYPE_SIZES[t]
    end = p
    while end > pos + HEADER_BYTES + 1 and out[end - 1] == 0:  # MAVLink 2 trims trailing zeros
        end -= 1
    msgid = plan[slot, P_MSGID]
    out[pos] = 0xFD
    out[pos + 1] = end - pos - HEADER_BYTES
    out[pos + 2] = 0
    out[pos + 3] = 0
    out[pos + 4] = seq
    out[pos + 5] = sysid
    out[pos + 6] = compid
    out[pos + 7] = msgid & 0xFF
    out[pos + 8] = (msgid >> 8) & 0xFF
    out[pos + 9] = (msgid >> 16) & 0xFF
    crc = x25_crc(out, pos + 1, end, plan[slot, P_CRC_EXTRA])
    out[end] = crc & 0xFF
    out[end + 1] = crc >> 8
    return end + CRC_BYTES


@jitable
def _true_accel(s: Any, coeffs: Any, g: float) -> tuple[bool, tuple[float, float, float]]:
    """The accelerometer's true specific force (m/s^2, body FRD), as ``imu_sample`` gives it.

    From the plant's equations in the true state s (still water, the fins as they act:
    ``full_derivatives``). (False, zeros) where the plant cannot say (the pitch guard,
    ``pitch_fault``: ``imu_sample`` gives None).
    """
    if pitch_fault(s[I_THETA]) != FAULT_NONE:
        return False, (0.0, 0.0, 0.0)
    s_dot = np.empty(N_STATE)
    full_derivatives(s, 0.0, 0.0, 0.0, coeffs, np.zeros(3), s_dot)  # the fins' commands unused
    return True, specific_force(s, s_dot, g)


#: A step's inputs besides the states (``state_frames``'s ``vs`` row): the clocks, the actuator
#: command, home's altitude, the plant's figures, the GPS's surface depth, the NED origin and
#: the estimated current.
V_TIME_BOOT_MS, V_UNIX_USEC, V_DELTA_S, V_DELTA_R, V_RPM_COMMAND, V_HOME_ALT = range(6)
V_FIN_MAX, V_RPM_MAX, V_RHO_G, V_G, V_SURFACE_DEPTH, V_LAT0, V_LON0, V_CUR_N, V_CUR_E = range(6, 15)
N_V = 15


@kernel
def state_frames(  # type: ignore[no-untyped-def]
    out, masks, n, xs, ss, vs, us, servo_functions, coeffs, seq, sysid, compid, plan, count,
    ends,
):  # fmt: skip
    """Frame the messages of ``n`` steps into out, in order; returns the bytes written.

    Step j frames the messages of ``masks[j]`` (bit i: plan row i, in row order) from its
    row j of the inputs, so a block of steps is framed in one call.

    Args:
        out: uint8 buffer of at least ``n * MAX_OUTPUT_BYTES``.
        masks: int64, each step's slots (``S_*`` bits).
        n: Steps (rows) to frame.
        xs: n x 15: the state the vehicle knows (``autopilot.state``).
        ss: n x 15: the true state (the IMU's specific force; x itself without an ocean).
        vs: n x ``N_V``: the other inputs (``V_*``; the clocks in ms and us, whole numbers).
        us: n x ``status_values.N_STATUS``: the status vectors (read for the status slots).
        servo_functions: int64 SERVO1..8_FUNCTION (8 entries).
        coeffs: The plant's coefficient vector (``sitl.plant.kernel``), for the IMU.
        seq: The first frame's sequence number; each next frame's is one more (mod 256).
        sysid: Source system id.
        compid: Source component id.
        plan: int64 rows of ``PLAN_WIDTH`` (module docstring), ``N_SLOTS`` of them.
        count: int64 array; ``count[0]`` is set to the number of frames written.
        ends: int64, at least n; ``ends[j]`` is set to where step j's frames end in out.

    A slot the vehicle cannot report now (the IMU with the pitch at the plant's guard, the
    target echoes in MANUAL, the battery without a model) is left out, as the Python encoders
    leave it out: the next frame takes its sequence number. NAMED_VALUE_FLOAT gives a frame
    per name (``status_values.named_value_count``).
    """
    f4 = np.empty(1, np.float32)
    f8 = np.empty(1, np.float64)
    b4, b8 = f4.view(np.uint8), f8.view(np.uint8)
    row = np.empty(MAX_FIELDS)
    pos, frames = 0, 0
    for j in range(n):
        pos, seq, k = _step_frames(out, pos, masks[j], xs[j], ss[j], vs[j], servo_functions,
                                   coeffs, us[j], seq, sysid, compid, plan, f4, b4, f8, b8,
                                   row)  # fmt: skip
        ends[j] = pos
        frames += k
    count[0] = frames
    return pos


@jitable
def _step_frames(
    out: Any, pos: int, mask: int, x: Any, s: Any, v: Any, servo_functions: Any, coeffs: Any,
    status: Any, seq: int, sysid: int, compid: int, plan: Any, f4: Any, b4: Any, f8: Any,
    b8: Any, row: Any,
) -> tuple[int, int, int]:  # fmt: skip
    """One step's frames at out[pos:] (``state_frames``): (the end, the next seq, frames)."""
    time_boot_ms, unix_usec = int(v[V_TIME_BOOT_MS]), int(v[V_UNIX_USEC])
    delta_s_cmd, delta_r_cmd, rpm_command = v[V_DELTA_S], v[V_DELTA_R], v[V_RPM_COMMAND]
    home_alt_m, fin_max, rpm_max, rho_g, g = (v[V_HOME_ALT], v[V_FIN_MAX], v[V_RPM_MAX],
                                              v[V_RHO_G], v[V_G])  # fmt: skip
    surface_depth_m, lat0_deg, lon0_deg = v[V_SURFACE_DEPTH], v[V_LAT0], v[V_LON0]
    vn, ve, vd = with_current(ned_velocity(x), v[V_CUR_N], v[V_CUR_E])
    lat_deg, lon_deg = lat_lon_deg(x[I_X], x[I_Y], lat0_deg, lon0_deg)
    lat, lon = deg_e7(lat_deg), deg_e7(lon_deg)
    has_imu, accel = False, (0.0, 0.0, 0.0)
    if mask & ACCEL_SLOTS:
        has_imu, accel = _true_accel(s, coeffs, g)
    units: tuple[int, ...] = (0, 0, 0, 0, 0, 0, 0, 0, 0)
    if has_imu and mask & IMU_SLOTS:  # the true specific force; the known rates and field
        units = imu_units(accel, (x[I_P], x[I_Q], x[I_R]), earth_field(x))
    frames = 0
    for slot in range(N_SLOTS):
        if (mask >> slot) & 1 == 0:
            continue
        row[:] = 0.0  # extension fields left out: pymavlink's default, 0
        if slot == S_NAMED_VALUE_FLOAT:
            u = status
            for i in range(su.named_value_count(u[su.U_P] != 0.0)):
                row[0] = time_boot_ms
                for c in range(10):
                    row[1 + c] = NAME_CODES[i, c]
                row[11] = su.named_value(i, u[su.U_RTF], u[su.U_P_GAIN], u[su.U_P_HOLD] != 0.0,
                                         u[su.U_P_ROLL_PITCH] != 0.0)  # fmt: skip
                pos = _frame(out, pos, plan, slot, row, seq, sysid, compid, f4, b4, f8, b8)
                seq = (seq + 1) & 0xFF
                frames += 1
            continue
        if slot >= S_HEARTBEAT:
            if not _status_values(slot, row, x, status, time_boot_ms, lat, lon, rpm_max):
                continue
        elif slot == S_ATTITUDE:
            _put7(row, attitude_values(time_boot_ms, x))
        elif slot == S_AHRS2:
            _put6(row, ahrs2_values(x, home_alt_m, lat, lon))
        elif slot == S_VFR_HUD:
            _put6(row, vfr_hud_values(x, vn, ve, vd, home_alt_m, rpm_max))
        elif slot == S_GLOBAL_POSITION_INT:
            v = global_position_int_values(time_boot_ms, x, vn, ve, vd, home_alt_m, lat, lon)
            _put7(row, v)
            row[7], row[8] = v[7], v[8]
        elif slot == S_LOCAL_POSITION_NED:
            _put7(row, local_position_ned_values(time_boot_ms, x, vn, ve, vd))
        elif slot == S_SYSTEM_TIME:
            _put2(row, system_time_values(unix_usec, time_boot_ms))
        elif slot == S_SCALED_PRESSURE:
            _put4(row, scaled_pressure_values(time_boot_ms))
        elif slot == S_RPM:
            _put2(row, rpm_values(x, rpm_command))
        elif slot == S_SCALED_PRESSURE2:
            _put4(row, scaled_pressure2_values(time_boot_ms, x[I_Z], rho_g))
        elif slot in (S_RAW_IMU, S_SCALED_IMU2):
            if not has_imu:
                continue
            if slot == S_RAW_IMU:
                _put_ints(row, raw_imu_values(time_boot_ms, units))
            else:
                _put_ints(row, scaled_imu2_values(time_boot_ms, units))
        elif slot == S_SIMSTATE:
            if not has_imu:
                continue
            t_lat, t_lon = lat_lon_deg(s[I_X], s[I_Y], lat0_deg, lon0_deg)
            v11 = simstate_values(s, accel, deg_e7(t_lat), deg_e7(t_lon))
            _put7(row, v11)
            row[7], row[8], row[9], row[10] = v11[7], v11[8], v11[9], v11[10]
        elif slot == S_SERVO_OUTPUT_RAW:
            _put_ints(row, servo_output_raw_values(time_boot_ms, delta_s_cmd, delta_r_cmd,
                                                   rpm_command, fin_max, rpm_max,
                                                   servo_functions))  # fmt: skip
        else:
            _put_ints(row, gps_raw_int_values(time_boot_ms, x, vn, ve, home_alt_m, lat, lon,
                                              surface_depth_m))  # fmt: skip
        pos = _frame(out, pos, plan, slot, row, seq, sysid, compid, f4, b4, f8, b8)
        seq = (seq + 1) & 0xFF
        frames += 1
    return pos, seq, frames


@jitable
def _kept_battery(u: Any, q: Any, r: int) -> None:
    """The status vector's battery figures from row r of the tick log of q (``log_tick``).

    What ``status_inputs`` reads from the pack's state after that tick (``BatteryState``).
    """
    used_ah, capacity = q[r + L_USED_AH], q[Q_CAPACITY]
    u[su.U_B_V], u[su.U_B_A] = q[r + L_VOLTS], q[r + L_CURRENT]
    u[su.U_B_MAH], u[su.U_B_WH] = used_ah * 1000.0, q[r + L_USED_WH]
    u[su.U_B_CHARGE] = soc_of(used_ah, capacity)
    u[su.U_B_LEFT_S] = time_left_s(used_ah, capacity, q[r + L_FILTERED])


@kernel
def kept_frames(  # type: ignore[no-untyped-def]
    out, rows, n, k0, ivs, cms, v, u, q, n_log, armed, live_pitch, dt, unix0_us,
    servo_functions, coeffs, seq, sysid, compid, plan, count, ends,
):  # fmt: skip
    """Frame the telemetry due at kept steps (``sitl.core.KeptSteps``) into out; bytes written.

    What ``state_frames`` gives, byte for byte, for the same steps' inputs, taken from the
    kept rows: in a steady block only the state, the controller state, the clocks and the
    pack change, the rest of each step's inputs is the block's start's.

    Args:
        out: uint8 buffer of at least ``n * MAX_OUTPUT_BYTES``.
        rows: The kept rows: row j the state (still water: what the vehicle knows) and the
            packed controller state after step k = k0 + 1 + j.
        n: Rows to frame.
        k0: The step before the first row.
        ivs: int64, the link's cohorts' intervals (steps; phase-locked to k = 0).
        cms: int64, each cohort's slots (``S_*`` bits): due at the steps k % ivs[c] == 0.
        v: The block's start's ``V_*`` row; each step's clocks and (armed) command replace
            its own there.
        u: The block's start's status vector; armed, each step's propeller target and
            (``live_pitch``) pitch reference replace its own, and the pack after each tick.
        q: The engine's tick array with its tick log (``sitl.vehicle.energy.log_tick``).
        n_log: Rows of the tick log the block wrote (the ticks it ran).
        armed: Nonzero: the commands are the controller state's; else none (zeros).
        live_pitch: Nonzero: the pitch target is theta_d of the controller state.
        dt: Physics step (s), for time_boot_ms = round(k * dt * 1000).
        unix0_us: The simulated UNIX time at boot (us, a whole number).
        servo_functions: int64 SERVO1..8_FUNCTION (8 entries).
        coeffs: The plant's coefficient vector, for the IMU.
        seq: The first frame's sequence number; each next frame's is one more (mod 256).
        sysid: Source system id.
        compid: Source component id.
        plan: int64 rows of ``PLAN_WIDTH``, ``N_SLOTS`` of them.
        count: int64 array; ``count[0]`` is set to the number of frames written.
        ends: int64, at least n; ``ends[j]`` is set to where row j's frames end in out.
    """
    f4 = np.empty(1, np.float32)
    f8 = np.empty(1, np.float64)
    b4, b8 = f4.view(np.uint8), f8.view(np.uint8)
    row = np.empty(MAX_FIELDS)
    vv, uu = v.copy(), u.copy()
    pos, frames, li = 0, 0, 0
    for j in range(n):
        k = k0 + 1 + j
        while li < n_log and li < LOG_ROWS and q[Q_LOG + li * LOG_WIDTH + L_K] <= k:
            if uu[su.U_B] != 0.0:
                _kept_battery(uu, q, Q_LOG + li * LOG_WIDTH)
            li += 1
        mask = 0
        for c in range(ivs.shape[0]):
            if k % ivs[c] == 0:
                mask |= cms[c]
        if mask == 0:
            ends[j] = pos
            continue
        x = rows[j, :N_STATE]
        st = rows[j, N_STATE:]
        ms = round(k * dt * 1000.0)
        vv[V_TIME_BOOT_MS], vv[V_UNIX_USEC] = ms, unix0_us + ms * 1000
        if armed:
            vv[V_DELTA_S], vv[V_DELTA_R] = st[A_DELTA_S_CMD], st[A_DELTA_R_CMD]
            vv[V_RPM_COMMAND] = uu[su.U_T_RPM] = st[A_N_CMD]
            if live_pitch:
                uu[su.U_T_PITCH] = st[A_THETA_D]
        else:  # a disarmed steady step drives no command (the engine's ZERO_CMD)
            vv[V_DELTA_S] = vv[V_DELTA_R] = vv[V_RPM_COMMAND] = uu[su.U_T_RPM] = 0.0
        pos, seq, f = _step_frames(out, pos, mask, x, x, vv, servo_functions, coeffs, uu, seq,
                                   sysid, compid, plan, f4, b4, f8, b8, row)  # fmt: skip
        ends[j] = pos
        frames += f
    count[0] = frames
    return pos
