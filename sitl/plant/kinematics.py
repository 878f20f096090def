"""Frames and attitude: zyx Euler angles, rotation matrices and quaternions.

Reference (numpy) forms of the paper's Eqs. 4 and 31. The compiled plant writes the same
matrices out in scalars (``sitl.plant.kernel``); tests check the two agree.
"""

from __future__ import annotations

import math
from typing import TypeAlias

import numpy as np
import numpy.typing as npt

from autopilot.angles import ssa

__all__ = [
    "attitude_transform_zyx",
    "euler_from_quaternion",
    "quaternion_from_euler",
    "rotation_zyx",
    "ssa",
]

Vec: TypeAlias = npt.NDArray[np.float64]


def rotation_zyx(phi: float, theta: float, psi: float) -> Vec:
    """J1 of Eq. 4: rotation from body FRD to NED for zyx Euler angles (rad).

    Returns:
        3x3 orthonormal matrix R with v_ned = R @ v_body.
    """
    cphi, sphi = math.cos(phi), math.sin(phi)
    cth, sth = math.cos(theta), math.sin(theta)
    cpsi, spsi = math.cos(psi), math.sin(psi)
    return np.array(
        [
            [cpsi * cth, -spsi * cphi + cpsi * sth * sphi, spsi * sphi + cpsi * cphi * sth],
            [spsi * cth, cpsi * cphi + sphi * sth * spsi, -cpsi * sphi + sth * spsi * cphi],
            [-sth, cth * sphi, cth * cphi],
        ]
    )


def attitude_transform_zyx(phi: float, theta: float) -> Vec:
    """J2 of Eq. 31: body rates (p, q, r) to Euler-angle rates, singular at theta = +-90 deg.

    Args:
        phi: Roll (rad).
        theta: Pitch (rad).

    Returns:
        3x3 matrix T with [phi_dot, theta_dot, psi_dot] = T @ [p, q, r].
    """
    cphi, sphi = math.cos(phi), math.sin(phi)
    cth, tth = math.cos(theta), math.tan(theta)
    return np.array(
        [
            [1.0, sphi * tth, cphi * tth],
            [0.0, cphi, -sphi],
            [0.0, sphi / cth, cphi / cth],
        ]
    )


def quaternion_from_euler(
    phi: float, theta: float, psi: float
) -> tuple[float, float, float, float]:
    """Unit quaternion (w, x, y, z) of the body-to-NED rotation for zyx Euler angles (rad)."""
    cr, sr = math.cos(phi / 2), math.sin(phi / 2)
    cp, sp = math.cos(theta / 2), math.sin(theta / 2)
    cy, sy = math.cos(psi / 2), math.sin(psi / 2)
    return (
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    )


def euler_from_quaternion(qw: float, qx: float, qy: float, qz: float) -> tuple[float, float, float]:
    """Euler angles zyx (phi, theta, psi) in rad of a unit quaternion (w, x, y, z)."""
    phi = math.atan2(2 * (qw * qx + qy * qz), 1 - 2 * (qx * qx + qy * qy))
    theta = math.asin(max(-1.0, min(1.0, 2 * (qw * qy - qz * qx))))
    psi = math.atan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))
    return phi, theta, psi
