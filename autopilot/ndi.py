"""The autopilot step: pitch plane, yaw plane and speed, composed (pure; no clocks or I/O).

``step(state, measurement=..., setpoint=..., gains=..., model=..., dt=...)`` returns the
actuator command and the next state. The model is injected (``InversionModel``), so the
autopilot never holds a second copy of the physics. Feedback poles are scheduled on speed:
every K_i at the reference speed is multiplied by sched^i with sched = V / speed_ref (clipped
to [sched_min, 1]), which scales all closed-loop poles by sched (NDI makes each loop linear).

The per-step math is the compiled ``autopilot.law.control_law``; this module is its Python
API: it asks the injected model for its probe rows, packs the frozen dataclasses
(``autopilot.layout``) and unpacks the result.
"""

from __future__ import annotations

from typing import TypeAlias

import numpy as np
import numpy.typing as npt

from autopilot.gains import Gains
from autopilot.inversion import InversionModel, probe_rows
from autopilot.law import control_law, initial_state_into
from autopilot.layout import N_AP, command_of, pack_setpoint, pack_state, unpack_state
from autopilot.state import N_STATE
from autopilot.types import ActuatorCommand, AutopilotState, Setpoint, SpeedMode

Vec: TypeAlias = npt.NDArray[np.float64]


def initial_state(measurement: Vec) -> AutopilotState:
    """A bumpless start: references at the measured state, integrators empty, modes MANUAL.

    Args:
        measurement: Full 15-entry plant state [u v w p q r x y z phi theta psi delta_s
            delta_r n] (body m/s, rad/s; NED m; rad; rpm).

    Returns:
        The controller state. The first step in an automatic mode re-initialises its
        references from the measurement again and hands over from the measured fin angles.
    """
    out = np.empty(N_AP)
    initial_state_into(np.asarray(measurement, dtype=np.float64), out)
    return unpack_state(out)


def step(
    state: AutopilotState, *, measurement: Vec, setpoint: Setpoint, gains: Gains,
    model: InversionModel, dt: float,
) -> tuple[ActuatorCommand, AutopilotState]:  # fmt: skip
    """One control step.

    Args:
        state: Controller state from ``initial_state`` or the previous step.
        measurement: Full 15-entry plant state (true states, as in the paper).
        setpoint: Raw setpoints and modes; clamped to the gains' limits here.
        gains: Gains and limits (``fin_max`` must be the vehicle's fin limit).
        model: Vehicle model the dynamic inversion uses.
        dt: Control step (s), > 0.

    Returns:
        The actuator command (always within the limits) and the next state.
    """
    if not dt > 0.0:
        raise ValueError(f"dt must be > 0, got {dt}")
    x = _as_state(measurement)
    rows = probe_rows(model, x, with_thrust=setpoint.speed_mode is SpeedMode.SPEED)
    out = np.empty(N_AP)
    control_law(x, rows, pack_setpoint(setpoint), gains.vector, pack_state(state), float(dt), out)
    return command_of(out), unpack_state(out)


def _as_state(measurement: Vec) -> Vec:
    """The measurement as the one array type the compiled law is specialised for.

    A writable C-contiguous float64 vector passes through; anything else (a read-only or
    strided view, a list) is copied, so that no second specialisation is ever compiled.
    """
    m = measurement
    if isinstance(m, np.ndarray) and m.dtype == np.float64 and m.ndim == 1:
        f = m.flags
        if f.c_contiguous and f.writeable and m.shape[0] >= N_STATE:
            return m
    return np.array(m[:N_STATE], dtype=np.float64)
