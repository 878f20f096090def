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
from dataclasses import dataclass

from autopilot.flight import Flight
from autopilot.gains import Gains
from autopilot.inversion import Affine
from autopilot.reference import ref_step
from autopilot.types import AutopilotState, PitchMode, Setpoint


@dataclass(slots=True)  # per-step value, never mutated; not frozen: 5x cheaper to build
class PitchOut:
    """Pitch-plane result of one step (fields as in ``AutopilotState``)."""

    z_d: float
    z_dot_d: float
    theta_d: float
    q_d: float
    z_int: float
    theta_int: float
    delta_s_cmd: float
    ds_bump: float


@dataclass(slots=True)  # per-step value, never mutated; not frozen: 5x cheaper to build
class _Inner:
    raw: float  # unsaturated stern-plane command (rad)
    theta_int: float


def _authority(fl: Flight, aff: Affine) -> tuple[float, float]:
    """(F, G) of theta_ddot = F + G delta_s; the rudder's and thrust's shares are in F."""
    cphi, sphi = math.cos(fl.phi), math.sin(fl.phi)
    f, gs, gr = aff.f, aff.g_s, aff.g_r
    rate_term = (fl.q * sphi + fl.r * cphi) * fl.phi_dot
    q_dot0 = f[4] + gr[4] * fl.delta_r
    r_dot0 = f[5] + gr[5] * fl.delta_r
    F = q_dot0 * cphi - r_dot0 * sphi - rate_term
    return F, gs[4] * cphi - gs[5] * sphi


def _inner(
    st_int: float, *, theta_d: float, q_d: float, qdot_d: float, fl: Flight, g: Gains,
    FG: tuple[float, float], bump: float,
) -> _Inner:  # fmt: skip
    s = fl.sched
    k1, k2, k3 = g.pitch_k1 * s, g.pitch_k2 * s * s, g.pitch_k3 * s * s * s
    e = fl.theta - theta_d
    acc = qdot_d - k1 * (fl.theta_dot - q_d) - k2 * e - k3 * st_int
    F, G = FG
    raw = (acc - F) / min(G, -g.g_min) + bump
    # Anti-windup: raising the integral raises delta_s (d delta / d int = -K3 / G > 0).
    hold = -g.g_min < G or (raw >= g.fin_max and e > 0.0) or (raw <= -g.fin_max and e < 0.0)
    new_int = st_int if hold else st_int + e * fl.dt
    lim = g.pitch_int_max
    return _Inner(raw=raw, theta_int=max(-lim, min(lim, new_int)))


def pitch_plane(st: AutopilotState, *, sp: Setpoint, g: Gains, fl: Flight, aff: Affine) -> PitchOut:
    """One step of the pitch plane in the setpoint's mode.

    Args:
        st: Controller state of the previous step.
        sp: Setpoint (pitch_mode, depth, pitch, delta_s used).
        g: Gains and limits.
        fl: Flight condition.
        aff: The model's affine decomposition at the measured state.

    Returns:
        The stern-plane command and the pitch-plane states.
    """
    fmax = g.fin_max
    if sp.pitch_mode is PitchMode.MANUAL:
        cmd = max(-fmax, min(fmax, sp.delta_s))
        return PitchOut(fl.z, fl.z_dot, fl.theta, fl.theta_dot, 0.0, 0.0, cmd, 0.0)
    switched = sp.pitch_mode is not st.pitch_mode
    if switched:  # bumpless: references restart from the measured state
        z_d, z_dot_d, theta_d, q_d = fl.z, fl.z_dot, fl.theta, fl.theta_dot
        z_int = theta_int = bump = 0.0
    else:
        z_d, z_dot_d, theta_d, q_d = st.z_d, st.z_dot_d, st.theta_d, st.q_d
        z_int, theta_int, bump = st.z_int, st.theta_int, st.ds_bump * fl.decay
    FG = _authority(fl, aff)
    # Reference accelerations within a fraction of what the stern plane can give from here
    # (the range F +- |G| fin_max is off-centre when the plane trims the buoyancy).
    span = abs(FG[1]) * fmax
    floor = 0.05 * span
    a_max = g.pitch_accel_frac * max(floor, FG[0] + span)
    a_min = g.pitch_accel_frac * max(floor, span - FG[0])
    sin_ref = 0.0
    e_z = 0.0
    if sp.pitch_mode is PitchMode.DEPTH:
        V = fl.V
        zr = ref_step(
            z_d, z_dot_d, max(0.0, min(g.depth_max, sp.depth)), omega=g.depth_ref_omega,
            v_max=V * math.sin(g.depth_dive_pitch), a_max=g.depth_ref_accel * V * V, dt=fl.dt,
        )  # fmt: skip
        z_d, z_dot_d = zr.x, zr.v
        s = fl.sched
        e_z = fl.z - z_d
        z_dot_cmd = z_dot_d - g.depth_k1 * s * e_z - g.depth_k2 * s * s * z_int
        sin_ref = -z_dot_cmd / V
        lim = math.sin(g.pitch_max)
        # Eq. 43 with the angle of attack: z_dot = -V sin(theta - alpha) exactly (phi = 0).
        theta_ref = fl.alpha + math.asin(max(-lim, min(lim, sin_ref)))
        theta_ref = max(-g.pitch_max, min(g.pitch_max, theta_ref))
        th = ref_step(
            theta_d, q_d, theta_ref, omega=g.depth_filter_omega, v_max=g.pitch_rate_max,
            a_max=a_max, a_min=a_min, dt=fl.dt,
        )  # fmt: skip
    else:
        target = max(-g.pitch_max, min(g.pitch_max, sp.pitch))
        th = ref_step(
            theta_d, q_d, target, omega=g.pitch_ref_omega, v_max=g.pitch_rate_max,
            a_max=a_max, a_min=a_min, dt=fl.dt,
        )  # fmt: skip
    inner = _inner(theta_int, theta_d=th.x, q_d=th.v, qdot_d=th.a, fl=fl, g=g, FG=FG, bump=bump)
    raw = inner.raw
    if switched:
        bump = st.delta_s_cmd - raw
        raw += bump
    if sp.pitch_mode is PitchMode.DEPTH:
        z_int = _depth_int(z_int, e_z=e_z, sin_ref=sin_ref, raw=raw, fl=fl, g=g)
    cmd = max(-fmax, min(fmax, raw))
    return PitchOut(z_d, z_dot_d, th.x, th.v, z_int, inner.theta_int, cmd, bump)


def _depth_int(
    z_int: float, *, e_z: float, sin_ref: float, raw: float, fl: Flight, g: Gains
) -> float:
    """Depth integral with anti-windup on pitch-reference and stern-plane saturation.

    Raising the integral (e_z > 0, too deep) raises theta_ref, which needs a more negative
    delta_s; hold it when either is already at its limit in that direction.
    """
    lim = math.sin(g.pitch_max)
    up = e_z > 0.0
    if (up and (sin_ref >= lim or raw <= -g.fin_max)) or (
        not up and (sin_ref <= -lim or raw >= g.fin_max)
    ):
        return z_int
    m = g.depth_int_max
    return max(-m, min(m, z_int + e_z * fl.dt))
