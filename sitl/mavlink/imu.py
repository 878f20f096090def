"""Inertial telemetry: RAW_IMU, SCALED_IMU2 (from ``Simulation.imu``) and AHRS2 (ArduPilot's units).

RAW_IMU (27) and SCALED_IMU2 (116), RAW_SENS group at 2 Hz as ArduSub: acceleration in mG
(1000 / g per m/s^2; at rest z reads -1000), rates in mrad/s, field in mgauss, body FRD; the
IMU temperature is the water's (15 degC). Both IMUs read the same simulated sensor (in an
environment with sensors: the AHRS model's rates, ``sitl.core.imu.sensed_imu``). AHRS2 (178,
EXTRA1 at 10 Hz): ArduPilot's second attitude estimate; here the vehicle's attitude and
position (m AMSL = surface datum - depth): in an environment, its estimate.
"""

from __future__ import annotations

from sitl.mavlink.framing import Values
from sitl.mavlink.snapshot import Snapshot
from sitl.mavlink.state_values import WATER_TEMPERATURE_CDEG, ahrs2_values

#: IMU temperature reported (cdegC): the water's.
IMU_TEMPERATURE_CDEG = WATER_TEMPERATURE_CDEG
STANDARD_GRAVITY = 9.80665


def _scaled(sn: Snapshot) -> tuple[int, ...] | None:
    imu = sn.imu
    if imu is None:
        return None
    acc = (round(a * 1000.0 / STANDARD_GRAVITY) for a in imu.accel)
    gyro = (round(w * 1000.0) for w in imu.gyro)
    mag = (round(b * 1000.0) for b in imu.mag)
    return (*acc, *gyro, *mag)


def raw_imu(sn: Snapshot) -> Values | None:
    """RAW_IMU (first IMU), or None while the plant cannot give a reading."""
    values = _scaled(sn)
    if values is None:
        return None
    return (sn.time_boot_ms * 1000, *values, 0, IMU_TEMPERATURE_CDEG)


def scaled_imu2(sn: Snapshot) -> Values | None:
    """SCALED_IMU2 (second IMU: the same simulated sensor)."""
    values = _scaled(sn)
    if values is None:
        return None
    return (sn.time_boot_ms, *values, IMU_TEMPERATURE_CDEG)


def ahrs2(sn: Snapshot) -> Values:
    """AHRS2: attitude (rad) and position (m AMSL, degE7)."""
    return ahrs2_values(sn.state, sn.home.alt_m, sn.lat_e7, sn.lon_e7)
