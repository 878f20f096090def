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
from sitl.mavlink.state_values import ahrs2_values, imu_units, raw_imu_values, scaled_imu2_values


def _units(sn: Snapshot) -> tuple[int, ...] | None:
    imu = sn.imu
    return None if imu is None else imu_units(imu.accel, imu.gyro, imu.mag)


def raw_imu(sn: Snapshot) -> Values | None:
    """RAW_IMU (first IMU), or None while the plant cannot give a reading."""
    units = _units(sn)
    return None if units is None else raw_imu_values(sn.time_boot_ms, units)


def scaled_imu2(sn: Snapshot) -> Values | None:
    """SCALED_IMU2 (second IMU: the same simulated sensor)."""
    units = _units(sn)
    return None if units is None else scaled_imu2_values(sn.time_boot_ms, units)


def ahrs2(sn: Snapshot) -> Values:
    """AHRS2: attitude (rad) and position (m AMSL, degE7)."""
    return ahrs2_values(sn.state, sn.home.alt_m, sn.lat_e7, sn.lon_e7)
