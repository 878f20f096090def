"""The state-derived telemetry: one definition, plain Python and compiled.

ATTITUDE, AHRS2, VFR_HUD, GLOBAL_POSITION_INT, LOCAL_POSITION_NED, SYSTEM_TIME,
SCALED_PRESSURE and RPM are functions of the state the vehicle knows (the truth, or in an
ocean its estimate; layout ``autopilot.state``), its velocity over ground, the clocks, the
propeller command and the home altitude and position. Each is a
``jitable`` (``autopilot.jit``): the Python encoders (``sitl.mavlink.encoders``) call them with
a snapshot's values (the state as Python floats), and the compiled framer
(``sitl.mavlink.state_frames``) inlines the same functions, so both give the same wire values.
They return each message's wire values (``sitl.mavlink.framing``). Velocities are NED m/s,
angles radians, altitudes m AMSL (the surface datum minus depth), positions degE7.
"""

from __future__ import annotations

import math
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

#: Surface pressure of the depth sensor (hPa), as ArduSub's BARO2_GND_PRESS default; the
#: autopilot's own barometer (SCALED_PRESSURE) reads it all the time, at 20 degC.
SURFACE_PRESSURE_HPA = 1013.25
BARO_TEMPERATURE_CDEG = 2000
#: The water's temperature (cdegC, 15 degC): what the depth sensor and the IMUs report.
WATER_TEMPERATURE_CDEG = 1500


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
    return round(math.degrees(angle) * 100.0) % 36000


@jitable
def attitude_values(time_boot_ms: int, s: Any) -> tuple[Any, ...]:
    """ATTITUDE: roll, pitch, yaw (-pi..pi) and their body rates."""
    return (time_boot_ms, s[I_PHI], s[I_THETA], ssa(s[I_PSI]), s[I_P], s[I_Q], s[I_R])


@jitable
def ahrs2_values(s: Any, home_alt_m: float, lat_e7: int, lon_e7: int) -> tuple[Any, ...]:
    """AHRS2: attitude (rad) and position (m AMSL, degE7)."""
    return (s[I_PHI], s[I_THETA], ssa(s[I_PSI]), home_alt_m - s[I_Z], lat_e7, lon_e7)


@jitable
def vfr_hud_values(
    s: Any, vn: float, ve: float, vd: float, home_alt_m: float, rpm_max: float
) -> tuple[Any, ...]:
    """VFR_HUD: surge as airspeed, ground speed, heading (deg), throttle (% of max rpm), climb."""
    throttle = round(100.0 * abs(s[I_N]) / rpm_max)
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
        time_boot_ms, lat_e7, lon_e7, round((home_alt_m - depth) * 1000.0),
        round(-depth * 1000.0), round(vn * 100.0), round(ve * 100.0), round(vd * 100.0),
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
