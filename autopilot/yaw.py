"""Yaw plane: heading loop (Eqs. 51-57) feeding the yaw-rate loop (Eqs. 58-62), inverted.

The rudder command comes from the injected model's f and g (Eq. 38).

Yaw-rate loop (e = y - r_d): y_dot_des = r_dot_d - K1 e - K2 int(e) (Eq. 62) and
delta_r = (y_dot_des - F) / G with y_dot = F + G delta_r from the model (the stern plane's
share through the coupled mass matrix is folded into F). Error dynamics s^2 + K1 s + K2.

Roll damping: the inverted output is y = r + k phi_dot (k = yaw_rate_roll_k; k = 0 is the
paper's y = r). With y = r held, the roll mode is the loop's zero dynamics and has almost no
linear damping (REMUS has no roll actuator; zeta ~ 0.01 at 5 m/s). With k > 0 the loop lets
r swing by -k phi_dot, and the centripetal heel of the low CG (d p_dot / d r > 0) turns that
into roll damping (linear zeta ~ 0.12 at 5 m/s, k = 0.1). y_dot = r_dot + k p_dot (phi_ddot
~ p_dot); both rows come from the model, so G = g_r[r] + k g_r[p] includes the rudder's own
roll authority through the coupled mass matrix. phi_dot = 0 in a steady turn: no bias.

Heading loop (e = ssa(psi - psi_d), wrapped the short way, so 350 -> 10 deg turns +20 deg):
psi_dot_cmd = psi_dot_d - K1 e - K2 int(e) (Eq. 54); r_ref = (psi_dot_cmd cos(theta) -
q sin(phi)) / cos(phi), Eq. 55 solved for r (Eq. 57 when phi = 0), clamped to the yaw-rate
limit; r_dot_d = psi_ddot_d cos(theta) is the reference's feedforward.

Guard: G is proportional to u^2; it is floored at -g_min (+delta_r gives a negative yaw
moment, so G < 0); below that the command saturates and the integrators hold.
"""

from __future__ import annotations

import math
from typing import TypeAlias

import numpy as np
import numpy.typing as npt

from autopilot.angles import ssa
from autopilot.flight import Flight, invert
from autopilot.jit import jitable
from autopilot.layout import (
    A_DELTA_R_CMD,
    A_DR_BUMP,
    A_PSI_D,
    A_PSI_DOT_D,
    A_PSI_INT,
    A_R_D,
    A_R_DOT_D,
    A_R_INT,
    A_YAW_MODE,
    G_FIN_MAX,
    G_HEADING_ACCEL_FRAC,
    G_HEADING_INT_MAX,
    G_HEADING_K1,
    G_HEADING_K2,
    G_HEADING_RATE_FRAC,
    G_HEADING_REF_OMEGA,
    G_YAW_RATE_ACCEL_FRAC,
    G_YAW_RATE_INT_MAX,
    G_YAW_RATE_JERK,
    G_YAW_RATE_K1,
    G_YAW_RATE_K2,
    G_YAW_RATE_MAX,
    G_YAW_RATE_REF_OMEGA,
    G_YAW_RATE_ROLL_K,
    P_DR,
    P_DS,
    P_F,
    SP_DELTA_R,
    SP_HEADING,
    SP_YAW_MODE,
    SP_YAW_RATE,
    YAW_HEADING,
    YAW_MANUAL,
)  # fmt: skip
from autopilot.reference import ref_advance
from autopilot.state import I_P, I_R

Vec: TypeAlias = npt.NDArray[np.float64]


# Few, larger functions on purpose: numba's cold compile costs ~0.2 s per jitable function
# whatever its size (benchmarks/cold_compile.py), paid on the first run after an install.


@jitable
def _rate_loop(
    r_int: float, ref_r: tuple[float, float], fl: Flight, g: Vec, probes: Vec, bump: float
) -> tuple[float, float]:
    """(raw rudder command rad, new integral rad) of the yaw-rate loop."""
    r_d, r_dot_d = ref_r
    s = fl.sched
    kr = g[G_YAW_RATE_ROLL_K]  # roll-damping blend of the output y = r + kr phi_dot
    e = fl.r + kr * fl.phi_dot - r_d
    acc = r_dot_d - g[G_YAW_RATE_K1] * s * e - g[G_YAW_RATE_K2] * s * s * r_int
    # y_dot = r_dot + kr p_dot (phi_ddot ~ p_dot), both rows affine in delta_r.
    F = (
        probes[P_F, I_R]
        + probes[P_DS, I_R] * fl.delta_s
        + kr * (probes[P_F, I_P] + probes[P_DS, I_P] * fl.delta_s)
    )
    G = probes[P_DR, I_R] + kr * probes[P_DR, I_P]
    return invert(acc, (F, G, bump), e, (r_int, g[G_YAW_RATE_INT_MAX]), fl, g)


@jitable
def yaw_plane(st: Vec, sp: Vec, g: Vec, fl: Flight, probes: Vec, out: Vec) -> None:
    """One step of the yaw plane in the setpoint's mode.

    Args:
        st: Packed controller state of the previous step (``autopilot.layout``).
        sp: Packed setpoint (yaw mode, heading, yaw rate, delta_r used).
        g: Packed gains.
        fl: Flight condition.
        probes: The model's probe rows at the measured state (4 x 12).
        out: Packed next state: the yaw-plane entries and the rudder command are written
            (A_PSI_D, A_PSI_DOT_D, A_R_D, A_R_DOT_D, A_PSI_INT, A_R_INT, A_DELTA_R_CMD,
            A_DR_BUMP).
    """
    fmax = g[G_FIN_MAX]
    mode = sp[SP_YAW_MODE]
    if mode == YAW_MANUAL:
        out[A_PSI_D], out[A_PSI_DOT_D], out[A_R_D] = fl.psi, fl.psi_dot, fl.r
        out[A_R_DOT_D] = out[A_PSI_INT] = out[A_R_INT] = out[A_DR_BUMP] = 0.0
        out[A_DELTA_R_CMD] = max(-fmax, min(fmax, sp[SP_DELTA_R]))
        return
    switched = mode != st[A_YAW_MODE]
    if switched:  # bumpless: references restart from the measured state
        psi_d, psi_dot_d, r_d, r_dot_d = fl.psi, fl.psi_dot, fl.r, 0.0
        psi_int = r_int = bump = 0.0
    else:
        psi_d, psi_dot_d, r_d, r_dot_d = st[A_PSI_D], st[A_PSI_DOT_D], st[A_R_D], st[A_R_DOT_D]
        psi_int, r_int, bump = st[A_PSI_INT], st[A_R_INT], st[A_DR_BUMP] * fl.decay
    authority = fmax * abs(probes[P_DR, I_R])
    r_max = g[G_YAW_RATE_MAX]
    r_raw = 0.0
    e_psi = 0.0
    if mode == YAW_HEADING:
        cth = math.cos(fl.theta)
        accel = g[G_HEADING_ACCEL_FRAC] * authority
        v_max = g[G_HEADING_RATE_FRAC] * r_max / cth
        hr = ref_advance(psi_d, psi_dot_d, sp[SP_HEADING], g[G_HEADING_REF_OMEGA], v_max,
                         accel, accel, fl.dt, True)  # fmt: skip
        psi_d, psi_dot_d = hr.x, hr.v
        s = fl.sched
        e_psi = ssa(fl.psi - psi_d)
        psi_dot_cmd = psi_dot_d - g[G_HEADING_K1] * s * e_psi - g[G_HEADING_K2] * s * s * psi_int
        r_raw = (psi_dot_cmd * cth - fl.q * math.sin(fl.phi)) / math.cos(fl.phi)
        r_d = max(-r_max, min(r_max, r_raw))
        r_dot_d = hr.a * cth
    else:
        psi_d, psi_dot_d = fl.psi, fl.psi_dot
        jerk = g[G_YAW_RATE_JERK]
        rr = ref_advance(r_d, r_dot_d, max(-r_max, min(r_max, sp[SP_YAW_RATE])),
                         g[G_YAW_RATE_REF_OMEGA], g[G_YAW_RATE_ACCEL_FRAC] * authority, jerk,
                         jerk, fl.dt, False)  # fmt: skip
        r_d, r_dot_d = rr.x, rr.v
    raw, r_int = _rate_loop(r_int, (r_d, r_dot_d), fl, g, probes, bump)
    if switched:
        bump = st[A_DELTA_R_CMD] - raw
        raw += bump
    if mode == YAW_HEADING:
        # Heading integral, anti-windup on yaw-rate-reference and rudder saturation: raising
        # it (e_psi > 0, heading too far right) lowers r_ref, which needs a more positive
        # delta_r; hold it when either is already at its limit in that direction.
        up = e_psi > 0.0
        if not ((up and (r_raw <= -r_max or raw >= fmax))
                or (not up and (r_raw >= r_max or raw <= -fmax))):  # fmt: skip
            m = g[G_HEADING_INT_MAX]
            psi_int = max(-m, min(m, psi_int + e_psi * fl.dt))
    out[A_PSI_D], out[A_PSI_DOT_D], out[A_R_D], out[A_R_DOT_D] = psi_d, psi_dot_d, r_d, r_dot_d
    out[A_PSI_INT], out[A_R_INT] = psi_int, r_int
    out[A_DELTA_R_CMD], out[A_DR_BUMP] = max(-fmax, min(fmax, raw)), bump
