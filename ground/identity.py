"""Which kind of vehicle is on the link, from its HEARTBEAT and AUTOPILOT_VERSION.

What it decides: whether the vehicle echoes accepted setpoints (POSITION_TARGET_GLOBAL_INT,
POSITION_TARGET_LOCAL_NED, ATTITUDE_TARGET) and whether simulated time can be paused and
stepped (lock-step). remus-sitl puts ``remus`` and its version in AUTOPILOT_VERSION's
``flight_custom_version`` (where ArduPilot puts its 8-character git hash) and does both.
ArduSub (HEARTBEAT autopilot ARDUPILOTMEGA, type SUBMARINE) sends none of the three echoes
(``GCS_MAVLINK_Sub`` does not implement them, even on request), so setpoints are confirmed
from NAV_CONTROLLER_OUTPUT or returned "sent, unconfirmed". Anything else is learned from its
first setpoint.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from ground.commands import Context, request_message
from ground.errors import CommandDenied

ML = mavlink  # the MAVLink 2 dialect, whatever pymavlink's default (MAVLINK20)
#: Prefix of remus-sitl's AUTOPILOT_VERSION.flight_custom_version ("remus010").
REMUS_CUSTOM_PREFIX = "remus"


class Kind(enum.Enum):
    """The vehicle families the client tells apart."""

    REMUS_SITL = "remus-sitl"
    ARDUSUB = "ArduSub"
    OTHER = "an unidentified vehicle"


@dataclass(frozen=True, slots=True, kw_only=True)
class Identity:
    """What the client knows about the vehicle.

    Attributes:
        kind: the family.
        custom_version: AUTOPILOT_VERSION.flight_custom_version as text ("" if not sent).
    """

    kind: Kind
    custom_version: str = ""

    @property
    def echoes(self) -> bool | None:
        """Whether accepted setpoints are echoed (None: unknown, learn from the first one)."""
        return {Kind.REMUS_SITL: True, Kind.ARDUSUB: False}.get(self.kind)

    @property
    def steppable(self) -> bool:
        """Whether simulated time can be paused and stepped (SIM_PAUSE / SIM_STEP)."""
        return self.kind is Kind.REMUS_SITL


def custom_version_text(msg: Any) -> str:
    """AUTOPILOT_VERSION.flight_custom_version (8 bytes) as text, NULs stripped."""
    raw = bytes(int(b) & 0xFF for b in msg.flight_custom_version)
    return raw.rstrip(b"\x00").decode("ascii", "replace")


def classify(heartbeat: Any, version: Any | None) -> Identity:
    """Identity from the vehicle's HEARTBEAT and its AUTOPILOT_VERSION (None if it sent none)."""
    custom = custom_version_text(version) if version is not None else ""
    if custom.startswith(REMUS_CUSTOM_PREFIX):
        return Identity(kind=Kind.REMUS_SITL, custom_version=custom)
    ardupilot = heartbeat.autopilot == ML.MAV_AUTOPILOT_ARDUPILOTMEGA
    if ardupilot and heartbeat.type == ML.MAV_TYPE_SUBMARINE:
        return Identity(kind=Kind.ARDUSUB, custom_version=custom)
    return Identity(kind=Kind.OTHER, custom_version=custom)


def identify(ctx: Context, heartbeat: Any) -> Identity:
    """Ask for AUTOPILOT_VERSION (MAV_CMD_REQUEST_MESSAGE 148) and classify the vehicle.

    A vehicle that refuses or does not answer within the ACK timeout is classified from its
    HEARTBEAT alone.
    """
    try:
        version = request_message(ctx, ML.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    except CommandDenied:
        version = None
    return classify(heartbeat, version)
