"""Depth sensor: noise and per-run bias statistics, the density scale error, dropouts."""

from __future__ import annotations

import numpy as np
import pytest

from autopilot.state import I_Z
from sitl.ocean import OceanRun
from sitl.ocean.layout import W_DEPTH, W_DEPTH_AGE, W_PRESSURE
from sitl.ocean.sensors.depth import P_ATM_PA
from tests.sitl.ocean.harness import environment, glide, ocean, sensors_toml, state

N_SAMPLES = 20_000
SD_REL_TOL = 0.05  # 20 000 samples: the sample sd is within 1.5 % (3 sigma)
N_SEEDS = 400
BIAS_SD_REL_TOL = 0.15  # 400 runs: within about 10 % (3 sigma 10.6 %)
DROPOUT_TOL = 0.02


def readings(tmp_path, seed=0, n=N_SAMPLES, **depth):
    env = environment(tmp_path, sensors_toml(depth={"rate_hz": 100.0, **depth}))
    run = OceanRun(ocean(env), state(depth=12.0), seed=seed)
    out = np.empty((n, 3))
    s = state(depth=12.0)
    for k in range(n):
        run.step(s.copy())
        out[k] = run.world[W_DEPTH], run.world[W_PRESSURE], run.world[W_DEPTH_AGE]
    return out, run


def test_white_noise_has_its_sd_and_no_bias(tmp_path):
    out, _ = readings(tmp_path, noise_sd_m=0.05)
    err = out[:, 0] - 12.0
    assert err.std() == pytest.approx(0.05, rel=SD_REL_TOL)
    assert abs(err.mean()) < 3 * 0.05 / np.sqrt(N_SAMPLES), f"want no bias got {err.mean():.4f} m"


def test_bias_is_drawn_once_per_run(tmp_path):
    env = environment(tmp_path, sensors_toml(depth={"noise_sd_m": 0.0, "bias_sd_m": 0.1}))
    oc = ocean(env)
    first = []
    for seed in range(N_SEEDS):
        run = OceanRun(oc, state(depth=12.0), seed=seed)
        a = run.estimate[I_Z]
        glide(run, state(depth=12.0, u=0.0), 30)
        assert run.estimate[I_Z] == a, f"seed {seed}: want a constant bias within the run"
        first.append(a - 12.0)
    assert np.std(first) == pytest.approx(0.1, rel=BIAS_SD_REL_TOL)


def test_other_water_gives_the_density_scale_error_and_consistent_pressure(tmp_path):
    text = '[water]\nkind = "fresh"\n' + sensors_toml(depth={"noise_sd_m": 0.0})
    oc = ocean(environment(tmp_path, text))
    run = OceanRun(oc, state(depth=20.0), seed=1)
    want = 20.0 * oc.vehicle_in_water.rho / oc.vehicle.rho  # 998.2 / 1030
    assert run.estimate[I_Z] == pytest.approx(want, rel=1e-12), "want (rho / rho_assumed) z"
    pressure = P_ATM_PA + oc.vehicle.rho * oc.vehicle.g * want
    assert run.world[W_PRESSURE] == pytest.approx(pressure, rel=1e-12)


def test_dropouts_occur_at_their_rate(tmp_path):
    out, _ = readings(tmp_path, noise_sd_m=0.0, dropout_frac=0.3)
    fresh = np.mean(out[:, 2] == 0.0)
    assert fresh == pytest.approx(0.7, abs=DROPOUT_TOL), f"want 70 % valid samples got {fresh:.3f}"
