"""What a COMMAND_LONG / COMMAND_INT handler gets and gives: its arguments, its ACK, its context.

Shared by the command tables (``sitl.mavlink.commands``, ``sitl.mavlink.maintenance``,
``sitl.mavlink.goto``) so none of them imports another.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl.core import Simulation
from sitl.mavlink.addressing import Ids
from sitl.mavlink.link import Link
from sitl.mavlink.parameters import ParamTable
from sitl.vehicle import Outcome

ACCEPTED, DENIED = mavlink.MAV_RESULT_ACCEPTED, mavlink.MAV_RESULT_DENIED
FAILED, UNSUPPORTED = mavlink.MAV_RESULT_FAILED, mavlink.MAV_RESULT_UNSUPPORTED


@dataclass(frozen=True, slots=True)
class Args:
    """A command's parameters as floats (COMMAND_INT x/y are degE7 integers, kept as is).

    ``frame`` is COMMAND_INT's coordinate frame; COMMAND_LONG has none and reads as
    GLOBAL_RELATIVE_ALT (3), altitudes above home (the water surface).
    """

    command: int
    p: tuple[float, float, float, float, float, float, float]
    is_int: bool
    frame: int = 3


@dataclass(frozen=True, slots=True)
class Ack:
    """COMMAND_ACK result, the reason (STATUSTEXT when not accepted) and what follows it.

    ``then`` holds messages for the sender that go out *after* the COMMAND_ACK, as the
    command protocol says for requests ("ACK the command and then emit the message") and as
    ArduPilot does: a client that waits for the ACK and then for the message sees both.
    """

    result: int
    text: str = ""
    then: tuple[Any, ...] = ()
    after: Callable[[], None] | None = None  # runs once the ACK (and ``then``) is out


class Context(Protocol):
    """What a command needs of the MAVLink vehicle: the simulation, ids, encoders, parameters."""

    @property
    def sim(self) -> Simulation:
        """The simulation core the commands act on."""
        ...

    @property
    def ids(self) -> Ids:
        """The vehicle's own ids."""
        ...

    @property
    def params(self) -> ParamTable:
        """The parameter table (calibrations write to it)."""
        ...

    def message_now(self, msgid: int) -> Any:
        """One message as it would be streamed now; None if there is none."""
        ...

    def save_params(self) -> None:
        """Keep the parameter file current (after a calibration)."""
        ...

    def reboot(self) -> None:
        """Restart the vehicle in place (MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN)."""
        ...


Handler = Callable[[Context, Link, Args], Ack]


def ack_of(out: Outcome, refused: int = DENIED) -> Ack:
    """ACCEPTED for an accepted outcome, else ``refused``; the outcome's text as the reason."""
    return Ack(ACCEPTED if out.ok else refused, out.text)
