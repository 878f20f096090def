"""What happened: the events the vehicle and the simulation core report, in simulated time.

The core collects events while it steps and while it applies commands; whoever drives it
takes them (``Simulation.step`` returns them, ``Simulation.take_events`` drains them). The
MAVLink vehicle turns each kind into its message (a ``Notice`` into STATUSTEXT, ``ItemReached``
into MISSION_ITEM_REACHED, ...); a headless user reads them as values. Nothing here knows
MAVLink: severities are the syslog levels (which MAVLink's MAV_SEVERITY numbers as well).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

from sitl.geo import Home


class Severity(enum.IntEnum):
    """How urgent a notice is (syslog levels, 0 most urgent)."""

    EMERGENCY = 0
    ALERT = 1
    CRITICAL = 2
    ERROR = 3
    WARNING = 4
    NOTICE = 5
    INFO = 6
    DEBUG = 7


@dataclass(frozen=True, slots=True, kw_only=True)
class Notice:
    """A message for the operator (STATUSTEXT on MAVLink).

    Attributes:
        t: Simulated time (s).
        text: What happened, for a person.
        severity: How urgent.
        key: Repeats of a keyed notice are rate-limited (ignored setpoints re-sent by a
            client), None for one-off notices.
    """

    t: float
    text: str
    severity: Severity = Severity.INFO
    key: str | None = None


@dataclass(frozen=True, slots=True, kw_only=True)
class ItemReached:
    """A mission item was reached (``miss_m`` > 0: a waypoint passed outside its radius)."""

    t: float
    seq: int
    miss_m: float = 0.0


@dataclass(frozen=True, slots=True, kw_only=True)
class MissionCurrent:
    """The current mission item or the mission's state (active, complete) changed."""

    t: float
    seq: int


@dataclass(frozen=True, slots=True, kw_only=True)
class HomeMoved:
    """Home was moved (DO_SET_HOME); the NED origin stays where it was."""

    t: float
    home: Home


@dataclass(frozen=True, slots=True, kw_only=True)
class Fault:
    """The plant faulted (pitch guard, non-finite state): the vehicle was reset, disarmed."""

    t: float
    text: str


@dataclass(frozen=True, slots=True, kw_only=True)
class BottomContact:
    """The hull touched the seafloor (stopped there: no tunnelling); ``depth_m`` of the CB."""

    t: float
    depth_m: float


Event = Notice | ItemReached | MissionCurrent | HomeMoved | Fault | BottomContact
