"""The predicted navigation error agrees with Monte-Carlo runs of the filter and sensors.

40 seeded runs of the coastal-survey sensors dead-reckon a 1 km straight leg at 1.5 m/s in
bottom lock (kinematic truth, dt = 0.1 s so it stays fast). The RMS of their final radial
errors is compared with ``predicted_error``: with 40 runs the sample RMS has a relative sd of
about 11 % (Gaussian errors), so the band is +-35 % (3 sd).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from autopilot.state import I_X, I_Y
from sitl.ocean import Ocean, OceanRun, load_environment, predicted_error
from sitl.ocean.layout import E_POS_SD
from sitl.plant import load_params
from tests.sitl.ocean.harness import glide, state

N_RUNS = 40
MC_REL_TOL = 0.35
DT_S = 0.1
LEG_M, SPEED_M_S, HEADING_RAD = 1000.0, 1.5, 0.3
SD_REL_TOL = 0.2  # the filter's own uncertainty against the heading-averaged prediction


@pytest.fixture(scope="module")
def monte_carlo():
    env = load_environment("coastal_survey")
    oc = Ocean(environment=env, vehicle=load_params(), dt=DT_S)
    n = round(LEG_M / SPEED_M_S / DT_S)
    errors, sds = [], []
    for seed in range(N_RUNS):
        s = state(depth=10.0, heading=HEADING_RAD, u=SPEED_M_S)
        run = OceanRun(oc, s, seed=seed)
        truth, est = glide(run, s, n)
        errors.append(math.hypot(est[-1, I_X] - truth[-1, I_X], est[-1, I_Y] - truth[-1, I_Y]))
        sds.append(est[-1, E_POS_SD])
    return env, np.array(errors), np.array(sds)


@pytest.mark.slow
def test_monte_carlo_error_matches_the_prediction_after_1_km(monte_carlo):
    env, errors, _ = monte_carlo
    assert env.sensors is not None
    pred = predicted_error(env.sensors, env.navigation, distance_m=LEG_M, speed_m_s=SPEED_M_S,
                           heading_rad=HEADING_RAD, start_sd_m=0.0, dt=DT_S)  # fmt: skip
    rms = math.sqrt(float(np.mean(errors**2)))
    assert rms == pytest.approx(pred.drms_m, rel=MC_REL_TOL), (
        f"want RMS {pred.drms_m:.2f} m (+-{MC_REL_TOL:.0%}) got {rms:.2f} m over {N_RUNS} runs "
        f"at t={LEG_M / SPEED_M_S:.0f} s"
    )


@pytest.mark.slow
def test_the_filter_reports_the_predicted_uncertainty(monte_carlo):
    env, _, sds = monte_carlo
    assert env.sensors is not None
    # The filter starts with the GPS's variance and averages the deviation over headings.
    pred = predicted_error(env.sensors, env.navigation, distance_m=LEG_M, speed_m_s=SPEED_M_S,
                           dt=DT_S)  # fmt: skip
    assert float(np.mean(sds)) == pytest.approx(pred.drms_m, rel=SD_REL_TOL)


def test_prediction_terms():
    env = load_environment("coastal_survey")
    assert env.sensors is not None
    near = predicted_error(env.sensors, env.navigation, distance_m=100.0, speed_m_s=1.5)
    far = predicted_error(env.sensors, env.navigation, distance_m=2000.0, speed_m_s=1.5)
    assert near.drms_m < far.drms_m
    # far from the fix the distance-proportional terms dominate: about 1 % of the distance
    assert far.per_distance == pytest.approx(0.0105, rel=0.1)
    with pytest.raises(ValueError, match="must be > 0"):
        predicted_error(env.sensors, env.navigation, distance_m=0.0, speed_m_s=1.5)
