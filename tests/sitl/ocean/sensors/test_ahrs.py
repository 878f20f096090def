"""AHRS: attitude noise and bias, rate noise, and the gyro bias random walk."""

from __future__ import annotations

import math

import numpy as np
import pytest

from autopilot.state import I_P, I_PHI, I_THETA
from sitl.ocean import OceanRun
from sitl.ocean.layout import W_GYRO_BIAS
from tests.sitl.ocean.harness import environment, glide, ocean, sensors_toml, state

N_SEEDS = 300
VAR_REL_TOL = 0.2  # 300 runs x 3 axes: the sample variance has a 4.7 % sd; 0.2 is 4 sd
WALK_DEG_H_RT_H = 30.0
T_WALK_S = 60.0
WALK_DT_S = 1.0  # the walk is exact per sample at any step: 1 Hz keeps the test fast


def test_gyro_bias_walks_with_variance_growing_linearly_in_time(tmp_path):
    ahrs = {"rate_hz": 1.0, "rate_sd_deg_s": 0.0, "bias_walk_deg_h_rt_h": WALK_DEG_H_RT_H}
    oc = ocean(environment(tmp_path, sensors_toml(ahrs=ahrs)), dt=WALK_DT_S)
    half, full = [], []
    for seed in range(N_SEEDS):
        run = OceanRun(oc, state(u=0.0), seed=seed)
        glide(run, state(u=0.0), round(T_WALK_S / 2 / WALK_DT_S))
        half.extend(run.world[W_GYRO_BIAS : W_GYRO_BIAS + 3])
        glide(run, state(u=0.0), round(T_WALK_S / 2 / WALK_DT_S))
        full.extend(run.world[W_GYRO_BIAS : W_GYRO_BIAS + 3])
        assert run.estimate[I_P] == pytest.approx(run.world[W_GYRO_BIAS], abs=1e-15), (
            "want the rate reading to carry the bias"
        )
    sigma = math.radians(WALK_DEG_H_RT_H) / 3600.0 / 60.0  # rad/s per sqrt(s)
    for got, t in ((np.var(half), T_WALK_S / 2), (np.var(full), T_WALK_S)):
        assert got == pytest.approx(sigma**2 * t, rel=VAR_REL_TOL), f"want sigma^2 t at t={t} s"


N_SAMPLES = 20_000
SD_REL_TOL = 0.05


def test_attitude_and_rate_noise_have_their_sd(tmp_path):
    ahrs = {"rate_hz": 100.0, "attitude_sd_deg": 0.3, "rate_sd_deg_s": 0.05}
    run = OceanRun(ocean(environment(tmp_path, sensors_toml(ahrs=ahrs))), state(), seed=2)
    _, est = glide(run, state(), N_SAMPLES)
    assert est[:, I_PHI].std() == pytest.approx(math.radians(0.3), rel=SD_REL_TOL)
    assert est[:, I_THETA].std() == pytest.approx(math.radians(0.3), rel=SD_REL_TOL)
    assert est[:, I_P + 2].std() == pytest.approx(math.radians(0.05), rel=SD_REL_TOL)
