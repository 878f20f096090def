"""The flight condition one control step works from: speed, attitude, rates, schedule."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from autopilot.gains import Gains
from autopilot.inversion import Affine


@dataclass(slots=True)  # per-step value, never mutated; not frozen: 5x cheaper to build
class Flight:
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


def flight_from(x: npt.NDArray[np.float64], *, g: Gains, aff: Affine, dt: float) -> Flight:
    """Build the flight condition from a 15-entry measurement and the model's x_dot rows.

    The Euler and depth rates are the kinematic rows of the model's x_dot (paper Eqs. 29-31),
    which do not depend on the inputs, so f gives them.
    """
    xs: list[float] = x[:15].tolist()
    u, v, w = xs[0], xs[1], xs[2]
    V = max(math.sqrt(u * u + v * v + w * w), g.speed_min)
    fmax = g.fin_max
    f = aff.f
    n = xs[14]
    return Flight(
        V=V,
        sched=max(g.sched_min, min(1.0, V / g.speed_ref)),
        alpha=math.atan2(w, u) if u > 0.0 else 0.0,
        u=u,
        q=xs[4],
        r=xs[5],
        z=xs[8],
        z_dot=f[8],
        phi=xs[9],
        theta=xs[10],
        psi=xs[11],
        phi_dot=f[9],
        theta_dot=f[10],
        psi_dot=f[11],
        delta_s=max(-fmax, min(fmax, xs[12])),
        delta_r=max(-fmax, min(fmax, xs[13])),
        nn=n * abs(n),
        dt=dt,
        decay=math.exp(-dt / g.bump_tau),
    )
