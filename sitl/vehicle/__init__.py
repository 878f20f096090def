"""The vehicle's logic: modes, arming, the setpoint channels, AUTO, failsafe decisions.

Pure of I/O: no MAVLink, no sockets, no clocks. ``sitl.core.Simulation`` wires it to the
plant and the autopilot; ``sitl.mavlink`` translates wire messages into its inputs.
"""

from sitl.vehicle.channels import ModeLogic
from sitl.vehicle.events import (
    BottomContact,
    Event,
    Fault,
    HomeMoved,
    ItemReached,
    MissionCurrent,
    Notice,
    Severity,
)
from sitl.vehicle.failsafe import GcsAction, GcsFailsafe
from sitl.vehicle.inputs import ManualInput, Outcome, SetpointInput, TurnRequest
from sitl.vehicle.modes import ARDUSUB_MODE_NAMES, Limits, Mode
from sitl.vehicle.settings import Settings

__all__ = [
    "ARDUSUB_MODE_NAMES",
    "BottomContact",
    "Event",
    "Fault",
    "GcsAction",
    "GcsFailsafe",
    "HomeMoved",
    "ItemReached",
    "Limits",
    "ManualInput",
    "MissionCurrent",
    "Mode",
    "ModeLogic",
    "Notice",
    "Outcome",
    "SetpointInput",
    "Settings",
    "Severity",
    "TurnRequest",
]
