"""Nonlinear dynamic inversion autopilot for the REMUS 100 (paper Eqs. 32-62). Pure code.

Public API (contracts: ``notes/contracts.md``)::

    from autopilot import (PitchMode, YawMode, SpeedMode, Setpoint, ActuatorCommand,
                           AutopilotState, Gains, load_gains, initial_state, step,
                           InversionModel)

No module here imports sitl, sockets, clocks, pymavlink or rerun; the vehicle model the
inversion uses is injected through ``InversionModel``.
"""

from autopilot.gains import (
    PARAM_RANGES,
    PARAM_UNITS,
    PARAMS,
    Gains,
    GainsFileError,
    gains_from_params,
    gains_to_params,
    load_gains,
)
from autopilot.inversion import InversionModel
from autopilot.ndi import initial_state, step
from autopilot.types import (
    ActuatorCommand,
    AutopilotState,
    PitchMode,
    Setpoint,
    SpeedMode,
    YawMode,
)

__all__ = [
    "PARAMS",
    "PARAM_RANGES",
    "PARAM_UNITS",
    "ActuatorCommand",
    "AutopilotState",
    "Gains",
    "GainsFileError",
    "InversionModel",
    "PitchMode",
    "Setpoint",
    "SpeedMode",
    "YawMode",
    "gains_from_params",
    "gains_to_params",
    "initial_state",
    "load_gains",
    "step",
]
