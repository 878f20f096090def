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
from dataclasses import dataclass

from autopilot.flight import Flight
from autopilot.gains import Gains
from autopilot.inversion import Affine
from autopilot.reference import ref_step, ssa
from autopilot.types import AutopilotState, Setpoint, YawMode


@dataclass(slots=True)  # per-step value, never mutated; not frozen: 5x cheaper to build
class YawOut:
    """Yaw-plane result of one step (fields as in ``AutopilotState``)."""

    psi_d: float
    psi_dot_d: float
    r_d: float
    r_dot_d: float
    psi_int: float
    r_int: float
    delta_r_cmd: float
    dr_bump: float


def _rate_loop(
    r_int: float, *, r_d: float, r_dot_d: float, fl: Flight, g: Gains, aff: Affine, bump: float,
) -> tuple[float, float]:  # fmt: skip
    """(raw rudder command, new integral) of the yaw-rate loop."""
    s = fl.sched
    kr = g.yaw_rate_roll_k  # roll-damping blend of the output y = r + kr phi_dot
    e = fl.r + kr * fl.phi_dot - r_d
    acc = r_dot_d - g.yaw_rate_k1 * s * e - g.yaw_rate_k2 * s * s * r_int
    f, g_s, g_r = aff.f, aff.g_s, aff.g_r
    # y_dot = r_dot + kr p_dot (phi_ddot ~ p_dot), both rows affine in delta_r.
    F = f[5] + g_s[5] * fl.delta_s + kr * (f[3] + g_s[3] * fl.delta_s)
    G = g_r[5] + kr * g_r[3]
    raw = (acc - F) / min(G, -g.g_min) + bump
    # Anti-windup: raising the integral raises delta_r (d delta / d int = -K2 / G > 0).
    hold = -g.g_min < G or (raw >= g.fin_max and e > 0.0) or (raw <= -g.fin_max and e < 0.0)
    new_int = r_int if hold else r_int + e * fl.dt
    lim = g.yaw_rate_int_max
    return raw, max(-lim, min(lim, new_int))


def yaw_plane(st: AutopilotState, *, sp: Setpoint, g: Gains, fl: Flight, aff: Affine) -> YawOut:
    """One step of the yaw plane in the setpoint's mode.

    Args:
        st: Controller state of the previous step.
        sp: Setpoint (yaw_mode, heading, yaw_rate, delta_r used).
        g: Gains and limits.
        fl: Flight condition.
        aff: The model's affine decomposition at the measured state.

    Returns:
        The rudder command and the yaw-plane states.
    """
    fmax = g.fin_max
    if sp.yaw_mode is YawMode.MANUAL:
        cmd = max(-fmax, min(fmax, sp.delta_r))
        return YawOut(fl.psi, fl.psi_dot, fl.r, 0.0, 0.0, 0.0, cmd, 0.0)
    switched = sp.yaw_mode is not st.yaw_mode
    if switched:  # bumpless: references restart from the measured state
        psi_d, psi_dot_d, r_d, r_dot_d = fl.psi, fl.psi_dot, fl.r, 0.0
        psi_int = r_int = bump = 0.0
    else:
        psi_d, psi_dot_d, r_d, r_dot_d = st.psi_d, st.psi_dot_d, st.r_d, st.r_dot_d
        psi_int, r_int, bump = st.psi_int, st.r_int, st.dr_bump * fl.decay
    authority = g.fin_max * abs(aff.g_r[5])
    r_max = g.yaw_rate_max
    r_raw = 0.0
    e_psi = 0.0
    if sp.yaw_mode is YawMode.HEADING:
        cth = math.cos(fl.theta)
        hr = ref_step(
            psi_d, psi_dot_d, sp.heading, omega=g.heading_ref_omega,
            v_max=g.heading_rate_frac * r_max / cth, a_max=g.heading_accel_frac * authority,
            dt=fl.dt, wrap=True,
        )  # fmt: skip
        psi_d, psi_dot_d = hr.x, hr.v
        s = fl.sched
        e_psi = ssa(fl.psi - psi_d)
        psi_dot_cmd = psi_dot_d - g.heading_k1 * s * e_psi - g.heading_k2 * s * s * psi_int
        r_raw = (psi_dot_cmd * cth - fl.q * math.sin(fl.phi)) / math.cos(fl.phi)
        r_d = max(-r_max, min(r_max, r_raw))
        r_dot_d = hr.a * cth
    else:
        psi_d, psi_dot_d = fl.psi, fl.psi_dot
        rr = ref_step(
            r_d, r_dot_d, max(-r_max, min(r_max, sp.yaw_rate)), omega=g.yaw_rate_ref_omega,
            v_max=g.yaw_rate_accel_frac * authority, a_max=g.yaw_rate_jerk, dt=fl.dt,
        )  # fmt: skip
        r_d, r_dot_d = rr.x, rr.v
    raw, r_int = _rate_loop(r_int, r_d=r_d, r_dot_d=r_dot_d, fl=fl, g=g, aff=aff, bump=bump)
    if switched:
        bump = st.delta_r_cmd - raw
        raw += bump
    if sp.yaw_mode is YawMode.HEADING:
        psi_int = _heading_int(psi_int, e_psi=e_psi, r_raw=r_raw, raw=raw, fl=fl, g=g)
    cmd = max(-fmax, min(fmax, raw))
    return YawOut(psi_d, psi_dot_d, r_d, r_dot_d, psi_int, r_int, cmd, bump)


def _heading_int(
    psi_int: float, *, e_psi: float, r_raw: float, raw: float, fl: Flight, g: Gains
) -> float:
    """Heading integral with anti-windup on yaw-rate-reference and rudder saturation.

    Raising the integral (e_psi > 0, heading too far right) lowers r_ref, which needs a more
    positive delta_r; hold it when either is already at its limit in that direction.
    """
    up = e_psi > 0.0
    r_max, fmax = g.yaw_rate_max, g.fin_max
    if (up and (r_raw <= -r_max or raw >= fmax)) or (not up and (r_raw >= r_max or raw <= -fmax)):
        return psi_int
    m = g.heading_int_max
    return max(-m, min(m, psi_int + e_psi * fl.dt))
