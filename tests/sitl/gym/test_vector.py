"""sitl/gym/vector.py: K vehicles in one compiled call equal K single environments in
Gymnasium's own SyncVectorEnv, step for step, through every autoreset mode."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import sitl.gym  # noqa: F401 (registers the environments)
from sitl.gym import Reason, RemusEnv, RemusVectorEnv

EQUAL_TOL = 1e-12  # rewards (1) and true states (m, rad, m/s, rpm), absolute
K = 3
EPISODE_S = 8.0  # short episodes: every vehicle is reset twice in a run
STEPS = 170
#: Vehicle 0 pitches up into the 80 deg guard (a fault at about 6.4 s); the others fly
#: random actions until the time limit, so episodes end at different steps.
NOSE_UP = np.array([1.0, 0.0, 0.5], dtype=np.float32)


def _actions(seed: int) -> np.ndarray:
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    a = rng.uniform(-0.3, 0.3, (STEPS, K, 3)).astype(np.float32)
    a[:, :, 2] = 0.25
    a[:, 0] = NOSE_UP
    return a


def _same(ref, vec, what, k):
    (o1, r1, te1, tr1, i1), (o2, r2, te2, tr2, i2) = ref, vec
    assert np.array_equal(o1, o2), f"{what}: observations differ at step {k}"
    assert np.max(np.abs(r1 - r2)) <= EQUAL_TOL, f"{what}: want rewards {r1} got {r2} at {k}"
    assert np.array_equal(te1, te2), f"{what}: terminations differ at step {k}"
    assert np.array_equal(tr1, tr2), f"{what}: truncations differ at step {k}"
    assert sorted(i1) == sorted(i2), f"{what}: info keys {sorted(i1)} vs {sorted(i2)} at {k}"
    d = np.max(np.abs(i1["truth"] - i2["truth"]))
    assert d <= EQUAL_TOL, f"{what}: want true states equal to {EQUAL_TOL} got {d:.3g} at {k}"
    assert np.array_equal(i1["reason"], i2["reason"]), f"{what}: reasons differ at step {k}"
    if "final_obs" in i1:
        for a, b in zip(i1["final_obs"], i2["final_obs"], strict=True):
            assert (a is None and b is None) or np.array_equal(a, b), f"{what}: final_obs at {k}"
        f1, f2 = i1["final_info"], i2["final_info"]
        assert np.max(np.abs(f1["truth"] - f2["truth"])) <= EQUAL_TOL


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
@pytest.mark.parametrize("action", ["actuators", "setpoints"])
@pytest.mark.parametrize("task", ["depth", "heading", "waypoint"])
def test_vector_env_equals_sync_vector_env_of_single_ones(task, action, mode):
    options = {"action": action, "episode_s": EPISODE_S}
    ref = SyncVectorEnv([lambda: RemusEnv(task, **options) for _ in range(K)],
                        autoreset_mode=mode)  # fmt: skip
    vec = RemusVectorEnv(task, K, autoreset_mode=mode, **options)
    o1, i1 = ref.reset(seed=21)
    o2, i2 = vec.reset(seed=21)
    assert np.array_equal(o1, o2)
    assert sorted(i1) == sorted(i2)
    ends = 0
    for k, a in enumerate(_actions(5)):
        if action == "setpoints":
            a = a.copy()
            a[:, 0] = 0.7 * a[:, 0]
        r1, r2 = ref.step(a), vec.step(a)
        _same(r1, r2, f"{task}/{action}/{mode.value}", k)
        ends += int(np.sum(r1[2] | r1[3]))
    assert ends >= 2 * K, f"want every vehicle's episode to end twice got {ends} ends"
    reasons = set(i1.get("reason", [])) | {Reason.NONE}
    assert Reason.NONE in reasons


def test_disabled_autoreset_takes_a_reset_mask_like_sync_vector_env():
    options = {"action": "actuators", "episode_s": 1.0}
    mode = AutoresetMode.DISABLED
    ref = SyncVectorEnv([lambda: RemusEnv("depth", **options) for _ in range(K)],
                        autoreset_mode=mode)  # fmt: skip
    vec = RemusVectorEnv("depth", K, autoreset_mode=mode, **options)
    ref.reset(seed=[4, 5, 6])
    vec.reset(seed=[4, 5, 6])
    a = np.zeros((K, 3), dtype=np.float32)
    for k in range(10):
        r1, r2 = ref.step(a), vec.step(a)
        _same(r1, r2, "disabled", k)
    assert r2[3].all(), "every episode truncated at 1 s"
    with pytest.raises(RuntimeError, match="reset_mask"):
        vec.step(a)
    mask = np.array([True, False, True])
    (o1, i1), (o2, i2) = (
        ref.reset(options={"reset_mask": mask}),
        vec.reset(options={"reset_mask": mask}),
    )
    assert np.array_equal(o1, o2)
    assert np.array_equal(i1["_truth"], mask)
    assert np.array_equal(i1["_truth"], i2["_truth"])
    with pytest.raises(ValueError, match="reset_mask"):
        vec.reset(options={"reset_mask": np.zeros(K, dtype=np.bool_)})


def test_make_vec_uses_the_compiled_vector_entry_point():
    env = gymnasium.make_vec("remus-sitl/HeadingTracking-v0", num_envs=4, action="setpoints")
    assert isinstance(env.unwrapped, RemusVectorEnv), f"got {type(env.unwrapped)}"
    obs, _ = env.reset(seed=0)
    assert obs.shape == (4, env.unwrapped.task.n_obs)
    assert obs.dtype == np.float32
    assert env.unwrapped.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    with pytest.raises(ValueError, match="num_envs"):
        RemusVectorEnv("depth", 0)
    with pytest.raises(ValueError, match="seeds"):
        env.reset(seed=[1, 2])
