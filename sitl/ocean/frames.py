"""Body FRD <-> NED rotations of a 15-entry state's attitude, for the ocean kernels and the IMU.

R = J1(phi, theta, psi) of the plant's Eq. 29 (zyx Euler angles) takes body vectors to NED.
They are ``jitable``: inlined into the compiled code that calls them (the ocean's kernels,
the compiled telemetry's IMU), plain Python from Python (``sitl.core.imu``).
"""

from __future__ import annotations

import math
from typing import Any

from autopilot.jit import jitable
from autopilot.state import I_PHI, I_PSI, I_THETA, I_U, I_V, I_W


@jitable
def rotation(phi: float, theta: float, psi: float) -> tuple[float, ...]:
    """The nine entries of R (row-major) for zyx Euler angles (rad)."""
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    return (
        cp * ct, cp * st * sf - sp * cf, sp * sf + cp * cf * st,
        sp * ct, cp * cf + sf * st * sp, st * sp * cf - cp * sf,
        -st, ct * sf, ct * cf,
    )  # fmt: skip


@jitable
def body_to_ned(s: Any, x: float, y: float, z: float) -> tuple[float, float, float]:
    """R v for a body vector v = (x, y, z) at the attitude of state s; returns (N, E, D)."""
    r = rotation(s[I_PHI], s[I_THETA], s[I_PSI])
    return (
        r[0] * x + r[1] * y + r[2] * z,
        r[3] * x + r[4] * y + r[5] * z,
        r[6] * x + r[7] * y + r[8] * z,
    )


@jitable
def ned_to_body(s: Any, n: float, e: float, d: float) -> tuple[float, float, float]:
    """R^T v for a NED vector v = (n, e, d) at the attitude of state s; returns body (x, y, z)."""
    r = rotation(s[I_PHI], s[I_THETA], s[I_PSI])
    return (
        r[0] * n + r[3] * e + r[6] * d,
        r[1] * n + r[4] * e + r[7] * d,
        r[2] * n + r[5] * e + r[8] * d,
    )


def water_relative(s, current_ned):  # type: ignore[no-untyped-def]
    """A copy of a state with its body velocity taken relative to the water (nu - R^T v_c).

    What the autopilot's NDI should measure in a current: it inverts the still-water model,
    whose hydrodynamic terms need the velocity through the water (the kernel's nu_r); fed the
    velocity over ground it sees a sideslip that is not there.

    Args:
        s: Full state (velocity over ground); not modified.
        current_ned: Water velocity (NED, m/s, 3 floats) or None for still water.

    Returns:
        A new state array.
    """
    out = s.copy()
    if current_ned is not None:
        uc, vc, wc = ned_to_body(s, current_ned[0], current_ned[1], current_ned[2])
        out[I_U], out[I_V], out[I_W] = s[I_U] - uc, s[I_V] - vc, s[I_W] - wc
    return out
