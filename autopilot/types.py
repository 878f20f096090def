"""Value types of the autopilot: modes, setpoints, commands and the controller state.

All values are SI and radians; body frame FRD, world NED with depth positive down.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt


class PitchMode(enum.Enum):
    """Pitch-plane mode."""

    MANUAL = "manual"  # stern plane = setpoint.delta_s
    PITCH = "pitch"  # inner loop (paper Eqs. 44-50) on the prefiltered setpoint.pitch
    DEPTH = "depth"  # outer loop (Eqs. 39-43) feeding the pitch loop


class YawMode(enum.Enum):
    """Yaw-plane mode."""

    MANUAL = "manual"  # rudder = setpoint.delta_r
    YAW_RATE = "yaw_rate"  # inner loop (Eqs. 58-62) on the prefiltered setpoint.yaw_rate
    HEADING = "heading"  # outer loop (Eqs. 51-57) feeding the yaw-rate loop


class SpeedMode(enum.Enum):
    """Propulsion mode."""

    RPM = "rpm"  # setpoint.rpm straight to the engine
    SPEED = "speed"  # setpoint.speed mapped to rpm through the model, with integral trim


class Packed:
    """Base of the frozen dataclasses that carry a derived packed vector beside their fields.

    The slot is no dataclass field: equality, repr, ``dataclasses.replace`` and pickling
    ignore it (a replaced or unpickled value is packed again when needed).
    """

    __slots__ = ("_vector",)
    _vector: npt.NDArray[np.float64]


@dataclass(frozen=True, slots=True, kw_only=True)
class Setpoint:
    """Raw setpoints from the ground (the paper's ``_ref``), clamped to the gains' limits.

    Attributes:
        pitch_mode, yaw_mode, speed_mode: Active modes.
        depth: Depth of the CB (m, positive down), used in DEPTH.
        pitch: Pitch angle theta (rad, nose up positive), used in PITCH.
        heading: Heading psi (rad, NED, clockwise from north), used in HEADING.
        yaw_rate: Body yaw rate r (rad/s, FRD; NED psi_dot = r / cos theta), used in YAW_RATE.
        rpm: Propeller command (rpm) in RPM mode.
        speed: Surge speed u (m/s, body) in SPEED mode.
        delta_s: Stern-plane command (rad, + = nose-down moment) in pitch MANUAL.
        delta_r: Rudder command (rad, + = negative yaw moment) in yaw MANUAL.
    """

    pitch_mode: PitchMode = PitchMode.MANUAL
    yaw_mode: YawMode = YawMode.MANUAL
    speed_mode: SpeedMode = SpeedMode.RPM
    depth: float = 0.0
    pitch: float = 0.0
    heading: float = 0.0
    yaw_rate: float = 0.0
    rpm: float = 0.0
    speed: float = 0.0
    delta_s: float = 0.0
    delta_r: float = 0.0


@dataclass(frozen=True, slots=True, kw_only=True)
class ActuatorCommand:
    """Actuator commands for one control step.

    Attributes:
        delta_s: Stern-plane command (rad), within +-fin_max.
        delta_r: Rudder command (rad), within +-fin_max.
        n: Propeller command (rpm), within +-rpm_max.
    """

    delta_s: float
    delta_r: float
    n: float


@dataclass(frozen=True, slots=True, kw_only=True)
class AutopilotState(Packed):
    """Reference-model states, integrators and memory of the previous step.

    The first seven fields are the public targets the SITL streams and the recorder plots.
    ``_d`` is the smoothed desired value from a reference model, ``_int`` an integrator of
    the loop's error, ``_bump`` a decaying offset that makes mode changes bumpless.

    Attributes:
        z_d, z_dot_d: Smoothed depth reference (m, positive down) and its rate (m/s, NED).
        theta_d, q_d: Pitch reference fed to the inner loop (rad) and its rate (rad/s).
        psi_d: Smoothed heading reference (rad, NED, in [-pi, pi)).
        r_d: Yaw-rate reference fed to the inner loop (rad/s, body).
        n_cmd: Propeller command (rpm).
        psi_dot_d: Heading reference rate (rad/s, NED).
        r_dot_d: Yaw-rate reference derivative (rad/s^2, body).
        u_d: Smoothed surge-speed reference (m/s, body).
        z_int: Depth-error integral (m*s). theta_int: pitch-error integral (rad*s).
        psi_int: Heading-error integral (rad*s). r_int: yaw-rate-error integral (rad).
        u_int: Speed-error integral (m).
        delta_s_cmd, delta_r_cmd: Last fin commands (rad).
        ds_bump, dr_bump: Bumpless-transfer fin offsets (rad), decaying to zero.
        pitch_mode, yaw_mode, speed_mode: Modes of the last step.
    """

    z_d: float
    z_dot_d: float
    theta_d: float
    q_d: float
    psi_d: float
    r_d: float
    n_cmd: float
    psi_dot_d: float
    r_dot_d: float
    u_d: float
    z_int: float
    theta_int: float
    psi_int: float
    r_int: float
    u_int: float
    delta_s_cmd: float
    delta_r_cmd: float
    ds_bump: float
    dr_bump: float
    pitch_mode: PitchMode
    yaw_mode: YawMode
    speed_mode: SpeedMode
