"""Pitch plane: depth loop (Eqs. 39-43) feeding the pitch loop (Eqs. 44-50), inverted (Eq. 38).

The stern-plane command comes from the injected model's f and g.

Pitch loop, with the paper's K1, K2 and an integral gain K3 (error e = theta - theta_d)::

    theta_ddot_des = theta_ddot_d - K1 (theta_dot - q_d) - K2 e - K3 int(e)
    delta_s = (theta_ddot_des - F) / G

where theta_ddot = F + G delta_s is exact: theta_dot = q cos(phi) - r sin(phi) (Eq. 46
without the phi = 0 simplification), differentiated, with q_dot and r_dot from the model's
f and g_s (coupled mass matrix included). The error dynamics are s^3 + K1 s^2 + K2 s + K3.

Depth loop (e = z - z_d): z_dot_cmd = z_dot_d - K1 e - K2 int(e) (Eq. 41), theta_ref =
asin(-z_dot_cmd / V) (Eq. 43) clamped to the pitch limit, then smoothed by a second-order
command filter that gives theta_d, q_d and theta_ddot_d to the pitch loop.

Guard: the stern plane's authority G is proportional to u^2 and vanishes at rest. G is
floored at -g_min (the sign convention: +delta_s gives a nose-down moment, so G < 0); below
that the loop has no authority, the command saturates and the integrators hold.
"""

from __future__ import annotations

import math
from typing import TypeAlias

import numpy as np
import numpy.typing as npt

from autopilot.flight import Flight, invert
from autopilot.jit import jitable
from autopilot.layout import (
    A_DELTA_S_CMD,
    A_DS_BUMP,
    A_PITCH_MODE,
    A_Q_D,
    A_THETA_D,
    A_THETA_INT,
    A_Z_D,
    A_Z_DOT_D,
    A_Z_INT,
    G_DEPTH_DIVE_PITCH,
    G_DEPTH_FILTER_OMEGA,
    G_DEPTH_INT_MAX,
    G_DEPTH_K1,
    G_DEPTH_K2,
    G_DEPTH_MAX,
    G_DEPTH_REF_ACCEL,
    G_DEPTH_REF_OMEGA,
    G_FIN_MAX,
    G_PITCH_ACCEL_FRAC,
    G_PITCH_INT_MAX,
    G_PITCH_K1,
    G_PITCH_K2,
    G_PITCH_K3,
    G_PITCH_MAX,
    G_PITCH_RATE_MAX,
    G_PITCH_REF_OMEGA,
    P_DR,
    P_DS,
    P_F,
    PITCH_DEPTH,
    PITCH_MANUAL,
    SP_DELTA_S,
    SP_DEPTH,
    SP_PITCH,
    SP_PITCH_MODE,
)  # fmt: skip
from autopilot.reference import ref_advance
from autopilot.state import I_Q, I_R

Vec: TypeAlias = npt.NDArray[np.float64]


# Few, larger functions on purpose: numba's cold compile costs ~0.2 s per jitable function
# whatever its size (benchmarks/cold_compile.py), paid on the first run after an install.


@jitable
def pitch_plane(st: Vec, sp: Vec, g: Vec, fl: Flight, probes: Vec, out: Vec) -> None:
    """One step of the pitch plane in the setpoint's mode.

    Args:
        st: Packed controller state of the previous step (``autopilot.layout``).
        sp: Packed setpoint (pitch mode, depth, pitch, delta_s used).
        g: Packed gains.
        fl: Flight condition.
        probes: The model's probe rows at the measured state (4 x 12).
        out: Packed next state: the pitch-plane entries and the stern-plane command are
            written (A_Z_D, A_Z_DOT_D, A_THETA_D, A_Q_D, A_Z_INT, A_THETA_INT,
            A_DELTA_S_CMD, A_DS_BUMP).
    """
    fmax = g[G_FIN_MAX]
    mode = sp[SP_PITCH_MODE]
    if mode == PITCH_MANUAL:
        out[A_Z_D], out[A_Z_DOT_D] = fl.z, fl.z_dot
        out[A_THETA_D], out[A_Q_D] = fl.theta, fl.theta_dot
        out[A_Z_INT] = out[A_THETA_INT] = out[A_DS_BUMP] = 0.0
        out[A_DELTA_S_CMD] = max(-fmax, min(fmax, sp[SP_DELTA_S]))
        return
    switched = mode != st[A_PITCH_MODE]
    if switched:  # bumpless: references restart from the measured state
        z_d, z_dot_d, theta_d, q_d = fl.z, fl.z_dot, fl.theta, fl.theta_dot
        z_int = theta_int = bump = 0.0
    else:
        z_d, z_dot_d, theta_d, q_d = st[A_Z_D], st[A_Z_DOT_D], st[A_THETA_D], st[A_Q_D]
        z_int, theta_int, bump = st[A_Z_INT], st[A_THETA_INT], st[A_DS_BUMP] * fl.decay
    # (F, G) of theta_ddot = F + G delta_s; the rudder's and thrust's shares are in F.
    cphi, sphi = math.cos(fl.phi), math.sin(fl.phi)
    q_dot0 = probes[P_F, I_Q] + probes[P_DR, I_Q] * fl.delta_r
    r_dot0 = probes[P_F, I_R] + probes[P_DR, I_R] * fl.delta_r
    F = q_dot0 * cphi - r_dot0 * sphi - (fl.q * sphi + fl.r * cphi) * fl.phi_dot
    G = probes[P_DS, I_Q] * cphi - probes[P_DS, I_R] * sphi
    # Reference accelerations within a fraction of what the stern plane can give from here
    # (the range F +- |G| fin_max is off-centre when the plane trims the buoyancy).
    span = abs(G) * fmax
    a_max = g[G_PITCH_ACCEL_FRAC] * max(0.05 * span, F + span)
    a_min = g[G_PITCH_ACCEL_FRAC] * max(0.05 * span, span - F)
    sin_ref = e_z = 0.0
    pitch_max = g[G_PITCH_MAX]
    if mode == PITCH_DEPTH:
        V = fl.V
        target_z = max(0.0, min(g[G_DEPTH_MAX], sp[SP_DEPTH]))
        acc_z = g[G_DEPTH_REF_ACCEL] * V * V
        rate_z = V * math.sin(g[G_DEPTH_DIVE_PITCH])
        zr = ref_advance(z_d, z_dot_d, target_z, g[G_DEPTH_REF_OMEGA], rate_z, acc_z, acc_z,
                         fl.dt, False)  # fmt: skip
        z_d, z_dot_d = zr.x, zr.v
        s = fl.sched
        e_z = fl.z - z_d
        z_dot_cmd = z_dot_d - g[G_DEPTH_K1] * s * e_z - g[G_DEPTH_K2] * s * s * z_int
        sin_ref = -z_dot_cmd / V
        lim = math.sin(pitch_max)
        # Eq. 43 with the angle of attack: z_dot = -V sin(theta - alpha) exactly (phi = 0).
        theta_ref = fl.alpha + math.asin(max(-lim, min(lim, sin_ref)))
        target, omega = max(-pitch_max, min(pitch_max, theta_ref)), g[G_DEPTH_FILTER_OMEGA]
    else:
        target, omega = max(-pitch_max, min(pitch_max, sp[SP_PITCH])), g[G_PITCH_REF_OMEGA]
    th = ref_advance(theta_d, q_d, target, omega, g[G_PITCH_RATE_MAX], a_max, a_min, fl.dt,
                     False)  # fmt: skip
    # The pitch loop (Eqs. 44-50): error dynamics s^3 + K1 s^2 + K2 s + K3, poles scheduled.
    s = fl.sched
    k1, k2, k3 = g[G_PITCH_K1] * s, g[G_PITCH_K2] * s * s, g[G_PITCH_K3] * s * s * s
    e = fl.theta - th.x
    acc = th.a - k1 * (fl.theta_dot - th.v) - k2 * e - k3 * theta_int
    raw, theta_int = invert(acc, (F, G, bump), e, (theta_int, g[G_PITCH_INT_MAX]), fl, g)
    if switched:  # hand over from the last command; the offset decays over bump_tau
        bump = st[A_DELTA_S_CMD] - raw
        raw += bump
    if mode == PITCH_DEPTH:
        # Depth integral, anti-windup on pitch-reference and stern-plane saturation: raising
        # it (e_z > 0, too deep) raises theta_ref, which needs a more negative delta_s; hold
        # it when either is already at its limit in that direction.
        lim = math.sin(pitch_max)
        up = e_z > 0.0
        if not ((up and (sin_ref >= lim or raw <= -fmax))
                or (not up and (sin_ref <= -lim or raw >= fmax))):  # fmt: skip
            m = g[G_DEPTH_INT_MAX]
            z_int = max(-m, min(m, z_int + e_z * fl.dt))
    out[A_Z_D], out[A_Z_DOT_D], out[A_THETA_D], out[A_Q_D] = z_d, z_dot_d, th.x, th.v
    out[A_Z_INT], out[A_THETA_INT] = z_int, theta_int
    out[A_DELTA_S_CMD], out[A_DS_BUMP] = max(-fmax, min(fmax, raw)), bump
