"""sitl/core/imu.py: an ideal IMU at the CB: specific force, rates and the Earth's field."""

from __future__ import annotations

import math

import pytest

from autopilot.state import I_PSI, I_Q, I_THETA
from sitl.core.imu import EARTH_FIELD_NED_GAUSS, imu_sample
from sitl.plant import load_vehicle

G = 9.81
ACC_TOL = 1e-9  # m/s^2


def test_at_rest_submerged_it_reads_the_rise_minus_g():
    model = load_vehicle()
    s = model.initial_state(depth_m=20.0)  # at rest: only the 7 N net buoyancy acts
    imu = imu_sample(model, s)
    x_dot = model.derivatives(s, (0.0, 0.0, 0.0))  # no rates: no transport term
    want = (x_dot[0], x_dot[1], x_dot[2] - G)
    assert imu.accel == pytest.approx(want, abs=ACC_TOL)
    assert x_dot[2] < 0.0, "a positively buoyant vehicle accelerates up (z down)"
    w_dot = model.M_inv[2, 2] * (model.params.W - model.params.B)
    assert x_dot[2] == pytest.approx(w_dot, rel=1e-9), "heave: (M^-1 tau)_z, tau_z = W - B"


def test_floating_at_rest_reads_minus_g_and_the_field_follows_the_heading():
    model = load_vehicle()
    s = model.initial_state(heading_rad=math.radians(90.0))
    imu = imu_sample(model, s)
    assert imu.accel == pytest.approx((0.0, 0.0, -G), abs=1e-6)
    north, _, down = EARTH_FIELD_NED_GAUSS
    assert imu.mag == pytest.approx((0.0, -north, down), abs=1e-12), "heading east: north is left"
    s[I_PSI] = 0.0
    s[I_THETA] = math.radians(30.0)
    s[I_Q] = 0.1
    imu = imu_sample(model, s)
    assert imu.gyro == (0.0, 0.1, 0.0)
    th = math.radians(30.0)
    assert imu.mag[0] == pytest.approx(north * math.cos(th) - down * math.sin(th), abs=1e-12)
