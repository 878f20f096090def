"""One REMUS 100 as a Gymnasium environment, on the same core the MAVLink vehicle wraps.

``RemusEnv`` drives one ``sitl.core.Simulation`` per episode: the vehicle the SITL flies,
with its mode logic, autopilot, plant and ocean. An action is held for ``control_period_s``
(the plant steps at 0.01 s); the observation is the navigation estimate (``sitl.gym.layout``),
the truth is in ``info``. ``sitl.gym.vector.RemusVectorEnv`` runs K of them in one compiled
call and equals K of these (tested).

* actions ``"actuators"``: the vehicle armed in MANUAL, ``Simulation.set_actuators``;
* actions ``"setpoints"``: the vehicle armed in GUIDED, ``set_depth`` / ``set_heading`` /
  ``set_speed``: the same commands the MAVLink vehicle takes from SET_POSITION_TARGET_*,
  MAV_CMD_CONDITION_YAW and MAV_CMD_DO_CHANGE_SPEED.

An episode ends (``terminated``) at a broach, a bottom contact, a plant fault or, in
WaypointFollowing, the last waypoint; it is truncated at ``episode_s``. Plant stepping stops
at the physics step where a failure happens, so the last observation shows it.
"""

from __future__ import annotations

import math
from typing import Any, TypeAlias

import gymnasium
import numpy as np
import numpy.typing as npt
from gymnasium import spaces

from autopilot.state import I_Z
from sitl.core import DEFAULT_HOME, BottomContact, Fault, SimConfig, Simulation, load_battery
from sitl.gym.config import DT_S, Action, EnvConfig, make_config, to_commands
from sitl.gym.episode import Episode, Reason, build_episode, obs_bounds, observe, outcome
from sitl.gym.tasks import TASKS, Refs, Task
from sitl.ocean.layout import E_ALTITUDE, N_EST

Vec: TypeAlias = npt.NDArray[np.float64]
Obs: TypeAlias = npt.NDArray[np.float32]

__all__ = ["RemusEnv", "spaces_of"]


def spaces_of(task: Task) -> tuple[spaces.Box, spaces.Box]:
    """The observation and action spaces of a task's environments (float32)."""
    low, high = obs_bounds(task.n_obs)
    obs = spaces.Box(low.copy(), high.copy(), dtype=np.float32)
    act = spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)
    return obs, act


class RemusEnv(gymnasium.Env[Obs, Obs]):
    """A REMUS 100 task on ``sitl.core.Simulation`` (the registered ids, by ``task``).

    * ``DepthTracking-v0`` (``"depth"``): depth steps of 2-8 m every 60 s within 3-20 m,
      holding the initial heading and the speed; 180 s.
    * ``HeadingTracking-v0`` (``"heading"``): heading steps of 30-90 deg every 30 s, holding
      the initial depth and the speed; 120 s.
    * ``WaypointFollowing-v0`` (``"waypoint"``): four waypoints 40-80 m apart at 3-15 m,
      reached within 5 m on the estimate; 300 s.

    Reward per action, from the truth over the time T it ran: ``-T (|z - z_ref| + 5
    |ssa(psi - psi_ref)| + 2 |u_r - u_ref| + 0.1 (fins / fin_max)^2)``; WaypointFollowing
    takes the leg's cross-track error (m) for the heading term and adds 1 per m of progress
    and 20 per waypoint (``sitl.gym.tasks``). A failure costs 100 per second of episode left.

    Terminated (``info["reason"]``): ``BROACH`` (above the surface after diving deeper than
    1 m), ``BOTTOM`` (the hull at the seafloor), ``FAULT`` (the 80 deg pitch guard or a
    non-finite state: the last good state is returned), ``ARRIVED`` (the last waypoint).
    Truncated: ``TIME_LIMIT`` at ``episode_s``. Options in ``sitl.gym.config``, layouts in
    ``sitl.gym.layout``, the full description in docs/gym.md.
    """

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012 (gymnasium's convention)

    def __init__(self, task: str = "depth", render_mode: str | None = None, **options: Any):
        """Build the environment (the first reset builds its vehicle).

        Args:
            task: ``"depth"``, ``"heading"`` or ``"waypoint"``.
            render_mode: None (no rendering: record with ``remus-sitl --record`` instead).
            **options: See ``sitl.gym.config``.

        Raises:
            ValueError: an unknown task, option or render mode.
        """
        if task not in TASKS:
            raise ValueError(f"task: want one of {sorted(TASKS)}, got {task!r}")
        if render_mode is not None:
            raise ValueError(f"render_mode: want None (no rendering), got {render_mode!r}")
        self.task: Task = TASKS[task]
        self.config: EnvConfig = make_config(self.task.episode_s, **options)
        obs_space, act_space = spaces_of(self.task)
        # Box is typed by its bounds' dtype; these are float32 spaces of float32 arrays.
        self.observation_space, self.action_space = obs_space, act_space  # type: ignore[assignment]
        self.render_mode = render_mode
        self._battery = load_battery(options.get("vehicle"))
        self._seq: np.random.SeedSequence | None = None
        self.sim: Simulation | None = None
        self.episode: Episode | None = None
        self.refs = Refs(1, segments=self.task.segments(self.config.episode_s),
                         waypoints=self.task.n_waypoints)  # fmt: skip
        self._k = 0
        self._done = True
        self._cmd = self._last_cmd = np.zeros((1, 3))  # commands acting (rad, rad, rpm)
        self._vc = np.zeros((1, 3))  # the water velocity at the last good step (NED, m/s)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Obs, dict[str, Any]]:
        """Start an episode: a new draw of the dispersion, the plan and the sensor seed.

        Args:
            seed: Seeds this and the following episodes (``SeedSequence(seed)``, one child per
                episode); None continues the sequence (or starts a random one).
            options: Unused (accepted for the API).
        """
        super().reset(seed=seed)
        if seed is not None or self._seq is None:
            self._seq = np.random.SeedSequence(seed)
        cfg = self.config
        ep = self.episode = build_episode(cfg, self.task, self._seq.spawn(1)[0])
        self.sim = sim = Simulation(
            SimConfig(home=DEFAULT_HOME, dt=DT_S), model=ep.vehicle, gains=cfg.gains,
            inversion_model=cfg.model, battery=self._battery, environment=ep.environment,
            seed=ep.values.sensor_seed, initial_state=ep.s0,
        )  # fmt: skip
        sim.arm()
        if cfg.action is Action.SETPOINTS:
            sim.set_mode("GUIDED")
        self.refs.load(0, ep.plan, s0=ep.s0, speed_m_s=cfg.speed_m_s)
        est = self._estimate()
        self.task.refresh(self.refs, t=np.zeros(1), est=est, s=sim.s[None, :])
        st = sim.ap_state  # the command held before the first step (bumpless start)
        self._cmd = self._last_cmd = np.array([[st.delta_s_cmd, st.delta_r_cmd, st.n_cmd]])
        self._k, self._done = 0, False
        return self._observation(est), self._info(sim.s, Reason.NONE)

    def step(self, action: Obs) -> tuple[Obs, float, bool, bool, dict[str, Any]]:
        """Hold an action for one control period (see the module docstring)."""
        if self._done or self.sim is None:
            raise RuntimeError("the episode is over (or never started): call reset() first")
        self._command(action)
        s, est, stop, n = self._run(self.config.control_steps)
        self._cmd = self._last_cmd
        self._k += n
        t = np.array([self._k * DT_S])
        vc = self._vc
        out = outcome(self.config, self.task, refs=self.refs, s=s[None, :], vc=vc, t=t,
                      elapsed=np.array([n * DT_S]), stopped=np.array([int(stop)]),
                      est=est)  # fmt: skip
        self._done = bool(out.terminated[0] or out.truncated[0])
        info = self._info(s, Reason(int(out.reason[0])))
        return (self._observation(est), float(out.reward[0]), bool(out.terminated[0]),
                bool(out.truncated[0]), info)  # fmt: skip

    def _command(self, action: Obs) -> None:
        sim, cmd = self.sim, to_commands(self.config, action)
        assert sim is not None
        a, b, c = float(cmd.a[0]), float(cmd.b[0]), float(cmd.c[0])
        if self.config.action is Action.ACTUATORS:
            sim.set_actuators(a, b, c)
            return
        sim.set_depth(a)
        sim.set_heading(b)  # the vehicle wraps it with ssa
        sim.set_speed(c)

    def _run(self, steps: int) -> tuple[Vec, Vec, Reason, int]:
        """Up to ``steps`` plant steps; stops at a failure (then the state it was found in)."""
        sim = self.sim
        assert sim is not None
        z_min = float(self.refs.z_min[0])
        for j in range(steps):
            before, est_before, self._last_cmd = sim.s, self._estimate(), self._cmd
            self._vc = sim.current_ned[None, :].copy()
            events = sim.step(1)
            if any(isinstance(e, Fault) for e in events):
                return before, est_before, Reason.FAULT, j  # the core reset it: not a state
            c = sim.command  # what this step computed, now acting
            self._cmd = self._last_cmd = np.array([[c.delta_s, c.delta_r, c.n]])
            self._vc = sim.current_ned[None, :].copy()
            if any(isinstance(e, BottomContact) for e in events):
                return sim.s, self._estimate(), Reason.BOTTOM, j + 1
            if float(sim.s[I_Z]) < z_min:
                return sim.s, self._estimate(), Reason.BROACH, j + 1
        return sim.s, self._estimate(), Reason.NONE, steps

    def _estimate(self) -> Vec:
        """The navigation estimate as one N_EST row (the truth, altitude NaN, in still water)."""
        sim = self.sim
        assert sim is not None
        run = sim.ocean_run
        if run is not None:
            return run.estimate[None, :].copy()
        est = np.zeros((1, N_EST))
        est[0, : sim.s.size] = sim.measurement
        est[0, E_ALTITUDE] = math.nan
        return est

    def _observation(self, est: Vec) -> Obs:
        obs: Obs = observe(self.config, self.task, refs=self.refs, est=est, cmd=self._cmd)[0]
        return obs

    def _info(self, s: Vec, reason: Reason) -> dict[str, Any]:
        ep = self.episode
        assert ep is not None
        v = ep.values
        return {
            "truth": np.array(s, dtype=np.float64), "t": self._k * DT_S, "reason": int(reason),
            "hydro": v.hydro, "mass": v.mass,
            "current_speed_m_s": math.nan if v.current_speed_m_s is None else v.current_speed_m_s,
            "current_toward_deg": (math.nan if v.current_toward_deg is None
                                   else v.current_toward_deg),
            "sensor_seed": v.sensor_seed,
        }  # fmt: skip
