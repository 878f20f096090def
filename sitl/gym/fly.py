"""Fly a policy on the MAVLink vehicle, unchanged: the same observations, decoded from telemetry.

``fly(client, policy, ...)`` runs a policy of a ``"setpoints"`` environment on any vehicle the
client reaches (``ground.Vehicle`` connected to ``remus-sitl``, paused: lock-step), one
action per control period: it builds the observation from MAVLink telemetry, asks the
policy, sends the setpoints the action commands and steps the vehicle. The task's references
come from the same episode draw as ``env.reset(seed=seed)``; this module imports no MAVLink
code (the client is duck-typed and the messages are read by field name).

Which telemetry field gives which observation entry (remus-sitl sends the vehicle's
navigation estimate where ArduSub sends its EKF's; in still water with perfect sensors that
is the truth):

    ====================  ====================================================  =============
    entry                 MAVLink field                                         quantisation
    ====================  ====================================================  =============
    O_ROLL, O_PITCH       ATTITUDE.roll, .pitch                                 float32
    O_SIN/COS_HDG         sin, cos of ATTITUDE.yaw                              float32 yaw
    O_P, O_Q, O_R         ATTITUDE.rollspeed, .pitchspeed, .yawspeed            float32
    O_U                   VFR_HUD.airspeed (speed through the water)            float32
    O_V, O_W              LOCAL_POSITION_NED.vx, vy, vz rotated into the body   float32 inputs
    O_DEPTH               LOCAL_POSITION_NED.z                                  float32
    position (tasks)      LOCAL_POSITION_NED.x, .y                              float32
    O_RPM                 RPM.rpm1 / rpm_max (propeller speed)                  float32
    O_N_CMD               RPM.rpm2 / rpm_max (propeller command)                float32
    O_DS_CMD, O_DR_CMD    SERVO_OUTPUT_RAW servo1, servo2: (pwm - 1500) / 400   1 us = 1/400
    O_ALTITUDE, ..LOCK    not sent: no bottom lock (0, 0)                       exact in
                                                                                bottomless water
    ====================  ====================================================  =============

So the observations agree with the environment's to float32 rounding (the fin commands to
1/400 of full scale), and a policy that does not read the fin commands flies the
environment's trajectory to that rounding grown through the closed loop (tested). Commands:
depth by SET_POSITION_TARGET_GLOBAL_INT (float32 m), heading by MAV_CMD_CONDITION_YAW
(float32 deg), speed by MAV_CMD_DO_CHANGE_SPEED (float32 m/s), each sent when it changes.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol, TypeAlias

import numpy as np
import numpy.typing as npt

from autopilot.state import I_DR, I_DS, I_N, I_P, I_PHI, I_PSI, I_THETA, I_U, I_X, I_Y, I_Z
from sitl.core import PWM_CENTRE, PWM_HALF_RANGE
from sitl.gym.config import Action, EnvConfig, to_commands
from sitl.gym.episode import build_episode, observe
from sitl.gym.tasks import Refs, Task
from sitl.ocean.layout import E_ALTITUDE, N_EST

Vec: TypeAlias = npt.NDArray[np.float64]
Obs: TypeAlias = npt.NDArray[np.float32]

#: MAVLink message ids (common.xml, ardupilotmega.xml for RPM).
ATTITUDE, LOCAL_POSITION_NED, VFR_HUD, SERVO_OUTPUT_RAW, RPM = 30, 32, 74, 36, 226
#: How far the vehicle's clock may be from the actions' (s): it counts whole 10 ms steps.
STEP_TOL_S = 1e-6


class Client(Protocol):
    """What ``fly`` needs of a vehicle client (``ground.Vehicle`` has it)."""

    def arm(self) -> Any:
        """Arm."""

    def set_mode(self, name: str) -> Any:
        """Switch mode by ArduSub name."""

    def set_depth(self, depth_m: float) -> Any:
        """Depth target (m)."""

    def set_heading(self, heading_deg: float) -> Any:
        """Heading target (deg)."""

    def set_speed(self, speed_m_s: float) -> Any:
        """Speed target through the water (m/s)."""

    def step(self, steps: int) -> float:
        """Run physics steps (lock-step); returns the vehicle's time (s)."""

    def request_message(self, msgid: int) -> Any:
        """One message, as it would be streamed now."""

    def sim_time_s(self) -> float:
        """The vehicle's time now (s)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class Flight:
    """A flown episode: time, decoded state and observation at the start and per action.

    Attributes:
        t: Time since the start (s), N + 1. states: Decoded 15-entry states (N + 1) x 15 (fins:
            their commands). observations: (N + 1) x n_obs. actions: N x 3.
    """

    t: Vec
    states: Vec
    observations: Obs
    actions: Obs


def decode(config: EnvConfig, messages: dict[int, Any]) -> tuple[Vec, Vec]:
    """An estimate row (1 x N_EST) and the commands acting (1 x 3) from telemetry.

    Args:
        config: The environment's options (fin and rpm limits).
        messages: ATTITUDE, LOCAL_POSITION_NED, VFR_HUD, SERVO_OUTPUT_RAW and RPM by id.
    """
    att, pos, hud = messages[ATTITUDE], messages[LOCAL_POSITION_NED], messages[VFR_HUD]
    servo, rpm = messages[SERVO_OUTPUT_RAW], messages[RPM]
    est = np.zeros((1, N_EST))
    e = est[0]
    e[I_PHI], e[I_THETA], e[I_PSI] = att.roll, att.pitch, att.yaw
    e[I_P], e[I_P + 1], e[I_P + 2] = att.rollspeed, att.pitchspeed, att.yawspeed
    e[I_X], e[I_Y], e[I_Z] = pos.x, pos.y, pos.z
    body = _to_body(e[I_PHI], e[I_THETA], e[I_PSI], (pos.vx, pos.vy, pos.vz))
    e[I_U], e[I_U + 1], e[I_U + 2] = float(hud.airspeed), body[1], body[2]
    fins = [(float(p) - PWM_CENTRE) / PWM_HALF_RANGE * config.fin_max
            for p in (servo.servo1_raw, servo.servo2_raw)]  # fmt: skip
    e[I_DS], e[I_DR], e[I_N] = fins[0], fins[1], rpm.rpm1
    e[E_ALTITUDE] = math.nan
    return est, np.array([[fins[0], fins[1], float(rpm.rpm2)]])


def _to_body(phi: float, theta: float, psi: float, v: tuple[float, float, float]) -> Vec:
    """NED velocity -> body FRD (R^T v, zyx Euler angles)."""
    cf, sf, ct, st = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    r = np.array([[cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf],
                  [sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf],
                  [-st, ct * sf, ct * cf]])  # fmt: skip
    out: Vec = r.T @ np.array(v, dtype=np.float64)
    return out


def _messages(client: Client) -> dict[int, Any]:
    return {m: client.request_message(m) for m in (ATTITUDE, LOCAL_POSITION_NED, VFR_HUD,
                                                    SERVO_OUTPUT_RAW, RPM)}  # fmt: skip


def fly(
    client: Client, policy: Callable[[Obs], Obs], *, config: EnvConfig, task: Task, seed: int,
    steps: int, reset: Callable[[Obs], None] | None = None,
) -> Flight:  # fmt: skip
    """Fly ``steps`` actions of a setpoint policy on a paused (lock-step) vehicle.

    Args:
        client: A connected client, its vehicle paused at the start (``Vehicle.pause()``);
            the episode's times count from its time then.
        policy: Observation -> action, as in the environment.
        config: The environment's options (``env.unwrapped.config``); actions "setpoints".
        task: Its task (``env.unwrapped.task``).
        seed: The episode, as ``env.reset(seed=seed)``: the task's references.
        steps: Actions to fly (at most the episode's).
        reset: Called with the first observation (e.g. ``NdiPolicy.reset``), or None.

    Raises:
        ValueError: actuator actions (MAVLink has no direct fin command: ArduSub's MANUAL
            takes the pilot's sticks through the joystick gain), or too many steps.
        RuntimeError: the vehicle's time did not move by whole control periods (not paused).
    """
    if config.action is not Action.SETPOINTS:
        raise ValueError("fly: only 'setpoints' policies fly over MAVLink (no fin command)")
    if not 0 < steps <= config.max_steps:
        raise ValueError(f"steps: want 1..{config.max_steps} actions, got {steps}")
    plan = build_episode(config, task, np.random.SeedSequence(seed).spawn(1)[0]).plan
    refs = Refs(1, segments=task.segments(config.episode_s), waypoints=task.n_waypoints)
    t0 = client.sim_time_s()
    client.arm()
    client.set_mode("GUIDED")
    est, cmd = decode(config, _messages(client))
    refs.load(0, plan, s0=est[0, :15], speed_m_s=config.speed_m_s)
    rows = [_row(config, task, refs, est, cmd, 0.0)]
    if reset is not None:
        reset(rows[0][2])
    actions, sent = [], (math.nan, math.nan, math.nan)
    for k in range(1, steps + 1):
        a = np.asarray(policy(rows[-1][2]), dtype=np.float32)
        actions.append(a)
        sent = _send(client, config, a, sent)
        t = client.step(config.control_steps) - t0
        if abs(t - k * config.control_period_s) > STEP_TOL_S:  # not lock-step: not the episode
            want = k * config.control_period_s
            raise RuntimeError(f"fly: want the vehicle {want:.2f} s after the start, got {t} s")
        est, cmd = decode(config, _messages(client))
        rows.append(_row(config, task, refs, est, cmd, k * config.control_period_s))
    return Flight(t=np.array([r[0] for r in rows]), states=np.array([r[1] for r in rows]),
                  observations=np.array([r[2] for r in rows]),
                  actions=np.array(actions, dtype=np.float32))  # fmt: skip


def _row(config: EnvConfig, task: Task, refs: Refs, est: Vec, cmd: Vec, t: float) -> Any:
    """(t, state, observation) after refreshing the references as the environment does."""
    task.refresh(refs, t=np.array([t]), est=est, s=est[:, :15])
    obs = observe(config, task, refs=refs, est=est, cmd=cmd)[0]
    return t, est[0, :15].copy(), obs


def _send(client: Client, config: EnvConfig, action: Obs, sent: tuple[float, ...]) -> Any:
    """Send the setpoints the action commands that differ from those last sent."""
    c = to_commands(config, action)
    now = (float(c.a[0]), float(c.b[0]), float(c.c[0]))
    if now[0] != sent[0]:
        client.set_depth(now[0])
    if now[1] != sent[1]:
        client.set_heading(math.degrees(now[1]) % 360.0)
    if now[2] != sent[2]:
        client.set_speed(now[2])
    return now
