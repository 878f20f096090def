"""K REMUS 100s as one Gymnasium vector environment: one compiled call per step for all K.

``RemusVectorEnv`` steps a ``sitl.core.fleet.Fleet``: per vehicle the autopilot and plant
step and the ocean step (sensors, navigation) that ``Simulation`` runs, in one compiled loop
over vehicles and plant steps. Everything around it (episode draws, observations, rewards,
terminations) is the single environment's own code on K rows, so K vehicles equal K
``RemusEnv`` in ``gymnasium.vector.SyncVectorEnv`` with the same seeds (tested to 1e-12).

Gymnasium 1.x semantics: ``reset(seed=s)`` seeds vehicle i with ``s + i`` (a list seeds each);
autoreset ``NEXT_STEP`` (default: the step after an episode ends resets that vehicle, with
reward 0 and its action ignored), ``SAME_STEP`` (reset at once; the last observation and info
in ``info["final_obs"]`` / ``info["final_info"]``) or ``DISABLED`` (reset with
``reset(options={"reset_mask": mask})``). ``info`` holds arrays with one row per vehicle and a
``_key`` mask each, as ``SyncVectorEnv`` builds them.
"""

from __future__ import annotations

import math
from typing import Any, TypeAlias

import numpy as np
import numpy.typing as npt
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from autopilot.layout import (
    SP_DELTA_R,
    SP_DELTA_S,
    SP_DEPTH,
    SP_HEADING,
    SP_PITCH_MODE,
    SP_RPM,
    SP_SPEED,
    SP_SPEED_MODE,
    SP_YAW_MODE,
    pack_setpoint,
)  # fmt: skip
from autopilot.types import PitchMode, Setpoint, SpeedMode, YawMode
from sitl.core.compiled import FAULT_NONE
from sitl.core.fleet import STOP_CONTACT, STOP_NONE, STOP_SHALLOW, Fleet
from sitl.gym.config import DT_S, Action, EnvConfig, make_config, to_commands
from sitl.gym.env import spaces_of
from sitl.gym.episode import Episode, Reason, build_episode, observe, outcome
from sitl.gym.tasks import TASKS, Refs, Task, ssa

Vec: TypeAlias = npt.NDArray[np.float64]
Obs: TypeAlias = npt.NDArray[np.float32]
Rows: TypeAlias = npt.NDArray[np.intp]

#: A stop code of ours: a vehicle reset in this step (NEXT_STEP) does not step.
_HOLD = 99
_MANUAL = pack_setpoint(Setpoint())  # MANUAL, RPM, zero commands: an armed vehicle in MANUAL
_GUIDED = pack_setpoint(Setpoint(pitch_mode=PitchMode.DEPTH, yaw_mode=YawMode.HEADING,
                                 speed_mode=SpeedMode.SPEED))  # fmt: skip

__all__ = ["RemusVectorEnv"]


class RemusVectorEnv(VectorEnv[Obs, Obs, Any]):
    """K vehicles of one task (module docstring; options as ``RemusEnv``'s)."""

    def __init__(
        self, task: str = "depth", num_envs: int = 16, *,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        render_mode: str | None = None, **options: Any,
    ) -> None:  # fmt: skip
        """Build K vehicles (the first reset draws their episodes).

        Raises:
            ValueError: a bad task, number, autoreset mode, render mode or option.
        """
        if task not in TASKS:
            raise ValueError(f"task: want one of {sorted(TASKS)}, got {task!r}")
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise ValueError(f"num_envs: want an integer >= 1, got {num_envs!r}")
        if render_mode is not None:
            raise ValueError(f"render_mode: want None (no rendering), got {render_mode!r}")
        self.task: Task = TASKS[task]
        self.config: EnvConfig = make_config(self.task.episode_s, **options)
        self.num_envs = num_envs
        self.autoreset_mode = AutoresetMode(autoreset_mode)
        self.metadata = {"autoreset_mode": self.autoreset_mode, "render_modes": []}
        self.render_mode = render_mode
        self.single_observation_space, self.single_action_space = spaces_of(self.task)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.fleet = Fleet([self.config.model] * num_envs, gains=self.config.gains, dt=DT_S)
        self.refs = Refs(num_envs, segments=self.task.segments(self.config.episode_s),
                         waypoints=self.task.n_waypoints)  # fmt: skip
        self._seqs: list[np.random.SeedSequence | None] = [None] * num_envs
        self.episodes: list[Episode | None] = [None] * num_envs
        self._autoreset = np.zeros(num_envs, dtype=np.bool_)
        self._reason = np.zeros(num_envs, dtype=np.int64)
        self._values = {name: np.zeros(num_envs) for name in
                        ("hydro", "mass", "current_speed_m_s", "current_toward_deg")}  # fmt: skip
        self._sensor_seed = np.zeros(num_envs, dtype=np.int64)

    # ----------------------------------------------------------------- reset
    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Obs, dict[str, Any]]:
        """Reset every vehicle (or those of ``options["reset_mask"]``), seeding as documented."""
        k = self.num_envs
        seeds = _seeds(seed, k)
        if isinstance(seed, int):
            super().reset(seed=seed)
        mask = np.ones(k, dtype=np.bool_)
        if options is not None and "reset_mask" in options:
            mask = _mask(options["reset_mask"], k)
        rows = np.flatnonzero(mask)
        for i in rows:
            if seeds[i] is not None or self._seqs[i] is None:
                self._seqs[i] = np.random.SeedSequence(seeds[i])
            self._reset_one(int(i))
        self._autoreset[rows] = False
        obs = self._observe()
        return obs, self._info(rows)

    def _reset_one(self, i: int) -> None:
        cfg, seq = self.config, self._seqs[i]
        assert seq is not None
        ep = self.episodes[i] = build_episode(cfg, self.task, seq.spawn(1)[0])
        self.fleet.reset(i, ep.s0, plant=ep.plant, inversion=cfg.model, ocean=ep.ocean,
                         seed=ep.values.sensor_seed)  # fmt: skip
        self.fleet.batch.setpoint[i] = _MANUAL if cfg.action is Action.ACTUATORS else _GUIDED
        self.refs.load(i, ep.plan, s0=ep.s0, speed_m_s=cfg.speed_m_s)
        sub = self.refs if self.num_envs == 1 else _take(self.refs, np.array([i]))
        self.task.refresh(sub, t=np.zeros(1), est=self.fleet.est[[i]],
                          s=self.fleet.batch.state[[i]])  # fmt: skip
        if sub is not self.refs:
            _put(self.refs, np.array([i]), sub)
        self.fleet.z_min[i] = self.refs.z_min[i]
        v = ep.values
        self._values["hydro"][i], self._values["mass"][i] = v.hydro, v.mass
        self._values["current_speed_m_s"][i] = _nan(v.current_speed_m_s)
        self._values["current_toward_deg"][i] = _nan(v.current_toward_deg)
        self._sensor_seed[i] = v.sensor_seed
        self._reason[i] = Reason.NONE

    # ----------------------------------------------------------------- step
    def step(
        self, actions: Obs
    ) -> tuple[Obs, Vec, npt.NDArray[np.bool_], npt.NDArray[np.bool_], dict[str, Any]]:
        """One control period for every vehicle (autoreset as the module docstring says)."""
        k = self.num_envs
        actions = np.asarray(actions).reshape(k, 3)
        if self.autoreset_mode is AutoresetMode.NEXT_STEP:
            resets = np.flatnonzero(self._autoreset)
        else:
            if self.autoreset_mode is AutoresetMode.DISABLED and self._autoreset.any():
                raise RuntimeError("autoreset DISABLED: reset the ended vehicles (reset_mask)")
            resets = np.zeros(0, dtype=np.intp)
        for i in resets:
            self._reset_one(int(i))
        rows = np.setdiff1d(np.arange(k), resets)
        reward = np.zeros(k)
        term, trunc = np.zeros(k, dtype=np.bool_), np.zeros(k, dtype=np.bool_)
        if rows.size:
            self._advance(rows, actions[rows], reward, term, trunc)
        obs = self._observe()
        info = self._info(np.arange(k))
        ended = np.flatnonzero(term | trunc)
        if self.autoreset_mode is AutoresetMode.SAME_STEP and ended.size:
            obs, info = self._same_step(obs, info, ended)
        self._autoreset = term | trunc
        return obs, reward, term, trunc, info

    def _advance(self, rows: Rows, actions: Obs, reward: Vec, term: Any, trunc: Any) -> None:
        """Command, step and judge the vehicles ``rows`` (the others hold still)."""
        b, fleet = self.fleet.batch, self.fleet
        self._command(rows, actions)
        hold = np.setdiff1d(np.arange(self.num_envs), rows)
        fleet.stop[hold] = _HOLD
        before = b.steps.copy()
        fleet.step(self.config.control_steps)
        fleet.stop[hold] = STOP_NONE
        stopped = np.full(self.num_envs, int(Reason.NONE), dtype=np.int64)
        stopped[fleet.stop == STOP_CONTACT] = Reason.BOTTOM
        stopped[fleet.stop == STOP_SHALLOW] = Reason.BROACH
        stopped[b.fault != FAULT_NONE] = Reason.FAULT
        sub = self.refs if rows.size == self.num_envs else _take(self.refs, rows)
        out = outcome(self.config, self.task, refs=sub, s=b.state[rows],
                      vc=self.fleet_current()[rows], t=_seconds(b.steps[rows]),
                      elapsed=_seconds(b.steps[rows] - before[rows]), stopped=stopped[rows],
                      est=fleet.est[rows])  # fmt: skip
        if sub is not self.refs:
            _put(self.refs, rows, sub)
        fleet.z_min[rows] = self.refs.z_min[rows]
        reward[rows], term[rows], trunc[rows] = out.reward, out.terminated, out.truncated
        self._reason[rows] = out.reason

    def _command(self, rows: Rows, actions: Obs) -> None:
        cmd, sp = to_commands(self.config, actions), self.fleet.batch.setpoint
        if self.config.action is Action.ACTUATORS:
            sp[rows, SP_DELTA_S], sp[rows, SP_DELTA_R], sp[rows, SP_RPM] = cmd.a, cmd.b, cmd.c
            return
        sp[rows, SP_DEPTH], sp[rows, SP_SPEED] = cmd.a, cmd.c
        sp[rows, SP_HEADING] = ssa(cmd.b)  # as the vehicle wraps what it is sent
        for mode in (SP_PITCH_MODE, SP_YAW_MODE, SP_SPEED_MODE):
            sp[rows, mode] = _GUIDED[mode]

    def fleet_current(self) -> Vec:
        """Each vehicle's water velocity now (K x 3, NED m/s)."""
        return self.fleet.current_ned()

    def _same_step(self, obs: Obs, info: dict[str, Any], ended: Rows) -> tuple[Obs, Any]:
        """SAME_STEP: the ended vehicles' last observation and info, then their resets."""
        final_obs = np.full(self.num_envs, None, dtype=object)
        for i in ended:
            final_obs[i] = obs[i].copy()
        final_info = _masked(info, ended, self.num_envs)
        for i in ended:
            self._reset_one(int(i))
        obs = self._observe()
        info = self._info(np.arange(self.num_envs))
        flag = np.zeros(self.num_envs, dtype=np.bool_)
        flag[ended] = True
        info.update(final_obs=final_obs, _final_obs=flag, final_info=final_info,
                    _final_info=flag.copy())  # fmt: skip
        return obs, info

    # ----------------------------------------------------------------- read-outs
    def _observe(self) -> Obs:
        return observe(self.config, self.task, refs=self.refs, est=self.fleet.est,
                       cmd=self.fleet.batch.command)  # fmt: skip

    def _info(self, rows: Rows) -> dict[str, Any]:
        """Info arrays (every vehicle's values, masked to ``rows``), as SyncVectorEnv's."""
        b, k = self.fleet.batch, self.num_envs
        mask = np.zeros(k, dtype=np.bool_)
        mask[rows] = True
        out: dict[str, Any] = {}
        values: dict[str, Any] = {
            "truth": b.state.copy(), "t": b.steps * DT_S, "reason": self._reason.copy(),
            **{name: a.copy() for name, a in self._values.items()},
            "sensor_seed": self._sensor_seed.copy(),
        }  # fmt: skip
        for name, a in values.items():
            a[~mask] = 0
            out[name], out[f"_{name}"] = a, mask.copy()
        return out


def _seconds(steps: npt.NDArray[np.int64]) -> Vec:
    out: Vec = steps.astype(np.float64) * DT_S
    return out


def _seeds(seed: int | list[int | None] | None, k: int) -> list[int | None]:
    if seed is None:
        return [None] * k
    if isinstance(seed, bool):
        raise ValueError(f"seed: want an integer, a list of them or None, got {seed!r}")
    if isinstance(seed, int):
        return [seed + i for i in range(k)]
    seeds = list(seed)
    if len(seeds) != k:
        raise ValueError(f"seed: want {k} seeds (one per vehicle), got {len(seeds)}")
    return seeds


def _mask(mask: Any, k: int) -> npt.NDArray[np.bool_]:
    if not (isinstance(mask, np.ndarray) and mask.dtype == np.bool_ and mask.shape == (k,)):
        raise ValueError(f"options['reset_mask']: want a bool array of shape ({k},)")
    if not mask.any():
        raise ValueError("options['reset_mask']: want at least one True")
    return mask


def _masked(info: dict[str, Any], rows: Rows, k: int) -> dict[str, Any]:
    """The info of ``rows`` only (the others zero, masks off), as ``final_info``."""
    keep = np.zeros(k, dtype=np.bool_)
    keep[rows] = True
    out: dict[str, Any] = {}
    for name, a in info.items():
        if name.startswith("_"):
            continue
        v = a.copy()
        v[~keep] = 0
        out[name], out[f"_{name}"] = v, keep.copy()
    return out


def _nan(v: float | None) -> float:
    return math.nan if v is None else v


def _take(refs: Refs, rows: Rows) -> Refs:
    """A copy of some rows of the references (the outcome of those vehicles only)."""
    sub = Refs.__new__(Refs)
    for name, a in vars(refs).items():
        setattr(sub, name, a[rows].copy() if isinstance(a, np.ndarray) else a)
    return sub


def _put(refs: Refs, rows: Rows, sub: Refs) -> None:
    for name, a in vars(refs).items():
        if isinstance(a, np.ndarray):
            a[rows] = getattr(sub, name)
