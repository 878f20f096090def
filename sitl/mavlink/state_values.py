"""The state-derived telemetry: one definition, plain Python and compiled.

ATTITUDE, AHRS2, VFR_HUD, GLOBAL_POSITION_INT, LOCAL_POSITION_NED, SYSTEM_TIME,
SCALED_PRESSURE and RPM are functions of the state the vehicle knows (the truth, or in an
ocean its estimate; layout ``autopilot.state``), its velocity over ground, the clocks, the
propeller command and the home altitude and position. RAW_IMU and SCALED_IMU2 (the IMU's
reading, ``sitl.core.imu``), SERVO_OUTPUT_RAW (the actuator command on the outputs the
SERVOn_FUNCTION parameters name) and, without an ocean, SCALED_PRESSURE2 (the depth sensor)
and GPS_RAW_INT (the receiver) are as well, and SIMSTATE is of the true state. Each is a
``jitable`` (``autopilot.jit``): the Python encoders (``sitl.mavlink.encoders``) call them with
a snapshot's values (the state as Python floats), and the compiled framer
(``sitl.mavlink.state_frames``) inlines the same functions, so both give the same wire values.
They return each message's wire values (``sitl.mavlink.framing``). Velocities are NED m/s,
angles radians, altitudes m AMSL (the surface datum minus depth), positions degE7.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from autopilot.angles import ssa
from autopilot.jit import jitable
from autopilot.state import (
    I_N,
    I_P,
    I_PHI,
    I_PSI,
    I_Q,
    I_R,
    I_THETA,
    I_U,
    I_V,
    I_W,
    I_X,
    I_Y,
    I_Z,
)  # fmt: skip
from sitl.vehicle.pwm import PWM_CENTRE, PWM_HALF_RANGE

#: Surface pressure of the depth sensor (hPa), as ArduSub's BARO2_GND_PRESS default; the
#: autopilot's own barometer (SCALED_PRESSURE) reads it all the time, at 20 degC.
SURFACE_PRESSURE_HPA = 1013.25
BARO_TEMPERATURE_CDEG = 2000
#: The water's temperature (cdegC, 15 degC): what the depth sensor and the IMUs report.
WATER_TEMPERATURE_CDEG = 1500
#: Where ``wire_int`` clamps a value before rounding it: beyond every integer field but the
#: 64-bit ones (which carry times, never a rounded value), and inside int64.
ROUND_LIMIT = 2.0**62
#: m/s^2 per g: the IMU's accelerations in mG.
STANDARD_GRAVITY = 9.80665
#: GPS_RAW_INT fix types (MAVLink's GPS_FIX_TYPE): a 3D fix at the surface, none under water.
GPS_FIX_TYPE_NO_FIX, GPS_FIX_TYPE_3D_FIX = 1, 3
#: Receiver figures at the surface: eph, epv (cm) and satellites.
GPS_EPH_CM, GPS_EPV_CM, GPS_SATELLITES = 100, 100, 10
#: SERVO_OUTPUT_RAW: PWM 1500 +- 400 us over the output's range (``sitl.vehicle.pwm``); its
#: time_usec is a uint32 (it wraps every 71.6 min, as ArduPilot's micros32).
UINT32_WRAP = 1 << 32
#: SERVOn_FUNCTION values an output can carry here (ArduPilot's SRV_Channel numbers).
FUNCTION_NONE, FUNCTION_ELEVATOR, FUNCTION_RUDDER, FUNCTION_MOTOR1, FUNCTION_THROTTLE = (
    0, 19, 21, 33, 70,
)  # fmt: skip
#: Outputs SERVO_OUTPUT_RAW reports (SERVO1..8; servo9..16 are left at 0).
SERVO_OUTPUTS = 8


def servo_functions_of(functions: Sequence[int]) -> tuple[int, ...]:
    """SERVO1..8_FUNCTION as the value functions take them: ``SERVO_OUTPUTS``, padded with 0."""
    given = tuple(functions[:SERVO_OUTPUTS])
    return given + (FUNCTION_NONE,) * (SERVO_OUTPUTS - len(given))


@jitable
def wire_int(v: float) -> int:
    """``round(v)`` for an integer field, v first clamped to +-``ROUND_LIMIT``.

    Far outside a field (a plant blowing up) compiled code would overflow int64 where Python's
    integers do not; clamped first, both give the same integer, which the framers then send
    saturated to its field.
    """
    return round(min(max(v, -ROUND_LIMIT), ROUND_LIMIT))


@jitable
def amsl_mm(home_alt_m: float, depth: float) -> int:
    """Altitude AMSL (mm) at a depth (m): the surface datum (home's altitude) minus the depth."""
    return wire_int((home_alt_m - depth) * 1000.0)


@jitable
def ned_velocity(s: Any) -> tuple[float, float, float]:
    """Body velocity (u, v, w) rotated to NED with the zyx Euler angles (m/s)."""
    u, v, w = s[I_U], s[I_V], s[I_W]
    phi, th, psi = s[I_PHI], s[I_THETA], s[I_PSI]
    cf, sf, ct, st, cp, sp = (math.cos(phi), math.sin(phi), math.cos(th), math.sin(th),
                              math.cos(psi), math.sin(psi))  # fmt: skip
    vn = cp * ct * u + (cp * st * sf - sp * cf) * v + (cp * st * cf + sp * sf) * w
    ve = sp * ct * u + (sp * st * sf + cp * cf) * v + (sp * st * cf - cp * sf) * w
    vd = -st * u + ct * sf * v + ct * cf * w
    return (vn, ve, vd)


@jitable
def with_current(
    v: tuple[float, float, float], cur_n: float, cur_e: float
) -> tuple[float, float, float]:
    """A velocity through the water plus a horizontal current: the velocity over ground (NED)."""
    return (v[0] + cur_n, v[1] + cur_e, v[2])


@jitable
def ground_speed(vn: float, ve: float) -> float:
    """Horizontal speed (m/s) of a NED velocity (a square root: the same bits compiled)."""
    return math.sqrt(vn * vn + ve * ve)


@jitable
def cdeg360(angle: float) -> int:
    """An angle (rad) in centidegrees, 0..35999 (MAVLink headings)."""
    return wire_int(math.degrees(angle) * 100.0) % 36000


@jitable
def attitude_values(time_boot_ms: int, s: Any) -> tuple[Any, ...]:
    """ATTITUDE: roll, pitch, yaw (-pi..pi) and their body rates."""
    return (time_boot_ms, s[I_PHI], s[I_THETA], ssa(s[I_PSI]), s[I_P], s[I_Q], s[I_R])


@jitable
def ahrs2_values(s: Any, home_alt_m: float, lat_e7: int, lon_e7: int) -> tuple[Any, ...]:
    """AHRS2: attitude (rad) and position (m AMSL, degE7)."""
    return (s[I_PHI], s[I_THETA], ssa(s[I_PSI]), home_alt_m - s[I_Z], lat_e7, lon_e7)


@jitable
def simstate_values(s: Any, accel: Any, lat_e7: int, lon_e7: int) -> tuple[Any, ...]:
    """SIMSTATE (ArduPilot's SITL ground truth): the true state s, not what the vehicle knows.

    Attitude (rad, yaw -pi..pi), the accelerometer's true specific force (m/s^2, body FRD),
    the body rates (rad/s) and the position (degE7), as ArduPilot's ``SIM::simstate_send``.
    """
    return (s[I_PHI], s[I_THETA], ssa(s[I_PSI]), accel[0], accel[1], accel[2], s[I_P], s[I_Q],
            s[I_R], lat_e7, lon_e7)  # fmt: skip


@jitable
def vfr_hud_values(
    s: Any, vn: float, ve: float, vd: float, home_alt_m: float, rpm_max: float
) -> tuple[Any, ...]:
    """VFR_HUD: surge as airspeed, ground speed, heading (deg), throttle (% of max rpm), climb."""
    throttle = wire_int(100.0 * abs(s[I_N]) / rpm_max)
    return (s[I_U], ground_speed(vn, ve), cdeg360(s[I_PSI]) // 100, throttle,
            home_alt_m - s[I_Z], -vd)  # fmt: skip


@jitable
def global_position_int_values(
    time_boot_ms: int, s: Any, vn: float, ve: float, vd: float, home_alt_m: float,
    lat_e7: int, lon_e7: int,
) -> tuple[Any, ...]:  # fmt: skip
    """GLOBAL_POSITION_INT: position, altitudes (mm), velocity (cm/s), heading (cdeg)."""
    depth = s[I_Z]
    return (
        time_boot_ms, lat_e7, lon_e7, amsl_mm(home_alt_m, depth),
        wire_int(-depth * 1000.0), wire_int(vn * 100.0), wire_int(ve * 100.0),
        wire_int(vd * 100.0),
        cdeg360(s[I_PSI]),
    )  # fmt: skip


@jitable
def local_position_ned_values(
    time_boot_ms: int, s: Any, vn: float, ve: float, vd: float
) -> tuple[Any, ...]:
    """LOCAL_POSITION_NED: position (m) and velocity over ground (m/s) about the origin."""
    return (time_boot_ms, s[I_X], s[I_Y], s[I_Z], vn, ve, vd)


@jitable
def system_time_values(unix_usec: int, time_boot_ms: int) -> tuple[int, int]:
    """SYSTEM_TIME: the simulated Unix time (us) and boot time (ms)."""
    return (unix_usec, time_boot_ms)


@jitable
def scaled_pressure_values(time_boot_ms: int) -> tuple[Any, ...]:
    """SCALED_PRESSURE: the autopilot's barometer, dry inside the hull (surface pressure)."""
    return (time_boot_ms, SURFACE_PRESSURE_HPA, 0.0, BARO_TEMPERATURE_CDEG)


@jitable
def rpm_values(s: Any, rpm_command: float) -> tuple[float, float]:
    """RPM (ardupilotmega): rpm1 = propeller speed, rpm2 = its command (rpm, signed)."""
    return (s[I_N], rpm_command)


@jitable
def scaled_pressure2_values(time_boot_ms: int, depth: float, rho_g: float) -> tuple[Any, ...]:
    """SCALED_PRESSURE2: the depth sensor (hPa), the water's pressure above the surface's."""
    press = SURFACE_PRESSURE_HPA + rho_g * max(depth, 0.0) / 100.0
    return (time_boot_ms, press, 0.0, WATER_TEMPERATURE_CDEG)


@jitable
def gps_raw_int_values(
    time_boot_ms: int, s: Any, vn: float, ve: float, home_alt_m: float, lat_e7: int,
    lon_e7: int, surface_depth_m: float,
) -> tuple[Any, ...]:  # fmt: skip
    """GPS_RAW_INT of a perfect receiver: a fix at the surface, none below ``surface_depth_m``."""
    depth = s[I_Z]
    at_surface = depth < surface_depth_m
    return (
        time_boot_ms * 1000, GPS_FIX_TYPE_3D_FIX if at_surface else GPS_FIX_TYPE_NO_FIX,
        lat_e7, lon_e7, amsl_mm(home_alt_m, depth), GPS_EPH_CM, GPS_EPV_CM,
        wire_int(ground_speed(vn, ve) * 100.0), cdeg360(s[I_PSI]),
        GPS_SATELLITES if at_surface else 0,
    )  # fmt: skip


@jitable
def imu_units(accel: Any, gyro: Any, mag: Any) -> tuple[int, ...]:
    """An IMU reading (m/s^2, rad/s, gauss) in ArduPilot's units: mG, mrad/s, mgauss."""
    mg = 1000.0 / STANDARD_GRAVITY
    return (
        wire_int(accel[0] * mg), wire_int(accel[1] * mg), wire_int(accel[2] * mg),
        wire_int(gyro[0] * 1000.0), wire_int(gyro[1] * 1000.0), wire_int(gyro[2] * 1000.0),
        wire_int(mag[0] * 1000.0), wire_int(mag[1] * 1000.0), wire_int(mag[2] * 1000.0),
    )  # fmt: skip


@jitable
def raw_imu_values(time_boot_ms: int, units: Any) -> tuple[int, ...]:
    """RAW_IMU: the first IMU (``imu_units``), id 0, at the water's temperature."""
    return (time_boot_ms * 1000, units[0], units[1], units[2], units[3], units[4], units[5],
            units[6], units[7], units[8], 0, WATER_TEMPERATURE_CDEG)  # fmt: skip


@jitable
def scaled_imu2_values(time_boot_ms: int, units: Any) -> tuple[int, ...]:
    """SCALED_IMU2: the second IMU, the same simulated sensor."""
    return (time_boot_ms, units[0], units[1], units[2], units[3], units[4], units[5],
            units[6], units[7], units[8], WATER_TEMPERATURE_CDEG)  # fmt: skip


@jitable
def pwm(value: float, limit: float) -> int:
    """An output's PWM (us) for value in -limit..limit (clipped)."""
    return round(PWM_CENTRE + PWM_HALF_RANGE * max(-1.0, min(1.0, value / limit)))


@jitable
def servo_pwm(
    function: int, delta_s: float, delta_r: float, n: float, fin_max: float, rpm_max: float
) -> int:
    """What an output carrying SERVOn_FUNCTION ``function`` reads (us; 0: nothing)."""
    if function == FUNCTION_ELEVATOR:
        return pwm(delta_s, fin_max)
    if function == FUNCTION_RUDDER:
        return pwm(delta_r, fin_max)
    if function in (FUNCTION_MOTOR1, FUNCTION_THROTTLE):
        return pwm(n, rpm_max)
    return 0


@jitable
def servo_output_raw_values(
    time_boot_ms: int, delta_s: float, delta_r: float, n: float, fin_max: float,
    rpm_max: float, functions: Any,
) -> tuple[int, ...]:  # fmt: skip
    """SERVO_OUTPUT_RAW: the command (rad, rad, rpm) on SERVO1..8 (``functions``, 8 of them)."""
    f = functions
    return (
        time_boot_ms * 1000 % UINT32_WRAP, 0,
        servo_pwm(f[0], delta_s, delta_r, n, fin_max, rpm_max),
        servo_pwm(f[1], delta_s, delta_r, n, fin_max, rpm_max),
        servo_pwm(f[2], delta_s, delta_r, n, fin_max, rpm_max),
        servo_pwm(f[3], delta_s, delta_r, n, fin_max, rpm_max),
        servo_pwm(f[4], delta_s, delta_r, n, fin_max, rpm_max),
        servo_pwm(f[5], delta_s, delta_r, n, fin_max, rpm_max),
        servo_pwm(f[6], delta_s, delta_r, n, fin_max, rpm_max),
        servo_pwm(f[7], delta_s, delta_r, n, fin_max, rpm_max),
    )  # fmt: skip
