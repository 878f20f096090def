"""What the inertial sensors read: specific force, body rates, magnetic field (body FRD, SI).

``imu_sample`` is the one source of the IMU telemetry (RAW_IMU, SCALED_IMU2): it reads the
plant, an ideal IMU at the centre of buoyancy; in an ocean with sensors ``sensed_imu`` puts the
AHRS model's readings in it (``sitl.ocean.sensors``: gyro rates with noise and bias random
walk, and the field as the measured attitude and compass heading see it). The ocean has no
accelerometer model, so the specific force stays the plant's.

The accelerometer measures the specific force

    f = (d nu_1 / dt + omega x nu_1) - R^T g_n,   g_n = (0, 0, g) NED

(the body-frame derivative of the velocity nu_1 = (u, v, w) from the plant's equations, plus the
transport term, minus gravity), so a vehicle at rest reads (0, 0, -g): ArduPilot's
convention, z down. The gyros read omega = (p, q, r). The magnetometer reads a constant Earth
field (``EARTH_FIELD_NED_GAUSS``, no declination) rotated into the body.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from autopilot.jit import jitable
from autopilot.state import I_N, I_P, I_Q, I_R, I_U, I_V, I_W
from sitl.ocean.frames import ned_to_body
from sitl.plant import PlantFault, VehicleModel

#: The Earth's field (gauss, NED): 0.22 G horizontal to the north, 0.42 G down (a mid-latitude
#: northern field; the declination is taken as zero, so magnetic north is true north).
EARTH_FIELD_NED_GAUSS = (0.22, 0.0, 0.42)


@dataclass(frozen=True, slots=True, kw_only=True)
class ImuSample:
    """One reading, body FRD.

    Attributes:
        accel: Specific force (m/s^2).
        gyro: Angular rate (rad/s).
        mag: Magnetic field (gauss).
    """

    accel: tuple[float, float, float]
    gyro: tuple[float, float, float]
    mag: tuple[float, float, float]


@jitable
def specific_force(s: Any, x_dot: Any, g: float) -> tuple[float, float, float]:
    """The accelerometer's reading (m/s^2, body FRD) in state s, from the plant's x_dot.

    d nu_1 / dt (x_dot[0:3]) plus omega x nu_1, minus gravity in the body frame (module doc).
    """
    u, v, w, p, q, r = s[I_U], s[I_V], s[I_W], s[I_P], s[I_Q], s[I_R]
    gx, gy, gz = ned_to_body(s, 0.0, 0.0, g)
    return (x_dot[0] + q * w - r * v - gx, x_dot[1] + r * u - p * w - gy,
            x_dot[2] + p * v - q * u - gz)  # fmt: skip


@jitable
def earth_field(s: Any) -> tuple[float, float, float]:
    """The magnetometer's reading (gauss, body FRD) in the attitude of state s."""
    n, e, d = EARTH_FIELD_NED_GAUSS
    return ned_to_body(s, n, e, d)


def imu_sample(model: VehicleModel, s: np.ndarray) -> ImuSample | None:
    """The IMU reading in state ``s`` (15 entries), or None where the plant cannot say.

    Args:
        model: The plant (its equations give d nu / dt).
        s: Full state (layout ``autopilot.state``); the fins and the propeller as they are.
    """
    ds, dr = model.applied_fins(s)
    try:
        x_dot = model.derivatives(s, (ds, dr, float(s[I_N])))
    except PlantFault:
        return None
    ax, ay, az = specific_force(s, x_dot, model.params.g)
    return ImuSample(
        accel=(float(ax), float(ay), float(az)),
        gyro=(float(s[I_P]), float(s[I_Q]), float(s[I_R])),
        mag=earth_field(s),
    )


def sensed_imu(ideal: ImuSample, x: np.ndarray) -> ImuSample:
    """The IMU reading with the AHRS's rates and the field in its measured attitude.

    Args:
        ideal: The plant's reading (``imu_sample``): its specific force is kept.
        x: The navigation estimate (15 entries): p, q, r the AHRS rates (rad/s), phi, theta
            the AHRS attitude and psi the compass heading (rad).
    """
    return ImuSample(
        accel=ideal.accel, gyro=(float(x[I_P]), float(x[I_Q]), float(x[I_R])), mag=earth_field(x)
    )
