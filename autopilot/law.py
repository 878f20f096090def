"""The NDI control law, compiled: one step of all three channels on packed vectors.

This is the one implementation of the autopilot's per-step math (flight condition,
reference models, pitch/yaw/speed loops, anti-windup, limits, bumpless transfer). It consumes
the injected model's probe rows (f(x) and the input columns of paper Eq. 38, computed by
whoever holds the model), so it holds no physics of its own:

* ``autopilot.step`` (the Python API) gets the rows from ``model.derivatives`` or
  ``model.affine_probe`` and calls ``control_law`` with its dataclasses packed;
* the SITL composes the plant's compiled ``affine_kernel`` with ``control_law`` inside
  compiled code (``sitl.core.compiled``), for one vehicle or a batch of K.

Layouts of the vectors: ``autopilot.layout``. Compiled with ``cache=True``; every caller
passes the same argument types (C-contiguous float64, gains read-only, dt a float), so one
specialisation serves them all.
"""

from __future__ import annotations

import math
from typing import TypeAlias

import numpy as np
import numpy.typing as npt

from autopilot.flight import flight_from
from autopilot.inversion import thrust_probe
from autopilot.jit import jitable, kernel
from autopilot.layout import (
    A_DELTA_R_CMD,
    A_DELTA_S_CMD,
    A_DR_BUMP,
    A_DS_BUMP,
    A_N_CMD,
    A_PITCH_MODE,
    A_PSI_D,
    A_PSI_DOT_D,
    A_PSI_INT,
    A_Q_D,
    A_R_D,
    A_R_DOT_D,
    A_R_INT,
    A_SPEED_MODE,
    A_THETA_D,
    A_THETA_INT,
    A_U_D,
    A_U_INT,
    A_YAW_MODE,
    A_Z_D,
    A_Z_DOT_D,
    A_Z_INT,
    PITCH_MANUAL,
    SP_PITCH_MODE,
    SP_SPEED_MODE,
    SP_YAW_MODE,
    SPEED_RPM,
    SPEED_SPEED,
    YAW_MANUAL,
)  # fmt: skip
from autopilot.pitch import pitch_plane
from autopilot.speed import speed_channel
from autopilot.state import I_DR, I_DS, I_N, I_PHI, I_PSI, I_Q, I_R, I_THETA, I_U, I_V, I_W, I_Z
from autopilot.yaw import yaw_plane

Vec: TypeAlias = npt.NDArray[np.float64]

__all__ = ["control_law", "initial_state_into", "thrust_probe", "wants_thrust"]


@kernel
def control_law(x, probes, sp, g, st, dt, out):  # type: ignore[no-untyped-def]
    """One control step: the next controller state, whose A_*_CMD entries are the command.

    Args:
        x: Measured 15-entry state (``autopilot.state``: body m/s, rad/s; NED m; rad; rpm).
        probes: The inverted model's probe rows at x (4 x 12, ``autopilot.layout`` P_*); the
            thrust row is read in SPEED mode only.
        sp: Packed setpoint (``N_SETPOINT``), raw: clamped to the gains' limits here.
        g: Packed gains (``Gains.vector``, read-only).
        st: Packed controller state of the previous step (``N_AP``).
        dt: Control step (s), > 0 (the caller checks).
        out: Packed next state (``N_AP``), every entry written; may not alias ``st``.
    """
    fl = flight_from(x, probes, g, dt)
    pitch_plane(st, sp, g, fl, probes, out)
    yaw_plane(st, sp, g, fl, probes, out)
    speed_channel(st, sp, g, fl, probes, out)
    out[A_PITCH_MODE] = sp[SP_PITCH_MODE]
    out[A_YAW_MODE] = sp[SP_YAW_MODE]
    out[A_SPEED_MODE] = sp[SP_SPEED_MODE]


@jitable
def wants_thrust(sp: Vec) -> bool:
    """Whether the setpoint's speed mode needs the model's thrust column (SPEED mode)."""
    return bool(sp[SP_SPEED_MODE] == SPEED_SPEED)


@jitable
def initial_state_into(x: Vec, out: Vec) -> None:
    """A bumpless start: references at the measured state, integrators empty, modes MANUAL.

    Args:
        x: Measured 15-entry state.
        out: Packed controller state to fill (``N_AP``).
    """
    u, v, w, q, r = x[I_U], x[I_V], x[I_W], x[I_Q], x[I_R]
    phi, theta = x[I_PHI], x[I_THETA]
    sphi, cphi, sth, cth = math.sin(phi), math.cos(phi), math.sin(theta), math.cos(theta)
    out[A_Z_D] = x[I_Z]
    out[A_Z_DOT_D] = -sth * u + cth * sphi * v + cth * cphi * w  # third row of J1 (Eq. 29)
    out[A_THETA_D] = theta
    out[A_Q_D] = q * cphi - r * sphi
    out[A_PSI_D] = x[I_PSI]
    out[A_R_D] = r
    out[A_N_CMD] = x[I_N]
    out[A_PSI_DOT_D] = (q * sphi + r * cphi) / cth
    out[A_U_D] = u
    for i in (A_R_DOT_D, A_Z_INT, A_THETA_INT, A_PSI_INT, A_R_INT, A_U_INT, A_DS_BUMP, A_DR_BUMP):
        out[i] = 0.0
    out[A_DELTA_S_CMD] = x[I_DS]
    out[A_DELTA_R_CMD] = x[I_DR]
    out[A_PITCH_MODE] = PITCH_MANUAL
    out[A_YAW_MODE] = YAW_MANUAL
    out[A_SPEED_MODE] = SPEED_RPM
