"""Nonlinear dynamic inversion autopilot for the REMUS 100 (paper Eqs. 32-62). Pure code.

Public API (contracts: ``notes/contracts.md``)::

    from autopilot import (PitchMode, YawMode, SpeedMode, Setpoint, ActuatorCommand,
                           AutopilotState, Gains, load_gains, initial_state, step,
                           InversionModel)

No module here imports sitl, sockets, clocks, pymavlink or rerun; the vehicle model the
inversion uses is injected through ``InversionModel``.
"""

import importlib
from typing import TYPE_CHECKING, Any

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
from autopilot.types import (
    ActuatorCommand,
    AutopilotState,
    PitchMode,
    Setpoint,
    SpeedMode,
    YawMode,
)

if TYPE_CHECKING:
    from autopilot.inversion import InversionModel
    from autopilot.ndi import initial_state, step

#: Loaded on first use: the control law defines the kernels (and so imports numba, 0.3 s and
#: 50 MiB), which a reader of the gains or the state layout (the recording process) does not
#: need.
_LAZY = {"InversionModel": "autopilot.inversion", "initial_state": "autopilot.ndi",
         "step": "autopilot.ndi"}  # fmt: skip


def __getattr__(name: str) -> Any:
    """``InversionModel``, ``initial_state`` and ``step``, imported on first use."""
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'autopilot' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # later reads find it at once
    return value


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
