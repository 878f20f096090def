"""The flight condition one control step works from: speed, attitude, rates, schedule."""

from __future__ import annotations

import math
from typing import NamedTuple, TypeAlias

import numpy as np
import numpy.typing as npt

from autopilot.jit import jitable
from autopilot.layout import (
    G_BUMP_TAU,
    G_FIN_MAX,
    G_G_MIN,
    G_SCHED_MIN,
    G_SPEED_MIN,
    G_SPEED_REF,
    P_F,
)
from autopilot.state import (
    I_DR,
    I_DS,
    I_N,
    I_PHI,
    I_PSI,
    I_Q,
    I_R,
    I_THETA,
    I_U,
    I_V,
    I_W,
    I_Z,
)  # fmt: skip

Vec: TypeAlias = npt.NDArray[np.float64]


class Flight(NamedTuple):
    """Measured quantities and derived terms shared by the loops (SI, rad).

    Attributes:
        V: Total speed |(u, v, w)| (m/s), floored at ``gains.speed_min``.
        sched: Gain-schedule factor clip(V / speed_ref, sched_min, 1); loop poles scale by it.
        alpha: Angle of attack atan2(w, u) (rad).
        u, q, r: Surge (m/s) and body pitch/yaw rates (rad/s, FRD).
        z, z_dot: Depth (m) and its NED rate (m/s).
        phi, theta, psi: zyx Euler angles (rad). phi_dot, theta_dot, psi_dot: their rates.
        delta_s, delta_r: Fin angles acting now (rad, saturated).
        nn: Thrust input n|n| of the propeller now (rpm^2).
        dt: Control step (s). decay: Bumpless-offset decay factor over dt.
    """

    V: float
    sched: float
    alpha: float
    u: float
    q: float
    r: float
    z: float
    z_dot: float
    phi: float
    theta: float
    psi: float
    phi_dot: float
    theta_dot: float
    psi_dot: float
    delta_s: float
    delta_r: float
    nn: float
    dt: float
    decay: float


@jitable
def flight_from(x: Vec, probes: Vec, g: Vec, dt: float) -> Flight:
    """Build the flight condition from a 15-entry measurement and the model's x_dot rows.

    The Euler and depth rates are the kinematic rows of the model's x_dot (paper Eqs. 29-31),
    which do not depend on the inputs, so f gives them.

    Args:
        x: Measured 15-entry state (``autopilot.state`` layout).
        probes: Model probe rows (``autopilot.layout`` P_*), 4 x 12.
        g: Packed gains (``Gains.vector``).
        dt: Control step (s).

    Returns:
        The flight condition.
    """
    u, v, w = x[I_U], x[I_V], x[I_W]
    V = max(math.sqrt(u * u + v * v + w * w), g[G_SPEED_MIN])
    fmax = g[G_FIN_MAX]
    n = x[I_N]
    return Flight(
        V,
        max(g[G_SCHED_MIN], min(1.0, V / g[G_SPEED_REF])),
        math.atan2(w, u) if u > 0.0 else 0.0,
        u,
        x[I_Q],
        x[I_R],
        x[I_Z],
        probes[P_F, I_Z],
        x[I_PHI],
        x[I_THETA],
        x[I_PSI],
        probes[P_F, I_PHI],
        probes[P_F, I_THETA],
        probes[P_F, I_PSI],
        max(-fmax, min(fmax, x[I_DS])),
        max(-fmax, min(fmax, x[I_DR])),
        n * abs(n),
        dt,
        math.exp(-dt / g[G_BUMP_TAU]),
    )


@jitable
def invert(
    acc: float, FGb: tuple[float, float, float], e: float, integral: tuple[float, float],
    fl: Flight, g: Vec,
) -> tuple[float, float]:  # fmt: skip
    """One inner loop's inversion (paper Eq. 38) with its integrator's anti-windup.

    Args:
        acc: Desired derivative of the loop's output (rad/s^2).
        FGb: (F, G) of output_dot = F + G delta (G < 0 by the fins' sign convention) and the
            bumpless offset (rad) added to the command.
        e: The loop's error (rad or rad/s); the integrator adds e * dt.
        integral: (the integrator's value, its bound).
        fl: Flight condition.
        g: Packed gains (fin limit, authority floor g_min).

    Returns:
        (raw fin command rad, unsaturated; the new integral). G is floored at -g_min; below
        that the loop has no authority and the integral holds, as it does while the command
        is saturated in the direction the error drives it (raising the integral raises the
        command: d delta / d int = -K / G > 0 in both loops).
    """
    F, G, bump = FGb
    g_min, fmax = g[G_G_MIN], g[G_FIN_MAX]
    raw = (acc - F) / min(G, -g_min) + bump
    hold = -g_min < G or (raw >= fmax and e > 0.0) or (raw <= -fmax and e < 0.0)
    value, lim = integral
    new = value if hold else value + e * fl.dt
    return raw, max(-lim, min(lim, new))
