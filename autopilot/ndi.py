"""The autopilot step: pitch plane, yaw plane and speed, composed (pure; no clocks or I/O).

``step(state, measurement=..., setpoint=..., gains=..., model=..., dt=...)`` returns the
actuator command and the next state. The model is injected (``InversionModel``), so the
autopilot never holds a second copy of the physics. Feedback poles are scheduled on speed:
every K_i at the reference speed is multiplied by sched^i with sched = V / speed_ref (clipped
to [sched_min, 1]), which scales all closed-loop poles by sched (NDI makes each loop linear).
"""

from __future__ import annotations

import math
from typing import TypeAlias

import numpy as np
import numpy.typing as npt

from autopilot.flight import flight_from
from autopilot.gains import Gains
from autopilot.inversion import InversionModel, affine_terms
from autopilot.pitch import pitch_plane
from autopilot.speed import speed_channel
from autopilot.types import (
    ActuatorCommand,
    AutopilotState,
    PitchMode,
    Setpoint,
    SpeedMode,
    YawMode,
)
from autopilot.yaw import yaw_plane

Vec: TypeAlias = npt.NDArray[np.float64]


def initial_state(measurement: Vec) -> AutopilotState:
    """A bumpless start: references at the measured state, integrators empty, modes MANUAL.

    Args:
        measurement: Full 15-entry plant state [u v w p q r x y z phi theta psi delta_s
            delta_r n] (body m/s, rad/s; NED m; rad; rpm).

    Returns:
        The controller state. The first step in an automatic mode re-initialises its
        references from the measurement again and hands over from the measured fin angles.
    """
    x = [float(a) for a in measurement[:15]]
    u, v, w, _, q, r = x[:6]
    phi, theta, psi = x[9:12]
    sphi, cphi, sth, cth = math.sin(phi), math.cos(phi), math.sin(theta), math.cos(theta)
    z_dot = -sth * u + cth * sphi * v + cth * cphi * w  # third row of J1 (paper Eq. 29)
    return AutopilotState(
        z_d=x[8], z_dot_d=z_dot, theta_d=theta, q_d=q * cphi - r * sphi, psi_d=psi, r_d=r,
        n_cmd=x[14], psi_dot_d=(q * sphi + r * cphi) / cth, r_dot_d=0.0, u_d=u,
        z_int=0.0, theta_int=0.0, psi_int=0.0, r_int=0.0, u_int=0.0,
        delta_s_cmd=x[12], delta_r_cmd=x[13], ds_bump=0.0, dr_bump=0.0,
        pitch_mode=PitchMode.MANUAL, yaw_mode=YawMode.MANUAL, speed_mode=SpeedMode.RPM,
    )  # fmt: skip


def step(
    state: AutopilotState, *, measurement: Vec, setpoint: Setpoint, gains: Gains,
    model: InversionModel, dt: float,
) -> tuple[ActuatorCommand, AutopilotState]:  # fmt: skip
    """One control step.

    Args:
        state: Controller state from ``initial_state`` or the previous step.
        measurement: Full 15-entry plant state (true states, as in the paper).
        setpoint: Raw setpoints and modes; clamped to the gains' limits here.
        gains: Gains and limits (``fin_max`` must be the vehicle's fin limit).
        model: Vehicle model the dynamic inversion uses.
        dt: Control step (s), > 0.

    Returns:
        The actuator command (always within the limits) and the next state.
    """
    if not dt > 0.0:
        raise ValueError(f"dt must be > 0, got {dt}")
    aff = affine_terms(model, measurement, with_thrust=setpoint.speed_mode is SpeedMode.SPEED)
    fl = flight_from(measurement, g=gains, aff=aff, dt=dt)
    po = pitch_plane(state, sp=setpoint, g=gains, fl=fl, aff=aff)
    yo = yaw_plane(state, sp=setpoint, g=gains, fl=fl, aff=aff)
    so = speed_channel(state, sp=setpoint, g=gains, fl=fl, aff=aff)
    cmd = ActuatorCommand(delta_s=po.delta_s_cmd, delta_r=yo.delta_r_cmd, n=so.n_cmd)
    nxt = AutopilotState(
        z_d=po.z_d, z_dot_d=po.z_dot_d, theta_d=po.theta_d, q_d=po.q_d, psi_d=yo.psi_d,
        r_d=yo.r_d, n_cmd=so.n_cmd, psi_dot_d=yo.psi_dot_d, r_dot_d=yo.r_dot_d, u_d=so.u_d,
        z_int=po.z_int, theta_int=po.theta_int, psi_int=yo.psi_int, r_int=yo.r_int,
        u_int=so.u_int, delta_s_cmd=po.delta_s_cmd, delta_r_cmd=yo.delta_r_cmd,
        ds_bump=po.ds_bump, dr_bump=yo.dr_bump, pitch_mode=setpoint.pitch_mode,
        yaw_mode=setpoint.yaw_mode, speed_mode=setpoint.speed_mode,
    )  # fmt: skip
    return cmd, nxt
