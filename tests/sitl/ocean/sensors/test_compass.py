"""Compass: the one-cycle deviation, the per-run bias, wrapping."""

from __future__ import annotations

import math

import numpy as np
import pytest

from autopilot.state import I_PSI
from sitl.ocean import OceanRun
from sitl.ocean.sensors.compass import CompassSpec
from tests.sitl.ocean.harness import environment, ocean, sensors_toml, state

ANGLE_TOL_RAD = 1e-12


@pytest.mark.parametrize("heading_deg", [0.0, 75.0, 179.9, -120.0])
def test_deviation_follows_heading(tmp_path, heading_deg):
    compass = {"noise_sd_deg": 0.0, "deviation_deg": 2.0, "deviation_phase_deg": 40.0}
    env = environment(tmp_path, sensors_toml(compass=compass))
    psi = math.radians(heading_deg)
    run = OceanRun(ocean(env), state(heading=psi), seed=0)
    err = math.remainder(run.estimate[I_PSI] - psi, 2 * math.pi)
    want = CompassSpec(rate_hz=10.0, noise_sd=0.0, deviation=math.radians(2.0),
                       deviation_phase=math.radians(40.0)).heading_error(psi)  # fmt: skip
    assert err == pytest.approx(want, abs=ANGLE_TOL_RAD)
    assert want == pytest.approx(math.radians(2.0) * math.sin(psi + math.radians(40.0)))
    assert -math.pi <= run.estimate[I_PSI] < math.pi, "want the heading wrapped"


def test_bias_spread_across_runs(tmp_path):
    env = environment(tmp_path, sensors_toml(compass={"noise_sd_deg": 0.0, "bias_sd_deg": 0.5}))
    oc = ocean(env)
    errs = [
        OceanRun(oc, state(heading=1.0), seed=seed).estimate[I_PSI] - 1.0 for seed in range(400)
    ]
    assert np.std(errs) == pytest.approx(math.radians(0.5), rel=0.15)
