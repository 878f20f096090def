"""Reference models: smooth, rate- and acceleration-limited desired trajectories.

A second-order model with both poles at -omega for small errors (x_dd = omega^2 e -
2 omega x_d_dot), and a square-root velocity law for large ones, so that a step never asks
for more than ``a_max`` nor overshoots when the acceleration limit is active (the
``sqrt_controller`` shape of ArduPilot's AC_PosControl). It returns the desired value and
its first two derivatives, which the NDI loops use as feedforward (paper Eqs. 41, 49, 62).

``ref_advance`` is the ``jitable`` form the compiled control law calls (all arguments
positional, numba has no keyword-only ones); ``ref_step`` is its keyword API for Python.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from autopilot.angles import ssa
from autopilot.jit import jitable

#: Fraction of a_max the square-root braking curve plans with; the rest absorbs the lag of
#: the velocity loop so that the reference does not overshoot.
_BRAKE_FRACTION = 0.7


class Ref(NamedTuple):
    """A reference sample: value x, rate v = x_dot, acceleration a = x_ddot (units of x)."""

    x: float
    v: float
    a: float


@jitable
def ref_advance(  # positional: numba compiles no keyword-only arguments
    x: float, v: float, target: float, omega: float, v_max: float, a_max: float,
    a_min: float, dt: float, wrap: bool,
) -> Ref:  # fmt: skip
    """``ref_step`` with every argument positional and ``a_min`` given (see there)."""
    e = ssa(target - x) if wrap else target - x
    p = 0.5 * omega  # position gain; with the velocity gain 2 omega: poles at -omega, -omega
    # Braking toward a target above needs negative acceleration, and vice versa.
    a_brake = _BRAKE_FRACTION * (a_min if e > 0.0 else a_max)
    linear = a_brake / (p * p)
    ae = abs(e)
    if ae > linear:
        v_star = math.copysign(math.sqrt(2.0 * a_brake * (ae - 0.5 * linear)), e)
    else:
        v_star = p * e
    v_star = max(-v_max, min(v_max, v_star))
    a = 2.0 * omega * (v_star - v)
    a = max(-a_min, min(a_max, a))
    # No hard clip on the rate: a reference that starts beyond v_max (re-initialised from a
    # fast-moving vehicle) comes back within the acceleration limit, without an impulse.
    v_new = v + a * dt
    x_new = x + 0.5 * (v + v_new) * dt
    if wrap:
        x_new = ssa(x_new)
    return Ref(x_new, v_new, (v_new - v) / dt)


def ref_step(
    x: float, v: float, target: float, *, omega: float, v_max: float, a_max: float,
    dt: float, a_min: float | None = None, wrap: bool = False,
) -> Ref:  # fmt: skip
    """Advance a reference model one step toward a target.

    Args:
        x: Current reference value.
        v: Its rate (per s).
        target: Raw setpoint (the paper's ``_ref``).
        omega: Small-signal bandwidth (rad/s), critically damped.
        v_max: Rate limit (>= 0).
        a_max: Largest positive acceleration (> 0).
        dt: Step (s).
        a_min: Magnitude of the largest negative acceleration (> 0); None for a_max. An
            asymmetric pair follows an actuator whose trim is off-centre.
        wrap: Treat x as an angle (rad): errors the short way, x kept in [-pi, pi).

    Returns:
        The reference after the step, with the acceleration used over it.
    """
    a_neg = a_max if a_min is None else a_min
    return ref_advance(x, v, target, omega, v_max, a_max, a_neg, dt, wrap)
