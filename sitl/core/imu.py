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

import math
from dataclasses import dataclass

import numpy as np

from autopilot.state import I_N, I_P, I_PHI, I_PSI, I_Q, I_R, I_THETA, I_U, I_V, I_W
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


def _to_body(
    vec: tuple[float, float, float], *, phi: float, theta: float, psi: float
) -> tuple[float, float, float]:
    """R(phi, theta, psi)^T vec: an NED vector in body FRD (zyx Euler angles, rad)."""
    cf, sf, ct, st, cp, sp = (math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta),
                              math.cos(psi), math.sin(psi))  # fmt: skip
    n, e, d = vec
    x = ct * cp * n + ct * sp * e - st * d
    y = (sf * st * cp - cf * sp) * n + (sf * st * sp + cf * cp) * e + sf * ct * d
    z = (cf * st * cp + sf * sp) * n + (cf * st * sp - sf * cp) * e + cf * ct * d
    return (x, y, z)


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
    u, v, w = float(s[I_U]), float(s[I_V]), float(s[I_W])
    p, q, r = float(s[I_P]), float(s[I_Q]), float(s[I_R])
    phi, theta, psi = float(s[I_PHI]), float(s[I_THETA]), float(s[I_PSI])
    gx, gy, gz = _to_body((0.0, 0.0, model.params.g), phi=phi, theta=theta, psi=psi)
    accel = (
        float(x_dot[0]) + q * w - r * v - gx,
        float(x_dot[1]) + r * u - p * w - gy,
        float(x_dot[2]) + p * v - q * u - gz,
    )
    mag = _to_body(EARTH_FIELD_NED_GAUSS, phi=phi, theta=theta, psi=psi)
    return ImuSample(accel=accel, gyro=(p, q, r), mag=mag)


def sensed_imu(ideal: ImuSample, x: np.ndarray) -> ImuSample:
    """The IMU reading with the AHRS's rates and the field in its measured attitude.

    Args:
        ideal: The plant's reading (``imu_sample``): its specific force is kept.
        x: The navigation estimate (15 entries): p, q, r the AHRS rates (rad/s), phi, theta
            the AHRS attitude and psi the compass heading (rad).
    """
    mag = _to_body(EARTH_FIELD_NED_GAUSS, phi=float(x[I_PHI]), theta=float(x[I_THETA]),
                   psi=float(x[I_PSI]))  # fmt: skip
    return ImuSample(accel=ideal.accel, gyro=(float(x[I_P]), float(x[I_Q]), float(x[I_R])),
                     mag=mag)  # fmt: skip
