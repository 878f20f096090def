"""sitl/gym/baselines.py: the NDI policy beats the random one, evaluation is the single
environment's episode, and the docs' five-line example runs one episode of each."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from autopilot.state import I_PSI, I_Z
from sitl.gym import RemusEnv
from sitl.gym.baselines import NdiPolicy, RandomPolicy, evaluate, measurement, references

SEEDS = (0, 1)
EPISODE_S = 20.0
RETURN_TOL = 1e-9  # the vector run equals the single one (bit for bit, tested elsewhere)


@pytest.mark.parametrize("action", ["actuators", "setpoints"])
@pytest.mark.parametrize("task", ["depth", "heading", "waypoint"])
def test_the_ndi_policy_beats_random_actions(task, action):
    ndi = evaluate(task, "ndi", seeds=SEEDS, action=action, episode_s=EPISODE_S)
    rnd = evaluate(task, "random", seeds=SEEDS, action=action, episode_s=EPISODE_S)
    assert ndi.returns.max() < 0.0
    assert ndi.mean > 2.0 * rnd.mean, (
        f"want NDI's mean return above twice random's got {ndi.mean:.1f} vs {rnd.mean:.1f}"
    )


def test_evaluate_gives_the_single_environments_episode():
    got = evaluate("depth", "ndi", seeds=[5], action="actuators", episode_s=10.0)
    env = RemusEnv("depth", action="actuators", episode_s=10.0)
    policy = NdiPolicy(env.config, env.task)
    obs, _ = env.reset(seed=5)
    policy.reset(obs)
    total, done, n = 0.0, False, 0
    while not done:
        obs, r, term, trunc, _ = env.step(policy(obs))
        total, done, n = total + r, term or trunc, n + 1
    assert abs(got.returns[0] - total) <= RETURN_TOL, f"want {total} got {got.returns[0]}"
    assert got.lengths[0] == n


def test_the_policy_reads_measurement_and_references_from_the_observation():
    env = RemusEnv("heading", action="setpoints", environment=None, dispersion=None)
    obs, info = env.reset(seed=2)
    x = measurement(env.config, obs)[0]
    got, want = x[I_Z : I_PSI + 1], info["truth"][I_Z : I_PSI + 1]
    assert np.allclose(got, want, atol=1e-6), f"want depth and attitude {want} got {got}"
    refs = references(env.task, obs)
    assert abs(refs.depth[0] - env.refs.z_ref[0]) < 1e-5
    e_psi = np.remainder(refs.heading[0] - env.refs.psi_ref[0] + np.pi, 2 * np.pi) - np.pi
    assert abs(e_psi) < 1e-5, f"want the heading reference got {e_psi} rad off"
    assert RandomPolicy(1)(obs).shape == (3,)


#: The docs' example prints one line per policy: its class name and the episode's return.
EXAMPLE_LINE = re.compile(r"^(RandomPolicy|NdiPolicy) (-?\d+\.\d+(?:e-?\d+)?)$")
#: The NDI return is at least this multiple of the random one better (both negative): the
#: docs' baselines table has it about 10x better over 20 seeds.
NDI_BETTER_BY = 4.0
#: The docs show the NDI return to 2 decimals (seed 0 repeats it bit for bit on one machine;
#: the slack is for another CPU's last bits, which a stable closed loop does not grow).
SHOWN_TOL = 0.02


@pytest.mark.slow  # two full DepthTracking episodes (180 s of simulated time each)
def test_the_five_line_example_in_the_docs_prints_both_returns(capsys):
    doc = (Path(__file__).resolve().parents[3] / "docs" / "gym.md").read_text()
    found = re.search(r"## Five lines.*?```python\n(.*?)```", doc, re.S)
    assert found, "want the five-line example in docs/gym.md"
    code = found.group(1)
    lines = [line for line in code.splitlines() if line.strip()]
    assert len(lines) == 5, f"want five lines of code got:\n{code}"
    exec(compile(code, "docs/gym.md", "exec"), {})
    lines = capsys.readouterr().out.strip().splitlines()
    got = dict(m.groups() for m in map(EXAMPLE_LINE.match, lines) if m)
    assert sorted(got) == ["NdiPolicy", "RandomPolicy"], f"want both returns printed got {lines}"
    ndi, rnd = float(got["NdiPolicy"]), float(got["RandomPolicy"])
    assert rnd < NDI_BETTER_BY * ndi < 0.0, f"want NDI {ndi:.1f} well above random {rnd:.1f}"
    shown = re.search(r"NdiPolicy (-?\d+\.\d+)\.\.\.", doc)
    assert shown, "want the example's printed NDI return in docs/gym.md"
    want = float(shown.group(1))
    assert abs(ndi - want) <= SHOWN_TOL, (
        f"want the return the docs show, {want} (+- {SHOWN_TOL}), got {ndi} (seed 0 repeats it)"
    )
