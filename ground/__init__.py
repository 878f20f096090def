"""Ground control for ArduSub-compatible vehicles: a client library and the remus-ground CLI.

``from ground import Vehicle, Near`` is the usual start; see :mod:`ground.vehicle`.
"""

from ground.commands import Confirmation
from ground.conditions import Above, Below, Equals, Near, NearAngle
from ground.errors import (
    CommandDenied,
    ConnectError,
    GroundError,
    LinkLostError,
    MissionError,
    ScenarioError,
    TelemetryLost,
    WaitTimeout,
)
from ground.telemetry import SubMode, Telemetry
from ground.texts import VehicleText
from ground.vehicle import Vehicle
from ground.waits import Decision, Wait

__all__ = [
    "Above",
    "Below",
    "CommandDenied",
    "Confirmation",
    "ConnectError",
    "Decision",
    "Equals",
    "GroundError",
    "LinkLostError",
    "MissionError",
    "Near",
    "NearAngle",
    "ScenarioError",
    "SubMode",
    "Telemetry",
    "TelemetryLost",
    "Vehicle",
    "VehicleText",
    "Wait",
    "WaitTimeout",
]
