"""Seeded runs: bit-identical for a seed whatever the block size, other noise for another seed,
the default environment changes nothing, and the autopilot can fly on the estimate."""

from __future__ import annotations

import math

import numpy as np
import pytest

from autopilot.state import I_U, I_X, I_Z, N_STATE
from sitl.ocean import Ocean, OceanRun, load_environment
from sitl.ocean.layout import E_EVENTS
from sitl.plant import VehicleModel, load_params
from tests.sitl.ocean.harness import environment, glide, ocean, state

N_STEPS = 3000  # 30 s: every sensor samples, noise blocks of 64 refill many times


def history(oc: Ocean, seed: int, *, block: int = 4096) -> np.ndarray:
    s = state(depth=10.0, heading=0.4)
    run = OceanRun(oc, s, seed=seed, block=block)
    return glide(run, s, N_STEPS)[1]


@pytest.fixture(scope="module")
def coastal():
    return Ocean(environment=load_environment("coastal_survey"), vehicle=load_params(), dt=0.01)


def first_difference(a: np.ndarray, b: np.ndarray) -> str:
    bad = np.nonzero(~np.all((a == b) | (np.isnan(a) & np.isnan(b)), axis=1))[0]
    return "none" if bad.size == 0 else f"step {bad[0] + 1}"


def test_same_seed_is_bit_identical_at_any_block_size(coastal):
    a, b = history(coastal, 7), history(coastal, 7, block=64)
    assert first_difference(a, b) == "none", (
        f"want identical runs, first difference at {first_difference(a, b)}"
    )
    assert first_difference(a, history(coastal, 7)) == "none"


def test_another_seed_gives_other_noise(coastal):
    a, b = history(coastal, 7), history(coastal, 8)
    assert not np.array_equal(a[:, I_Z], b[:, I_Z]), "want other depth noise for another seed"


def test_perfect_sensors_report_the_truth_with_velocity_through_the_water(tmp_path):
    env = environment(tmp_path, "[current]\nspeed_m_s = 0.3\ntoward_deg = 90.0\n")
    s = state(heading=0.0)
    run = OceanRun(ocean(env), s, seed=1)
    truth, est = glide(run, s, 100)
    np.testing.assert_array_equal(est[:, I_X:N_STATE], truth[:, I_X:])
    np.testing.assert_allclose(est[:, I_U : I_U + 3], [[1.5, -0.3, 0.0]] * 100, atol=1e-12)


def test_the_default_environment_is_the_identity():
    oc = Ocean(environment=load_environment(None), vehicle=load_params(), dt=0.01)
    assert oc.is_identity
    assert oc.vehicle_in_water is oc.vehicle
    s = state(depth=10.0)
    run = OceanRun(oc, s, seed=0)
    assert np.array_equal(run.current_ned, np.zeros(3))
    truth, est = glide(run, s, 50)
    assert np.array_equal(est[:, :N_STATE], truth), "want the truth itself"
    assert not np.any(est[:, E_EVENTS]), "want no events"


def test_the_autopilot_holds_depth_flying_on_the_estimate(coastal):
    """Plant + NDI autopilot measuring the coastal-survey estimate: the true depth holds."""
    from autopilot import PitchMode, Setpoint, SpeedMode, YawMode, initial_state, load_gains
    from autopilot import step as ap_step

    model, gains = VehicleModel(coastal.vehicle_in_water), load_gains()
    s = model.initial_state(depth_m=10.0, heading_rad=0.4, u_m_s=1.5)
    run = OceanRun(coastal, s, seed=3)
    ap = initial_state(run.measurement)
    sp = Setpoint(pitch_mode=PitchMode.DEPTH, yaw_mode=YawMode.HEADING, speed_mode=SpeedMode.RPM,
                  depth=12.0, heading=0.4, rpm=1500.0)  # fmt: skip
    worst = 0.0
    for k in range(1, 6001):  # 60 s
        cmd, ap = ap_step(ap, measurement=run.measurement, setpoint=sp, gains=gains, model=model,
                          dt=0.01)  # fmt: skip
        s = run.step(model.step(s, (cmd.delta_s, cmd.delta_r, cmd.n), 0.01, run.current_ned))
        if k > 3000:
            worst = max(worst, abs(s[I_Z] - 12.0))
    # the depth sensor's bias (0.1 m sd) and noise are in the loop: allow 0.5 m
    assert worst < 0.5, f"want the true depth within 0.5 m of 12 m got {worst:.2f} m at t=30..60 s"
    assert math.isfinite(run.nav().pos_sd_m)
