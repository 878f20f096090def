"""Packed layouts of the autopilot's values, for its compiled control law (``autopilot.law``).

The control law reads and writes float64 vectors, so that one compiled function serves the
Python API (``autopilot.step`` packs its frozen dataclasses into these and back) and compiled
callers (the SITL's vehicle step and batch of K vehicles keep them packed all along). Modes
are stored as small integer codes in the same float vectors (exact in float64), so one row
of one array is a whole setpoint or a whole controller state.

Setpoint (``N_SETPOINT`` floats; fields as ``autopilot.Setpoint``, SI and rad)::

    SP_PITCH_MODE  PITCH_MANUAL | PITCH_PITCH | PITCH_DEPTH
    SP_YAW_MODE    YAW_MANUAL | YAW_RATE | YAW_HEADING
    SP_SPEED_MODE  SPEED_RPM | SPEED_SPEED
    SP_DEPTH (m, down)  SP_PITCH (rad)  SP_HEADING (rad, NED)  SP_YAW_RATE (rad/s, body)
    SP_RPM (rpm)  SP_SPEED (m/s, body surge)  SP_DELTA_S (rad)  SP_DELTA_R (rad)

Controller state (``N_AP`` floats): the fields of ``autopilot.AutopilotState`` in their
order (``A_Z_D`` ... ``A_DR_BUMP``), then the modes of the last step (``A_PITCH_MODE``,
``A_YAW_MODE``, ``A_SPEED_MODE``). The actuator command of a step is ``A_DELTA_S_CMD``,
``A_DELTA_R_CMD``, ``A_N_CMD`` of the state it returns.

Gains (``N_GAINS`` floats): the fields of ``autopilot.Gains`` in their order, ``G_FIN_MAX``
... ``G_BUMP_TAU`` (``Gains.vector`` holds them, read-only).

Model probe rows (4 x 12, ``P_F`` ... ``P_DN``): x_dot of the injected model at the measured
state with both fins at zero and the measured propeller speed; the change of x_dot for a
stern plane and a rudder of 1 rad; and the change for the propeller at the thrust probe
speed (``autopilot.inversion``), exactly what ``VehicleModel.affine_probe`` returns.
"""

from __future__ import annotations

from typing import TypeAlias

import numpy as np
import numpy.typing as npt

from autopilot.types import ActuatorCommand, AutopilotState, PitchMode, Setpoint, SpeedMode, YawMode

Vec: TypeAlias = npt.NDArray[np.float64]

PITCH_MANUAL, PITCH_PITCH, PITCH_DEPTH = 0, 1, 2
YAW_MANUAL, YAW_RATE, YAW_HEADING = 0, 1, 2
SPEED_RPM, SPEED_SPEED = 0, 1
#: Enum of each code (index = code).
PITCH_MODES = (PitchMode.MANUAL, PitchMode.PITCH, PitchMode.DEPTH)
YAW_MODES = (YawMode.MANUAL, YawMode.YAW_RATE, YawMode.HEADING)
SPEED_MODES = (SpeedMode.RPM, SpeedMode.SPEED)

SP_PITCH_MODE, SP_YAW_MODE, SP_SPEED_MODE = 0, 1, 2
SP_DEPTH, SP_PITCH, SP_HEADING, SP_YAW_RATE, SP_RPM, SP_SPEED, SP_DELTA_S, SP_DELTA_R = range(3, 11)
N_SETPOINT = 11

(A_Z_D, A_Z_DOT_D, A_THETA_D, A_Q_D, A_PSI_D, A_R_D, A_N_CMD, A_PSI_DOT_D, A_R_DOT_D, A_U_D,
 A_Z_INT, A_THETA_INT, A_PSI_INT, A_R_INT, A_U_INT, A_DELTA_S_CMD, A_DELTA_R_CMD, A_DS_BUMP,
 A_DR_BUMP, A_PITCH_MODE, A_YAW_MODE, A_SPEED_MODE) = range(22)  # fmt: skip
N_AP = 22

(G_FIN_MAX, G_PITCH_MAX, G_PITCH_RATE_MAX, G_YAW_RATE_MAX, G_DEPTH_MAX, G_RPM_MAX, G_SPEED_MAX,
 G_DEPTH_K1, G_DEPTH_K2, G_DEPTH_INT_MAX, G_DEPTH_DIVE_PITCH, G_DEPTH_REF_OMEGA,
 G_DEPTH_REF_ACCEL, G_DEPTH_FILTER_OMEGA, G_PITCH_K1, G_PITCH_K2, G_PITCH_K3, G_PITCH_INT_MAX,
 G_PITCH_REF_OMEGA, G_PITCH_ACCEL_FRAC, G_HEADING_K1, G_HEADING_K2, G_HEADING_INT_MAX,
 G_HEADING_REF_OMEGA, G_HEADING_RATE_FRAC, G_HEADING_ACCEL_FRAC, G_YAW_RATE_K1, G_YAW_RATE_K2,
 G_YAW_RATE_INT_MAX, G_YAW_RATE_REF_OMEGA, G_YAW_RATE_ACCEL_FRAC, G_YAW_RATE_JERK,
 G_YAW_RATE_ROLL_K, G_SPEED_KP, G_SPEED_KI, G_SPEED_INT_MAX, G_SPEED_ACCEL, G_SPEED_REF,
 G_SPEED_MIN, G_SCHED_MIN, G_G_MIN, G_BUMP_TAU) = range(42)  # fmt: skip
N_GAINS = 42

P_F, P_DS, P_DR, P_DN = 0, 1, 2, 3
N_PROBES = 4


def pack_setpoint(sp: Setpoint, out: Vec | None = None) -> Vec:
    """The setpoint as a packed vector (layout in the module docstring).

    Args:
        sp: Setpoint (SI, rad).
        out: Vector of ``N_SETPOINT`` floats to fill (e.g. a row of a batch), or None.

    Returns:
        ``out``, or a new vector.
    """
    v = np.empty(N_SETPOINT) if out is None else out
    v[:] = (
        _pitch_code(sp.pitch_mode), _yaw_code(sp.yaw_mode), _speed_code(sp.speed_mode),
        sp.depth, sp.pitch, sp.heading, sp.yaw_rate, sp.rpm, sp.speed, sp.delta_s, sp.delta_r,
    )  # fmt: skip
    return v


# Identity tests: several times cheaper than hashing an Enum member into a dict, per step.
def _pitch_code(m: PitchMode) -> float:
    return 2.0 if m is PitchMode.DEPTH else (1.0 if m is PitchMode.PITCH else 0.0)


def _yaw_code(m: YawMode) -> float:
    return 2.0 if m is YawMode.HEADING else (1.0 if m is YawMode.YAW_RATE else 0.0)


def _speed_code(m: SpeedMode) -> float:
    return 1.0 if m is SpeedMode.SPEED else 0.0


def pack_state(st: AutopilotState) -> Vec:
    """The controller state as a packed vector of ``N_AP`` floats (do not modify it).

    A state that ``unpack_state`` made carries its vector and returns it as it is.
    """
    try:
        v: Vec = st._vector
    except AttributeError:
        return _pack_fields(st)
    return v


def _pack_fields(st: AutopilotState) -> Vec:
    return np.array(
        [
            st.z_d, st.z_dot_d, st.theta_d, st.q_d, st.psi_d, st.r_d, st.n_cmd, st.psi_dot_d,
            st.r_dot_d, st.u_d, st.z_int, st.theta_int, st.psi_int, st.r_int, st.u_int,
            st.delta_s_cmd, st.delta_r_cmd, st.ds_bump, st.dr_bump,
            _pitch_code(st.pitch_mode), _yaw_code(st.yaw_mode), _speed_code(st.speed_mode),
        ]
    )  # fmt: skip


def unpack_state(v: Vec) -> AutopilotState:
    """The ``AutopilotState`` of a packed vector (``N_AP`` floats), which it keeps.

    Args:
        v: Packed state; owned by the result from now on (the caller must not modify it).
    """
    (z_d, z_dot_d, theta_d, q_d, psi_d, r_d, n_cmd, psi_dot_d, r_dot_d, u_d, z_int, theta_int,
     psi_int, r_int, u_int, ds_cmd, dr_cmd, ds_bump, dr_bump, pm, ym, sm) = v.tolist()  # fmt: skip
    st = AutopilotState(
        z_d=z_d, z_dot_d=z_dot_d, theta_d=theta_d, q_d=q_d, psi_d=psi_d, r_d=r_d, n_cmd=n_cmd,
        psi_dot_d=psi_dot_d, r_dot_d=r_dot_d, u_d=u_d, z_int=z_int, theta_int=theta_int,
        psi_int=psi_int, r_int=r_int, u_int=u_int, delta_s_cmd=ds_cmd, delta_r_cmd=dr_cmd,
        ds_bump=ds_bump, dr_bump=dr_bump, pitch_mode=PITCH_MODES[int(pm)],
        yaw_mode=YAW_MODES[int(ym)], speed_mode=SPEED_MODES[int(sm)],
    )  # fmt: skip
    object.__setattr__(st, "_vector", v)
    return st


def command_of(v: Vec) -> ActuatorCommand:
    """The actuator command held in a packed controller state."""
    return ActuatorCommand(
        delta_s=float(v[A_DELTA_S_CMD]), delta_r=float(v[A_DELTA_R_CMD]), n=float(v[A_N_CMD])
    )
