"""Typed state -> wire telemetry (the outbound MAVLink boundary).

A ``Snapshot`` is built at most once per physics step in which something is due; encoders
turn it into unpacked pymavlink messages that each link packs with its own sequence number.
Conventions (ArduSub): home is at the water surface, ``relative_alt = -depth``; AMSL altitude
is the surface datum minus depth; SCALED_PRESSURE2 is the water-pressure (depth) sensor,
``press_abs = 1013.25 hPa + rho g depth``; SERVO_OUTPUT_RAW carries the commanded stern plane
(servo1), rudder (servo2) and thruster (servo3) as PWM ``1500 + 400 * value / limit`` (so
1100..1900 us; + is the plant's sign: stern plane + dives, rudder + turns to port, thruster +
ahead). All times are simulated.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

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


@dataclass(frozen=True, slots=True, kw_only=True)
class Home:
    """Home at the water surface: lat/lon (deg), surface altitude AMSL (m), heading (rad)."""

    lat_deg: float
    lon_deg: float
    alt_m: float
    heading: float


@dataclass(frozen=True, slots=True, kw_only=True)
class Targets:
    """What the vehicle is trying to do (for POSITION_TARGET_* / NAV_CONTROLLER_OUTPUT)."""

    depth: float | None  # m, None when depth is not controlled
    pitch: float | None  # rad (the pitch reference, also in depth mode)
    heading: float | None  # rad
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


def _wrap_pi(a: float) -> float:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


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
        sn.time_boot_ms, s[9], s[10], _wrap_pi(s[11]), s[3], s[4], s[5]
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
    at_surface = float(sn.state[8]) < 0.5  # no GNSS under water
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


def _target_mask(t: Targets) -> int:
    mask = 1 | 2 | 8 | 16 | 32 | 64 | 128 | 256
    mask |= 0 if t.depth is not None else 4
    mask |= 0 if t.heading is not None else 1024
    return mask | (0 if t.yaw_rate is not None else 2048)


def position_target_global_int(sn: Snapshot) -> Any:
    """POSITION_TARGET_GLOBAL_INT from a snapshot; in AUTO lat/lon are the current target's."""
    t = sn.targets
    if sn.mode == 19:
        return None
    mask, lat, lon = _target_mask(t), sn.lat_e7, sn.lon_e7
    a = sn.auto
    if a is not None and a.lat_e7 is not None and a.lon_e7 is not None:
        mask, lat, lon = mask & ~3, a.lat_e7, a.lon_e7  # x/y valid: the waypoint
    return mavlink.MAVLink_position_target_global_int_message(
        sn.time_boot_ms, 6, mask, lat, lon,
        -(t.depth if t.depth is not None else 0.0), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        _wrap_pi(t.heading or 0.0), t.yaw_rate or 0.0,
    )  # fmt: skip


def position_target_local_ned(sn: Snapshot) -> Any:
    """POSITION_TARGET_LOCAL_NED from a snapshot."""
    t, s = sn.targets, sn.state
    if sn.mode == 19:
        return None
    return mavlink.MAVLink_position_target_local_ned_message(
        sn.time_boot_ms, 1, _target_mask(t), s[6], s[7],
        t.depth if t.depth is not None else 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        _wrap_pi(t.heading or 0.0), t.yaw_rate or 0.0,
    )  # fmt: skip


def attitude_target(sn: Snapshot) -> Any:
    """ATTITUDE_TARGET from a snapshot."""
    t = sn.targets
    if sn.mode == 19:
        return None
    th, psi = (t.pitch or 0.0) * 0.5, (t.heading or 0.0) * 0.5
    q = [math.cos(th) * math.cos(psi), -math.sin(th) * math.sin(psi),
         math.sin(th) * math.cos(psi), math.cos(th) * math.sin(psi)]  # fmt: skip
    mask = (0 if t.pitch is not None else 128) | 1 | 2 | (0 if t.yaw_rate is not None else 4)
    return mavlink.MAVLink_attitude_target_message(
        sn.time_boot_ms, mask, q, 0.0, 0.0, t.yaw_rate or 0.0, abs(t.rpm) / sn.rpm_max
    )


def nav_controller_output(sn: Snapshot) -> Any:
    """NAV_CONTROLLER_OUTPUT from a snapshot (bearings in deg 0..359).

    alt_error = depth - target depth (= target alt - alt, as ArduPilot); in AUTO also the
    bearing to and distance from the current target and the cross-track error (m).
    """
    t, s = sn.targets, sn.state
    if sn.mode == 19:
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


def rtf_value(sn: Snapshot) -> Any:
    """NAMED_VALUE_FLOAT "RTF": the achieved real-time factor."""
    return mavlink.MAVLink_named_value_float_message(sn.time_boot_ms, b"RTF", sn.rtf)


#: Message id -> encoder; an encoder may return None (nothing to send in this mode).
ENCODERS: dict[int, Callable[[Snapshot], Any]] = {
    0: heartbeat, 1: sys_status, 2: system_time, 24: gps_raw_int, 29: scaled_pressure,
    30: attitude, 32: local_position_ned, 33: global_position_int, 36: servo_output_raw,
    62: nav_controller_output, 74: vfr_hud, 83: attitude_target, 85: position_target_local_ned,
    87: position_target_global_int, 137: scaled_pressure2, 193: ekf_status_report,
    242: home_position, 251: rtf_value,
}  # fmt: skip
