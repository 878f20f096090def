"""sitl/gym/env.py: the registered environments pass Gymnasium's checker, repeat under a seed,
and end episodes for the documented reasons."""

from __future__ import annotations

import math
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import sitl.gym
from autopilot.state import I_PSI, I_THETA, I_Z
from sitl.core import simulation
from sitl.gym import Reason, RemusEnv
from sitl.gym.layout import O_DEPTH, O_PITCH, T_DEPTH_ERR
from sitl.gym.tasks import FAIL_COST_PER_S
from sitl.plant.model import PITCH_LIMIT_RAD

ACTIONS = ("actuators", "setpoints")
STEPS = 40  # actions compared in the determinism rollouts (4 s)
ZERO = np.zeros(3, dtype=np.float32)
CRUISE = np.array([0.0, 0.0, 0.25], dtype=np.float32)  # fins neutral, 1500 rpm


@pytest.mark.parametrize("action", ACTIONS)
@pytest.mark.parametrize("env_id", sorted(sitl.gym.ENV_IDS))
def test_every_registered_environment_passes_the_gymnasium_checker(env_id, action):
    env = gymnasium.make(env_id, action=action, episode_s=2.0)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert not caught, f"want no checker warnings got {[str(w.message) for w in caught]}"
    assert env.unwrapped.task.name == sitl.gym.ENV_IDS[env_id]


def _rollout(env, seed, actions):
    obs, info = env.reset(seed=seed)
    rows = [(obs, 0.0, info["truth"])]
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        rows.append((obs, r, info["truth"]))
        if term or trunc:
            break
    return rows


@pytest.mark.parametrize("action", ACTIONS)
def test_the_same_seed_repeats_an_episode_bit_for_bit_and_another_seed_differs(action):
    rng = np.random.default_rng(np.random.SeedSequence(4))
    actions = rng.uniform(-1.0, 1.0, (STEPS, 3)).astype(np.float32)
    one, two = RemusEnv("waypoint", action=action), RemusEnv("waypoint", action=action)
    a, b = _rollout(one, 7, actions), _rollout(two, 7, actions)
    assert len(a) == len(b)
    for k, ((oa, ra, sa), (ob, rb, sb)) in enumerate(zip(a, b, strict=True)):
        assert np.array_equal(oa, ob), f"observations differ at step {k}"
        assert ra == rb, f"want reward {ra} got {rb} at step {k}"
        assert np.array_equal(sa, sb), f"true states differ at step {k}"
    other = _rollout(RemusEnv("waypoint", action=action), 8, actions)
    assert not np.array_equal(other[0][2], a[0][2]), "another seed starts elsewhere"


def test_reset_without_a_seed_continues_the_seed_sequence():
    one, two = RemusEnv("depth"), RemusEnv("depth")
    first, _ = one.reset(seed=3)
    second, info = one.reset()
    again, _ = two.reset(seed=3)
    again2, info2 = two.reset()
    assert np.array_equal(first, again)
    assert np.array_equal(second, again2)
    assert not np.array_equal(first, second), "the next episode draws anew"
    assert info["sensor_seed"] == info2["sensor_seed"]


def test_the_observation_is_the_estimate_and_the_truth_is_in_info():
    env = RemusEnv("depth", action="setpoints")
    obs, info = env.reset(seed=1)
    for _ in range(20):
        obs, *_, info = env.step(CRUISE)
    nav = env.sim.estimate()
    assert obs[O_DEPTH] == np.float32(nav.depth), "the depth observed is the sensor's"
    assert obs[O_DEPTH] != np.float32(info["truth"][I_Z]), "not the true depth"
    assert abs(obs[O_DEPTH] - info["truth"][I_Z]) < DEPTH_SENSOR_TOL_M
    z_ref = env.refs.z_ref[0]
    assert obs[T_DEPTH_ERR] == np.float32(nav.depth - z_ref)


DEPTH_SENSOR_TOL_M = 0.5  # the coastal survey's depth sensor: 0.10 m bias sd + 0.03 m noise


def _run_until_done(env, action, limit=20_000):
    for _ in range(limit):
        obs, r, term, trunc, info = env.step(action)
        if term or trunc:
            return obs, r, term, trunc, info
    raise AssertionError(f"want the episode to end within {limit} actions")


def test_a_dive_into_the_seafloor_ends_with_bottom_contact_and_the_failure_cost():
    env = RemusEnv("depth", dispersion=None)  # coastal survey: a flat 25 m floor
    env.reset(seed=2)
    _, r, term, trunc, info = _run_until_done(env, np.array([0.1, 0.0, 0.5], np.float32))
    assert not trunc
    assert term, "want a termination"
    assert info["reason"] == Reason.BOTTOM, f"got {Reason(info['reason']).name}"
    left = env.config.episode_s - info["t"]
    assert r < -FAIL_COST_PER_S * left * 0.99, f"want the failure cost in {r} ({left:.1f} s left)"
    assert info["truth"][I_Z] > FLOOR_M - 1.0, f"want the hull at the floor got {info['truth']}"


FLOOR_M = 25.0


def test_climbing_out_of_the_water_is_a_broach_and_the_time_limit_truncates():
    env = RemusEnv("heading", dispersion=None)
    env.reset(seed=5)
    _, _, term, _, info = _run_until_done(env, np.array([-0.3, 0.0, 0.5], np.float32))
    assert term, "want a termination"
    assert info["reason"] == Reason.BROACH, f"got {Reason(info['reason']).name}"
    assert info["truth"][I_Z] < 0.0, f"want the CB above the surface got {info['truth']}"
    short = RemusEnv("heading", environment=None, dispersion=None, episode_s=1.0)
    short.reset(seed=5)
    steps = [short.step(CRUISE) for _ in range(10)]
    assert [s[3] for s in steps] == [False] * 9 + [True], "truncated after 1 s, not before"
    assert steps[-1][4]["reason"] == Reason.TIME_LIMIT
    assert not steps[-1][2]
    with pytest.raises(RuntimeError, match="reset"):
        short.step(CRUISE)


def test_the_pitch_guard_ends_an_episode_on_the_last_good_state():
    env = RemusEnv("heading", dispersion=None)
    env.reset(seed=5)
    obs, r, term, _, info = _run_until_done(env, np.array([1.0, 0.0, 0.5], np.float32))
    assert term, "want a termination"
    assert info["reason"] == Reason.FAULT, f"got {Reason(info['reason']).name}"
    pitch = abs(info["truth"][I_THETA])
    assert math.radians(75.0) < pitch < PITCH_LIMIT_RAD, (
        f"want the last state before the 80 deg guard got pitch {math.degrees(pitch):.2f} deg "
        f"at t={info['t']:.2f} s"
    )
    seen = abs(float(obs[O_PITCH]) - info["truth"][I_THETA])
    assert seen < AHRS_TOL_RAD, f"want the observation of that state got {seen:.4f} rad off"
    assert r < -FAIL_COST_PER_S * (env.config.episode_s - info["t"]) * 0.99


AHRS_TOL_RAD = math.radians(2.0)  # the coastal survey's AHRS: 0.2 deg bias + 0.3 deg noise


def test_a_surface_start_is_the_sitl_boot_state_and_no_broach():
    env = RemusEnv("depth", start="surface", environment=None, dispersion=None)
    _, info = env.reset(seed=0)
    boot = simulation().state  # what remus-sitl starts from
    assert np.array_equal(info["truth"], boot), f"want the SITL's boot state got {info['truth']}"
    _, _, term, _, _ = env.step(ZERO)
    assert not term, "floating at the surface before the first dive is no broach"
    assert math.isclose(info["truth"][I_PSI], math.radians(185.0))


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"action": "fins"}, "action: want one of"),
        ({"control_period_s": 0.015}, "whole number"),
        ({"episode_s": -1.0}, "episode_s"),
        ({"speed_m_s": 9.0}, "speed_m_s"),
        ({"colour": "red"}, "unknown option"),
        ({"dispersion": "wide"}, "dispersion"),
        ({"environment": "no_such_sea"}, "no_such_sea"),
    ],
)
def test_bad_options_are_one_line_errors(options, match):
    with pytest.raises((ValueError, OSError), match=match):
        RemusEnv("depth", **options)
    with pytest.raises(ValueError, match="task"):
        RemusEnv("loop")
