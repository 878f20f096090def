"""Speed channel: rpm straight through, or a surge-speed setpoint inverted to rpm.

The model's surge acceleration is affine in the thrust n|n| (``autopilot.inversion``), so
u_dot_des = u_dot_d + Kp (u_d - u) + Ki int(u_d - u) gives n|n| = (u_dot_des - F) / G_n with
F the surge acceleration at zero thrust (fins as applied) and G_n the model's thrust column.
The engine lag (about 1 s) is left to the integral; Kp is kept well below its bandwidth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.flight import Flight
from autopilot.gains import Gains
from autopilot.inversion import Affine
from autopilot.types import AutopilotState, Setpoint, SpeedMode


@dataclass(slots=True)  # per-step value, never mutated; not frozen: 5x cheaper to build
class SpeedOut:
    """Speed-channel result of one step (fields as in ``AutopilotState``)."""

    u_d: float
    u_int: float
    n_cmd: float


def speed_channel(
    st: AutopilotState, *, sp: Setpoint, g: Gains, fl: Flight, aff: Affine
) -> SpeedOut:
    """One step of the speed channel in the setpoint's mode.

    Args:
        st: Controller state of the previous step.
        sp: Setpoint (speed_mode, rpm, speed used).
        g: Gains and limits.
        fl: Flight condition.
        aff: The model's affine decomposition at the measured state.

    Returns:
        The propeller command (rpm) and the speed-channel states.
    """
    n_max = g.rpm_max
    if sp.speed_mode is SpeedMode.RPM:
        return SpeedOut(fl.u, 0.0, max(-n_max, min(n_max, sp.rpm)))
    if sp.speed_mode is not st.speed_mode:
        u_d, u_int = fl.u, 0.0
    else:
        u_d, u_int = st.u_d, st.u_int
    target = max(0.0, min(g.speed_max, sp.speed))
    step = g.speed_accel * fl.dt
    u_dot_d = max(-step, min(step, target - u_d)) / fl.dt
    u_d += u_dot_d * fl.dt
    e = u_d - fl.u
    acc = u_dot_d + g.speed_kp * e + g.speed_ki * u_int
    if aff.g_n is None:
        raise ValueError("speed mode needs the thrust column: affine_terms(with_thrust=True)")
    # Surge acceleration at zero thrust, fins as applied (f holds the measured thrust).
    G = aff.g_n[0]
    F = aff.f[0] + aff.g_s[0] * fl.delta_s + aff.g_r[0] * fl.delta_r - G * fl.nn
    nn = (acc - F) / G if G > 0.0 else 0.0
    raw = math.copysign(math.sqrt(abs(nn)), nn)
    n = max(-n_max, min(n_max, raw))
    # Anti-windup: hold the integral while the engine command is at its limit.
    if not ((raw >= n_max and e > 0.0) or (raw <= -n_max and e < 0.0)):
        m = g.speed_int_max
        u_int = max(-m, min(m, u_int + e * fl.dt))
    return SpeedOut(u_d, u_int, n)
