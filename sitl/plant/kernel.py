"""The one implementation of the REMUS equations of motion (compiled with numba).

Scalar formulation of Prestero's combined equations (paper Eqs. 1-31; the full form with
the cross terms is Prestero 2001, ch. 3, and ``docs/plant-and-autopilot.md``). Small fixed-size
vectors are where numpy's per-call overhead dominates, so the equations are written out in
scalars and compiled; ``derivatives_kernel.py_func`` is the same source run by the Python
interpreter, and a test checks the two agree.

Coefficients arrive packed in a float64 vector ``c`` (layout below, built once at load by
``sitl.plant.model``). The state layout (``autopilot.state``, shared with the autopilot) is:

    ====  ========  ===================================  =========
    idx   name      meaning                              unit
    ====  ========  ===================================  =========
    0-2   u v w     body velocity over ground (FRD, CB)  m/s
    3-5   p q r     body angular rate (FRD)              rad/s
    6-8   x y z     position in NED, z = depth           m
    9-11  phi ...   Euler angles zyx (phi, theta, psi)   rad
    12    delta_s   stern plane, +ve = nose-down moment  rad
    13    delta_r   rudder, +ve = negative yaw moment    rad
    14    n         propeller speed                      rpm
    ====  ========  ===================================  =========

The first 12 entries are Prestero's ``x`` of ``xdot = remus(x, ui)``; 12-14 are actuator
states, integrated by the same RK4 so that lags and limits are part of the physics.

Ocean current (Fossen 2011, sec. 10.3, the relative-velocity formulation): the water moves
with ``vc`` (NED, m/s, irrotational, constant over a step). Every hydrodynamic term (damping,
lift, fin forces, added mass and its Coriolis terms) sees the velocity through the water,
nu_r = nu - [R^T vc; 0]. For a current constant in NED the rigid-body terms keep their form in
nu_r as well, M_RB nu_dot + C_RB(nu) nu = M_RB nu_r_dot + C_RB(nu_r) nu_r, because
d/dt (R^T vc) = -omega x R^T vc in the body frame. So the kernel evaluates the combined
equations at nu_r, adds d/dt (R^T vc) to get the body acceleration over ground, and the
kinematics integrate the velocity over ground. With ``vc`` = 0 no term changes (the
derivatives are bit-identical to the model without current).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from autopilot.jit import jitable, kernel
from autopilot.state import (
    I_DR,
    I_DS,
    I_N,
    I_P,
    I_PHI,
    I_PSI,
    I_Q,
    I_R,
    I_THETA,
    I_U,
    I_V,
    I_W,
    I_X,
    I_Y,
    I_Z,
    N_RIGID,
    N_STATE,
)  # fmt: skip

# Packed coefficient vector layout (indices into ``c``).
C_M, C_W, C_B, C_XG, C_YG, C_ZG, C_XB, C_YB, C_ZB, C_IXX, C_IYY, C_IZZ = range(12)
(C_XUU, C_XWQ, C_XQQ, C_XVR, C_XRR) = range(12, 17)
(C_YVV, C_YRR, C_YUV, C_YUR, C_YWP, C_YPQ, C_YUUDR) = range(17, 24)
(C_ZWW, C_ZQQ, C_ZUW, C_ZUQ, C_ZVP, C_ZRP, C_ZUUDS) = range(24, 31)
(C_KPP,) = range(31, 32)
(C_MWW, C_MQQ, C_MUW, C_MUQ, C_MVP, C_MRP, C_MUUDS) = range(32, 39)
(C_NVV, C_NRR, C_NUV, C_NPQ, C_NWP, C_NUR, C_NUUDR) = range(39, 46)
(C_KT, C_KQ, C_RADIUS) = range(46, 49)  # thrust, torque per rpm^2; hull radius for the surface
(C_FIN_MAX, C_FIN_RATE, C_FIN_TAU, C_RPM_MAX, C_ENGINE_TAU) = range(49, 54)
C_MINV = 54  # 36 entries of the inverse combined mass matrix, row-major
N_COEFFS = C_MINV + 36

__all__ = [
    "I_DR",
    "I_DS",
    "I_N",
    "N_COEFFS",
    "N_RIGID",
    "N_STATE",
    "ROW_DN",
    "ROW_DR",
    "ROW_DS",
    "ROW_F",
]


@kernel
def _clip(a: float, lo: float, hi: float) -> float:
    return lo if a < lo else (hi if a > hi else a)


@kernel
def submerged_fraction(z: float, radius: float) -> float:
    """Fraction of the hull cross-section below the water surface.

    The simulator's one addition to Prestero's model (which has no surface): buoyancy is
    scaled by the submerged area of a circle of the hull radius whose centre (the CB) is
    at depth z. Below one radius of depth the fraction is exactly 1.

    Args:
        z: Depth of the CB, NED, positive down (m).
        radius: Hull radius (m).

    Returns:
        Fraction in [0, 1].
    """
    s = z / radius
    if s >= 1.0:  # fully submerged, the usual case: skip acos and sqrt (same value, 1.0)
        return 1.0
    s = max(s, -1.0)
    return (math.acos(-s) + s * math.sqrt(1.0 - s * s)) / math.pi


class Hull(NamedTuple):
    """The input-free part of one derivatives evaluation, reused for several inputs.

    Prestero's force sums end with the input terms (thrust, roll torque, fin forces), so
    ``apply_inputs`` adding them to these partial sums is the same arithmetic, bit for bit,
    as one evaluation; the autopilot's probes at several inputs share the rest.

    Attributes:
        X, Y, Z, K, M, N: Forces (N) and moments (N*m) about the CB, body FRD, without the
            input terms.
        uu: Squared surge speed through the water (m^2/s^2), the fin forces' factor.
        uc, vcb, wc: The current in the body frame, R^T vc (m/s); zeros in still water.
        sphi, cphi, sth, cth, spsi, cpsi: Sines and cosines of the Euler angles.
        has_current: Whether vc is non-zero.
    """

    X: float
    Y: float
    Z: float
    K: float
    M: float
    N: float
    uu: float
    uc: float
    vcb: float
    wc: float
    sphi: float
    cphi: float
    sth: float
    cth: float
    spsi: float
    cpsi: float
    has_current: bool


@kernel
def derivatives_kernel(x, delta_s, delta_r, n_rpm, c, vc, out):  # type: ignore[no-untyped-def]
    """Rigid-body derivatives: Prestero's ``xdot = remus(x, ui)``, in a current.

    Args:
        x: State, at least the 12 rigid-body entries (layout in the module docstring).
        delta_s: Applied stern-plane angle (rad), already saturated.
        delta_r: Applied rudder angle (rad), already saturated.
        n_rpm: Propeller speed (rpm).
        c: Packed coefficients (``N_COEFFS`` float64).
        vc: Water velocity (3 float64, NED, m/s); zeros for still water.
        out: Output, at least 12 float64; entries 0-11 are overwritten.
    """
    apply_inputs(x, hull_terms(x, c, vc), (delta_s, delta_r, n_rpm), c, out)


@kernel
def hull_terms(x, c, vc):  # type: ignore[no-untyped-def]
    """The input-free part of the derivatives at state x (``Hull``); see derivatives_kernel."""
    u_g, v_g, w_g, p, q, r = x[I_U], x[I_V], x[I_W], x[I_P], x[I_Q], x[I_R]
    z, phi, theta, psi = x[I_Z], x[I_PHI], x[I_THETA], x[I_PSI]
    m, W = c[C_M], c[C_W]
    B = c[C_B] * submerged_fraction(z, c[C_RADIUS])
    xg, yg, zg, xb, yb, zb = c[C_XG], c[C_YG], c[C_ZG], c[C_XB], c[C_YB], c[C_ZB]
    Ixx, Iyy, Izz = c[C_IXX], c[C_IYY], c[C_IZZ]
    sphi, cphi = math.sin(phi), math.cos(phi)
    sth, cth = math.sin(theta), math.cos(theta)
    spsi, cpsi = math.sin(psi), math.cos(psi)
    # The current in the body frame, R^T vc (R = J1 of Eq. 29); exactly zero in still water.
    has_current = vc[0] != 0.0 or vc[1] != 0.0 or vc[2] != 0.0
    uc = vcb = wc = 0.0
    if has_current:
        uc = cpsi * cth * vc[0] + spsi * cth * vc[1] - sth * vc[2]
        vcb = ((cpsi * sth * sphi - spsi * cphi) * vc[0]
               + (spsi * sth * sphi + cpsi * cphi) * vc[1] + cth * sphi * vc[2])  # fmt: skip
        wc = ((cpsi * sth * cphi + spsi * sphi) * vc[0]
              + (spsi * sth * cphi - cpsi * sphi) * vc[1] + cth * cphi * vc[2])  # fmt: skip
    u, v, w = u_g - uc, v_g - vcb, w_g - wc  # through the water

    # Forces and moments about the CB, body FRD (Eqs. 1-3, 6-16 in Prestero's combined form);
    # the input terms that end each sum are added by apply_inputs.
    X = (
        -(W - B) * sth + c[C_XUU] * u * abs(u) + (c[C_XWQ] - m) * w * q
        + (c[C_XQQ] + m * xg) * q * q + (c[C_XVR] + m) * v * r + (c[C_XRR] + m * xg) * r * r
        - m * yg * p * q - m * zg * p * r
    )  # fmt: skip
    Y = (
        (W - B) * cth * sphi + c[C_YVV] * v * abs(v) + c[C_YRR] * r * abs(r) + c[C_YUV] * u * v
        + (c[C_YWP] + m) * w * p + (c[C_YUR] - m) * u * r - m * zg * q * r
        + (c[C_YPQ] - m * xg) * p * q
    )  # fmt: skip
    Z = (
        (W - B) * cth * cphi + c[C_ZWW] * w * abs(w) + c[C_ZQQ] * q * abs(q) + c[C_ZUW] * u * w
        + (c[C_ZUQ] + m) * u * q + (c[C_ZVP] - m) * v * p + m * zg * (p * p + q * q)
        + (c[C_ZRP] - m * xg) * r * p
    )  # fmt: skip
    K = (
        -(yg * W - yb * B) * cth * cphi - (zg * W - zb * B) * cth * sphi + c[C_KPP] * p * abs(p)
        - (Izz - Iyy) * q * r - m * zg * w * p + m * zg * u * r
    )  # fmt: skip
    M = (
        -(zg * W - zb * B) * sth - (xg * W - xb * B) * cth * cphi + c[C_MWW] * w * abs(w)
        + c[C_MQQ] * q * abs(q) + (c[C_MRP] - (Ixx - Izz)) * r * p + m * zg * v * r
        - m * zg * w * q + (c[C_MUQ] - m * xg) * u * q + c[C_MUW] * u * w
        + (c[C_MVP] + m * xg) * v * p
    )  # fmt: skip
    N = (
        -(xg * W - xb * B) * cth * sphi - (yg * W - yb * B) * sth + c[C_NVV] * v * abs(v)
        + c[C_NRR] * r * abs(r) + c[C_NUV] * u * v + (c[C_NPQ] - (Iyy - Ixx)) * p * q
        + (c[C_NWP] - m * xg) * w * p + (c[C_NUR] + m * xg) * u * r
    )  # fmt: skip
    return Hull(X, Y, Z, K, M, N, u * u, uc, vcb, wc, sphi, cphi, sth, cth, spsi, cpsi,
                has_current)  # fmt: skip


@jitable
def propeller_thrust(c: np.ndarray, n_rpm: float) -> float:
    """Propeller thrust (N, body x, + ahead) at a propeller speed (rpm): c[C_KT] n |n|."""
    return float(c[C_KT] * n_rpm * abs(n_rpm))


@kernel
def apply_inputs(x, h, inputs, c, out):  # type: ignore[no-untyped-def]
    """Complete one derivatives evaluation: the input terms, M^-1 tau and the kinematics.

    Args:
        x: The state ``h`` was computed at.
        h: ``hull_terms(x, c, vc)``.
        inputs: (delta_s rad, delta_r rad, n rpm), fins already saturated.
        c: Packed coefficients.
        out: Output, at least 12 float64; entries 0-11 are overwritten.
    """
    delta_s, delta_r, n_rpm = inputs
    p, q, r = x[I_P], x[I_Q], x[I_R]
    uu, uc, vcb, wc = h.uu, h.uc, h.vcb, h.wc
    X = h.X + propeller_thrust(c, n_rpm)  # Eq. 12 replaced by an rpm law (see data file)
    Y = h.Y + c[C_YUUDR] * uu * delta_r
    Z = h.Z + c[C_ZUUDS] * uu * delta_s
    K = h.K + c[C_KQ] * n_rpm * abs(n_rpm)
    M = h.M + c[C_MUUDS] * uu * delta_s
    N = h.N + c[C_NUUDR] * uu * delta_r

    # Rigid body with added mass (Eqs. 17-22): nu_dot = M^-1 tau, M the combined 6x6 matrix.
    for i in range(6):
        b = C_MINV + 6 * i
        out[i] = c[b] * X + c[b + 1] * Y + c[b + 2] * Z + c[b + 3] * K + c[b + 4] * M + c[b + 5] * N
    if h.has_current:  # nu_dot = nu_r_dot + d/dt (R^T vc), with d/dt (R^T vc) = -omega x R^T vc
        out[I_U] -= q * wc - r * vcb
        out[I_V] -= r * uc - p * wc
        out[I_W] -= p * vcb - q * uc

    # Kinematics (Eqs. 29-31): NED velocity = J1 nu1 (over ground), Euler rates = J2 nu2.
    u, v, w = x[I_U], x[I_V], x[I_W]
    sphi, cphi, sth, cth, spsi, cpsi = h.sphi, h.cphi, h.sth, h.cth, h.spsi, h.cpsi
    out[I_X] = (
        cpsi * cth * u
        + (cpsi * sth * sphi - spsi * cphi) * v
        + (spsi * sphi + cpsi * cphi * sth) * w
    )
    out[I_Y] = (
        spsi * cth * u
        + (cpsi * cphi + sphi * sth * spsi) * v
        + (sth * spsi * cphi - cpsi * sphi) * w
    )
    out[I_Z] = -sth * u + cth * sphi * v + cth * cphi * w
    tth = sth / cth
    out[I_PHI] = p + sphi * tth * q + cphi * tth * r
    out[I_THETA] = cphi * q - sphi * r
    out[I_PSI] = (sphi * q + cphi * r) / cth


@kernel
def full_derivatives(s, cmd_s, cmd_r, cmd_n, c, vc, out):  # type: ignore[no-untyped-def]
    """Derivatives of the 15-entry state: rigid body plus fin and engine actuators.

    Fins are first-order, slew-limited servos with mechanical stops; the engine is a
    first-order lag toward the limited rpm command (the paper's Fig. 4).

    Args:
        s: Full state (15 float64).
        cmd_s: Stern-plane command (rad).
        cmd_r: Rudder command (rad).
        cmd_n: Propeller command (rpm).
        c: Packed coefficients.
        vc: Water velocity (3 float64, NED, m/s).
        out: Output (15 float64).
    """
    fmax, rate, tau = c[C_FIN_MAX], c[C_FIN_RATE], c[C_FIN_TAU]
    ds = _clip(s[I_DS], -fmax, fmax)
    dr = _clip(s[I_DR], -fmax, fmax)
    derivatives_kernel(s, ds, dr, s[I_N], c, vc, out)
    # The servo drives toward the command and stops at the mechanical limit (rk4_kernel
    # projects the fin states onto +-fmax after each step), so a command beyond the
    # limit leaves the fin exactly at the stop.
    out[I_DS] = _clip((cmd_s - s[I_DS]) / tau, -rate, rate)
    out[I_DR] = _clip((cmd_r - s[I_DR]) / tau, -rate, rate)
    nmax = c[C_RPM_MAX]
    out[I_N] = (_clip(cmd_n, -nmax, nmax) - s[I_N]) / c[C_ENGINE_TAU]


@kernel
def rk4_kernel(s, cmd_s, cmd_r, cmd_n, c, vc, dt, out):  # type: ignore[no-untyped-def]
    """One classical fixed-step RK4 step of the full state (commands and current held).

    Args:
        s: Full state at t (15 float64, not modified).
        cmd_s: Stern-plane command (rad).
        cmd_r: Rudder command (rad).
        cmd_n: Propeller command (rpm).
        c: Packed coefficients.
        vc: Water velocity over the step (3 float64, NED, m/s).
        dt: Step (s).
        out: State at t + dt (15 float64).

    Returns:
        The sum of ``out``: finite if and only if (barring overflow) every entry is, so the
        caller checks finiteness without another pass over the array.
    """
    return rk4_work(s, (cmd_s, cmd_r, cmd_n), c, vc, dt, out, np.empty((5, s.shape[0])))


@kernel
def rk4_work(s, cmd, c, vc, dt, out, work):  # type: ignore[no-untyped-def]
    """``rk4_kernel`` with the caller's scratch: no allocation (a batch reuses one).

    Args:
        s: Full state at t (15 float64, not modified).
        cmd: (stern plane rad, rudder rad, propeller rpm) commands, a tuple of floats.
        c: Packed coefficients.
        vc: Water velocity over the step (3 float64, NED, m/s).
        dt: Step (s).
        out: State at t + dt (15 float64).
        work: Scratch, 5 x 15 float64.

    Returns:
        The sum of ``out`` (see ``rk4_kernel``).
    """
    n = s.shape[0]
    cmd_s, cmd_r, cmd_n = cmd
    k1, k2, k3, k4, tmp = work[0], work[1], work[2], work[3], work[4]
    full_derivatives(s, cmd_s, cmd_r, cmd_n, c, vc, k1)
    for i in range(n):
        tmp[i] = s[i] + 0.5 * dt * k1[i]
    full_derivatives(tmp, cmd_s, cmd_r, cmd_n, c, vc, k2)
    for i in range(n):
        tmp[i] = s[i] + 0.5 * dt * k2[i]
    full_derivatives(tmp, cmd_s, cmd_r, cmd_n, c, vc, k3)
    for i in range(n):
        tmp[i] = s[i] + dt * k3[i]
    full_derivatives(tmp, cmd_s, cmd_r, cmd_n, c, vc, k4)
    for i in range(n):
        out[i] = s[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
    fmax = c[C_FIN_MAX]
    out[I_DS] = _clip(out[I_DS], -fmax, fmax)
    out[I_DR] = _clip(out[I_DR], -fmax, fmax)
    total = 0.0
    for i in range(n):
        total += out[i]
    return total


#: Rows of ``affine_kernel``'s output (the autopilot's probe rows, ``autopilot.layout`` P_*).
ROW_F, ROW_DS, ROW_DR, ROW_DN = range(4)

#: Still water, for the callers that model none (the autopilot's inversion probes).
_NO_CURRENT = np.zeros(3)


@kernel
def affine_kernel(x, n_probe, with_thrust, c, out):  # type: ignore[no-untyped-def]
    """Drift and input columns of the rigid-body derivatives in one compiled call.

    The same ``derivatives_kernel`` evaluated at probe inputs (the physics exists once):
    ``out[ROW_F]`` = x_dot at fins 0 and the propeller at x[I_N] (rpm), ``out[ROW_DS]`` /
    ``out[ROW_DR]`` = x_dot at a stern plane / rudder of 1 rad minus ``out[ROW_F]``, and, when
    ``with_thrust``, ``out[ROW_DN]`` = x_dot at the propeller at ``n_probe`` minus
    ``out[ROW_F]`` (else untouched).

    Args:
        x: State, at least the 12 rigid-body entries and x[I_N] the propeller speed (rpm).
        n_probe: Probe propeller speed (rpm) for ``out[ROW_DN]``.
        with_thrust: Evaluate ``out[ROW_DN]``.
        c: Packed coefficients.
        out: Output (4 x 12 float64).
    """
    n0 = x[I_N]
    h = hull_terms(x, c, _NO_CURRENT)  # the probes differ in the inputs only: share the rest
    apply_inputs(x, h, (0.0, 0.0, n0), c, out[ROW_F])
    apply_inputs(x, h, (1.0, 0.0, n0), c, out[ROW_DS])
    apply_inputs(x, h, (0.0, 1.0, n0), c, out[ROW_DR])
    if with_thrust:
        apply_inputs(x, h, (0.0, 0.0, n_probe), c, out[ROW_DN])
    for i in range(N_RIGID):
        out[ROW_DS, i] -= out[ROW_F, i]
        out[ROW_DR, i] -= out[ROW_F, i]
        if with_thrust:
            out[ROW_DN, i] -= out[ROW_F, i]
