"""What the single and the vector environment share: an episode's draw, observations, rewards.

An episode is a pure function of its ``numpy.random.SeedSequence``: the dispersion is drawn
first, then the task's plan, from one generator; the sensor noise gets its own seed from it.
The observation and the reward are computed from K-row arrays by the same functions in both
environments, so they agree to the bit.
"""

from __future__ import annotations

import enum
import functools
from dataclasses import dataclass
from typing import TypeAlias

import numpy as np
import numpy.typing as npt

from autopilot.state import I_N, I_P, I_PHI, I_PSI, I_THETA, I_U, I_Z
from sitl.core import DEFAULT_HOME
from sitl.core.fleet import plant_in
from sitl.gym.config import DT_S, EnvConfig, Start
from sitl.gym.dispersion import (
    EpisodeDraw,
    dispersed_environment,
    dispersed_plant,
    draw,
)  # fmt: skip
from sitl.gym.layout import (
    O_ALTITUDE,
    O_BOTTOM_LOCK,
    O_COS_HDG,
    O_DEPTH,
    O_DR_CMD,
    O_DS_CMD,
    O_N_CMD,
    O_P,
    O_PITCH,
    O_ROLL,
    O_RPM,
    O_SIN_HDG,
    O_U,
    OBS_BOUND,
    OBS_NONNEGATIVE,
)  # fmt: skip
from sitl.gym.tasks import FAIL_COST_PER_S, WAYPOINT_BONUS, Plan, Refs, Task
from sitl.ocean import Environment, Ocean
from sitl.ocean.layout import E_ALTITUDE
from sitl.plant import VehicleModel

Vec: TypeAlias = npt.NDArray[np.float64]


class Reason(enum.IntEnum):
    """Why an episode ended (``info["reason"]``); NONE while it runs."""

    NONE = 0
    BROACH = 1  # the centre of buoyancy above the surface (z < 0) after the vehicle had dived
    BOTTOM = 2  # the hull reached the seafloor
    FAULT = 3  # the plant faulted: the 80 deg pitch guard, or a non-finite state
    ARRIVED = 4  # every waypoint reached (success)
    TIME_LIMIT = 5  # episode_s reached (truncation)


FAILURES = (Reason.BROACH, Reason.BOTTOM, Reason.FAULT)


@dataclass(frozen=True, slots=True, kw_only=True)
class Episode:
    """One episode's inputs.

    Attributes:
        values: What the dispersion drew (and the sensor seed). plan: The task's plan.
        environment: The ocean of this episode. vehicle: The true vehicle as its file would
            describe it (dispersed). plant: The true vehicle in this water. ocean: The ocean
            bound to it. s0: The true state at t = 0.
    """

    values: EpisodeDraw
    plan: Plan
    environment: Environment
    vehicle: VehicleModel
    plant: VehicleModel
    ocean: Ocean
    s0: Vec


def build_episode(config: EnvConfig, task: Task, seq: np.random.SeedSequence) -> Episode:
    """Draw an episode from its seed sequence (dispersion first, then the plan)."""
    rng = np.random.default_rng(seq)
    values = draw(config.dispersion, rng)
    plan = task.plan(rng, episode_s=config.episode_s)
    env = dispersed_environment(config.environment, values)
    vehicle = dispersed_plant(config.model, values)
    ocean = Ocean(environment=env, vehicle=vehicle.params, dt=DT_S)
    plant = plant_in(ocean, vehicle)
    if config.start is Start.SURFACE:  # as the SITL boots: floating at rest at home
        s0 = plant.initial_state(heading_rad=DEFAULT_HOME.heading)
    else:
        s0 = plant.initial_state(depth_m=plan.depth_m, heading_rad=plan.heading_rad,
                                 u_m_s=config.speed_m_s)  # fmt: skip
    return Episode(values=values, plan=plan, environment=env, vehicle=vehicle, plant=plant,
                   ocean=ocean, s0=s0)  # fmt: skip


def observe(
    config: EnvConfig, task: Task, *, refs: Refs, est: Vec, cmd: Vec
) -> npt.NDArray[np.float32]:
    """Observations (K x task.n_obs, float32) from estimates (K x N_EST) and commands (K x 3).

    Args:
        config: The environment's options.
        task: The task (its block follows the navigation block).
        refs: The task's references now.
        est: Navigation estimates (``sitl.ocean.layout``; the truth in perfect water).
        cmd: Commands acting (delta_s rad, delta_r rad, n rpm).
    """
    k = est.shape[0]
    out = np.empty((k, task.n_obs))
    out[:, O_U : O_U + 3] = est[:, I_U : I_U + 3]
    out[:, O_P : O_P + 3] = est[:, I_P : I_P + 3]
    out[:, O_DEPTH] = est[:, I_Z]
    out[:, O_ROLL], out[:, O_PITCH] = est[:, I_PHI], est[:, I_THETA]
    out[:, O_SIN_HDG], out[:, O_COS_HDG] = np.sin(est[:, I_PSI]), np.cos(est[:, I_PSI])
    out[:, O_RPM] = est[:, I_N] / config.rpm_max
    out[:, O_DS_CMD], out[:, O_DR_CMD] = cmd[:, 0] / config.fin_max, cmd[:, 1] / config.fin_max
    out[:, O_N_CMD] = cmd[:, 2] / config.rpm_max
    alt = est[:, E_ALTITUDE]
    lock = np.isfinite(alt)
    out[:, O_ALTITUDE] = np.where(lock, alt, 0.0)
    out[:, O_BOTTOM_LOCK] = lock
    task.observe(refs, est, out)
    low, high = obs_bounds(task.n_obs)
    obs: npt.NDArray[np.float32] = np.clip(out, low, high).astype(np.float32)
    return obs


@functools.cache
def obs_bounds(n: int) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]:
    """Lower and upper bounds of the first n observation entries (``layout.OBS_BOUND``).

    Read-only arrays, built once per length.
    """
    high = np.array(OBS_BOUND[:n], dtype=np.float32)
    low = -high
    low[[i for i in OBS_NONNEGATIVE if i < n]] = 0.0
    for a in (low, high):
        a.setflags(write=False)
    return low, high


@dataclass(frozen=True, slots=True, kw_only=True)
class Outcome:
    """One action's result per vehicle (K each)."""

    reward: Vec
    terminated: npt.NDArray[np.bool_]
    truncated: npt.NDArray[np.bool_]
    reason: npt.NDArray[np.int64]


def outcome(
    config: EnvConfig, task: Task, *, refs: Refs, s: Vec, vc: Vec, t: Vec, elapsed: Vec,
    stopped: npt.NDArray[np.int64], est: Vec,
) -> Outcome:  # fmt: skip
    """Reward, termination and truncation of an action, and the references for the next.

    Args:
        config: The options.
        task: The task.
        refs: Its references (advanced here for the next action).
        s: True states after the action (K x 15).
        vc: Currents now (K x 3, NED m/s).
        t: Time since reset (s, K).
        elapsed: Time the action ran (s, K).
        stopped: Reason per vehicle the plant stepping stopped for (BROACH, BOTTOM, FAULT)
            or NONE.
        est: Navigation estimates (K x N_EST).
    """
    reward = -elapsed * task.cost(refs, s=s, vc=vc, fin_max=config.fin_max)
    reward += task.progress(refs, s=s)
    reached = task.refresh(refs, t=t, est=est, s=s)
    reward += reached * (WAYPOINT_BONUS if task.n_waypoints else 0.0)
    reason = stopped.astype(np.int64)
    none, arrived, limit = int(Reason.NONE), int(Reason.ARRIVED), int(Reason.TIME_LIMIT)
    failed = (reason >= int(Reason.BROACH)) & (reason <= int(Reason.FAULT))  # FAILURES
    if failed.any():
        reward -= np.where(failed, FAIL_COST_PER_S * np.maximum(config.episode_s - t, 0.0), 0.0)
    if task.n_waypoints:
        reason = np.where((reason == none) & task.is_done(refs), arrived, reason)
    terminated = reason != none
    truncated = ~terminated & (t >= config.episode_s - 1e-9)
    reason = np.where(truncated, limit, reason)
    return Outcome(reward=reward, terminated=terminated, truncated=truncated, reason=reason)
