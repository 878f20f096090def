"""Identities of the frames module and the kernel's kinematic rows (paper Eqs. 4, 29-31)."""

import math

import numpy as np
import pytest

from sitl.plant import load_vehicle
from sitl.plant.kinematics import (
    attitude_transform_zyx,
    euler_from_quaternion,
    quaternion_from_euler,
    rotation_zyx,
    ssa,
)

ANGLES = [
    (0.0, 0.0, 0.0),
    (0.3, -0.2, 1.0),
    (-1.2, 0.7, -2.5),
    (0.05, 1.2, 3.0),
]


def _rx(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _skew(w: np.ndarray) -> np.ndarray:
    return np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


@pytest.mark.parametrize(("phi", "theta", "psi"), ANGLES)
def test_j1_is_orthonormal_and_the_zyx_product(phi: float, theta: float, psi: float) -> None:
    R = rotation_zyx(phi, theta, psi)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    assert math.isclose(np.linalg.det(R), 1.0, rel_tol=1e-12)
    np.testing.assert_allclose(R, _rz(psi) @ _ry(theta) @ _rx(phi), atol=1e-12)


@pytest.mark.parametrize(("phi", "theta", "psi"), ANGLES)
def test_j2_matches_finite_differences_of_the_rotation(
    phi: float, theta: float, psi: float
) -> None:
    # R_dot = R S(omega) for body rates omega; J2 gives the Euler rates that produce it.
    omega = np.array([0.4, -0.3, 0.2])
    eta_dot = attitude_transform_zyx(phi, theta) @ omega
    h = 1e-6
    eta = np.array([phi, theta, psi])
    R_plus = rotation_zyx(*(eta + h * eta_dot))
    R_minus = rotation_zyx(*(eta - h * eta_dot))
    R_dot = (R_plus - R_minus) / (2 * h)
    np.testing.assert_allclose(R_dot, rotation_zyx(phi, theta, psi) @ _skew(omega), atol=1e-7)


@pytest.mark.parametrize(("phi", "theta", "psi"), ANGLES)
def test_kernel_kinematic_rows_equal_j1_and_j2(phi: float, theta: float, psi: float) -> None:
    model = load_vehicle()
    x = np.array([1.2, -0.3, 0.2, 0.1, -0.2, 0.3, 5.0, -3.0, 12.0, phi, theta, psi])
    xdot = model.derivatives(x, (0.0, 0.0, 0.0))
    np.testing.assert_allclose(xdot[6:9], rotation_zyx(phi, theta, psi) @ x[0:3], atol=1e-12)
    np.testing.assert_allclose(xdot[9:12], attitude_transform_zyx(phi, theta) @ x[3:6], atol=1e-12)


@pytest.mark.parametrize(("phi", "theta", "psi"), ANGLES)
def test_quaternion_round_trip_and_rotation(phi: float, theta: float, psi: float) -> None:
    qw, qx, qy, qz = quaternion_from_euler(phi, theta, psi)
    assert math.isclose(qw * qw + qx * qx + qy * qy + qz * qz, 1.0, rel_tol=1e-12)
    back = euler_from_quaternion(qw, qx, qy, qz)
    np.testing.assert_allclose(
        [ssa(a - b) for a, b in zip(back, (phi, theta, psi), strict=True)], 0, atol=1e-9
    )
    # Rotation matrix of the quaternion equals J1.
    R_q = np.array(
        [
            [1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qw * qz), 2 * (qx * qz + qw * qy)],
            [2 * (qx * qy + qw * qz), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qw * qx)],
            [2 * (qx * qz - qw * qy), 2 * (qy * qz + qw * qx), 1 - 2 * (qx * qx + qy * qy)],
        ]
    )
    np.testing.assert_allclose(R_q, rotation_zyx(phi, theta, psi), atol=1e-12)


@pytest.mark.parametrize("angle", [-10.0, -math.pi, -0.1, 0.0, math.pi, 3 * math.pi, 7.5])
def test_ssa_stays_in_range_and_keeps_the_angle(angle: float) -> None:
    wrapped = ssa(angle)
    assert -math.pi <= wrapped < math.pi
    assert math.isclose(math.cos(wrapped), math.cos(angle), abs_tol=1e-12)
    assert math.isclose(math.sin(wrapped), math.sin(angle), abs_tol=1e-12)
