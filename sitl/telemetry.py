"""Typed state -> wire telemetry (the outbound MAVLink boundary).

A ``Snapshot`` is built at most once per physics step in which something is due; encoders
turn it into unpacked pymavlink messages that each link packs with its own sequence number.
Conventions (ArduSub): home is at the water surface, ``relative_alt = -depth``; AMSL altitude
is the surface datum minus depth; SCALED_PRESSURE2 is the water-pressure (depth) sensor,
``press_abs = 1013.25 hPa + rho g depth``; SERVO_OUTPUT_RAW carries the commanded stern plane
(servo1), rudder (servo2) and thruster (servo3) as PWM ``1500 + 400 * value / limit`` (so
1100..1900 us; + is the plant's sign: stern plane + dives, rudder + turns to port, thruster +
ahead). RPM (ardupilotmega 226, EXTRA3 group as ArduSub sends it): rpm1 = propeller speed
(the engine state, rpm, signed: negative astern), rpm2 = propeller command (rpm, signed).
EXTENDED_SYS_STATE (245, on request only, e.g. MAVSDK's SET_MESSAGE_INTERVAL at arming):
vtol_state UNDEFINED; landed_state ON_GROUND while floating at the surface disarmed, IN_AIR
("under way") when armed or submerged. Target echoes live in ``sitl.telemetry_targets``. All
times are simulated.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl.telemetry_targets import (
    AutoTarget,
    Targets,
    attitude_target,
    nav_controller_output,
    position_target_global_int,
    position_target_local_ned,
    wrap_pi,
)

#: Surface pressure of the depth sensor (hPa), as ArduSub's BARO2_GND_PRESS default.
SURFACE_PRESSURE_HPA = 1013.25
#: WGS-84 equatorial radius for the flat-earth lat/lon of the NED tangent plane (m).
EARTH_RADIUS_M = 6378137.0
WATER_TEMPERATURE_CDEG = 1500
PWM_CENTRE, PWM_HALF_RANGE = 1500, 400
#: SYS_STATUS sensor bits (present = enabled = healthy): gyro, accel, mag, abs pressure, GPS
#: (position source: simulated navigation), rate/attitude/yaw/depth/xy control, motors,
#: geofence, AHRS, battery, pre-arm check.
SENSOR_BITS = (
    1
    | 2
    | 4
    | 8
    | 32
    | 0x400
    | 0x800
    | 0x1000
    | 0x2000
    | 0x4000
    | 0x8000
    | 0x100000
    | 0x200000
    | 0x2000000
    | 0x10000000
)
EKF_FLAGS_OK = 1 | 2 | 4 | 8 | 16 | 32 | 256 | 512
MAV_STATE_STANDBY, MAV_STATE_ACTIVE, MAV_STATE_CRITICAL = 3, 4, 5
#: Depth (m) above which the vehicle counts as at the surface (GNSS fix, landed state).
SURFACE_DEPTH_M = 0.5
MAV_VTOL_STATE_UNDEFINED = 0
MAV_LANDED_STATE_ON_GROUND, MAV_LANDED_STATE_IN_AIR = 1, 2
SAFETY_ARMED = 128


@dataclass(frozen=True, slots=True, kw_only=True)
class Home:
    """Home at the water surface: lat/lon (deg), surface altitude AMSL (m), heading (rad)."""

    lat_deg: float
    lon_deg: float
    alt_m: float
    heading: float


@dataclass(frozen=True, slots=True, kw_only=True)
class Snapshot:
    """Everything telemetry needs at one step, in SI (radians, m, m/s)."""

    time_boot_ms: int
    unix_usec: int
    state: Any  # 15-entry plant state
    v_ned: tuple[float, float, float]
    lat_e7: int
    lon_e7: int
    home: Home
    cmd: tuple[float, float, float]  # delta_s rad, delta_r rad, n rpm (commanded)
    fin_max: float
    rpm_max: float
    rho_g: float
    mode: int
    base_mode: int
    system_status: int
    targets: Targets
    rtf: float
    auto: AutoTarget | None = None  # set while AUTO runs
    home_ned: tuple[float, float] = (0.0, 0.0)  # home north/east of the NED origin (m)


def ned_velocity(s: Any) -> tuple[float, float, float]:
    """Body velocity (u, v, w) rotated to NED with the zyx Euler angles (m/s)."""
    u, v, w, phi, th, psi = s[0], s[1], s[2], s[9], s[10], s[11]
    cf, sf, ct, st, cp, sp = (math.cos(phi), math.sin(phi), math.cos(th), math.sin(th),
                              math.cos(psi), math.sin(psi))  # fmt: skip
    vn = cp * ct * u + (cp * st * sf - sp * cf) * v + (cp * st * cf + sp * sf) * w
    ve = sp * ct * u + (sp * st * sf + cp * cf) * v + (sp * st * cf - cp * sf) * w
    vd = -st * u + ct * sf * v + ct * cf * w
    return (vn, ve, vd)


def lat_lon_e7(home: Home, north_m: float, east_m: float) -> tuple[int, int]:
    """Flat-earth lat/lon (degE7) of a point north/east of home."""
    lat = home.lat_deg + math.degrees(north_m / EARTH_RADIUS_M)
    scale = EARTH_RADIUS_M * math.cos(math.radians(home.lat_deg))
    lon = home.lon_deg + math.degrees(east_m / scale)
    return (round(lat * 1e7), round(lon * 1e7))


def _cdeg360(a: float) -> int:
    return round(math.degrees(a) * 100.0) % 36000


def _pwm(value: float, limit: float) -> int:
    return round(PWM_CENTRE + PWM_HALF_RANGE * max(-1.0, min(1.0, value / limit)))


def heartbeat(sn: Snapshot) -> Any:
    """HEARTBEAT from a snapshot."""
    return mavlink.MAVLink_heartbeat_message(12, 3, sn.base_mode, sn.mode, sn.system_status, 3)


def sys_status(sn: Snapshot) -> Any:
    """SYS_STATUS from a snapshot."""
    b = SENSOR_BITS
    return mavlink.MAVLink_sys_status_message(b, b, b, 0, 16000, 0, 100, 0, 0, 0, 0, 0, 0)


def system_time(sn: Snapshot) -> Any:
    """SYSTEM_TIME from a snapshot."""
    return mavlink.MAVLink_system_time_message(sn.unix_usec, sn.time_boot_ms)


def attitude(sn: Snapshot) -> Any:
    """ATTITUDE from a snapshot."""
    s = sn.state
    return mavlink.MAVLink_attitude_message(
        sn.time_boot_ms, s[9], s[10], wrap_pi(s[11]), s[3], s[4], s[5]
    )


def global_position_int(sn: Snapshot) -> Any:
    """GLOBAL_POSITION_INT from a snapshot."""
    s, (vn, ve, vd) = sn.state, sn.v_ned
    depth = float(s[8])
    return mavlink.MAVLink_global_position_int_message(
        sn.time_boot_ms, sn.lat_e7, sn.lon_e7, round((sn.home.alt_m - depth) * 1000.0),
        round(-depth * 1000.0), round(vn * 100.0), round(ve * 100.0), round(vd * 100.0),
        _cdeg360(s[11]),
    )  # fmt: skip


def local_position_ned(sn: Snapshot) -> Any:
    """LOCAL_POSITION_NED from a snapshot."""
    s, (vn, ve, vd) = sn.state, sn.v_ned
    return mavlink.MAVLink_local_position_ned_message(sn.time_boot_ms, s[6], s[7], s[8], vn, ve, vd)


def vfr_hud(sn: Snapshot) -> Any:
    """VFR_HUD from a snapshot."""
    s, (vn, ve, vd) = sn.state, sn.v_ned
    throttle = round(100.0 * abs(float(s[14])) / sn.rpm_max)
    return mavlink.MAVLink_vfr_hud_message(
        s[0], math.hypot(vn, ve), _cdeg360(s[11]) // 100, throttle, sn.home.alt_m - s[8], -vd
    )


def scaled_pressure2(sn: Snapshot) -> Any:
    """SCALED_PRESSURE2 from a snapshot."""
    press = SURFACE_PRESSURE_HPA + sn.rho_g * max(float(sn.state[8]), 0.0) / 100.0
    return mavlink.MAVLink_scaled_pressure2_message(
        sn.time_boot_ms, press, 0.0, WATER_TEMPERATURE_CDEG
    )


def scaled_pressure(sn: Snapshot) -> Any:
    """SCALED_PRESSURE from a snapshot."""
    return mavlink.MAVLink_scaled_pressure_message(sn.time_boot_ms, SURFACE_PRESSURE_HPA, 0.0, 2000)


def servo_output_raw(sn: Snapshot) -> Any:
    """SERVO_OUTPUT_RAW from a snapshot."""
    ds, dr, n = sn.cmd
    pwm = [_pwm(ds, sn.fin_max), _pwm(dr, sn.fin_max), _pwm(n, sn.rpm_max)] + [0] * 5
    return mavlink.MAVLink_servo_output_raw_message(sn.time_boot_ms * 1000, 0, *pwm)


def ekf_status_report(sn: Snapshot) -> Any:
    """EKF_STATUS_REPORT from a snapshot."""
    return mavlink.MAVLink_ekf_status_report_message(EKF_FLAGS_OK, 0.0, 0.0, 0.0, 0.0, 0.0)


def gps_raw_int(sn: Snapshot) -> Any:
    """GPS_RAW_INT from a snapshot."""
    at_surface = float(sn.state[8]) < SURFACE_DEPTH_M  # no GNSS under water
    return mavlink.MAVLink_gps_raw_int_message(
        sn.time_boot_ms * 1000, 3 if at_surface else 1, sn.lat_e7, sn.lon_e7,
        round((sn.home.alt_m - float(sn.state[8])) * 1000.0), 100, 100,
        round(math.hypot(*sn.v_ned[:2]) * 100.0), _cdeg360(float(sn.state[11])),
        10 if at_surface else 0,
    )  # fmt: skip


def home_position(sn: Snapshot) -> Any:
    """HOME_POSITION from a snapshot (x, y: home in the local NED frame)."""
    h = sn.home
    return mavlink.MAVLink_home_position_message(
        round(h.lat_deg * 1e7), round(h.lon_deg * 1e7), round(h.alt_m * 1000.0),
        sn.home_ned[0], sn.home_ned[1], 0.0, [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0,
        sn.time_boot_ms * 1000,
    )  # fmt: skip


def rpm(sn: Snapshot) -> Any:
    """RPM (ardupilotmega): rpm1 = propeller speed, rpm2 = propeller command (rpm, signed)."""
    return mavlink.MAVLink_rpm_message(float(sn.state[14]), float(sn.cmd[2]))


def extended_sys_state(sn: Snapshot) -> Any:
    """EXTENDED_SYS_STATE: ON_GROUND floating at the surface disarmed, else IN_AIR (under way)."""
    floating = float(sn.state[8]) < SURFACE_DEPTH_M and not sn.base_mode & SAFETY_ARMED
    landed = MAV_LANDED_STATE_ON_GROUND if floating else MAV_LANDED_STATE_IN_AIR
    return mavlink.MAVLink_extended_sys_state_message(MAV_VTOL_STATE_UNDEFINED, landed)


def rtf_value(sn: Snapshot) -> Any:
    """NAMED_VALUE_FLOAT "RTF": the achieved real-time factor."""
    return mavlink.MAVLink_named_value_float_message(sn.time_boot_ms, b"RTF", sn.rtf)


#: Message id -> encoder; an encoder may return None (nothing to send in this mode).
ENCODERS: dict[int, Callable[[Snapshot], Any]] = {
    0: heartbeat, 1: sys_status, 2: system_time, 24: gps_raw_int, 29: scaled_pressure,
    30: attitude, 32: local_position_ned, 33: global_position_int, 36: servo_output_raw,
    62: nav_controller_output, 74: vfr_hud, 83: attitude_target, 85: position_target_local_ned,
    87: position_target_global_int, 137: scaled_pressure2, 193: ekf_status_report,
    226: rpm, 242: home_position, 245: extended_sys_state, 251: rtf_value,
}  # fmt: skip
