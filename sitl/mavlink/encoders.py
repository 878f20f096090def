"""Typed state -> wire telemetry (the outbound MAVLink boundary).

A ``Snapshot`` is built at most once per physics step in which something is due; encoders
turn it into wire values (``sitl.mavlink.framing``: the fields in the order of the dialect's
message class, no message object) that each link frames with its own sequence number.
Conventions (ArduSub): home is at the water surface, ``relative_alt = -depth``; AMSL altitude
is the surface datum minus depth; SCALED_PRESSURE2 is the water-pressure (depth) sensor,
``press_abs = 1013.25 hPa + rho g depth``; SERVO_OUTPUT_RAW, RC_CHANNELS and the named values
live in ``sitl.mavlink.pilot_telemetry``, the battery in ``sitl.mavlink.power``, the IMU in
``sitl.mavlink.imu``. RPM (ardupilotmega 226, EXTRA3 group as ArduSub sends it): rpm1 =
propeller speed (the engine state, rpm, signed: negative astern), rpm2 = propeller command
(rpm, signed).
EXTENDED_SYS_STATE (245, on request only, e.g. MAVSDK's SET_MESSAGE_INTERVAL at arming):
vtol_state UNDEFINED; landed_state ON_GROUND while floating at the surface disarmed, IN_AIR
("under way") when armed or submerged. Target echoes live in ``sitl.mavlink.targets``. All
times are simulated. On an unsigned link the default streams are framed compiled instead
(``sitl.mavlink.state_telemetry``), from the same value functions these encoders call
(``sitl.mavlink.state_values``, ``sitl.mavlink.status_values``); these encoders serve
signed links, REQUEST_MESSAGE and what no compiled slot frames.
"""

from __future__ import annotations

from collections.abc import Callable

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from autopilot.state import I_Z
from sitl.mavlink import nav_telemetry as nav_tm
from sitl.mavlink.framing import Values
from sitl.mavlink.imu import ahrs2, raw_imu, scaled_imu2
from sitl.mavlink.pilot_telemetry import named_values, rc_channels, servo_output_raw
from sitl.mavlink.power import battery_status, sys_status_battery
from sitl.mavlink.snapshot import Snapshot
from sitl.mavlink.state_values import (
    attitude_values,
    global_position_int_values,
    gps_raw_int_values,
    local_position_ned_values,
    rpm_values,
    scaled_pressure2_values,
    scaled_pressure_values,
    simstate_values,
    system_time_values,
    vfr_hud_values,
)
from sitl.mavlink.status_values import (
    ekf_status_report_values,
    heartbeat_values,
    mission_current_values,
    sys_status_values,
)
from sitl.mavlink.targets import (
    attitude_target,
    nav_controller_output,
    position_target_global_int,
    position_target_local_ned,
)
from sitl.vehicle import fence

MAV_VTOL_STATE_UNDEFINED = 0
MAV_LANDED_STATE_ON_GROUND, MAV_LANDED_STATE_IN_AIR = 1, 2


def heartbeat(sn: Snapshot) -> Values:
    """HEARTBEAT from a snapshot (``status_values.heartbeat_values``)."""
    return heartbeat_values(sn.mode, sn.armed, sn.failsafe)


def sys_status(sn: Snapshot) -> Values:
    """SYS_STATUS from a snapshot: the battery bit is unhealthy in a battery failsafe."""
    nav_dvl = nav_bad = 0
    if sn.nav is not None:  # in an ocean the sensors' health (sitl.mavlink.nav_telemetry)
        nav_dvl, nav_bad = nav_tm.dvl_present(sn.nav), nav_tm.unhealthy_sensors(sn.nav)
    b, f = sn.battery, sn.fence
    level, empty = (0, False) if b is None else (b.level, b.is_empty)
    return sys_status_values(sys_status_battery(b), b is not None, level, empty,
                             0 if f is None else f.on, 0 if f is None else f.breached, nav_dvl,
                             nav_bad)  # fmt: skip


def fence_status(sn: Snapshot) -> Values | None:
    """FENCE_STATUS while a fence is on (as ArduPilot): breached, count, type, time.

    The type is the most serious fence breached now: the boundary (circle or polygon), else
    the ceiling, else the floor; no mitigation (ArduSub only reports).
    """
    f = sn.fence
    if f is None:
        return None
    kind = mavlink.FENCE_BREACH_NONE
    if f.breached & fence.MIN_ALT:
        kind = mavlink.FENCE_BREACH_MINALT
    if f.breached & fence.MAX_ALT:
        kind = mavlink.FENCE_BREACH_MAXALT
    if f.breached & (fence.CIRCLE | fence.POLYGON):
        kind = mavlink.FENCE_BREACH_BOUNDARY
    return (int(f.breached != 0), min(f.count, 65535), kind, f.breach_ms,
            mavlink.FENCE_MITIGATE_NONE)  # fmt: skip


def system_time(sn: Snapshot) -> Values:
    """SYSTEM_TIME from a snapshot."""
    return system_time_values(sn.unix_usec, sn.time_boot_ms)


def attitude(sn: Snapshot) -> Values:
    """ATTITUDE from a snapshot."""
    return attitude_values(sn.time_boot_ms, sn.state)


def global_position_int(sn: Snapshot) -> Values:
    """GLOBAL_POSITION_INT from a snapshot."""
    vn, ve, vd = sn.v_ned
    return global_position_int_values(sn.time_boot_ms, sn.state, vn, ve, vd, sn.home.alt_m,
                                      sn.lat_e7, sn.lon_e7)  # fmt: skip


def local_position_ned(sn: Snapshot) -> Values:
    """LOCAL_POSITION_NED from a snapshot."""
    vn, ve, vd = sn.v_ned
    return local_position_ned_values(sn.time_boot_ms, sn.state, vn, ve, vd)


def vfr_hud(sn: Snapshot) -> Values:
    """VFR_HUD from a snapshot."""
    vn, ve, vd = sn.v_ned
    return vfr_hud_values(sn.state, vn, ve, vd, sn.home.alt_m, sn.rpm_max)


def scaled_pressure2(sn: Snapshot) -> Values:
    """SCALED_PRESSURE2 from a snapshot (in an ocean: the depth sensor's reading)."""
    reading = None if sn.nav is None else nav_tm.scaled_pressure2(sn, sn.nav)
    if reading is not None:
        return reading
    return scaled_pressure2_values(sn.time_boot_ms, float(sn.state[I_Z]), sn.rho_g)


def scaled_pressure(sn: Snapshot) -> Values:
    """SCALED_PRESSURE from a snapshot."""
    return scaled_pressure_values(sn.time_boot_ms)


def ekf_status_report(sn: Snapshot) -> Values:
    """EKF_STATUS_REPORT from a snapshot (all good, or the navigation's in an ocean)."""
    if sn.nav is not None:
        return nav_tm.ekf_status_report(sn.nav)
    return ekf_status_report_values()


def gps_raw_int(sn: Snapshot) -> Values:
    """GPS_RAW_INT from a snapshot (in an ocean with sensors: the receiver's)."""
    if sn.nav is not None and sn.nav.has_sensors:
        return nav_tm.gps_raw_int(sn, sn.nav)
    vn, ve, _ = sn.v_ned  # no GNSS under water (SURFACE_DEPTH)
    return gps_raw_int_values(sn.time_boot_ms, sn.state, vn, ve, sn.home.alt_m, sn.lat_e7,
                              sn.lon_e7, sn.surface_depth_m)  # fmt: skip


def simstate(sn: Snapshot) -> Values | None:
    """SIMSTATE: the plant's truth (ArduPilot's SITL sends it in EXTRA1), not the estimate.

    Left out where the plant cannot give an accelerometer reading (the pitch guard), as the
    IMU's messages are.
    """
    t = sn.truth
    return None if t is None else simstate_values(t.state, t.accel, t.lat_e7, t.lon_e7)


def home_position(sn: Snapshot) -> Values:
    """HOME_POSITION from a snapshot (x, y: home in the local NED frame)."""
    h = sn.home
    return (
        round(h.lat_deg * 1e7), round(h.lon_deg * 1e7), round(h.alt_m * 1000.0),
        sn.home_ned[0], sn.home_ned[1], 0.0, [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0,
        sn.time_boot_ms * 1000,
    )  # fmt: skip


def gps_global_origin(sn: Snapshot) -> Values:
    """GPS_GLOBAL_ORIGIN: the NED origin the local frame is measured from (alt: the surface)."""
    o = sn.origin if sn.origin is not None else sn.home
    return (round(o.lat_deg * 1e7), round(o.lon_deg * 1e7), round(o.alt_m * 1000.0),
            sn.time_boot_ms * 1000)  # fmt: skip


def rpm(sn: Snapshot) -> Values:
    """RPM (ardupilotmega): rpm1 = propeller speed, rpm2 = propeller command (rpm, signed)."""
    return rpm_values(sn.state, float(sn.cmd[2]))


def extended_sys_state(sn: Snapshot) -> Values:
    """EXTENDED_SYS_STATE: ON_GROUND floating at the surface disarmed, else IN_AIR (under way)."""
    floating = float(sn.state[I_Z]) < sn.surface_depth_m and not sn.armed
    landed = MAV_LANDED_STATE_ON_GROUND if floating else MAV_LANDED_STATE_IN_AIR
    return (MAV_VTOL_STATE_UNDEFINED, landed)


def mission_current(sn: Snapshot) -> Values:
    """MISSION_CURRENT (``total`` excludes home, as MAVLink asks)."""
    m = sn.mission
    return mission_current_values(m.seq, m.total, m.is_active, m.is_complete)


#: What an encoder gives: one message's wire values (``sitl.mavlink.framing``), None (nothing
#: to send in this mode) or a list of them (NAMED_VALUE_FLOAT: one per name).
Encoded = Values | list[Values] | None
_ID = mavlink
#: Message id -> encoder (``Encoded``).
ENCODERS: dict[int, Callable[[Snapshot], Encoded]] = {
    _ID.MAVLINK_MSG_ID_HEARTBEAT: heartbeat,
    _ID.MAVLINK_MSG_ID_SYS_STATUS: sys_status,
    _ID.MAVLINK_MSG_ID_SYSTEM_TIME: system_time,
    _ID.MAVLINK_MSG_ID_FENCE_STATUS: fence_status,
    _ID.MAVLINK_MSG_ID_GPS_RAW_INT: gps_raw_int,
    _ID.MAVLINK_MSG_ID_SCALED_PRESSURE: scaled_pressure,
    _ID.MAVLINK_MSG_ID_ATTITUDE: attitude,
    _ID.MAVLINK_MSG_ID_LOCAL_POSITION_NED: local_position_ned,
    _ID.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: global_position_int,
    _ID.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW: servo_output_raw,
    _ID.MAVLINK_MSG_ID_MISSION_CURRENT: mission_current,
    _ID.MAVLINK_MSG_ID_NAV_CONTROLLER_OUTPUT: nav_controller_output,
    _ID.MAVLINK_MSG_ID_VFR_HUD: vfr_hud,
    _ID.MAVLINK_MSG_ID_ATTITUDE_TARGET: attitude_target,
    _ID.MAVLINK_MSG_ID_POSITION_TARGET_LOCAL_NED: position_target_local_ned,
    _ID.MAVLINK_MSG_ID_POSITION_TARGET_GLOBAL_INT: position_target_global_int,
    _ID.MAVLINK_MSG_ID_SCALED_PRESSURE2: scaled_pressure2,
    _ID.MAVLINK_MSG_ID_EKF_STATUS_REPORT: ekf_status_report,
    _ID.MAVLINK_MSG_ID_RPM: rpm,
    _ID.MAVLINK_MSG_ID_HOME_POSITION: home_position,
    _ID.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN: gps_global_origin,
    _ID.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: extended_sys_state,
    _ID.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT: lambda sn: named_values(sn) + nav_tm.nav_named_values(sn),
    _ID.MAVLINK_MSG_ID_DISTANCE_SENSOR: nav_tm.distance_sensor,
    _ID.MAVLINK_MSG_ID_WATER_DEPTH: nav_tm.water_depth,
    _ID.MAVLINK_MSG_ID_RC_CHANNELS: rc_channels,
    _ID.MAVLINK_MSG_ID_RAW_IMU: raw_imu,
    _ID.MAVLINK_MSG_ID_SCALED_IMU2: scaled_imu2,
    _ID.MAVLINK_MSG_ID_AHRS2: ahrs2,
    _ID.MAVLINK_MSG_ID_SIMSTATE: simstate,
    _ID.MAVLINK_MSG_ID_BATTERY_STATUS: lambda sn: battery_status(sn.battery),
}
