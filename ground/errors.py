"""Exceptions raised by the ground client (never sys.exit: the CLI turns them into one line)."""

from __future__ import annotations


class GroundError(Exception):
    """Base class of every error the ground package raises on purpose."""


class ConnectError(GroundError):
    """No heartbeat from a vehicle arrived on the URL within the timeout."""


class LinkLostError(GroundError):
    """The vehicle stopped sending (no message for the link-loss timeout, in wall time)."""


class CommandDenied(GroundError):  # noqa: N818  (the name reads as the MAVLink result)
    """The vehicle refused a command or setpoint (COMMAND_ACK not ACCEPTED, or no echo).

    Attributes:
        reason: the vehicle's STATUSTEXT explaining the refusal, if one arrived.
    """

    def __init__(self, message: str, *, reason: str | None = None) -> None:
        super().__init__(f"{message}: {reason}" if reason else message)
        self.reason = reason


class WaitTimeout(GroundError):  # noqa: N818  (reads as "the wait timed out")
    """A wait_until condition was not met within its simulated-time budget."""


class MissionError(GroundError):
    """A mission upload, download or file could not be handled."""


class ScenarioError(GroundError):
    """A scenario file is malformed (the message names the key path)."""


class TelemetryLost(LinkLostError):  # noqa: N818  (reads as what happened)
    """Telemetry messages went missing (sequence gaps) during a lock-step run.

    A repeatable run evaluates every sample; with some lost, the result could differ from
    run to run, so the run stops instead of printing an unrepeatable result.
    """
