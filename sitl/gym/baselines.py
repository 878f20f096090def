"""Baselines: the NDI autopilot as a policy over the environments, and a random policy.

``NdiPolicy`` is the paper's autopilot (``autopilot.step``, inverting the *nominal* model)
acting on nothing but the observation, so a learned controller has a number to beat in the
same environment, with the same dispersions and sensors:

* it rebuilds the measurement from the observation (velocities, rates, depth, attitude,
  propeller speed) and the references from the task block (depth = depth - T_DEPTH_ERR,
  heading = heading - atan2(T_SIN_HDG_ERR, T_COS_HDG_ERR), speed = u - T_SPEED_ERR); in
  WaypointFollowing the heading is LOS guidance on the leg the observation gives;
* with ``"actuators"`` actions it runs the NDI loops at the control period and returns their
  fin and rpm commands; with ``"setpoints"`` it returns the references (the vehicle's own NDI
  loops track them at 100 Hz).

``python -m sitl.gym.baselines [--seeds N]`` prints the returns of both over N seeds
(mean and standard deviation) for every environment and action kind.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, TypeAlias

import numpy as np
import numpy.typing as npt

import autopilot as ap
from autopilot.guidance import Point, los_heading
from autopilot.state import I_DR, I_DS, I_N, I_P, I_PHI, I_PSI, I_THETA, I_U, I_Z, N_STATE
from sitl.gym import ENV_IDS
from sitl.gym.config import Action, EnvConfig, setpoint_action
from sitl.gym.episode import Reason
from sitl.gym.layout import (
    O_COS_HDG,
    O_DEPTH,
    O_DR_CMD,
    O_DS_CMD,
    O_P,
    O_PITCH,
    O_ROLL,
    O_RPM,
    O_SIN_HDG,
    O_U,
    T_COS_HDG_ERR,
    T_DEPTH_ERR,
    T_SIN_HDG_ERR,
    T_SPEED_ERR,
    W_AHEAD,
    W_PREV_AHEAD,
    W_PREV_STBD,
    W_STBD,
)  # fmt: skip
from sitl.gym.tasks import Task
from sitl.gym.vector import RemusVectorEnv

Vec: TypeAlias = npt.NDArray[np.float64]
Obs: TypeAlias = npt.NDArray[np.float32]
Policy: TypeAlias = Callable[[Obs], Obs]

#: LOS lookahead of the waypoint baseline (m): about 4 hull lengths, as AUTO's default.
LOOKAHEAD_M = 8.0


@dataclass(frozen=True, slots=True, kw_only=True)
class References:
    """What the task asks of each vehicle (K each): depth (m), heading (rad), speed (m/s)."""

    depth: Vec
    heading: Vec
    speed: Vec


def measurement(config: EnvConfig, obs: Obs) -> Vec:
    """The 15-entry measured states (K x 15) an observation carries (x, y unknown: 0).

    The fins are their commands (the autopilot's inversion does not use fin states).
    """
    o = np.asarray(obs, dtype=np.float64).reshape(-1, obs.shape[-1])
    x = np.zeros((o.shape[0], N_STATE))
    x[:, I_U : I_U + 3] = o[:, O_U : O_U + 3]
    x[:, I_P : I_P + 3] = o[:, O_P : O_P + 3]
    x[:, I_Z], x[:, I_PHI], x[:, I_THETA] = o[:, O_DEPTH], o[:, O_ROLL], o[:, O_PITCH]
    x[:, I_PSI] = np.arctan2(o[:, O_SIN_HDG], o[:, O_COS_HDG])
    x[:, I_DS], x[:, I_DR] = o[:, O_DS_CMD] * config.fin_max, o[:, O_DR_CMD] * config.fin_max
    x[:, I_N] = o[:, O_RPM] * config.rpm_max
    return x


def references(task: Task, obs: Obs) -> References:
    """The references in the observation's task block (LOS heading for waypoints)."""
    o = np.asarray(obs, dtype=np.float64).reshape(-1, obs.shape[-1])
    psi = np.arctan2(o[:, O_SIN_HDG], o[:, O_COS_HDG])
    heading = psi - np.arctan2(o[:, T_SIN_HDG_ERR], o[:, T_COS_HDG_ERR])
    if task.n_waypoints:
        heading = np.array([_los(row) for row in o])
    return References(depth=o[:, O_DEPTH] - o[:, T_DEPTH_ERR], heading=heading,
                      speed=o[:, O_U] - o[:, T_SPEED_ERR])  # fmt: skip


def _los(o: Vec) -> float:
    """LOS heading (rad, NED) on the leg whose ends the observation row gives."""
    c, s = o[O_COS_HDG], o[O_SIN_HDG]

    def ned(ahead: float, stbd: float) -> Point:
        return Point(north=c * ahead - s * stbd, east=s * ahead + c * stbd)

    start, end = ned(o[W_PREV_AHEAD], o[W_PREV_STBD]), ned(o[W_AHEAD], o[W_STBD])
    return los_heading(start, end, Point(north=0.0, east=0.0), lookahead_m=LOOKAHEAD_M).heading


class NdiPolicy:
    """The NDI autopilot as a policy over K observation rows (module docstring).

    Call ``reset(obs)`` with the observations of a reset, then ``policy(obs)`` every step.
    """

    def __init__(self, config: EnvConfig, task: Task) -> None:
        self.config, self.task = config, task
        self.gains = config.gains.replace(fin_max=config.fin_max)
        self.states: list[ap.AutopilotState] = []

    @classmethod
    def of(cls, env: Any) -> NdiPolicy:
        """The policy for an environment (``gymnasium.make``'s, wrapped or not, or a vector one)."""
        inner = env.unwrapped
        return cls(inner.config, inner.task)

    def reset(self, obs: Obs, rows: Sequence[int] | None = None) -> None:
        """Restart the autopilots (bumpless from the measured state) of ``rows`` (None: all)."""
        x = measurement(self.config, obs)
        if rows is None or not self.states:
            self.states = [ap.initial_state(xi) for xi in x]
            return
        for i in rows:
            self.states[i] = ap.initial_state(x[i])

    def __call__(self, obs: Obs) -> Obs:
        """Actions (K x 3, or 3 for one observation) for the observations."""
        single = np.ndim(obs) == 1
        refs = references(self.task, obs)
        if self.config.action is Action.SETPOINTS:
            out = setpoint_action(self.config, depth=refs.depth, heading=refs.heading,
                                  speed=refs.speed)  # fmt: skip
        else:
            out = self._fins(measurement(self.config, obs), refs)
        act = out.astype(np.float32)
        return act[0] if single else act

    def _fins(self, x: Vec, refs: References) -> Vec:
        cfg, out = self.config, np.empty((x.shape[0], 3))
        if not self.states:
            self.states = [ap.initial_state(xi) for xi in x]
        for i, xi in enumerate(x):
            sp = ap.Setpoint(
                pitch_mode=ap.PitchMode.DEPTH, yaw_mode=ap.YawMode.HEADING,
                speed_mode=ap.SpeedMode.SPEED, depth=float(refs.depth[i]),
                heading=float(refs.heading[i]), speed=float(refs.speed[i]),
            )  # fmt: skip
            cmd, self.states[i] = ap.step(self.states[i], measurement=xi, setpoint=sp,
                                          gains=self.gains, model=cfg.model,
                                          dt=cfg.control_period_s)  # fmt: skip
            out[i] = cmd.delta_s / cfg.fin_max, cmd.delta_r / cfg.fin_max, cmd.n / cfg.rpm_max
        return np.clip(out, -1.0, 1.0)


class RandomPolicy:
    """Uniform random actions in [-1, 1] from a seeded generator (a floor, not a controller)."""

    def __init__(self, seed: int) -> None:
        """Actions drawn from ``SeedSequence(seed)``."""
        self.rng = np.random.default_rng(np.random.SeedSequence(seed))

    def reset(self, obs: Obs, rows: Sequence[int] | None = None) -> None:
        """Nothing to restart."""

    def __call__(self, obs: Obs) -> Obs:
        """Random actions shaped like the observation's rows."""
        shape = (3,) if np.ndim(obs) == 1 else (np.shape(obs)[0], 3)
        return self.rng.uniform(-1.0, 1.0, shape).astype(np.float32)


@dataclass(frozen=True, slots=True, kw_only=True)
class Returns:
    """One episode per seed: returns, lengths (actions) and end reasons (``Reason``)."""

    returns: Vec
    lengths: npt.NDArray[np.int64]
    reasons: npt.NDArray[np.int64]

    @property
    def mean(self) -> float:
        """Mean return."""
        return float(np.mean(self.returns))

    @property
    def sd(self) -> float:
        """Standard deviation of the returns (ddof = 1; 0 for one seed)."""
        return float(np.std(self.returns, ddof=1)) if self.returns.size > 1 else 0.0


def run_episode(env: Any, policy: NdiPolicy | RandomPolicy, *, seed: int) -> float:
    """The return of one episode of a (single) environment from ``reset(seed=seed)``."""
    obs, _ = env.reset(seed=seed)
    policy.reset(obs)
    total, done = 0.0, False
    while not done:
        obs, reward, terminated, truncated, _ = env.step(policy(obs))
        total += float(reward)
        done = terminated or truncated
    return total


def evaluate(task: str, policy: str, *, seeds: Sequence[int], **options: Any) -> Returns:
    """The first episode of each seed with the NDI (``"ndi"``) or random policy.

    Runs ``RemusVectorEnv`` with one vehicle per seed (``reset(seed=list(seeds))``), so each
    episode is the one ``RemusEnv(...).reset(seed=seed)`` gives.
    """
    env = RemusVectorEnv(task, len(seeds), **options)
    obs, _ = env.reset(seed=list(seeds))
    pi: NdiPolicy | RandomPolicy = (NdiPolicy(env.config, env.task) if policy == "ndi"
                                    else RandomPolicy(seeds[0]))  # fmt: skip
    pi.reset(obs)
    total, length = np.zeros(len(seeds)), np.zeros(len(seeds), dtype=np.int64)
    reasons, done = np.zeros(len(seeds), dtype=np.int64), np.zeros(len(seeds), dtype=np.bool_)
    while not done.all():
        obs, reward, term, trunc, info = env.step(pi(obs))
        live = ~done
        total[live] += reward[live]
        length[live] += 1
        ended = live & (term | trunc)
        reasons[ended] = info["reason"][ended]
        done |= ended
    return Returns(returns=total, lengths=length, reasons=reasons)


def main(argv: Sequence[str] | None = None) -> int:
    """Print the baselines' returns for every environment and action kind (markdown)."""
    ap_ = argparse.ArgumentParser(prog="python -m sitl.gym.baselines", description=__doc__)
    ap_.add_argument("--seeds", type=int, default=20, help="episodes (seeds 0..N-1)")
    args = ap_.parse_args(argv)
    if args.seeds < 2:
        print("--seeds: want at least 2", file=sys.stderr)
        return 2
    seeds = list(range(args.seeds))
    print(f"returns over seeds 0..{args.seeds - 1} (mean +- sd), default options\n")
    print("| environment | action | NDI | random | NDI episodes ended by |")
    print("|---|---|---|---|---|")
    for env_id, task in ENV_IDS.items():
        for action in ("actuators", "setpoints"):
            ndi = evaluate(task, "ndi", seeds=seeds, action=action)
            rnd = evaluate(task, "random", seeds=seeds, action=action)
            ends = _reasons(ndi.reasons)
            print(f"| {env_id} | {action} | {ndi.mean:.1f} +- {ndi.sd:.1f} | "
                  f"{rnd.mean:.1f} +- {rnd.sd:.1f} | {ends} |", flush=True)  # fmt: skip
    return 0


def _reasons(reasons: npt.NDArray[np.int64]) -> str:
    names, counts = np.unique(reasons, return_counts=True)
    return ", ".join(
        f"{Reason(int(n)).name.lower()} {c}" for n, c in zip(names, counts, strict=True)
    )


if __name__ == "__main__":
    sys.exit(main())
