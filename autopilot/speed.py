"""Speed channel: rpm straight through, or a surge-speed setpoint inverted to rpm.

The model's surge acceleration is affine in the thrust n|n| (``autopilot.inversion``), so
u_dot_des = u_dot_d + Kp (u_d - u) + Ki int(u_d - u) gives n|n| = (u_dot_des - F) / G_n with
F the surge acceleration at zero thrust (fins as applied) and G_n the model's thrust column.
The engine lag (about 1 s) is left to the integral; Kp is kept well below its bandwidth.
"""

from __future__ import annotations

import math
from typing import TypeAlias

import numpy as np
import numpy.typing as npt

from autopilot.flight import Flight
from autopilot.inversion import PER_PROBE
from autopilot.jit import jitable
from autopilot.layout import (
    A_N_CMD,
    A_SPEED_MODE,
    A_U_D,
    A_U_INT,
    G_RPM_MAX,
    G_SPEED_ACCEL,
    G_SPEED_INT_MAX,
    G_SPEED_KI,
    G_SPEED_KP,
    G_SPEED_MAX,
    P_DN,
    P_DR,
    P_DS,
    P_F,
    SP_RPM,
    SP_SPEED,
    SP_SPEED_MODE,
    SPEED_RPM,
)  # fmt: skip
from autopilot.state import I_U

Vec: TypeAlias = npt.NDArray[np.float64]


@jitable
def speed_channel(st: Vec, sp: Vec, g: Vec, fl: Flight, probes: Vec, out: Vec) -> None:
    """One step of the speed channel in the setpoint's mode.

    Args:
        st: Packed controller state of the previous step (``autopilot.layout``).
        sp: Packed setpoint (speed mode, rpm, speed used).
        g: Packed gains.
        fl: Flight condition.
        probes: The model's probe rows; the thrust row P_DN is used in SPEED mode only.
        out: Packed next state: A_U_D, A_U_INT and the propeller command A_N_CMD (rpm).
    """
    n_max = g[G_RPM_MAX]
    if sp[SP_SPEED_MODE] == SPEED_RPM:
        out[A_U_D], out[A_U_INT], out[A_N_CMD] = fl.u, 0.0, max(-n_max, min(n_max, sp[SP_RPM]))
        return
    if sp[SP_SPEED_MODE] != st[A_SPEED_MODE]:
        u_d, u_int = fl.u, 0.0
    else:
        u_d, u_int = st[A_U_D], st[A_U_INT]
    target = max(0.0, min(g[G_SPEED_MAX], sp[SP_SPEED]))
    step = g[G_SPEED_ACCEL] * fl.dt
    u_dot_d = max(-step, min(step, target - u_d)) / fl.dt
    u_d += u_dot_d * fl.dt
    e = u_d - fl.u
    acc = u_dot_d + g[G_SPEED_KP] * e + g[G_SPEED_KI] * u_int
    # Surge acceleration at zero thrust, fins as applied (f holds the measured thrust).
    G = probes[P_DN, I_U] * PER_PROBE
    F = (probes[P_F, I_U] + probes[P_DS, I_U] * fl.delta_s + probes[P_DR, I_U] * fl.delta_r
         - G * fl.nn)  # fmt: skip
    nn = (acc - F) / G if G > 0.0 else 0.0
    raw = math.copysign(math.sqrt(abs(nn)), nn)
    n = max(-n_max, min(n_max, raw))
    # Anti-windup: hold the integral while the engine command is at its limit.
    if not ((raw >= n_max and e > 0.0) or (raw <= -n_max and e < 0.0)):
        m = g[G_SPEED_INT_MAX]
        u_int = max(-m, min(m, u_int + e * fl.dt))
    out[A_U_D], out[A_U_INT], out[A_N_CMD] = u_d, u_int, n
