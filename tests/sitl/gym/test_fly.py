"""sitl/gym/fly.py: the NDI baseline, flown unchanged on remus-sitl over MAVLink in lock-step,
gives the environment's trajectory (same seed) to the telemetry's rounding."""

from __future__ import annotations

import math

import numpy as np
import pytest

from autopilot.state import I_PSI, I_U, I_X, I_Y, I_Z
from sitl.gym import RemusEnv
from sitl.gym.baselines import NdiPolicy
from sitl.gym.fly import ATTITUDE, decode, fly
from sitl.gym.layout import N_NAV, O_DR_CMD, O_DS_CMD, OBS_NAMES
from sitl.ocean.layout import E_ALTITUDE

pytestmark = [pytest.mark.integration, pytest.mark.slow, pytest.mark.sitl_lockstep]

SEED = 3
STEPS = 150  # 30 s of 0.2 s actions: the dive from the surface and the first leg
#: The environment as remus-sitl flies today: still, bottomless water, perfect sensors, the
#: nominal vehicle, starting as the SITL boots.
OPTIONS = {"action": "setpoints", "environment": None, "dispersion": None, "start": "surface",
           "control_period_s": 0.2, "episode_s": 60.0}  # fmt: skip
#: float32 telemetry grown through the closed loop: measured 1.8e-6 m, 2.3e-7 m and
#: 1.9e-7 rad at most over these 30 s (seed 3); the bounds leave 50x.
POSITION_TOL_M = 1e-4
HEADING_TOL_RAD = 1e-5
SPEED_TOL_M_S = 1e-5
#: Observation entries: float32 rounding (relative, measured <= 1.2e-7) and the fins' PWM
#: step (1 / 400 of full scale: half a step either way).
OBS_TOL = 1e-5
FIN_TOL = 0.5 / 400.0 + 1e-6


def _environment_run():
    env = RemusEnv("waypoint", **OPTIONS)
    policy = NdiPolicy(env.config, env.task)
    obs, info = env.reset(seed=SEED)
    policy.reset(obs)
    states, observations = [info["truth"]], [obs]
    for _ in range(STEPS):
        obs, _, term, trunc, info = env.step(policy(obs))
        states.append(info["truth"])
        observations.append(obs)
        assert not term, f"episode ended at t={info['t']} s: {info['reason']}"
        assert not trunc, f"episode truncated at t={info['t']} s"
    return env, np.array(states), np.array(observations)


def test_the_ndi_policy_flies_the_environments_trajectory_on_the_sitl(sitl):
    env, truth, env_obs = _environment_run()
    policy = NdiPolicy(env.config, env.task)
    flight = fly(sitl, policy, config=env.config, task=env.task, seed=SEED, steps=STEPS,
                 reset=policy.reset)  # fmt: skip
    assert flight.states.shape == truth.shape
    for k in range(STEPS + 1):
        t = flight.t[k]
        got, want = flight.states[k], truth[k]
        d = math.hypot(got[I_X] - want[I_X], got[I_Y] - want[I_Y])
        assert d <= POSITION_TOL_M, f"want position within {POSITION_TOL_M} m got {d} at t={t}"
        dz = abs(got[I_Z] - want[I_Z])
        assert dz <= POSITION_TOL_M, f"want depth {want[I_Z]:.6f} got {got[I_Z]:.6f} at t={t}"
        dpsi = abs(math.remainder(got[I_PSI] - want[I_PSI], 2 * math.pi))
        assert dpsi <= HEADING_TOL_RAD, f"want heading within {HEADING_TOL_RAD} got {dpsi} at t={t}"
        du = abs(got[I_U] - want[I_U])
        assert du <= SPEED_TOL_M_S, f"want u {want[I_U]:.6f} got {got[I_U]:.6f} at t={t}"
        _same_observation(flight.observations[k], env_obs[k], t)
    assert truth[-1][I_Z] > 2.0, f"want the vehicle dived by the end got {truth[-1][I_Z]} m"


def _same_observation(got, want, t):
    for i, (g, w) in enumerate(zip(got, want, strict=True)):
        tol = FIN_TOL if i in (O_DS_CMD, O_DR_CMD) else OBS_TOL * max(1.0, abs(float(w)))
        assert abs(float(g) - float(w)) <= tol, (
            f"{OBS_NAMES[i]}: want {w} (+- {tol:.2g}) got {g} at t={t:.1f} s"
        )
    assert got.size > N_NAV


def test_decode_reads_each_field_into_its_entry():
    class Msg:
        def __init__(self, **kw):
            self.__dict__.update(kw)

    env = RemusEnv("depth", **OPTIONS)
    messages = {
        ATTITUDE: Msg(roll=0.1, pitch=-0.2, yaw=1.0, rollspeed=0.01, pitchspeed=0.02,
                      yawspeed=0.03),
        32: Msg(x=5.0, y=-3.0, z=7.5, vx=math.cos(1.0), vy=math.sin(1.0), vz=0.0),
        74: Msg(airspeed=1.0),
        36: Msg(servo1_raw=1700, servo2_raw=1300),
        226: Msg(rpm1=1500.0, rpm2=1600.0),
    }  # fmt: skip
    est, cmd = decode(env.config, messages)
    fin = env.config.fin_max
    assert np.allclose(cmd, [[0.5 * fin, -0.5 * fin, 1600.0]]), f"got {cmd}"
    assert est[0, I_Z] == 7.5
    assert abs(est[0, I_U] - 1.0) < 1e-12
    assert math.isnan(est[0, E_ALTITUDE])  # no DVL altitude over MAVLink
